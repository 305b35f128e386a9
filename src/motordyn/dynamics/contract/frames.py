"""Reference frames of the frame terms, and the change between them (Pinocchio's conventions).

A frame term (``dyn.frame_jacobian``, ``frame_velocity``, ``frame_acceleration``,
``frame_jacobian_time_derivative``) is a 6-vector or 6-row matrix in Pinocchio's row order,
**linear then angular**, in one of three references:

``"world"``
    World axes, about the world origin: the twist ``[v_O; ω]``, ``v_O`` the velocity of the
    body point passing through the world origin (Pinocchio's ``WORLD``; motordyn's world twist
    ``[ω; v_O]`` with its halves swapped).
``"local_world_aligned"``
    World axes, at the frame's origin ``p``: ``[ṗ; ω]`` (``LOCAL_WORLD_ALIGNED``).
``"local"``
    The frame's own axes, at its origin: ``[Rᵀ ṗ; Rᵀ ω]`` (``LOCAL``).

Accelerations are spatial by default, as Pinocchio's ``getFrameAcceleration``: the world
reference is the rate of the world twist, ``local`` the rate of the local twist, and
``local_world_aligned`` the local one turned into world axes (so its linear part is
``p̈ - ω × ṗ``, not ``p̈``).  ``classical=True`` adds ``ω × v`` to the linear part
(``getFrameClassicalAcceleration``): ``p̈`` in ``local_world_aligned``.  The rates of the
Jacobians are their time derivatives along the motion in every reference, as Pinocchio's
``getFrameJacobianTimeVariation``, so ``J a + J̇ v`` is the spatial acceleration in
``"world"`` and ``"local"`` and the classical one in ``"local_world_aligned"``.

This module holds the validation of a reference and the conversions from the
local-world-aligned quantities that a backend may compute first (the MuJoCo backend does).
"""

from __future__ import annotations

import difflib

import numpy as np

__all__ = ["REFERENCES", "reference_name", "classical_flag", "from_aligned", "aligned_rate_to",
           "add_classical"]

#: the references of the frame terms, as Pinocchio's ``ReferenceFrame``
REFERENCES = ("world", "local", "local_world_aligned")


def reference_name(reference):
    """``reference`` checked: one of :data:`REFERENCES`, else a ``ValueError`` that suggests one.

    Parameters
    ----------
    reference : str

    Returns
    -------
    str
    """
    if isinstance(reference, str) and reference in REFERENCES:
        return reference
    near = difflib.get_close_matches(str(reference), REFERENCES, n=1, cutoff=0.4)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    raise ValueError(f"reference: expected one of {REFERENCES}, got {reference!r}{hint}")


def classical_flag(classical):
    """``classical`` checked: a bool (``True``, ``False`` or a numpy bool), else a ``TypeError``.

    Parameters
    ----------
    classical : bool

    Returns
    -------
    bool
    """
    if isinstance(classical, (bool, np.bool_)):
        return bool(classical)
    raise TypeError(f"classical: expected True or False, got {classical!r}")


def _cross_rows(a, x):
    """``a × x`` for 3-vectors ``a`` (B, 3) and 3-row blocks ``x`` (B, 3) or (B, 3, k)."""
    if x.ndim == 2:
        return np.cross(a, x)
    return np.swapaxes(np.cross(a[:, None], np.swapaxes(x, 1, 2)), 1, 2)


def _turn(R, x):
    """``Rᵀ`` applied to both 3-row halves of ``x`` (B, 6) or (B, 6, k)."""
    Rt = np.swapaxes(R, 1, 2)
    return np.concatenate([np.einsum("bij,bj...->bi...", Rt, x[:, :3]),
                           np.einsum("bij,bj...->bi...", Rt, x[:, 3:])], axis=1)


def from_aligned(x, X, reference):
    """Linear-first quantities at the frame's origin in world axes, moved to ``reference``.

    Velocities, spatial accelerations and Jacobian columns move alike: ``"world"`` takes the
    linear part back to the world origin, ``v_O = v_p - ω × p``; ``"local"`` turns both halves
    into the frame's axes.

    Parameters
    ----------
    x : ndarray, shape (B, 6) or (B, 6, k)
        In ``"local_world_aligned"``.
    X : ndarray, shape (B, 4, 4)
        The frame's placements (world from frame).
    reference : str
        One of :data:`REFERENCES`.

    Returns
    -------
    ndarray, the shape of ``x``
    """
    if reference == "local_world_aligned":
        return x
    if reference == "local":
        return _turn(X[:, :3, :3], x)
    out = x.copy()
    out[:, :3] += _cross_rows(X[:, :3, 3], x[:, 3:])               # v_O = v_p - ω × p = v_p + p × ω
    return out


def aligned_rate_to(dJ, J, X, vel, reference):
    """The time derivative of a Jacobian in ``reference``, from it and its rate in ``"local_world_aligned"``.

    With ``ṗ`` and ``ω`` the frame's velocity (``vel``, local-world-aligned): ``"world"``
    ``J̇_lin - J̇_ang × p - J_ang × ṗ`` (the rate of ``J_lin - J_ang × p``); ``"local"``
    ``Rᵀ (J̇ - ω × J)`` for each half (``Ṙᵀ = -Rᵀ [ω]×``).

    Parameters
    ----------
    dJ, J : ndarray, shape (B, 6, nv)
        The rate and the Jacobian in ``"local_world_aligned"``.
    X : ndarray, shape (B, 4, 4)
    vel : ndarray, shape (B, 6)
        The frame velocity ``[ṗ; ω]``.
    reference : str

    Returns
    -------
    ndarray, shape (B, 6, nv)
    """
    if reference == "local_world_aligned":
        return dJ
    w = vel[:, 3:]
    if reference == "local":
        return _turn(X[:, :3, :3], dJ - np.concatenate([_cross_rows(w, J[:, :3]), _cross_rows(w, J[:, 3:])], 1))
    out = dJ.copy()
    p, pdot = X[:, :3, 3], vel[:, :3]
    out[:, :3] += _cross_rows(p, dJ[:, 3:]) + _cross_rows(pdot, J[:, 3:])   # -a × p = p × a
    return out


def add_classical(acc, vel):
    """The classical acceleration ``[a_lin + ω × v_lin; a_ang]`` from the spatial one, in one reference.

    Parameters
    ----------
    acc, vel : ndarray, shape (B, 6)
        The spatial acceleration and the velocity, linear first, in the same reference.

    Returns
    -------
    ndarray, shape (B, 6)
    """
    out = acc.copy()
    out[:, :3] += np.cross(vel[:, 3:], vel[:, :3])
    return out

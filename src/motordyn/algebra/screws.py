"""Operations on 6-vectors of the motor algebra: bracket, co-bracket, pairing, inertia map.

Twists and lines are ``[ω; v]`` (``s = ω + I v``), wrenches and momenta ``[τ; f]``
(``w = τ + I f``), both angular-first as in the article (Eqs. 10, 14); see
``docs/conventions.md``.  Every function broadcasts over leading batch axes.  Re-exported
by :mod:`motordyn.algebra`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bracket", "cobracket", "pair", "skew", "inertia", "inertia_parts", "inertia_inverse"]


def bracket(a, b):
    """Lie bracket of twists, ``[a, b] = ½ (b a - a b)`` (Eqs. 19-20).

    ``[ωa; va], [ωb; vb] ↦ [ωa × ωb; va × ωb + ωa × vb]`` (Pinocchio's ``Motion.cross``).

    Parameters
    ----------
    a, b : array_like, shape (..., 6)
        Twists or lines.

    Returns
    -------
    ndarray, shape (..., 6)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    wa, va, wb, vb = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([np.cross(wa, wb), np.cross(va, wb) + np.cross(wa, vb)], axis=-1)


def cobracket(s, w):
    """Lie co-bracket of a twist and a wrench (Eq. 21).

    ``[ω; v], [τ; f] ↦ [ω × τ + v × f; ω × f]``; dual to the bracket:
    ``pair(cobracket(s, w), t) = -pair(w, bracket(s, t))``.

    Parameters
    ----------
    s : array_like, shape (..., 6)
        Twist.
    w : array_like, shape (..., 6)
        Wrench ``[τ; f]``.

    Returns
    -------
    ndarray, shape (..., 6)
    """
    s, w = np.asarray(s, dtype=float), np.asarray(w, dtype=float)
    om, v, tau, f = s[..., :3], s[..., 3:], w[..., :3], w[..., 3:]
    return np.concatenate([np.cross(om, tau) + np.cross(v, f), np.cross(om, f)], axis=-1)


def pair(w, s):
    """Twist-wrench pairing ``w · s = τ·ω + f·v`` (Eqs. 12, 16): power, or a joint torque.

    Parameters
    ----------
    w : array_like, shape (..., 6)
        Wrench or momentum ``[τ; f]``.
    s : array_like, shape (..., 6)
        Twist or line ``[ω; v]``.

    Returns
    -------
    ndarray, shape (...)
    """
    return np.einsum("...i,...i->...", w, s)


def skew(c):
    """Cross-product matrices ``[c]×`` of 3-vectors.

    Parameters
    ----------
    c : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    z = np.zeros(c.shape[:-1])
    return np.stack([z, -c[..., 2], c[..., 1], c[..., 2], z, -c[..., 0],
                     -c[..., 1], c[..., 0], z], axis=-1).reshape(c.shape[:-1] + (3, 3))


def inertia(mass, com, inertia_com):
    """Inertia map ``N`` as a 6x6 matrix on angular-first twists (Eq. 11).

    ``N = [[I_o, m [c]×], [m [c]×ᵀ, m 1]]`` where ``I_o = I_c - m [c]×²`` is the rotational
    inertia about the frame origin (not about the centre of mass ``c``).

    Parameters
    ----------
    mass : array_like, shape (...)
    com : array_like, shape (..., 3)
        Centre of mass in the frame of the twist.
    inertia_com : array_like, shape (..., 3, 3)
        Rotational inertia about the centre of mass, in the same frame's axes.

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    m = np.asarray(mass, dtype=float)[..., None, None]
    cx = skew(np.asarray(com, dtype=float))
    N = np.empty(cx.shape[:-2] + (6, 6))
    N[..., :3, :3] = np.asarray(inertia_com, dtype=float) - m * cx @ cx
    N[..., :3, 3:] = m * cx
    N[..., 3:, :3] = -m * cx
    N[..., 3:, 3:] = m * np.eye(3)
    return N


def inertia_parts(N):
    """``(mass, com, inertia_com)`` of inertia maps: the inverse of :func:`inertia`.

    A massless map (``m = 0``) has its centre of mass at the origin.

    Parameters
    ----------
    N : array_like, shape (..., 6, 6)

    Returns
    -------
    mass : ndarray, shape (...)
    com : ndarray, shape (..., 3)
    inertia_com : ndarray, shape (..., 3, 3)
    """
    N = np.asarray(N, dtype=float)
    mass = N[..., 3, 3]
    safe = np.where(mass > 0, mass, 1.0)
    com = np.stack([N[..., 2, 4], N[..., 0, 5], N[..., 1, 3]], axis=-1) / safe[..., None]
    cx = skew(com)
    return mass, com, N[..., :3, :3] + mass[..., None, None] * cx @ cx


def inertia_inverse(N):
    """Inverse inertia map ``N⁻¹`` (momentum → twist), by a Cholesky solve.

    Parameters
    ----------
    N : array_like, shape (..., 6, 6)
        Positive definite inertia maps (a body with mass and a full-rank inertia).

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    L = np.linalg.cholesky(N)
    Linv = np.linalg.solve(L, np.broadcast_to(np.eye(6), N.shape))
    return np.swapaxes(Linv, -1, -2) @ Linv

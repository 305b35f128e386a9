"""Rigid contacts: the :class:`Contact` type and the constrained solve every backend shares.

A contact holds a named frame (:mod:`motordyn.model.frames`) rigidly:

``Contact(frame, "3d")``
    the frame's origin does not accelerate: its classical acceleration ``p̈`` is zero (3 rows);
``Contact(frame, "6d")``
    the frame does not accelerate at all: its spatial acceleration is zero (6 rows, linear
    then angular).

Both in the frame's local-world-aligned axes (world axes at the frame's origin), as Pinocchio's
``RigidConstraintModel(CONTACT_3D / CONTACT_6D, ..., LOCAL_WORLD_ALIGNED)``.  Stacking the rows
of ``contacts`` in order gives the constraint ``J q̈ + γ = b`` (``J`` the frames' Jacobians,
``γ = J̇ v`` their accelerations at ``q̈ = 0``, ``b`` a desired constraint acceleration, zero by
default), and the forces ``λ`` act as ``M q̈ + h = τ + Jᵀ λ``: a 3d contact's force is the
3-vector applied at the frame's origin, a 6d contact's the wrench ``[f; n]`` about it, world
axes.  The solve (:func:`kkt_solve`) eliminates ``q̈`` through the Schur complement, the
Delassus matrix ``S = J M⁻¹ Jᵀ``:

    ``S λ = b - γ - J M⁻¹ (τ - h)``,  ``q̈ = M⁻¹ (τ - h + Jᵀ λ)``,

both factorizations by Cholesky under the one rule of :mod:`motordyn.dynamics.contract.solve`.
Redundant contacts (``J`` not of full row rank, so ``S`` singular: the same point held twice,
a 6d and a 3d contact on one frame, a frame fixed to the world, four contacts on one rigid
body) leave ``λ`` undetermined; they are refused with a :class:`RedundantContactsError` that
names the contacts involved, never answered with NaN or an arbitrary split of the force.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from motordyn.dynamics.contract.solve import MAX_CONDITION, cholesky_factor, refuse

__all__ = ["Contact", "KINDS", "RedundantContactsError", "contact_list", "kkt_solve", "refuse_redundant",
           "triangular_solve"]

#: the kinds of contact and their number of constraint rows
KINDS = {"3d": 3, "6d": 6}


@dataclasses.dataclass(frozen=True)
class Contact:
    """A rigid contact on a named frame (see the module docstring).

    Parameters
    ----------
    frame : str or int
        A name of ``dyn.frame_names`` or its index (checked against the robot when used).
    kind : {"3d", "6d"}
        ``"3d"``: the frame's origin is held (zero classical acceleration, a 3-vector force);
        ``"6d"``: the whole frame is held (zero spatial acceleration, a 6-vector wrench).

    Attributes
    ----------
    size : int
        The number of constraint rows and force components, 3 or 6.

    Examples
    --------
    >>> Contact("FL_FOOT", "3d").size
    3
    """

    frame: str | int
    kind: str

    def __post_init__(self):
        if isinstance(self.frame, bool) or not isinstance(self.frame, (str, int, np.integer)):
            raise TypeError(f"frame: expected a frame name (str) or index (int), got {self.frame!r}")
        if not (isinstance(self.kind, str) and self.kind in KINDS):
            raise ValueError(f"kind: expected one of {tuple(KINDS)}, got {self.kind!r}")

    @property
    def size(self):
        """The number of constraint rows, 3 or 6."""
        return KINDS[self.kind]

    def __str__(self):
        return f"{self.frame!r} ({self.kind})"


class RedundantContactsError(np.linalg.LinAlgError, ValueError):
    """Contacts whose constraint rows are linearly dependent (``J`` rank-deficient): the forces are undetermined.

    Attributes
    ----------
    bad : ndarray of bool, shape (B,)
        Which states of the batch were refused.
    contacts : tuple of Contact
        The contacts involved at the first refused state.
    """

    def __init__(self, message, bad=None, contacts=()):
        super().__init__(message)
        self.bad, self.contacts = bad, tuple(contacts)


def contact_list(contacts):
    """``contacts`` checked: a tuple of :class:`Contact` (one contact alone is accepted too).

    Parameters
    ----------
    contacts : Contact or sequence of Contact

    Returns
    -------
    tuple of Contact

    Raises
    ------
    TypeError
        An element that is not a :class:`Contact`.
    """
    if isinstance(contacts, Contact):
        return (contacts,)
    if isinstance(contacts, (str, bytes)) or not hasattr(contacts, "__iter__"):
        raise TypeError(f"contacts: expected a sequence of motordyn.Contact, got {contacts!r}")
    out = tuple(contacts)
    for k, c in enumerate(out):
        if not isinstance(c, Contact):
            raise TypeError(f"contacts[{k}]: expected a motordyn.Contact(frame, kind), got {c!r}")
    return out


def triangular_solve(U, b):
    """``(U Uᵀ)⁻¹ b`` for the factors of :func:`~motordyn.dynamics.contract.solve.cholesky_factor`.

    Parameters
    ----------
    U : ndarray, shape (B, n, n)
    b : ndarray, shape (B, n, k)

    Returns
    -------
    ndarray, shape (B, n, k)
    """
    if U.shape[-1] == 0:
        return np.zeros_like(b)
    return np.linalg.solve(np.swapaxes(U, -1, -2), np.linalg.solve(U, b))


def refuse_redundant(S, q, source, contacts, bad=None):
    """Raise :class:`RedundantContactsError` where the rule refuses a Delassus matrix ``S``.

    The rule is the mass matrix's (:mod:`motordyn.dynamics.contract.solve`): Cholesky fails,
    or its diagonal spans more than ``√MAX_CONDITION``.  The message names the contacts whose
    rows carry the null direction of ``S`` at the first refused state.

    Parameters
    ----------
    S : ndarray, shape (B, m, m)
        ``J M⁻¹ Jᵀ``, symmetric.
    q : ndarray, shape (B, nq)
    source : str
    contacts : tuple of Contact
    bad : ndarray of bool, shape (B,), optional
        The rule's verdict, if already computed.
    """
    if bad is None:
        bad = cholesky_factor(S)[1]
    if not np.any(bad):
        return
    k = int(np.argmax(bad))
    with np.errstate(all="ignore"):
        Sk = np.where(np.isfinite(S[k]), S[k], 0.0)
        w, z = np.linalg.eigh(0.5 * (Sk + Sk.T))
    null = np.abs(z[:, 0])
    owner = np.repeat(np.arange(len(contacts)), [c.size for c in contacts])
    share = np.array([null[owner == i].max() for i in range(len(contacts))])
    involved = tuple(c for c, s in zip(contacts, share) if s > 1e-3 * share.max())
    where = f" at configuration q = {np.array2string(q[k], precision=6)}" + (
        f" (batch index {k}; {int(np.sum(bad))} of {len(q)} states refused)" if len(q) > 1 else "")
    raise RedundantContactsError(
        f"{source}: redundant contacts: {', '.join(map(str, involved))} constrain linearly dependent "
        f"directions (J M⁻¹ Jᵀ singular or with condition > {MAX_CONDITION:.0e}){where}; their forces "
        "are undetermined: drop the duplicate rows (the same point twice, a 3d contact beside a 6d one "
        "on one body, a frame fixed to the world)", np.asarray(bad, dtype=bool), involved)


def kkt_solve(M, rhs, J, target, q, source, contacts):
    """Solve ``M x = rhs + Jᵀ λ`` with ``J x = target``, through the Delassus matrix ``J M⁻¹ Jᵀ``.

    ``x = M⁻¹ (rhs + Jᵀ λ)`` with ``(J M⁻¹ Jᵀ) λ = target - J M⁻¹ rhs``.  For the contact
    dynamics ``rhs = τ - h`` and ``target = b - γ``; for an impulse ``rhs = M v⁻`` and
    ``target = -e J v⁻``.  Refuses a singular ``M`` (:class:`SingularMassMatrixError`) and
    redundant contacts (:class:`RedundantContactsError`).

    Parameters
    ----------
    M : ndarray, shape (B, n, n)
    rhs : ndarray, shape (B, n)
    J : ndarray, shape (B, m, n)
    target : ndarray, shape (B, m)
    q : ndarray, shape (B, nq)
        The configurations (named in errors).
    source : str
    contacts : tuple of Contact
        The contacts whose rows ``J`` stacks (named in errors).

    Returns
    -------
    x : ndarray, shape (B, n)
    lam : ndarray, shape (B, m)
    """
    U, bad = cholesky_factor(M)
    refuse(q, bad, source)
    X = triangular_solve(U, np.concatenate([rhs[..., None], np.swapaxes(J, 1, 2)], axis=-1))
    x0, Y = X[..., 0], X[..., 1:]                                 # M⁻¹ rhs, M⁻¹ Jᵀ
    if J.shape[1] == 0:
        return x0, np.zeros(target.shape)
    S = J @ Y
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    US, bad = cholesky_factor(S)
    refuse_redundant(S, q, source, contacts, bad)
    lam = triangular_solve(US, (target - np.einsum("bmn,bn->bm", J, x0))[..., None])[..., 0]
    return x0 + np.einsum("bnm,bm->bn", Y, lam), lam

"""Solves with the mass matrix: one rule for every backend on when ``M`` is too singular.

``M = U Uᵀ`` (Cholesky, leaves first: ``U`` upper triangular, its pivots taken from the last
coordinate back).  A state is refused when ``U`` does not exist or is not finite, or when its
diagonal spans more than ``√MAX_CONDITION`` (``(max dᵢ / min dᵢ)² > MAX_CONDITION``, a lower
bound on cond(M)).  Every backend refuses by this rule, so the same states are refused
everywhere.  The order matters: with the coordinates in the tree's order (parents first),
eliminating from the last one back makes each pivot block the Schur complement of a body's
subtree, ``Sᵢᵀ N^A_i Sᵢ``, which is the articulated-body pivot ``Dᵢ`` of the O(n) forward
dynamics (:mod:`motordyn.dynamics.ga.aba`); so the ABA and the Cholesky route read the same
diagonal, and refuse the same states.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_CONDITION", "refused", "SingularMassMatrixError", "cholesky_solve", "cholesky_factor", "singular_states",
           "refuse", "diagonal_rule", "refused_any"]

#: forward_dynamics / velocities refuse a mass matrix whose estimated condition number is larger
MAX_CONDITION = 1e12


class SingularMassMatrixError(np.linalg.LinAlgError, ValueError):
    """The mass matrix is singular or too ill-conditioned to solve at a configuration.

    Attributes
    ----------
    bad : ndarray of bool, shape (B,)
        Which states of the batch were refused.
    """

    def __init__(self, message, bad=None):
        super().__init__(message)
        self.bad = bad


def _factor(M):
    """Leaves-first Cholesky factors ``M = U Uᵀ`` of a batch (B, n, n) and the states the rule
    refuses (B,).  ``U = J L J``, ``L`` the lower factor of ``J M J`` (``J`` reverses the order)."""
    with np.errstate(all="ignore"):
        finite = np.isfinite(M).all(axis=(-2, -1))
        Ms = np.where(finite[:, None, None], M, np.eye(M.shape[-1]))[..., ::-1, ::-1]
        try:
            L = np.linalg.cholesky(Ms)
            failed = np.zeros(len(M), dtype=bool)
        except np.linalg.LinAlgError:      # error path only: find the states that failed
            L = np.empty_like(Ms)
            failed = np.zeros(len(M), dtype=bool)
            for k, m in enumerate(Ms):
                try:
                    L[k] = np.linalg.cholesky(m)
                except np.linalg.LinAlgError:
                    L[k], failed[k] = np.eye(M.shape[-1]), True
        L = L[..., ::-1, ::-1]                               # U, upper triangular
        if M.shape[-1] == 0:
            return L, ~finite
        d = np.diagonal(L, axis1=-2, axis2=-1)
        bad = failed | ~finite | diagonal_rule(d.min(-1), d.max(-1))
    return L, bad


def cholesky_factor(M):
    """Leaves-first Cholesky factors ``M = U Uᵀ`` of a batch of symmetric matrices, and the rule's verdict.

    The factorization and the rule of this module (``U`` upper triangular; a state is refused
    where ``U`` fails, is not finite, or its diagonal spans more than ``√MAX_CONDITION``), for
    any symmetric positive matrix: the mass matrix, or the contact problem's ``J M⁻¹ Jᵀ``
    (:mod:`motordyn.dynamics.contract.contacts`).  A refused state's ``U`` is a placeholder.

    Parameters
    ----------
    M : ndarray, shape (B, n, n)

    Returns
    -------
    U : ndarray, shape (B, n, n)
    bad : ndarray of bool, shape (B,)
        Which states the rule refuses.
    """
    return _factor(M)


def refused(lo, hi, max_condition):
    """The rule on one state's smallest and largest Cholesky diagonal entries: True where refused.

    Refused where ``lo`` is not positive (or NaN), or ``(hi / lo)² > max_condition`` (which
    a NaN or infinite ratio fails too).  This is the rule; :func:`diagonal_rule` applies it to
    arrays, and compiled code calls this function itself, jitted
    (:mod:`motordyn.dynamics.ga.compiled.singular`).

    Parameters
    ----------
    lo, hi : float
    max_condition : float
        The bound: :data:`MAX_CONDITION`, read by the caller at each call.

    Returns
    -------
    bool
    """
    if not lo > 0:
        return True
    r = hi / lo
    return not r * r <= max_condition


def diagonal_rule(lo, hi):
    """:func:`refused` on arrays of the smallest and largest Cholesky diagonal entries: refused where True.

    ``lo`` not positive or not finite, or ``(hi / lo)² > MAX_CONDITION`` (``tests/test_solve.py``
    checks it equals :func:`refused` state by state, edge values included).

    Parameters
    ----------
    lo, hi : ndarray, shape (B,)

    Returns
    -------
    ndarray of bool, shape (B,)
    """
    with np.errstate(all="ignore"):
        ok = (lo > 0) & np.isfinite(hi) & ((hi / np.where(lo > 0, lo, 1.0)) ** 2 <= MAX_CONDITION)
    return ~ok


#: up to this many states, :func:`refused_any` applies the rule on Python floats (0.3 µs for one
#: state, against about 5 µs for numpy's ``errstate`` and ufuncs on arrays this small)
SMALL_BATCH = 16


def refused_any(diag):
    """Whether :func:`diagonal_rule` refuses any state of ``diag``, the kernels' ``(lo, hi)`` rows.

    The same rule, on Python floats for small batches (``r * r`` is what numpy's ``r ** 2``
    computes, and overflows to inf alike).

    Parameters
    ----------
    diag : ndarray, shape (B, 2)
        Smallest and largest Cholesky diagonal entry of each state.

    Returns
    -------
    bool
    """
    if len(diag) > SMALL_BATCH:
        return bool(diagonal_rule(diag[:, 0], diag[:, 1]).any())
    bound = MAX_CONDITION                       # read at each call (a test may lower it)
    for lo, hi in diag.tolist():
        if refused(lo, hi, bound):
            return True
    return False


def singular_states(M):
    """Which states of a batch of mass matrices the rule refuses.

    Parameters
    ----------
    M : ndarray, shape (B, n, n)

    Returns
    -------
    ndarray of bool, shape (B,)
    """
    return _factor(M)[1]


def refuse(q, bad, source):
    """Raise :class:`SingularMassMatrixError` naming the first configuration flagged ``bad``.

    Parameters
    ----------
    q : ndarray, shape (B, nq)
    bad : ndarray of bool, shape (B,)
    source : str
    """
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SingularMassMatrixError(
            f"{source}: mass matrix singular or ill-conditioned (condition > "
            f"{MAX_CONDITION:.0e}) at configuration q = {np.array2string(q[k], precision=6)}"
            + (f" (batch index {k}; {int(np.sum(bad))} of {len(q)} states refused)" if len(q) > 1 else ""),
            np.asarray(bad, dtype=bool))


def cholesky_solve(M, b, q, source):
    """Solve ``M x = b`` for a batch by Cholesky, refusing states by the module's rule.

    Parameters
    ----------
    M : ndarray, shape (B, n, n)
    b : ndarray, shape (B, n)
    q : ndarray, shape (B, nq)
        The configurations (named in the error).
    source : str

    Returns
    -------
    ndarray, shape (B, n)

    Raises
    ------
    SingularMassMatrixError
    """
    L, bad = _factor(M)
    refuse(q, bad, source)
    if M.shape[-1] == 0:
        return np.zeros_like(b)
    y = np.linalg.solve(L, b[..., None])
    return np.linalg.solve(np.swapaxes(L, -1, -2), y)[..., 0]

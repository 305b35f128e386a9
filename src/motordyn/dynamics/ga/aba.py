"""O(n) forward dynamics in the motor algebra: the articulated-body algorithm in the world frame.

The readable numpy reference (batch axis ``b`` first, loops over bodies only), with the
symbols of :mod:`motordyn.dynamics.ga.reference` (world frame, angular-first 6-vectors):

- ``S_i``  body ``i``'s joint lines ``L_c(q)`` (Eq. 17), its ``k_i`` columns (6 × k_i): one for
  a revolute or prismatic joint, three for a ball or planar joint, six for a floating one
- ``s_i = s_λ(i) + S_i q̇_i`` twists (Eq. 47), ``N_i`` world inertia maps (Eq. 11)
- ``c_i = [s_i, S_i q̇_i]`` the velocity-product rate (Eq. 48: ``Σ_c q̇_c L̇_c``, ``L̇_c = [s_i, L_c]``)
- ``p_i = {s_i, N_i s_i}`` the velocity-product wrench (Eq. 44)
- ``N^A_i``, ``p^A_i`` the articulated inertia and bias wrench of the subtree of ``i``

Everything is in the world frame, so, unlike Featherstone's link-frame ABA, nothing is
transformed from body to body: the articulated terms of a child simply add to its parent's
(the world-frame ABA, Featherstone, *Rigid Body Dynamics Algorithms*, §7.3).  With
``U_i = N^A_i S_i``, ``D_i = S_iᵀ U_i`` (k_i × k_i) and ``u_i = τ_i − S_iᵀ p^A_i``:

1. forward pass: ``s_i``, ``c_i``, ``p_i``; ``N^A_i = N_i``, ``p^A_i = p_i``;
2. backward pass, children first: ``N^a_i = N^A_i − U_i D_i⁻¹ U_iᵀ``,
   ``N^A_λ(i) += N^a_i``, ``p^A_λ(i) += p^A_i + N^a_i c_i + U_i D_i⁻¹ u_i``;
3. forward pass from ``ṡ_0 = −Gr`` (gravity as the base acceleration, as in the RNEA):
   ``q̈_i = D_i⁻¹ (u_i − U_iᵀ (ṡ_λ(i) + c_i))``, ``ṡ_i = ṡ_λ(i) + c_i + S_i q̈_i``.

The derivation is in ``docs/theory.md`` (§7b).  The cost per state is O(n); the Cholesky
route (``M`` by composite inertias, then a Cholesky solve) is O(n²) to build ``M`` and O(n³)
to factor it, and wins on small robots: :data:`ABA_MIN_DOF_NUMPY` (this reference) and
:data:`motordyn.dynamics.ga.compiled.tuning.ABA_MIN_DOF_COMPILED` (the numba kernels, :mod:`motordyn.dynamics.ga.compiled.kernels_aba`) are the
``nv`` from which ``forward_dynamics`` takes the ABA.  From the compiled threshold on, the
compiled ``∂H/∂q``, ``q̇ = M⁻¹ p`` and ``velocities`` take ``M⁻¹ b`` from it too (the ABA at
``v = 0``, ``τ = b``, without gravity).

**Mimic joints.** A mimic coupling ``v_col = G v`` ties columns of different bodies, so the
joint-space inertia ``Gᵀ M_col G`` is no longer that of a tree and the tree ABA does not apply;
robots with a non-identity ``G`` keep the Cholesky route.

**Singular states.** The pivots ``D_i`` are the blocks of the leaves-first factorization
``M = U Uᵀ`` (no fill-in on a tree), and the Cholesky factors of the ``D_i``, taken leaves
first too, are exactly the diagonal of ``U`` on which :mod:`motordyn.dynamics.contract.solve` states
its one rule.  So the ABA reads the same diagonal as the Cholesky route and refuses the same
states (up to rounding at the threshold itself).  Where a ``D_i`` is not positive definite or
the diagonal fails :func:`motordyn.dynamics.contract.solve.diagonal_rule`, the whole batch goes the
Cholesky route, which raises the rule's usual error naming the first refused state.
"""

from __future__ import annotations

import numpy as np

from motordyn import algebra as ga
from motordyn.dynamics.contract.solve import _factor, diagonal_rule

__all__ = ["ABA_MIN_DOF_NUMPY", "aba_applies", "articulated_accelerations",
           "aba_forward"]

#: ``nv`` from which the numpy reference's forward_dynamics takes the ABA.  Measured on random
#: revolute chains (benchmarks/bench_aba.py, 1 thread, load average 4.3 on 2 cores): with
#: B ≥ 500 states the ABA was already ahead from n = 2 (Cholesky/ABA 1.0–2.4 up to n = 32), at
#: B = 100 within ±10 % up to n = 16 (0.91–1.14) and ahead from n = 32 (1.72; 2.0 at 64,
#: 8–12 at 128–256): the crossover is n ≈ 32 at every batch size measured
ABA_MIN_DOF_NUMPY = 32


def aba_applies(dyn, min_dof):
    """Whether ``dyn`` (a :class:`~motordyn.dynamics.ga.reference.GADynamics`) takes the ABA: no mimic coupling, ``nv ≥ min_dof``.

    Parameters
    ----------
    dyn : GADynamics
    min_dof : int

    Returns
    -------
    bool
    """
    return dyn._Gc is None and dyn.nv >= min_dof


def articulated_accelerations(dyn, q, v, tau):
    """``q̈`` by the world-frame articulated-body algorithm, and the range of its pivots.

    Parameters
    ----------
    dyn : GADynamics
        Without mimic coupling (``dyn._Gc is None``): columns are the velocity coordinates.
    q : ndarray, shape (B, nq)
    v, tau : ndarray, shape (B, nv)

    Returns
    -------
    qdd : ndarray, shape (B, nv)
        Meaningful where ``bad`` is False.
    bad : ndarray of bool, shape (B,)
        States whose pivots ``D_i`` are not positive definite, or whose Cholesky diagonal
        (of all ``D_i`` together) fails :func:`~motordyn.dynamics.contract.solve.diagonal_rule`.
    """
    _, L, N, _ = dyn._kinematics(q)
    s, s_up = dyn._velocities(L, v)
    start = np.searchsorted(dyn._col, np.arange(len(dyn.parent) + 1))        # body i: columns start[i]:start[i+1]
    c = ga.bracket(s, s - s_up)                                              # c_i = [s_i, S_i q̇_i]
    NA = N.copy()                                                            # N^A_i
    pA = ga.cobracket(s, np.einsum("bnij,bnj->bni", N, s))                   # p^A_i = {s_i, N_i s_i}
    B = len(q)
    W, y = np.zeros((B, dyn.nv, 6)), np.zeros((B, dyn.nv))                   # rows of D⁻¹Uᵀ, D⁻¹u
    lo, hi, bad = np.full(B, np.inf), np.zeros(B), np.zeros(B, dtype=bool)
    for i in range(len(dyn.parent) - 1, -1, -1):                             # backward pass
        cols = slice(start[i], start[i + 1])
        S = L[:, cols]                                                       # (B, k, 6): S_iᵀ
        Na = NA[:, i]
        if S.shape[1]:
            U = Na @ np.swapaxes(S, 1, 2)                                    # U = N^A S    (B, 6, k)
            D = S @ U                                                        # D = Sᵀ N^A S (B, k, k)
            if dyn._arm is not None:
                D = D + np.diag(dyn._arm[cols])                              # + the joint's armature
            u = tau[:, cols] - np.einsum("bkx,bx->bk", S, pA[:, i])          # u = τ - Sᵀ p^A
            Lc, refused = _factor(D)                                         # D = Lc Lcᵀ
            d = np.diagonal(Lc, axis1=1, axis2=2)
            lo, hi, bad = np.minimum(lo, d.min(-1)), np.maximum(hi, d.max(-1)), bad | refused
            W[:, cols] = _chol_solve(Lc, np.swapaxes(U, 1, 2))               # D⁻¹ Uᵀ
            y[:, cols] = _chol_solve(Lc, u[..., None])[..., 0]               # D⁻¹ u
            Na = Na - U @ W[:, cols]                                         # N^a = N^A - U D⁻¹ Uᵀ
        p = dyn.parent[i]
        if p >= 0:
            NA[:, p] += Na
            pA[:, p] += pA[:, i] + np.einsum("bij,bj->bi", Na, c[:, i])      # p^A + N^a c + U D⁻¹ u
            if S.shape[1]:
                pA[:, p] += np.einsum("bxk,bk->bx", U, y[:, cols])
    qdd, sd = np.empty((B, dyn.nv)), np.empty_like(s)
    for i, p in enumerate(dyn.parent):                                       # forward pass
        cols = slice(start[i], start[i + 1])
        a = (-dyn._Gr if p < 0 else sd[:, p]) + c[:, i]                       # ṡ_λ + c_i
        qdd[:, cols] = y[:, cols] - np.einsum("bkx,bx->bk", W[:, cols], a)  # D⁻¹ (u - Uᵀ a)
        sd[:, i] = a + np.einsum("bk,bkx->bx", qdd[:, cols], L[:, cols])     # ṡ_i = a + S q̈
    return qdd, bad | diagonal_rule(lo, hi)


def _chol_solve(Lc, X):
    """``D⁻¹ X`` from ``D = Lc Lcᵀ``: (B, k, k), (B, k, m) → (B, k, m)."""
    return np.linalg.solve(np.swapaxes(Lc, 1, 2), np.linalg.solve(Lc, X))


def aba_forward(dyn, q, v, tau, cholesky_route):
    """Forward dynamics by the ABA; the batch goes ``cholesky_route`` where a pivot is refused.

    Parameters
    ----------
    dyn : GADynamics
    q : ndarray, shape (B, nq)
    v, tau : ndarray, shape (B, nv)
    cholesky_route : callable
        ``(q, v, tau) → q̈`` by ``M`` and a Cholesky solve, refusing by the one rule.

    Returns
    -------
    ndarray, shape (B, nv)
    """
    qdd, bad = articulated_accelerations(dyn, q, v, tau)
    return cholesky_route(q, v, tau) if bad.any() else qdd

"""Batch-SIMD driver of Hamilton's equations: ``q̇``, ``∂H/∂q`` and ``ṗ - τ`` on blocks of states.

The recursion of :func:`motordyn.dynamics.ga.reference.GADynamics._hamiltonian_gradient` (the numpy
reference) on the structure-of-arrays blocks of :mod:`motordyn.dynamics.ga.compiled.kernels_simd`: one
kinematics pass, the leaves-first Cholesky factor of ``M`` (:mod:`motordyn.dynamics.ga.compiled.kernels_simd_solve`),
``q̇ = M⁻¹ p`` (Eq. 41), the body twists and momenta, then, column by column,

``∂H/∂q_c = P^c_j · [L_c, s_λ(j)] - N^c_j(Gr) · L_c`` (Eq. 88) and
``ṗ_c - τ_c = P^c_j · [s_j, L_c] + N^c_j(Gr) · L_c``,

reduced by the coupling ``G``.  Where ``forward_dynamics`` takes the ABA (no mimic coupling,
``nv ≥`` :data:`~motordyn.dynamics.ga.compiled.tuning.ABA_MIN_DOF_COMPILED`), ``q̇`` comes from it instead of
the O(n³) factor (``given``: the ABA's ``M⁻¹ τ`` at ``v = 0``, no gravity, ``τ = p``).  Tested
equal to the numpy reference to 1e-12, and a state's bits do not depend on the batch around it
(``tests/test_one_state.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels_algebra import compiled
from motordyn.dynamics.ga.compiled.kernels_robot import robot
from motordyn.dynamics.ga.compiled.kernels_simd import (BLOCK_JIT, WIDTH, apply_N_at, bracket_at, columns_block,
                                                        composite_block, dot6_at, kinematics_block, subtree_masses,
                                                        twists_block)
from motordyn.dynamics.ga.compiled.kernels_simd_solve import mass_factor_block, solve_out

JIT = BLOCK_JIT


@njit(inline="always", **JIT)
def hamilton_block(Q, Em, P, rb, mc, b0, nw, given, dq, pd, qd, diag, W):
    """``∂H/∂q``, ``ṗ - τ`` and ``q̇`` of states ``b0 …`` into ``dq``, ``pd``, ``qd`` (B, nv); the
    Cholesky diagonal range into ``diag`` (B, 2).  ``given``: ``qd`` holds ``q̇ = M⁻¹ p`` already
    (from the ABA, :mod:`motordyn.dynamics.ga.compiled.kernels_aba`), and neither ``qd`` nor ``diag`` is written."""
    nb, nc, n = rb.parent.shape[0], rb.cbody.shape[0], qd.shape[1]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, False)
    hb, Iob = h.copy(), Io.copy()                     # the bodies' own; h, Io become composite
    if given:
        composite_block(rb, nw, h, Io)
    else:
        U, lo, hi = np.empty((n, n, W)), np.empty(W), np.empty(W)
        mass_factor_block(rb, mc, nw, L, h, Io, U, lo, hi, W)
        t = np.empty((n, W))
        for k in range(n):
            for w in range(nw):
                t[k, w] = P[b0 + w, k]
        solve_out(U, t, nw, b0, lo, hi, qd, diag, W)                  # q̇ = M⁻¹ p (Eq. 41)
    vc, s, Pc = np.empty((nc, W)), np.empty((nb, 6, W)), np.empty((nb, 6, W))
    columns_block(qd, rb, b0, nw, vc)
    twists_block(L, vc, rb, nw, s)                                    # Eq. 47
    for i in range(nb):
        for w in range(nw):
            apply_N_at(rb.mass[i], hb[i], Iob[i], s[i], Pc[i], w)     # P_j = N_j s_j (Eq. 49)
    for i in range(nb - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            for k in range(6):
                for w in range(nw):
                    Pc[p, k, w] += Pc[i, k, w]                        # P^c_j: subtree sums
    Gr, NG, br = np.empty((6, W)), np.empty((6, W)), np.empty((6, W))
    for k in range(6):
        for w in range(nw):
            Gr[k, w] = rb.Gr[k]
    for w in range(nw):
        for k in range(n):
            dq[b0 + w, k], pd[b0 + w, k] = 0.0, 0.0
    for c in range(nc):
        j, Lc, g, k = rb.cbody[c], L[c], rb.gm[c], rb.gi[c]
        p = rb.parent[j]
        for w in range(nw):
            apply_N_at(mc[j], h[j], Io[j], Gr, NG, w)
            gL = dot6_at(NG, Lc, w)
            if p >= 0:
                bracket_at(Lc, s[p], br, w)
                dq[b0 + w, k] += g * (dot6_at(Pc[j], br, w) - gL)     # Eq. 88
            else:                                                     # s_λ = 0 at the root
                dq[b0 + w, k] += g * -gL
            bracket_at(s[j], Lc, br, w)
            pd[b0 + w, k] += g * (dot6_at(Pc[j], br, w) + gL)


def _drivers():
    """``hamilton`` over blocks of :data:`WIDTH` states (``prange`` over blocks), and on one state."""
    def hamilton(Q, Em, P, pk, given, dq, pd, qd, diag):
        rb = robot(pk)
        B, mc = Q.shape[0], subtree_masses(rb)
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            hamilton_block(Q, Em, P, rb, mc, b0, min(WIDTH, B - b0), given, dq, pd, qd, diag, WIDTH)

    def hamilton_one(Q, Em, P, pk, given, dq, pd, qd, diag):
        rb = robot(pk)
        hamilton_block(Q, Em, P, rb, subtree_masses(rb), 0, 1, given, dq, pd, qd, diag, 1)

    return dict(hamilton=hamilton, hamilton_one=hamilton_one)


#: the compiled drivers: the one-state ``*_one`` (``SERIAL``) and the ``prange``-parallel batch ones
SERIAL, PARALLEL = compiled(_drivers(), __name__, BLOCK_JIT, serial=False)

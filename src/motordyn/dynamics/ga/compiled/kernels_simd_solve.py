"""Batch-SIMD forward dynamics and ``M⁻¹ b``: the bias, ``M`` and the leaves-first Cholesky solve on
blocks of states, structure of arrays, as in :mod:`motordyn.dynamics.ga.compiled.kernels_simd`.

One block runs the kinematics once, the recursion of ``τ(q, v, 0)`` (the bias) and the mass
matrix from it, then factors ``M = U Uᵀ`` lane by lane, every lane the same scalar formula of
:func:`motordyn.dynamics.ga.compiled.kernels_algebra.cholesky_factor` (pivots from the last coordinate back,
the articulated-body pivots of the ABA), so that the loops over a block's states vectorize.
A lane whose pivot is not positive gets the diagonal range ``(0, 1)``, which the rule of
:mod:`motordyn.dynamics.contract.solve` refuses; its other lanes are unaffected.  Tested equal to the
numpy reference (``tests/test_fast.py``), as solves, to 1e-12 × cond(M).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels_algebra import compiled
from motordyn.dynamics.ga.compiled.kernels_robot import robot
from motordyn.dynamics.ga.compiled.kernels_simd import (BLOCK_JIT, WIDTH, apply_N_at, columns_block, composite_block,
                                                        dot6_at, kinematics_block, rnea_lanes, subtree_masses)

JIT = BLOCK_JIT


@njit(inline="always", **JIT)
def mass_lanes(L, h, Io, rb, mc, nw, Mb, W):
    """``M`` of a block's lanes into ``Mb`` (nv, nv, W), from composite ``(mc, h, Io)``.

    ``M_ab = G_a G_b L_a · N^c_j L_b`` for ``body(a) ⪯ body(b) = j`` (Eqs. 96-97), mirrored.
    """
    n = Mb.shape[0]
    for r in range(n):
        for c in range(n):
            for w in range(nw):
                Mb[r, c, w] = 0.0
    F = np.empty((6, W))
    for b in range(rb.cbody.shape[0]):
        j, Lb = rb.cbody[b], L[b]
        for w in range(nw):
            apply_N_at(mc[j], h[j], Io[j], Lb, F, w)
        i = j
        while i >= 0:
            for a in range(rb.cstart[i], min(rb.cstart[i + 1], b + 1)):
                La, g, ka, kb = L[a], rb.gm[a] * rb.gm[b], rb.gi[a], rb.gi[b]
                for w in range(nw):
                    x = g * dot6_at(La, F, w)
                    Mb[ka, kb, w] += x
                    if a != b:
                        Mb[kb, ka, w] += x
            i = rb.parent[i]
    for c in range(rb.cbody.shape[0]):                # M + Gᵀ A G (diagonal: one coordinate per column)
        k, x = rb.gi[c], rb.gm[c] * rb.gm[c] * rb.arm[c]
        for w in range(nw):
            Mb[k, k, w] += x


@njit(inline="always", **JIT)
def schur_lanes(Mb, U, i, j, nw, out):
    """``out = M_ij - Σ_{k>j} U_ik U_jk`` of every lane (the entry of ``M`` left for column ``j``)."""
    for w in range(nw):
        out[w] = Mb[i, j, w]
    for k in range(j + 1, Mb.shape[0]):
        for w in range(nw):
            out[w] -= U[i, k, w] * U[j, k, w]


@njit(inline="always", **JIT)
def cholesky_lanes(Mb, nw, U, lo, hi, W):
    """Leaves-first ``M = U Uᵀ`` of every lane into ``U`` (nv, nv, W); ``lo``, ``hi`` its diagonal range.

    ``U_jj = √(M_jj - Σ_{k>j} U_jk²)``, ``U_ij = (M_ij - Σ_{k>j} U_ik U_jk) / U_jj`` for
    ``i < j``, ``j`` from the last coordinate back.  A non-positive pivot is replaced by 1 (the
    lane goes on, finite) and the lane's range set to ``(0, 1)``.
    """
    n = Mb.shape[0]
    d, acc = np.empty(W), np.empty(W)
    bad = np.zeros(W, dtype=np.bool_)
    for w in range(nw):
        lo[w], hi[w] = np.inf, 0.0
    for j in range(n - 1, -1, -1):
        schur_lanes(Mb, U, j, j, nw, d)
        for w in range(nw):
            if not d[w] > 0.0:
                bad[w], d[w] = True, 1.0
            d[w] = np.sqrt(d[w])
            U[j, j, w] = d[w]
            lo[w], hi[w] = min(lo[w], d[w]), max(hi[w], d[w])
        for i in range(j):
            schur_lanes(Mb, U, i, j, nw, acc)
            for w in range(nw):
                U[i, j, w] = acc[w] / d[w]
    for w in range(nw):
        if bad[w]:
            lo[w], hi[w] = 0.0, 1.0


@njit(inline="always", **JIT)
def subst_lanes(U, b, nw, x):
    """``x = (U Uᵀ)⁻¹ b`` of every lane (``b``, ``x`` (nv, W)): back, then forward substitution."""
    n = U.shape[0]
    for i in range(n - 1, -1, -1):
        for w in range(nw):
            x[i, w] = b[i, w]
        for k in range(i + 1, n):
            for w in range(nw):
                x[i, w] -= U[i, k, w] * x[k, w]
        for w in range(nw):
            x[i, w] /= U[i, i, w]
    for i in range(n):
        for k in range(i):
            for w in range(nw):
                x[i, w] -= U[k, i, w] * x[k, w]
        for w in range(nw):
            x[i, w] /= U[i, i, w]


@njit(inline="always", **JIT)
def mass_factor_block(rb, mc, nw, L, h, Io, U, lo, hi, W):
    """``M = U Uᵀ`` of a block's lanes from their kinematics (``h``, ``Io`` are left composite)."""
    n = U.shape[0]
    composite_block(rb, nw, h, Io)
    Mb = np.empty((n, n, W))
    mass_lanes(L, h, Io, rb, mc, nw, Mb, W)
    cholesky_lanes(Mb, nw, U, lo, hi, W)


@njit(inline="always", **JIT)
def solve_out(U, b, nw, b0, lo, hi, out, diag, W):
    """``x = M⁻¹ b`` of a block's lanes into ``out`` (B, nv), the diagonal range into ``diag`` (B, 2)."""
    n = U.shape[0]
    x = np.empty((n, W))
    subst_lanes(U, b, nw, x)
    for w in range(nw):
        for k in range(n):
            out[b0 + w, k] = x[k, w]
        diag[b0 + w, 0], diag[b0 + w, 1] = lo[w], hi[w]


@njit(inline="always", **JIT)
def forward_block(Q, Em, V, Tau, rb, mc, b0, nw, out, diag, W):
    """``q̈ = M⁻¹ (τ - τ(q, v, 0))`` of states ``b0 …`` (Eq. 120), one kinematics pass."""
    nb, nc, n = rb.parent.shape[0], rb.cbody.shape[0], out.shape[1]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, False)
    vc, ac = np.empty((nc, W)), np.zeros((nc, W))
    columns_block(V, rb, b0, nw, vc)
    t = np.empty((n, W))
    rnea_lanes(L, h, Io, vc, ac, rb, nw, t, W)                      # the bias C v + g
    for k in range(n):
        for w in range(nw):
            t[k, w] = Tau[b0 + w, k] - t[k, w]
    U, lo, hi = np.empty((n, n, W)), np.empty(W), np.empty(W)
    mass_factor_block(rb, mc, nw, L, h, Io, U, lo, hi, W)
    solve_out(U, t, nw, b0, lo, hi, out, diag, W)


@njit(inline="always", **JIT)
def mass_solve_block(Q, Em, Bv, rb, mc, b0, nw, out, diag, W):
    """``x = M⁻¹ b`` of states ``b0 …`` (Eq. 41 with ``b = p``)."""
    nb, nc, n = rb.parent.shape[0], rb.cbody.shape[0], out.shape[1]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, False)
    t = np.empty((n, W))
    for k in range(n):
        for w in range(nw):
            t[k, w] = Bv[b0 + w, k]
    U, lo, hi = np.empty((n, n, W)), np.empty(W), np.empty(W)
    mass_factor_block(rb, mc, nw, L, h, Io, U, lo, hi, W)
    solve_out(U, t, nw, b0, lo, hi, out, diag, W)


def _drivers():
    """``forward`` and ``mass_solve`` over blocks of :data:`WIDTH` states (``prange`` over blocks), and on one state."""
    def forward(Q, Em, V, Tau, pk, out, diag):
        rb = robot(pk)
        B, mc = Q.shape[0], subtree_masses(rb)
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            forward_block(Q, Em, V, Tau, rb, mc, b0, min(WIDTH, B - b0), out, diag, WIDTH)

    def mass_solve(Q, Em, Bv, pk, out, diag):
        rb = robot(pk)
        B, mc = Q.shape[0], subtree_masses(rb)
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            mass_solve_block(Q, Em, Bv, rb, mc, b0, min(WIDTH, B - b0), out, diag, WIDTH)

    def forward_one(Q, Em, V, Tau, pk, out, diag):
        rb = robot(pk)
        forward_block(Q, Em, V, Tau, rb, subtree_masses(rb), 0, 1, out, diag, 1)

    def mass_solve_one(Q, Em, Bv, pk, out, diag):
        rb = robot(pk)
        mass_solve_block(Q, Em, Bv, rb, subtree_masses(rb), 0, 1, out, diag, 1)

    return dict(forward=forward, mass_solve=mass_solve, forward_one=forward_one, mass_solve_one=mass_solve_one)


#: the compiled drivers: the one-state ``*_one`` (``SERIAL``) and the ``prange``-parallel batch ones
SERIAL, PARALLEL = compiled(_drivers(), __name__, BLOCK_JIT, serial=False)

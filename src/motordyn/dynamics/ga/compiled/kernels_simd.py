"""Batch-SIMD drivers of ``τ``, ``M`` and the Coriolis matrix: the recursion of :mod:`motordyn.dynamics.ga.compiled.kernels` on
blocks of states, structure of arrays, the state the innermost, contiguous axis.

A block of up to :data:`WIDTH` states is copied in as ``(k, W)`` arrays; every step of the
recursion is then a loop over the block's states of the same scalar formula (the ``*_at``
functions below, one lane ``w`` each), which the compiler turns into packed vector
instructions over states (``benchmarks/bench_batch_api.py`` greps the assembly).  The
formulas are those of :mod:`motordyn.dynamics.ga.compiled.kernels_algebra` (Eqs. 7-21 of the article).
The joint motors are packed over the states too: of line joints with a branch-free ``sincos``
(:func:`line_motors`), of floating and ball joints by :func:`quaternion_motors`; those of
planar and precomputed joints are built per state (one or a few joints a robot).  ``M`` is
computed with the root at the identity (:func:`mass_block`), and an ``M`` larger than the caches
is streamed out (:mod:`motordyn.dynamics.ga.compiled.kernels_stream`).
Tested equal to the numpy reference to 1e-12 (``tests/test_fast.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels_algebra import (BALL, FLOAT, JIT, MOTOR, SINCOS_LIMIT, SLIDE, TURN, compiled,
                                                           group_motor, sincos)
from motordyn.dynamics.ga.compiled.kernels_robot import robot
from motordyn.dynamics.ga.compiled.kernels_stream import stream_copy
from motordyn.dynamics.ga.compiled.tuning import WIDTH

#: compile options of the block drivers (:mod:`motordyn.dynamics.ga.compiled.kernels` compiles them so; the
#: inlined functions below take the flags of the driver they are inlined into): strict IEEE
#: arithmetic, no fused multiply-adds either, so that a vectorized lane and the loop's scalar
#: remainder round alike and a state's result does not depend on its place in the batch
#: (chunked and whole batches agree to the bit)
JIT = BLOCK_JIT = dict(JIT, fastmath=False)


# ------------------------------------------------------------------ one lane of the algebra
@njit(inline="always", **JIT)
def gp_at(A, B, out, w):
    """Lane ``w`` of the geometric product of even multivectors ``(8, W)``."""
    a0, a1, a2, a3, ad1, ad2, ad3, ad0 = A[0, w], A[1, w], A[2, w], A[3, w], A[4, w], A[5, w], A[6, w], A[7, w]
    b0, b1, b2, b3, bd1, bd2, bd3, bd0 = B[0, w], B[1, w], B[2, w], B[3, w], B[4, w], B[5, w], B[6, w], B[7, w]
    out[0, w] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    out[1, w] = a0 * b1 + b0 * a1 - (a2 * b3 - a3 * b2)
    out[2, w] = a0 * b2 + b0 * a2 - (a3 * b1 - a1 * b3)
    out[3, w] = a0 * b3 + b0 * a3 - (a1 * b2 - a2 * b1)
    out[7, w] = (a0 * bd0 - a1 * bd1 - a2 * bd2 - a3 * bd3) + (ad0 * b0 - ad1 * b1 - ad2 * b2 - ad3 * b3)
    out[4, w] = (a0 * bd1 + bd0 * a1 - (a2 * bd3 - a3 * bd2)) + (ad0 * b1 + b0 * ad1 - (ad2 * b3 - ad3 * b2))
    out[5, w] = (a0 * bd2 + bd0 * a2 - (a3 * bd1 - a1 * bd3)) + (ad0 * b2 + b0 * ad2 - (ad3 * b1 - ad1 * b3))
    out[6, w] = (a0 * bd3 + bd0 * a3 - (a1 * bd2 - a2 * bd1)) + (ad0 * b3 + b0 * ad3 - (ad1 * b2 - ad2 * b1))


@njit(inline="always", **JIT)
def place_at(D, R, t, w):
    """Lane ``w`` of the rotation ``R`` (3, 3, W) and translation ``t`` (3, W) of ``D = T R``."""
    a0, x, y, z = D[0, w], -D[1, w], -D[2, w], -D[3, w]
    R[0, 0, w] = 1 - 2 * (y * y + z * z)
    R[0, 1, w] = 2 * (x * y - z * a0)
    R[0, 2, w] = 2 * (x * z + y * a0)
    R[1, 0, w] = 2 * (x * y + z * a0)
    R[1, 1, w] = 1 - 2 * (x * x + z * z)
    R[1, 2, w] = 2 * (y * z - x * a0)
    R[2, 0, w] = 2 * (x * z - y * a0)
    R[2, 1, w] = 2 * (y * z + x * a0)
    R[2, 2, w] = 1 - 2 * (x * x + y * y)
    a1, a2, a3, d1, d2, d3, d0 = D[1, w], D[2, w], D[3, w], D[4, w], D[5, w], D[6, w], D[7, w]
    t[0, w] = -2 * (a0 * d1 - d0 * a1 + d2 * a3 - d3 * a2)
    t[1, w] = -2 * (a0 * d2 - d0 * a2 + d3 * a1 - d1 * a3)
    t[2, w] = -2 * (a0 * d3 - d0 * a3 + d1 * a2 - d2 * a1)


@njit(inline="always", **JIT)
def line_at(R, t, L0, out, w):
    """Lane ``w`` of ``D L0 D̃ = [R ω; R v + t × R ω]`` (Eq. 17), ``L0`` a constant 6-vector."""
    for r in range(3):
        out[r, w] = R[r, 0, w] * L0[0] + R[r, 1, w] * L0[1] + R[r, 2, w] * L0[2]
        out[3 + r, w] = R[r, 0, w] * L0[3] + R[r, 1, w] * L0[4] + R[r, 2, w] * L0[5]
    out[3, w] += t[1, w] * out[2, w] - t[2, w] * out[1, w]
    out[4, w] += t[2, w] * out[0, w] - t[0, w] * out[2, w]
    out[5, w] += t[0, w] * out[1, w] - t[1, w] * out[0, w]


@njit(inline="always", **JIT)
def inertia_at(m, com, Ic, R, t, h, Io, w):
    """Lane ``w`` of ``h = m c`` and ``I_o = R I_c Rᵀ + m ([c]×)ᵀ[c]×`` of a moved body."""
    c0 = R[0, 0, w] * com[0] + R[0, 1, w] * com[1] + R[0, 2, w] * com[2] + t[0, w]
    c1 = R[1, 0, w] * com[0] + R[1, 1, w] * com[1] + R[1, 2, w] * com[2] + t[1, w]
    c2 = R[2, 0, w] * com[0] + R[2, 1, w] * com[1] + R[2, 2, w] * com[2] + t[2, w]
    c = (c0, c1, c2)
    h[0, w], h[1, w], h[2, w] = m * c0, m * c1, m * c2
    cc = c0 * c0 + c1 * c1 + c2 * c2
    for r in range(3):
        a0 = R[r, 0, w] * Ic[0, 0] + R[r, 1, w] * Ic[1, 0] + R[r, 2, w] * Ic[2, 0]
        a1 = R[r, 0, w] * Ic[0, 1] + R[r, 1, w] * Ic[1, 1] + R[r, 2, w] * Ic[2, 1]
        a2 = R[r, 0, w] * Ic[0, 2] + R[r, 1, w] * Ic[1, 2] + R[r, 2, w] * Ic[2, 2]
        for k in range(r, 3):
            Io[r, k, w] = a0 * R[k, 0, w] + a1 * R[k, 1, w] + a2 * R[k, 2, w] - m * c[r] * c[k]
        Io[r, r, w] += m * cc
    for r in range(3):
        for k in range(r):
            Io[r, k, w] = Io[k, r, w]


@njit(inline="always", **JIT)
def bracket_at(a, b, out, w):
    """Lane ``w`` of ``[a, b]`` (Eq. 20)."""
    out[0, w] = a[1, w] * b[2, w] - a[2, w] * b[1, w]
    out[1, w] = a[2, w] * b[0, w] - a[0, w] * b[2, w]
    out[2, w] = a[0, w] * b[1, w] - a[1, w] * b[0, w]
    out[3, w] = (a[4, w] * b[2, w] - a[5, w] * b[1, w]) + (a[1, w] * b[5, w] - a[2, w] * b[4, w])
    out[4, w] = (a[5, w] * b[0, w] - a[3, w] * b[2, w]) + (a[2, w] * b[3, w] - a[0, w] * b[5, w])
    out[5, w] = (a[3, w] * b[1, w] - a[4, w] * b[0, w]) + (a[0, w] * b[4, w] - a[1, w] * b[3, w])


@njit(inline="always", **JIT)
def cobracket_add_at(s, x, out, w):
    """Lane ``w`` of ``out += {s, x}`` (Eq. 21)."""
    out[0, w] += (s[1, w] * x[2, w] - s[2, w] * x[1, w]) + (s[4, w] * x[5, w] - s[5, w] * x[4, w])
    out[1, w] += (s[2, w] * x[0, w] - s[0, w] * x[2, w]) + (s[5, w] * x[3, w] - s[3, w] * x[5, w])
    out[2, w] += (s[0, w] * x[1, w] - s[1, w] * x[0, w]) + (s[3, w] * x[4, w] - s[4, w] * x[3, w])
    out[3, w] += s[1, w] * x[5, w] - s[2, w] * x[4, w]
    out[4, w] += s[2, w] * x[3, w] - s[0, w] * x[5, w]
    out[5, w] += s[0, w] * x[4, w] - s[1, w] * x[3, w]


@njit(inline="always", **JIT)
def apply_N_at(m, h, Io, s, out, w):
    """Lane ``w`` of ``N s = [I_o ω + h × v; m v - h × ω]`` (Eq. 11), ``m`` a constant."""
    for r in range(3):
        out[r, w] = Io[r, 0, w] * s[0, w] + Io[r, 1, w] * s[1, w] + Io[r, 2, w] * s[2, w]
    out[0, w] += h[1, w] * s[5, w] - h[2, w] * s[4, w]
    out[1, w] += h[2, w] * s[3, w] - h[0, w] * s[5, w]
    out[2, w] += h[0, w] * s[4, w] - h[1, w] * s[3, w]
    out[3, w] = m * s[3, w] - (h[1, w] * s[2, w] - h[2, w] * s[1, w])
    out[4, w] = m * s[4, w] - (h[2, w] * s[0, w] - h[0, w] * s[2, w])
    out[5, w] = m * s[5, w] - (h[0, w] * s[1, w] - h[1, w] * s[0, w])


@njit(inline="always", **JIT)
def dot6_at(a, b, w):
    return (a[0, w] * b[0, w] + a[1, w] * b[1, w] + a[2, w] * b[2, w]
            + a[3, w] * b[3, w] + a[4, w] * b[4, w] + a[5, w] * b[5, w])


# ------------------------------------------------------------------ one block
@njit(inline="always", **JIT)
def line_motors(kind, L0, mu, off, iq, Q, b0, nw, E, X, W):
    """``E = exp(-½ θ L0) = cos ½θ - sin ½θ L0`` (turn) or ``1 - ½θ L0`` (slide), Eq. 9, of the
    lanes' ``θ = mu q[iq] + off``; ``X`` (3, W) scratch (unused for one state, ``W = 1``).

    :func:`~motordyn.dynamics.ga.compiled.kernels_algebra.sincos` packs over the lanes (libm for a lane
    beyond its limit) when its argument and results are contiguous scratch of their own: read
    from ``Q`` or written into ``E`` in the same loop, it stayed scalar.
    """
    if W == 1:                                        # one state: no scratch, the same arithmetic
        x = 0.5 * (mu * Q[b0, iq] + off)
        cs, sn = (sincos(x) if abs(x) <= SINCOS_LIMIT else (np.cos(x), np.sin(x))) if kind == TURN else (1.0, x)
        E[0, 0], E[7, 0] = cs, 0.0
        for k in range(6):
            E[1 + k, 0] = -sn * L0[k]
        return
    x, C, Sn = X[0], X[1], X[2]
    for w in range(nw):
        x[w] = 0.5 * (mu * Q[b0 + w, iq] + off)
    if kind == TURN:
        far = 0
        for w in range(nw):
            C[w], Sn[w] = sincos(x[w])
            far += 1 if abs(x[w]) > SINCOS_LIMIT else 0
        if far:
            for w in range(nw):
                if abs(x[w]) > SINCOS_LIMIT:
                    C[w], Sn[w] = np.cos(x[w]), np.sin(x[w])
    else:
        for w in range(nw):
            C[w], Sn[w] = 1.0, x[w]
    for w in range(nw):
        E[0, w], E[7, w] = C[w], 0.0
    for k in range(6):
        for w in range(nw):
            E[1 + k, w] = -Sn[w] * L0[k]


@njit(inline="always", **JIT)
def quaternion_motors(kind, F, k, Q, b0, nw, E, Y):
    """``E = F T(t) R(quat) F̃`` of a floating joint (``t = q[k:k+3]``, quaternion ``q[k+3:k+7]``)
    or a ball joint (quaternion ``q[k:k+4]``, ``T = 1``), every lane; ``Y`` (3, 8, W) scratch.

    The products of :func:`~motordyn.dynamics.ga.compiled.kernels_algebra.group_motor`, in its order (so its
    bits), packed over the lanes: the coordinates are first copied into scratch of their own.
    """
    T, Rq, C = Y[0], Y[1], Y[2]
    r0 = k if kind == BALL else k + 3
    for w in range(nw):
        Rq[0, w], Rq[1, w], Rq[2, w], Rq[3, w] = Q[b0 + w, r0 + 3], -Q[b0 + w, r0], -Q[b0 + w, r0 + 1], -Q[b0 + w, r0 + 2]
        for r in range(4, 8):
            Rq[r, w] = 0.0
        for r in range(8):
            T[r, w] = 0.0
        T[0, w] = 1.0
        if kind == FLOAT:
            T[4, w], T[5, w], T[6, w] = -0.5 * Q[b0 + w, k], -0.5 * Q[b0 + w, k + 1], -0.5 * Q[b0 + w, k + 2]
    for w in range(nw):
        gp_at(T, Rq, C, w)                                 # Q(q) = T R
    for r in range(8):
        for w in range(nw):
            T[r, w] = F[r]
    for w in range(nw):
        gp_at(T, C, Rq, w)                                 # F Q(q)
    for r in range(8):
        for w in range(nw):
            T[r, w] = F[r] if r == 0 or r == 7 else -F[r]  # F̃: the bivector part flips
    for w in range(nw):
        gp_at(Rq, T, E, w)


@njit(inline="always", **JIT)
def kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, rooted):
    """World lines ``L`` (n_cols, 6, W), ``h`` (nb, 3, W), ``I_o`` (nb, 3, 3, W) of states ``b0 …``.

    ``rooted``: the joint motor of every root (a body without a parent) is taken as the identity,
    ``E_root = 1``: every quantity of a root's tree is then that of the world moved by
    ``D̃_root``, one rigid motion of the whole tree (used by :func:`mass_block`).
    """
    nb = rb.parent.shape[0]
    D, E = np.empty((nb, 8, W)), np.empty((8, W))
    R, t = np.empty((3, 3, W)), np.empty((3, W))
    e8, T, Qs, Y = np.empty(8), np.empty(8), np.empty(8), np.empty((3, 8, W))
    for i in range(nb):
        c0, kind, p = rb.cstart[i], rb.kind[i], rb.parent[i]
        if rooted and p < 0:
            for k in range(8):
                for w in range(nw):
                    E[k, w] = 1.0 if k == 0 else 0.0
        elif kind == TURN or kind == SLIDE:
            line_motors(kind, rb.screws[c0], rb.jmu[i], rb.joff[i], rb.jq[i], Q, b0, nw, E, Y[0, :3], W)
        elif (kind == FLOAT or kind == BALL) and W > 1:
            quaternion_motors(kind, rb.frames[i], rb.jq[i], Q, b0, nw, E, Y)
        else:                                              # other joints, or one state: state by state
            for w in range(nw):
                if kind == MOTOR:
                    e8[:] = Em[b0 + w, rb.motor[i]]
                else:
                    group_motor(kind, Q[b0 + w], rb.jq[i], rb.frames[i], T, Qs, e8)
                for k in range(8):
                    E[k, w] = e8[k]
        Di = D[i]
        if p < 0 or (rooted and rb.parent[p] < 0):       # oD_i = E_i: no parent, or the root at 1
            for k in range(8):
                for w in range(nw):
                    Di[k, w] = E[k, w]
        else:
            Dp = D[p]
            for w in range(nw):
                gp_at(Dp, E, Di, w)                        # oD_i = oD_λ(i) E_i (Eq. 7)
        for w in range(nw):
            place_at(Di, R, t, w)
        for c in range(c0, rb.cstart[i + 1]):
            Lc, S = L[c], rb.screws[c]
            for w in range(nw):
                line_at(R, t, S, Lc, w)
        hi, Ioi, m, com, Ic = h[i], Io[i], rb.mass[i], rb.com[i], rb.Ic[i]
        for w in range(nw):
            inertia_at(m, com, Ic, R, t, hi, Ioi, w)


@njit(inline="always", **JIT)
def columns_block(V, rb, b0, nw, out):
    """``out[c, w] = (G v_{b0+w})_c``."""
    for c in range(out.shape[0]):
        g, k = rb.gm[c], rb.gi[c]
        for w in range(nw):
            out[c, w] = g * V[b0 + w, k]


@njit(inline="always", **JIT)
def twists_block(L, vc, rb, nw, s):
    """Body twists ``s_j = s_λ(j) + Σ_c v_c L_c`` (Eq. 47) of a block's lanes into ``s`` (nb, 6, W)."""
    for i in range(rb.parent.shape[0]):
        p, si = rb.parent[i], s[i]
        for k in range(6):
            for w in range(nw):
                si[k, w] = s[p, k, w] if p >= 0 else 0.0
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            for k in range(6):
                for w in range(nw):
                    si[k, w] += vc[c, w] * L[c, k, w]


@njit(inline="always", **JIT)
def rnea_block(Q, Em, V, A, rb, b0, nw, out, W):
    """``τ`` of states ``b0 … b0 + nw`` into ``out`` (B, nv) (:func:`motordyn.dynamics.ga.compiled.kernels.rnea_from`)."""
    nb, nc = rb.parent.shape[0], rb.cbody.shape[0]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, False)
    vc, ac = np.empty((nc, W)), np.empty((nc, W))
    columns_block(V, rb, b0, nw, vc)
    columns_block(A, rb, b0, nw, ac)
    t = np.empty((out.shape[1], W))
    rnea_lanes(L, h, Io, vc, ac, rb, nw, t, W)
    for w in range(nw):
        for k in range(t.shape[0]):
            out[b0 + w, k] = t[k, w]


@njit(inline="always", **JIT)
def rnea_lanes(L, h, Io, vc, ac, rb, nw, t, W):
    """``τ`` of a block's lanes into ``t`` (nv, W), from its kinematics and column rates ``vc``, ``ac``."""
    nb, nc = rb.parent.shape[0], rb.cbody.shape[0]
    s, sd, f = np.empty((nb, 6, W)), np.empty((nb, 6, W)), np.empty((nb, 6, W))
    P, br = np.empty((6, W)), np.empty((6, W))
    for i in range(nb):
        p = rb.parent[i]
        si, sdi, fi, hi, Ioi, m = s[i], sd[i], f[i], h[i], Io[i], rb.mass[i]
        for k in range(6):
            for w in range(nw):
                si[k, w] = s[p, k, w] if p >= 0 else 0.0
                sdi[k, w] = sd[p, k, w] if p >= 0 else -rb.Gr[k]
                P[k, w] = 0.0
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            Lc = L[c]
            for k in range(6):
                for w in range(nw):
                    si[k, w] += vc[c, w] * Lc[k, w]                         # Eq. 47
                    sdi[k, w] += ac[c, w] * Lc[k, w]
                    P[k, w] += vc[c, w] * Lc[k, w]
        for w in range(nw):
            bracket_at(si, P, br, w)                    # Eq. 48: Σ_c v_c L̇_c = [s_j, Σ_c v_c L_c]
            for k in range(6):
                sdi[k, w] += br[k, w]
            apply_N_at(m, hi, Ioi, si, P, w)                                # Eq. 49
            apply_N_at(m, hi, Ioi, sdi, fi, w)
            cobracket_add_at(si, P, fi, w)                                  # Eq. 44
    for i in range(nb - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            for k in range(6):
                for w in range(nw):
                    f[p, k, w] += f[i, k, w]                                # Eq. 46
    for k in range(t.shape[0]):
        for w in range(nw):
            t[k, w] = 0.0
    for c in range(nc):
        fj, Lc, g, k, a = f[rb.cbody[c]], L[c], rb.gm[c], rb.gi[c], rb.arm[c]
        for w in range(nw):
            t[k, w] += g * (dot6_at(fj, Lc, w) + a * ac[c, w])              # Eq. 51, + the armature's A a


@njit(inline="always", **JIT)
def mass_block(Q, Em, rb, mc, b0, nw, out, stream, W):
    """``M`` of states ``b0 …`` into ``out`` (B, nv, nv) (:func:`motordyn.dynamics.ga.compiled.kernels.mass_from`).

    ``M_ab = L_a · N^c L_b`` is invariant under one rigid motion of every line and inertia of a
    tree, and the root's joint motion is one (every line of the root moves with it); a pair
    lies in one tree: the kinematics is that of every root at the identity (``rooted``,
    :func:`kinematics_block`; ``docs/theory.md``, "M in the root's frame").  ``mc`` are the
    subtree masses (constant); the composite first moments and inertias are summed here, per
    state.  ``stream``: the block's matrices are built
    in scratch of their own and streamed out (:func:`~motordyn.dynamics.ga.compiled.kernels_stream.stream_copy`,
    an output larger than the caches); else written into ``out``, zeroed first.
    """
    nb, nc, n = rb.parent.shape[0], rb.cbody.shape[0], out.shape[1]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, True)
    composite_block(rb, nw, h, Io)                    # composite inertias N^c, in place
    F, x = np.empty((6, W)), np.empty(W)
    if stream:
        M, o = np.zeros((W, n, n)), 0                 # the block's matrices, in the cache
    else:
        M, o = out, b0
        for w in range(nw):
            M[o + w] = 0.0
    for b in range(nc):
        j, Lb = rb.cbody[b], L[b]
        hj, Ioj, m, gb, kb = h[j], Io[j], mc[j], rb.gm[b], rb.gi[b]
        for w in range(nw):
            apply_N_at(m, hj, Ioj, Lb, F, w)
        i = j
        while i >= 0:                                 # body(a) ⪯ body(b) = j
            for a in range(rb.cstart[i], min(rb.cstart[i + 1], b + 1)):
                La, g, ka = L[a], rb.gm[a] * gb, rb.gi[a]
                for w in range(nw):
                    x[w] = g * dot6_at(La, F, w)
                if rb.ident:                          # one pair per entry: a store, not a sum
                    for w in range(nw):
                        M[o + w, ka, kb] = x[w]       # the upper triangle (ka ≤ kb), mirrored below
                    continue
                for w in range(nw):
                    M[o + w, ka, kb] += x[w]
                if a != b:
                    for w in range(nw):
                        M[o + w, kb, ka] += x[w]
            i = rb.parent[i]
    for c in range(nc):                               # M + Gᵀ A G (diagonal: one coordinate per column)
        k, x = rb.gi[c], rb.gm[c] * rb.gm[c] * rb.arm[c]
        for w in range(nw):
            M[o + w, k, k] += x
    if rb.ident:
        for w in range(nw):
            Mw = M[o + w]
            for r in range(1, n):
                for c in range(r):
                    Mw[r, c] = Mw[c, r]
    if stream:
        stream_copy(out, b0 * n * n, M, nw * n * n)


@njit(inline="always", **JIT)
def composite_block(rb, nw, h, Io):
    """Composite first moments and inertias ``(h^c, I_o^c)``, summed over subtrees in place."""
    for i in range(rb.parent.shape[0] - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            for r in range(3):
                for w in range(nw):
                    h[p, r, w] += h[i, r, w]
                for k in range(3):
                    for w in range(nw):
                        Io[p, r, k, w] += Io[i, r, k, w]


@njit(inline="always", **JIT)
def coriolis_block(Q, Em, V, rb, mc, b0, nw, out, W):
    """Christoffel ``C`` of states ``b0 …`` into ``out`` (the Christoffel-consistent form of ``docs/dynamics.md``).

    ``C_ab = L_a · (N^c_k L̇_b + B^c_k L_b)``, ``k`` the outer body, ``L̇_b = [s_j, L_b]``,
    ``B_k = ½ ({s_k, N_k ·} - N_k [s_k, ·] + {·, N_k s_k})``; ``N`` is symmetric, so
    ``N^c`` acts by its composite ``(m^c, h^c, I_o^c)`` (``mc`` constant).
    """
    nb, nc = rb.parent.shape[0], rb.cbody.shape[0]
    L, h, Io = np.empty((nc, 6, W)), np.empty((nb, 3, W)), np.empty((nb, 3, 3, W))
    kinematics_block(Q, Em, rb, b0, nw, L, h, Io, W, False)
    vc, s = np.empty((nc, W)), np.empty((nb, 6, W))
    columns_block(V, rb, b0, nw, vc)
    twists_block(L, vc, rb, nw, s)
    Bc = np.empty((nb, 6, 6, W))
    e, x, y, u, P, Ne = (np.empty((6, W)), np.empty((6, W)), np.empty((6, W)),
                         np.empty((6, W)), np.empty((6, W)), np.empty((6, W)))
    for k in range(nb):
        sk, hk, Iok, m, Bk = s[k], h[k], Io[k], rb.mass[k], Bc[k]
        for w in range(nw):
            apply_N_at(m, hk, Iok, sk, P, w)
        for c in range(6):                     # column c of B_k, applied to the unit vector e_c
            for w in range(nw):
                for r in range(6):
                    e[r, w], x[r, w] = 0.0, 0.0
                e[c, w] = 1.0
                apply_N_at(m, hk, Iok, e, Ne, w)
                cobracket_add_at(sk, Ne, x, w)                          # {s, N e}
                bracket_at(sk, e, u, w)
                apply_N_at(m, hk, Iok, u, y, w)                         # N [s, e]
                cobracket_add_at(e, P, x, w)                            # {e, N s}
                for r in range(6):
                    Bk[r, c, w] = 0.5 * (x[r, w] - y[r, w])
    composite_block(rb, nw, h, Io)
    for i in range(nb - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            for r in range(6):
                for c in range(6):
                    for w in range(nw):
                        Bc[p, r, c, w] += Bc[i, r, c, w]
    Ld = np.empty((nc, 6, W))
    for c in range(nc):
        sj, Lc, Ldc = s[rb.cbody[c]], L[c], Ld[c]
        for w in range(nw):
            bracket_at(sj, Lc, Ldc, w)                                  # L̇_c = [s_j, L_c]
    for w in range(nw):
        out[b0 + w] = 0.0
    z = np.empty(W)
    for b in range(nc):                                        # body(a) ⪯ body(b) = j
        j, Lb = rb.cbody[b], L[b]
        Bj, gb, kb = Bc[j], rb.gm[b], rb.gi[b]
        for w in range(nw):
            apply_N_at(mc[j], h[j], Io[j], Ld[b], x, w)
            for r in range(6):
                y[r, w] = (Bj[r, 0, w] * Lb[0, w] + Bj[r, 1, w] * Lb[1, w] + Bj[r, 2, w] * Lb[2, w]
                           + Bj[r, 3, w] * Lb[3, w] + Bj[r, 4, w] * Lb[4, w] + Bj[r, 5, w] * Lb[5, w])
        i = j
        while i >= 0:
            for a in range(rb.cstart[i], rb.cstart[i + 1]):
                La, g, ka = L[a], rb.gm[a] * gb, rb.gi[a]
                for w in range(nw):
                    z[w] = g * (dot6_at(La, x, w) + dot6_at(La, y, w))
                for w in range(nw):
                    out[b0 + w, ka, kb] += z[w]
            i = rb.parent[i]
    for a in range(nc):                                        # body(b) ≺ body(a) = i
        i, La = rb.cbody[a], L[a]
        Bi, ga, ka = Bc[i], rb.gm[a], rb.gi[a]
        for w in range(nw):
            apply_N_at(mc[i], h[i], Io[i], La, x, w)
            for c in range(6):
                y[c, w] = (Bi[0, c, w] * La[0, w] + Bi[1, c, w] * La[1, w] + Bi[2, c, w] * La[2, w]
                           + Bi[3, c, w] * La[3, w] + Bi[4, c, w] * La[4, w] + Bi[5, c, w] * La[5, w])
        j = rb.parent[i]
        while j >= 0:
            for b in range(rb.cstart[j], rb.cstart[j + 1]):
                g, kb = ga * rb.gm[b], rb.gi[b]
                for w in range(nw):
                    z[w] = g * (dot6_at(x, Ld[b], w) + dot6_at(y, L[b], w))
                for w in range(nw):
                    out[b0 + w, ka, kb] += z[w]
            j = rb.parent[j]


@njit(inline="always", **JIT)
def subtree_masses(rb):
    """``m^c`` of every body: the masses of its subtree (constant)."""
    mc = rb.mass.copy()
    for i in range(mc.shape[0] - 1, -1, -1):
        if rb.parent[i] >= 0:
            mc[rb.parent[i]] += mc[i]
    return mc


def _drivers():
    """``rnea``, ``mass_matrix`` and ``coriolis`` over blocks of :data:`WIDTH` states (``prange`` over blocks), and on one state."""
    def rnea(Q, Em, V, A, pk, out):
        rb = robot(pk)
        B = Q.shape[0]
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            rnea_block(Q, Em, V, A, rb, b0, min(WIDTH, B - b0), out, WIDTH)

    def mass_matrix(Q, Em, pk, out, stream):
        rb = robot(pk)
        B, mc = Q.shape[0], subtree_masses(rb)
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            mass_block(Q, Em, rb, mc, b0, min(WIDTH, B - b0), out, stream, WIDTH)

    def coriolis(Q, Em, V, pk, out):
        rb = robot(pk)
        B, mc = Q.shape[0], subtree_masses(rb)
        for k in prange((B + WIDTH - 1) // WIDTH):
            b0 = k * WIDTH
            coriolis_block(Q, Em, V, rb, mc, b0, min(WIDTH, B - b0), out, WIDTH)

    def rnea_one(Q, Em, V, A, pk, out):
        rnea_block(Q, Em, V, A, robot(pk), 0, 1, out, 1)

    def mass_matrix_one(Q, Em, pk, out, stream):
        rb = robot(pk)
        mass_block(Q, Em, rb, subtree_masses(rb), 0, 1, out, False, 1)

    def coriolis_one(Q, Em, V, pk, out):
        rb = robot(pk)
        coriolis_block(Q, Em, V, rb, subtree_masses(rb), 0, 1, out, 1)

    return dict(rnea=rnea, mass_matrix=mass_matrix, coriolis=coriolis, rnea_one=rnea_one,
                mass_matrix_one=mass_matrix_one, coriolis_one=coriolis_one)


#: the compiled drivers: the one-state ``*_one`` (``SERIAL``) and the ``prange``-parallel batch ones
SERIAL, PARALLEL = compiled(_drivers(), __name__, BLOCK_JIT, serial=False)

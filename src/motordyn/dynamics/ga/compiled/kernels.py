"""Compiled (numba) kernels of the motor-algebra recursion, one state at a time.

The same column-based recursion as :mod:`motordyn.dynamics.ga.reference`, the readable reference:
every body has the columns of its joint (one line for a revolute or prismatic joint,
three for a ball or planar joint, six for a floating one), moving with it as world lines
``L_c = oD_j L_c(0) oD̃_j`` (Eq. 17).  A body's joint motor is ``exp(-½ θ L(0))`` for a
one-line joint (``θ = μ q_k + o`` also for mimic joints) or ``F Q(q) F̃`` (``F`` the joint
frame at home), computed here for ball, floating and planar joints and given precomputed
(``Em``, from :meth:`motordyn.model.joints.Joint.motor`) for any other joint type.  Column
velocities are ``v_c = G v`` with ``G`` one nonzero per row (``v_c = g_c v_{k_c}``, mimic
joints) and joint-space terms are reduced by it (``τ = Gᵀ τ_col``, ``M = Gᵀ M_col G``).
The robot's constant arrays travel as one :class:`Robot` tuple (packed in two arrays for
the drivers, :mod:`motordyn.dynamics.ga.compiled.kernels_robot`).  Every kernel is tested equal to the
reference to 1e-12 relative.  The batch drivers here come twice: serial (small batches, low
latency) and ``prange``-parallel, both loops over one compiled one-state kernel.  Those of ``τ``,
``M``, ``C``, ``q̈``, ``M⁻¹ b`` and Hamilton's equations run the recursion on blocks of states,
vectorized across the batch (:mod:`motordyn.dynamics.ga.compiled.kernels_simd`,
:mod:`~motordyn.dynamics.ga.compiled.kernels_simd_solve`, :mod:`~motordyn.dynamics.ga.compiled.kernels_simd_hamilton`):
one ``prange``-parallel driver a term, which runs a batch smaller than
:data:`~motordyn.dynamics.ga.compiled.tuning.PARALLEL_BATCH` on the caller's thread, and a one-state
driver (``*_one``) whose scratch is one state wide.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels_algebra import (JIT, compiled, MOTOR, SLIDE, TURN, add_into, add_into2,
                                                           apply_N, bracket, cobracket_add,
                                                           copy_into, dot6, gp, group_motor,
                                                           line_motor, moved_inertia, moved_line,
                                                           rotation_translation, zero, zero2)
from motordyn.dynamics.ga.compiled.kernels_simd import BLOCK_JIT, coriolis_block, rnea_block, subtree_masses
from motordyn.dynamics.ga.compiled.kernels_simd_hamilton import hamilton_block
from motordyn.dynamics.ga.compiled.kernels_robot import Robot, pack, robot  # noqa: F401 - re-exported

# ------------------------------------------------------------------ kinematics, columns
@njit(inline="always", **JIT)
def kinematics(q, Em, rb):
    """World lines ``L`` (n_cols, 6), first moments ``h`` (nb, 3), inertias about the origin ``Io``."""
    _, L, h, Io = body_kinematics(q, Em, rb)
    return L, h, Io


@njit(inline="always", **JIT)
def body_kinematics(q, Em, rb):
    """Body motors ``oD`` (nb, 8) and the :func:`kinematics` ``L``, ``h``, ``Io``.

    ``oD_i = oD_λ(i) E_i`` (Eq. 7); ``L_c = oD_i L_c(0) oD̃_i`` for body ``i``'s columns (Eq. 17).
    """
    nb = rb.parent.shape[0]
    L, h, Io = np.empty((rb.cbody.shape[0], 6)), np.empty((nb, 3)), np.empty((nb, 3, 3))
    D, E, R, t = np.empty((nb, 8)), np.empty(8), np.empty((3, 3)), np.empty(3)
    T, Q = np.empty(8), np.empty(8)
    for i in range(nb):
        c0, kind = rb.cstart[i], rb.kind[i]
        if kind == MOTOR:
            copy_into(E, Em[rb.motor[i]])
        elif kind == TURN or kind == SLIDE:
            line_motor(kind, rb.jmu[i] * q[rb.jq[i]] + rb.joff[i], rb.screws[c0], E)     # Eq. 9
        else:
            group_motor(kind, q, rb.jq[i], rb.frames[i], T, Q, E)
        p = rb.parent[i]
        if p < 0:
            copy_into(D[i], E)
        else:
            gp(D[p], E, D[i])
        rotation_translation(D[i], R, t)
        for c in range(c0, rb.cstart[i + 1]):
            moved_line(R, t, rb.screws[c], L[c])
        moved_inertia(rb.mass[i], rb.com[i], rb.Ic[i], R, t, h[i], Io[i])
    return D, L, h, Io


@njit(inline="always", **JIT)
def columns(v, rb):
    """Column velocities ``v_c = (G v)_c``."""
    out = np.empty(rb.cbody.shape[0])
    for c in range(out.shape[0]):
        out[c] = rb.gm[c] * v[rb.gi[c]]
    return out


@njit(inline="always", **JIT)
def add_col(out, c, x, rb):
    """Add column ``c``'s value ``x`` to the joint-space vector ``out`` (``out += Gᵀ x e_c``)."""
    out[rb.gi[c]] += rb.gm[c] * x


@njit(inline="always", **JIT)
def col_matrix(out, rb):
    """Zeroed scratch for a column matrix: ``out`` itself where ``G`` is the identity."""
    n = rb.cbody.shape[0]
    X = out if rb.ident else np.empty((n, n))
    zero2(X)
    return X


@njit(inline="always", **JIT)
def reduce_mat(X, rb, out):
    """``out = Gᵀ X G`` (nothing to do where ``X`` is ``out``, ``G`` the identity)."""
    if rb.ident:
        return
    zero2(out)
    for a in range(X.shape[0]):
        for b in range(X.shape[1]):
            out[rb.gi[a], rb.gi[b]] += rb.gm[a] * rb.gm[b] * X[a, b]


@njit(inline="always", **JIT)
def twists(vc, rb, L):
    """``s_j = s_λ(j) + Σ_c v_c L_c`` over body ``j``'s columns (Eq. 47)."""
    nb = rb.parent.shape[0]
    s = np.empty((nb, 6))
    for i in range(nb):
        p = rb.parent[i]
        for k in range(6):
            s[i, k] = s[p, k] if p >= 0 else 0.0
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            for k in range(6):
                s[i, k] += vc[c] * L[c, k]
    return s


@njit(inline="always", **JIT)
def composite(rb, h, Io):
    """Subtree sums ``(m^c, h^c, I_o^c)``: the composite inertia ``N^c`` (backward pass)."""
    mc, hc, Ioc = rb.mass.copy(), h.copy(), Io.copy()
    for i in range(rb.parent.shape[0] - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            mc[p] += mc[i]
            add_into(hc[p], hc[i])
            add_into2(Ioc[p], Ioc[i])
    return mc, hc, Ioc


@njit(inline="always", **JIT)
def momenta_sums(rb, h, Io, s):
    """Body momenta ``P_j = N_j s_j`` (Eq. 49) and their subtree sums ``P^c_j``."""
    nb = rb.parent.shape[0]
    P = np.empty((nb, 6))
    for i in range(nb):
        apply_N(rb.mass[i], h[i], Io[i], s[i], P[i])
    Pc = P.copy()
    for i in range(nb - 1, -1, -1):
        if rb.parent[i] >= 0:
            add_into(Pc[rb.parent[i]], Pc[i])
    return P, Pc


# ------------------------------------------------------------------ terms, one state
@njit(inline="always", **JIT)
def ne_state(L, h, Io, vc, ac, base, rb):
    """Twists ``s``, rates ``ṡ`` (``ṡ = base`` at the root), momenta ``P = N s`` and the subtree
    sums ``F`` of ``f = N ṡ + {s, P}`` (Eqs. 44-49), each (nb, 6)."""
    nb = rb.parent.shape[0]
    s = twists(vc, rb, L)
    sd, f, P, u, br = np.empty((nb, 6)), np.empty((nb, 6)), np.empty((nb, 6)), np.empty(6), np.empty(6)
    for i in range(nb):
        p = rb.parent[i]
        for k in range(6):
            sd[i, k] = sd[p, k] if p >= 0 else base[k]
            u[k] = 0.0
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            for k in range(6):
                sd[i, k] += ac[c] * L[c, k]
                u[k] += vc[c] * L[c, k]
        bracket(s[i], u, br)                            # Eq. 48: Σ_c v_c L̇_c = [s_j, Σ_c v_c L_c]
        add_into(sd[i], br)
        apply_N(rb.mass[i], h[i], Io[i], s[i], P[i])                        # Eq. 49
        apply_N(rb.mass[i], h[i], Io[i], sd[i], f[i])
        cobracket_add(s[i], P[i], f[i])                                     # Eq. 44
    for i in range(nb - 1, -1, -1):
        p = rb.parent[i]
        if p >= 0:
            add_into(f[p], f[i])                                            # Eq. 46
    return s, sd, P, f


@njit(inline="always", **JIT)
def rnea_from(L, h, Io, vc, ac, rb, tau):
    """``τ_c = L_c · Σ_{k ⪰ j} (N_k(ṡ_k - Gr) + {s_k, N_k s_k})``, reduced by G (Eqs. 44-55)."""
    f = ne_state(L, h, Io, vc, ac, -rb.Gr, rb)[3]
    zero(tau)
    for c in range(L.shape[0]):
        add_col(tau, c, dot6(f[rb.cbody[c]], L[c]) + rb.arm[c] * ac[c], rb)  # Eq. 51, + the armature's A a


@njit(**BLOCK_JIT)
def rnea1(q, Em, v, a, rb, tau):
    """``τ`` of one state: the block kernel on one lane, so bit for bit the batch drivers' result."""
    rnea_block(q.reshape((1, q.shape[0])), Em.reshape((1,) + Em.shape), v.reshape((1, v.shape[0])),
               a.reshape((1, a.shape[0])), rb, 0, 1, tau.reshape((1, tau.shape[0])), 1)


@njit(**BLOCK_JIT)
def coriolis1(q, Em, v, rb, C):
    """``C`` of one state: the block kernel on one lane (bit for bit the batch drivers' result)."""
    coriolis_block(q.reshape((1, q.shape[0])), Em.reshape((1,) + Em.shape), v.reshape((1, v.shape[0])),
                   rb, subtree_masses(rb), 0, 1, C.reshape((1,) + C.shape), 1)


@njit(inline="always", **JIT)
def mass_from(L, h, Io, rb, M):
    """``M_ab = L_a · N^c_j L_b`` for ``body(a) ⪯ body(b) = j``, mirrored, reduced by G; returns ``N^c``."""
    mc, hc, Ioc = composite(rb, h, Io)
    X = col_matrix(M, rb)
    F = np.empty(6)
    for b in range(L.shape[0]):
        j = rb.cbody[b]
        apply_N(mc[j], hc[j], Ioc[j], L[b], F)
        i = j
        while i >= 0:
            for a in range(rb.cstart[i], rb.cstart[i + 1]):
                X[a, b] = X[b, a] = dot6(L[a], F)
            i = rb.parent[i]
    for c in range(L.shape[0]):
        X[c, c] += rb.arm[c]                                                # M_col + A
    reduce_mat(X, rb, M)
    return mc, hc, Ioc


@njit(**BLOCK_JIT)
def hamilton_lane(q, Em, p, rb, mc, diag, dq, pd, qd):
    """:func:`hamilton1` given the subtree masses ``mc`` and a (1, 2) scratch ``diag`` (the compiled
    rollout makes both once per batch, not once per step)."""
    n = p.shape[0]
    hamilton_block(q.reshape((1, q.shape[0])), Em.reshape((1,) + Em.shape), p.reshape((1, n)), rb,
                   mc, 0, 1, False, dq.reshape((1, n)), pd.reshape((1, n)), qd.reshape((1, n)), diag, 1)
    return diag[0, 0], diag[0, 1]


@njit(**BLOCK_JIT)
def hamilton1(q, Em, p, rb, dq, pd, qd):
    """``∂H/∂q``, ``ṗ - τ`` and ``q̇`` of one state (:mod:`~motordyn.dynamics.ga.compiled.kernels_simd_hamilton`, one
    lane: bit for bit the batch drivers' result); returns the Cholesky diagonal range ``(lo, hi)``."""
    return hamilton_lane(q, Em, p, rb, subtree_masses(rb), np.empty((1, 2)), dq, pd, qd)


@njit(**JIT)
def momenta1(q, Em, v, rb, p):
    """``p_c = L_c · Σ_{k ⪰ j} N_k s_k + a_c v_c`` (Eq. 57, and the armature), reduced by G."""
    L, h, Io = kinematics(q, Em, rb)
    vc = columns(v, rb)
    _, Pc = momenta_sums(rb, h, Io, twists(vc, rb, L))
    zero(p)
    for c in range(L.shape[0]):
        add_col(p, c, dot6(Pc[rb.cbody[c]], L[c]) + rb.arm[c] * vc[c], rb)


@njit(**JIT)
def energies1(q, Em, v, rb, T, V):
    """Per-body ``T_j = ½ P_j · s_j`` (Eq. 12) ``+ ½ Σ_c a_c v_c²`` over its columns, and ``V_j = -g · h_j``
    (``h_j = m_j c_j``)."""
    L, h, Io = kinematics(q, Em, rb)
    vc = columns(v, rb)
    s = twists(vc, rb, L)
    P, _ = momenta_sums(rb, h, Io, s)
    for i in range(T.shape[0]):
        T[i] = 0.5 * dot6(P[i], s[i])
        V[i] = -(rb.g[0] * h[i, 0] + rb.g[1] * h[i, 1] + rb.g[2] * h[i, 2])
    for c in range(vc.shape[0]):
        T[rb.cbody[c]] += 0.5 * rb.arm[c] * vc[c] * vc[c]


# ------------------------------------------------------------------ batch drivers
def _drivers():
    """Serial and parallel batch loops over the one-state kernels."""
    def momenta(Q, Em, V, pk, out):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            momenta1(Q[b], Em[b], V[b], rb, out[b])

    def energies(Q, Em, V, pk, T, Vout):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            energies1(Q[b], Em[b], V[b], rb, T[b], Vout[b])

    return compiled(dict(momenta=momenta, energies=energies), __name__)


SERIAL, PARALLEL = _drivers()

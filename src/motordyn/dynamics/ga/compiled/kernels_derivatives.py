"""Compiled (numba) kernels of the analytical derivatives, one state at a time.

The same recursion as :mod:`motordyn.dynamics.ga.derivatives`, the readable reference, and
the same symbols (``docs/theory.md`` §11).  For every column ``k`` with body ``j = body(k)``,
parent twist and rate ``s_p``, ``ṡ_p`` and ``e_k = [s_p, L_k]``, the reference sums

- ``r_ki = N_i ([ṡ_p, L_k] + [e_k, s_i - s_p]) + {e_k, P_i} + {s_i, N_i e_k}`` (position) and
- ``N_i ([s_j, L_k] + [L_k, s_i - s_p]) + {L_k, P_i} + {s_i, N_i L_k}`` (velocity)

over subtrees (``R_k``), and ``∂τ_c/∂q_k = L_c · R_k,body(c)`` plus, where ``body(c) ≺ j``,
``F_j · [L_c, L_k]``.  Here ``r_ki`` is linear in two vectors constant over the subtree, so
``R_k`` comes from composite 6x6 maps ``N^c``, ``B^c`` built once per state
(:func:`dtau_from`): ``O(n)`` 6x6 work and ``O(n²)`` dot products per state.  Column
matrices are reduced by the coupling at the end (``Gᵀ X G``).  The drivers take the
:class:`~motordyn.dynamics.ga.compiled.kernels.Robot` tuple and come serial and ``prange``-parallel, as
those of :mod:`motordyn.dynamics.ga.compiled.kernels`; every kernel is tested equal to the reference to
1e-12 relative (``tests/test_kernels_derivatives.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels import (body_kinematics, col_matrix, columns, composite,
                                                   kinematics, mass_from, momenta_sums, ne_state,
                                                   reduce_mat, rnea_from, twists)
from motordyn.dynamics.ga.compiled.kernels_algebra import (JIT, compiled, add_into, add_into2, apply_N, bracket,
                                                           cholesky_factor, cholesky_subst, dot6, gp,
                                                           rotation_translation, zero2)
from motordyn.dynamics.ga.compiled.kernels_robot import robot


# ------------------------------------------------------------------ ∂τ/∂q, ∂τ/∂v in columns
@njit(inline="always", **JIT)
def subtree(rb, j, inside):
    """``inside[i] = j ⪯ i`` for ``i ≥ j`` (parents precede their children); entries below ``j`` are left."""
    for i in range(j, rb.parent.shape[0]):
        inside[i] = i == j or (rb.parent[i] >= j and inside[rb.parent[i]])


@njit(inline="always", **JIT)
def gyroscopic_block(h, Io, s, P, Bw):
    """``Bw`` of ``B x = N [x, s] + {x, P} + {s, N x} = [Bw x_ω; -2 f × x_ω]`` (``P = (τ, f) = N s``).

    Expanding the blocks of ``N = [[I_o, [h]×], [-[h]×, m]]`` and of the brackets,
    ``Bw = [ω]× I_o - I_o [ω]× - (h uᵀ + u hᵀ) + 2 (u · h) 1 - [τ]×`` for ``s = (ω, u)``
    (the linear columns of ``B`` vanish since ``f = m u + ω × h``).
    """
    w0, w1, w2, u0, u1, u2 = s[0], s[1], s[2], s[3], s[4], s[5]
    uh = 2.0 * (u0 * h[0] + u1 * h[1] + u2 * h[2])
    for c in range(3):                                      # ([ω]× I_o)[:, c] = ω × I_o[:, c]
        a0, a1, a2 = Io[0, c], Io[1, c], Io[2, c]
        Bw[0, c] = w1 * a2 - w2 * a1
        Bw[1, c] = w2 * a0 - w0 * a2
        Bw[2, c] = w0 * a1 - w1 * a0
    for r in range(3):                                      # - (I_o [ω]×)[r, :] = (ω × I_o[r, :])... as rows
        a0, a1, a2 = Io[r, 0], Io[r, 1], Io[r, 2]
        Bw[r, 0] -= a1 * w2 - a2 * w1
        Bw[r, 1] -= a2 * w0 - a0 * w2
        Bw[r, 2] -= a0 * w1 - a1 * w0
    for r in range(3):
        for c in range(3):
            Bw[r, c] -= h[r] * s[3 + c] + s[3 + r] * h[c]
        Bw[r, r] += uh
    Bw[0, 1] += P[2]                                        # - [τ]×
    Bw[0, 2] -= P[1]
    Bw[1, 0] -= P[2]
    Bw[1, 2] += P[0]
    Bw[2, 0] += P[1]
    Bw[2, 1] -= P[0]


@njit(inline="always", **JIT)
def add_B(Bw, f, x, out):
    """``out += B x = [Bw x_ω; -2 f × x_ω]`` (:func:`gyroscopic_block`)."""
    for r in range(3):
        out[r] += Bw[r, 0] * x[0] + Bw[r, 1] * x[1] + Bw[r, 2] * x[2]
    out[3] -= 2.0 * (f[1] * x[2] - f[2] * x[1])
    out[4] -= 2.0 * (f[2] * x[0] - f[0] * x[2])
    out[5] -= 2.0 * (f[0] * x[1] - f[1] * x[0])


@njit(**JIT)
def dtau_from(L, h, Io, s, sd, P, F, base, rb, Xq, Xv, with_v):
    """``Xq[c, k] = ∂τ_c/∂q_k`` and (``with_v``) ``Xv[c, k] = ∂τ_c/∂v_k`` in columns, zeroed before.

    ``ga.derivatives.GADerivatives._dtau_col``; ``s, sd, P, F`` from
    :func:`~motordyn.dynamics.ga.compiled.kernels.ne_state` with ``ṡ = base`` at the root.  The subtree
    sums of ``r_ki`` are re-associated: with ``B_i x = N_i [x, s_i] + {x, P_i} + {s_i, N_i x}``
    (:func:`gyroscopic_block`), ``s_i - s_p`` splits off ``-s_p`` and

      ``r_ki = N_i y_k + B_i e_k``,  ``y_k = [ṡ_p, L_k] + [s_p, e_k]``,

    constant ``y_k``, ``e_k`` over the subtree, so ``R_k,b = N^c_b y_k + B^c_b e_k`` from the
    composites ``N^c``, ``B^c``; the velocity terms are the same with ``(y, e) → ([s_j, L_k] + e_k, L_k)``.
    """
    nb, nc = rb.parent.shape[0], rb.cbody.shape[0]
    mc, hc, Ioc = composite(rb, h, Io)
    Bw, fc = np.zeros((nb, 3, 3)), np.zeros((nb, 3))        # B^c = [[Bw, 0], [-2 [fc]×, 0]]
    for i in range(nb):
        gyroscopic_block(h[i], Io[i], s[i], P[i], Bw[i])
        for m in range(3):
            fc[i, m] = P[i, 3 + m]
    for i in range(nb - 1, -1, -1):
        if rb.parent[i] >= 0:
            add_into2(Bw[rb.parent[i]], Bw[i])
            add_into(fc[rb.parent[i]], fc[i])
    NL, BL = np.empty((nc, 6)), np.empty((nc, 3))             # N^c_b L_c, (B^cᵀ_b L_c)_ω, b = body(c)
    for c in range(nc):
        b = rb.cbody[c]
        apply_N(mc[b], hc[b], Ioc[b], L[c], NL[c])
        f = fc[b]
        for r in range(3):                                  # Bwᵀ L_ω + 2 fc × L_v
            BL[c, r] = Bw[b, 0, r] * L[c, 0] + Bw[b, 1, r] * L[c, 1] + Bw[b, 2, r] * L[c, 2]
        BL[c, 0] += 2.0 * (f[1] * L[c, 5] - f[2] * L[c, 4])
        BL[c, 1] += 2.0 * (f[2] * L[c, 3] - f[0] * L[c, 5])
        BL[c, 2] += 2.0 * (f[0] * L[c, 4] - f[1] * L[c, 3])
    inside = np.empty(nb, dtype=np.bool_)
    w = np.empty((8, 6))                                    # scratch vectors
    sp, ap, e, y, yv, t, Rq, Rv = w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]
    for k in range(nc):
        j = rb.cbody[k]
        p = rb.parent[j]
        Lk = L[k]
        for m in range(6):                                  # parent of body(k): 0 and base at the root
            sp[m] = s[p, m] if p >= 0 else 0.0
            ap[m] = sd[p, m] if p >= 0 else base[m]
        bracket(sp, Lk, e)                                  # e_k = [s_p, L_k]
        bracket(ap, Lk, y)                                  # y_k = [ṡ_p, L_k] + [s_p, e_k]
        bracket(sp, e, t)
        add_into(y, t)
        bracket(s[j], Lk, yv)                               # [s_body(k), L_k] + e_k
        add_into(yv, e)
        subtree(rb, j, inside)
        for c in range(rb.cstart[j], nc):                   # body(c) ⪰ j: L_c · R_k,body(c)
            if inside[rb.cbody[c]]:
                Xq[c, k] = dot6(NL[c], y) + (BL[c, 0] * e[0] + BL[c, 1] * e[1] + BL[c, 2] * e[2])
                if with_v:
                    Xv[c, k] = dot6(NL[c], yv) + (BL[c, 0] * Lk[0] + BL[c, 1] * Lk[1] + BL[c, 2] * Lk[2])
        if p < 0:
            continue
        apply_N(mc[j], hc[j], Ioc[j], y, Rq)                # R_k,j = N^c_j y_k + B^c_j e_k
        add_B(Bw[j], fc[j], e, Rq)
        if with_v:
            apply_N(mc[j], hc[j], Ioc[j], yv, Rv)
            add_B(Bw[j], fc[j], Lk, Rv)
        a = p
        while a >= 0:                                       # body(c) ≺ j: L_c · R_k,j + F_j · [L_c, L_k]
            for c in range(rb.cstart[a], rb.cstart[a + 1]):
                bracket(L[c], Lk, t)
                Xq[c, k] = dot6(L[c], Rq) + dot6(F[j], t)
                if with_v:
                    Xv[c, k] = dot6(L[c], Rv)
            a = rb.parent[a]


@njit(**JIT)
def dtau_state(L, h, Io, vc, ac, base, rb, dq, dv, with_v):
    """``∂τ/∂q`` (and ``∂τ/∂v``) at ``(q, v, a)`` in joint space: ``Gᵀ X G``."""
    s, sd, P, F = ne_state(L, h, Io, vc, ac, base, rb)
    Xq, Xv = col_matrix(dq, rb), col_matrix(dv, rb)
    dtau_from(L, h, Io, s, sd, P, F, base, rb, Xq, Xv, with_v)
    reduce_mat(Xq, rb, dq)
    if with_v:
        reduce_mat(Xv, rb, dv)


@njit(**JIT)
def rnea_derivatives1(q, Em, v, a, rb, dq, dv):
    """``∂τ/∂q``, ``∂τ/∂v`` (``GADerivatives._rnea_derivatives``)."""
    L, h, Io = kinematics(q, Em, rb)
    dtau_state(L, h, Io, columns(v, rb), columns(a, rb), -rb.Gr, rb, dq, dv, True)


@njit(**JIT)
def gravity_derivative1(q, Em, rb, dg):
    """``∂g/∂q``: ``∂τ/∂q`` at ``v = a = 0`` (``GADerivatives._gravity_derivative``)."""
    L, h, Io = kinematics(q, Em, rb)
    z = np.zeros(L.shape[0])
    dtau_state(L, h, Io, z, z, -rb.Gr, rb, dg, dg, False)


# ------------------------------------------------------------------ solves with M
@njit(**JIT)
def minus_solve(Lc, X, out):
    """``out = -(Lc Lcᵀ)⁻¹ X`` column by column (``out`` may be ``X``)."""
    n = X.shape[0]
    b, x = np.empty(n), np.empty(n)
    for k in range(n):
        for i in range(n):
            b[i] = -X[i, k]
        cholesky_subst(Lc, b, x)
        for i in range(n):
            out[i, k] = x[i]


@njit(**JIT)
def inverse(Lc, Minv):
    """``M⁻¹ = (Lc Lcᵀ)⁻¹``, symmetric by construction (upper triangle mirrored)."""
    n = Lc.shape[0]
    b, x = np.zeros(n), np.empty(n)
    for k in range(n):
        b[k] = 1.0
        cholesky_subst(Lc, b, x)
        b[k] = 0.0
        for i in range(k, n):
            Minv[i, k] = Minv[k, i] = x[i]


@njit(**JIT)
def forward_derivatives1(q, Em, v, tau, rb, dq, dv, Minv):
    """``∂q̈/∂(q, v) = -M⁻¹ ∂τ/∂(q, v)`` at ``a = q̈`` and ``M⁻¹`` (``Dynamics._forward_derivatives``).

    ``q̈`` by the forward kernel's Cholesky solve; returns the factor's diagonal range (the
    caller refuses a bad ``M`` by the rule of :mod:`motordyn.dynamics.contract.solve`).
    """
    n = tau.shape[0]
    L, h, Io = kinematics(q, Em, rb)
    bias, M, Lc, qdd = np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(n)
    vc = columns(v, rb)
    rnea_from(L, h, Io, vc, np.zeros(L.shape[0]), rb, bias)
    mass_from(L, h, Io, rb, M)
    rng = cholesky_factor(M, Lc)
    if not rng[0] > 0.0:
        return rng
    cholesky_subst(Lc, tau - bias, qdd)
    dtau_state(L, h, Io, vc, columns(qdd, rb), -rb.Gr, rb, dq, dv, True)
    minus_solve(Lc, dq, dq)
    minus_solve(Lc, dv, dv)
    inverse(Lc, Minv)
    return rng


# ------------------------------------------------------------------ Hamiltonian blocks
@njit(**JIT)
def pair_derivatives(mc, hc, Ioc, Pc, L, w, e, coadjoint, rb, X):
    """``GADerivatives._pair_derivatives``: ``∂/∂q_k`` of ``Pc_body(c) · [w_c, L_c]``, columns, zeroed before.

    ``body(c) ⪰ body(k)``: ``(N^c_c Z_c) · e_k + Pc_c · [e_k, L_c]``; ``body(c) ≺ body(k)``:
    ``(N^c_k e_k) · Z_c - Pc_k · [L_k, Z_c]``, with ``Z_c = [w_c, L_c]`` (``N^c`` is symmetric).
    ``w``, ``e`` are (n_cols, 6).  Without ``coadjoint`` the last term is left out: with ``e = L``
    this is ``∂(Cᵀv)/∂v`` at fixed ``q`` (``rho_v`` of ``_hamiltonian_blocks``).
    """
    nb, nc = rb.parent.shape[0], L.shape[0]
    Z, NZ, Ne, t = np.empty((nc, 6)), np.empty((nc, 6)), np.empty((nc, 6)), np.empty(6)
    inside = np.empty(nb, dtype=np.bool_)
    for c in range(nc):
        b = rb.cbody[c]
        bracket(w[c], L[c], Z[c])
        apply_N(mc[b], hc[b], Ioc[b], Z[c], NZ[c])
        apply_N(mc[b], hc[b], Ioc[b], e[c], Ne[c])
    for k in range(nc):
        j = rb.cbody[k]
        subtree(rb, j, inside)
        for c in range(rb.cstart[j], nc):                        # body(k) ⪯ body(c)
            b = rb.cbody[c]
            if inside[b]:
                bracket(e[k], L[c], t)
                X[c, k] = dot6(NZ[c], e[k]) + dot6(Pc[b], t)
        a = rb.parent[j]
        while a >= 0:                                            # body(c) ≺ body(k)
            for c in range(rb.cstart[a], rb.cstart[a + 1]):
                X[c, k] = dot6(Ne[k], Z[c])
                if coadjoint:
                    bracket(L[k], Z[c], t)
                    X[c, k] -= dot6(Pc[j], t)
            a = rb.parent[a]


@njit(**JIT)
def hamiltonian_blocks1(q, Em, p, rb, Minv, K, dg, kin, rho, rho_v):
    """``M⁻¹``, ``K``, ``∂g/∂q``, ``∂κ/∂q``, ``∂ρ/∂q``, ``∂ρ/∂v`` at ``v = M⁻¹ p``
    (``GADerivatives._hamiltonian_blocks``); returns the Cholesky diagonal range."""
    n, nc = p.shape[0], rb.cbody.shape[0]
    L, h, Io = kinematics(q, Em, rb)
    M, Lc, v = np.empty((n, n)), np.empty((n, n)), np.empty(n)
    mc, hc, Ioc = mass_from(L, h, Io, rb, M)
    rng = cholesky_factor(M, Lc)
    if not rng[0] > 0.0:
        return rng
    cholesky_subst(Lc, p, v)
    inverse(Lc, Minv)
    z, vc = np.zeros(nc), columns(v, rb)
    dtau_state(L, h, Io, z, vc, np.zeros(6), rb, K, K, False)      # K = ∂(M u)/∂q at u = v
    dtau_state(L, h, Io, z, z, -rb.Gr, rb, dg, dg, False)          # ∂g/∂q
    s = twists(vc, rb, L)
    _, Pc = momenta_sums(rb, h, Io, s)
    w_up, w, e = np.zeros((nc, 6)), np.empty((nc, 6)), np.empty((nc, 6))
    for c in range(nc):
        j = rb.cbody[c]
        if rb.parent[j] >= 0:
            w_up[c] = s[rb.parent[j]]                                # s_λ(body(c))
        w[c] = s[j]
        bracket(w_up[c], L[c], e[c])                                 # e_c = [s_λ, L_c]
    X = col_matrix(kin, rb)
    pair_derivatives(mc, hc, Ioc, Pc, L, w_up, e, True, rb, X)       # ∂κ/∂q at fixed v
    reduce_mat(X, rb, kin)
    X = col_matrix(rho, rb)
    pair_derivatives(mc, hc, Ioc, Pc, L, w, e, True, rb, X)          # ∂(Cᵀv)/∂q at fixed v
    reduce_mat(X, rb, rho)
    X = col_matrix(rho_v, rb)
    pair_derivatives(mc, hc, Ioc, Pc, L, w, L, False, rb, X)         # ∂(Cᵀv)/∂v at fixed q
    reduce_mat(X, rb, rho_v)
    return rng


# ------------------------------------------------------------------ Jacobians
@njit(**JIT)
def origins(D, rb):
    """World positions of the body frames' origins, ``translation(oD_i F_i)``, (nb, 3)."""
    nb = D.shape[0]
    t, X, R = np.empty((nb, 3)), np.empty(8), np.empty((3, 3))
    for i in range(nb):
        gp(D[i], rb.frames[i], X)
        rotation_translation(X, R, t[i])
    return t


@njit(inline="always", **JIT)
def add_column(J, i, c, x, rb):
    """``J_i[:, gi_c] += gm_c x`` (the coupling ``J G``)."""
    for m in range(6):
        J[i, m, rb.gi[c]] += rb.gm[c] * x[m]


@njit(**JIT)
def jacobians1(q, Em, rb, local, J):
    """Columns ``L_c`` of every body ``i ⪰ body(c)``, reduced by G; ``local``: the linear part at
    the body origin ``t_i``, ``v_o + ω × t_i`` (``GADerivatives._frame_jacobians``)."""
    D, L, _, _ = body_kinematics(q, Em, rb)
    zero_jacobian(J)
    t = origins(D, rb)
    x, inside = np.empty(6), np.empty(rb.parent.shape[0], dtype=np.bool_)
    for c in range(L.shape[0]):
        subtree(rb, rb.cbody[c], inside)
        for i in range(rb.cbody[c], rb.parent.shape[0]):
            if inside[i]:
                line_at(L[c], t[i], local, x)
                add_column(J, i, c, x, rb)


@njit(inline="always", **JIT)
def line_at(Lc, t, local, x):
    """``x = L`` (world) or ``[ω; v + ω × t]`` (``_shift``)."""
    for m in range(6):
        x[m] = Lc[m]
    if local:
        x[3] += Lc[1] * t[2] - Lc[2] * t[1]
        x[4] += Lc[2] * t[0] - Lc[0] * t[2]
        x[5] += Lc[0] * t[1] - Lc[1] * t[0]


@njit(**JIT)
def zero_jacobian(J):
    for i in range(J.shape[0]):
        zero2(J[i])


@njit(**JIT)
def jacobians_dot1(q, Em, v, rb, local, J):
    """``J̇_i``: world columns ``L̇_c = [s_body(c), L_c]``; ``local`` adds the origin's motion,
    ``[ω̇; v̇_o + ω̇ × t_i + ω × ṫ_i]`` with ``ṫ_i = v_i + ω_i × t_i`` (``GADerivatives._jacobians_dot``)."""
    D, L, _, _ = body_kinematics(q, Em, rb)
    zero_jacobian(J)
    nb = rb.parent.shape[0]
    s = twists(columns(v, rb), rb, L)
    t = origins(D, rb)
    td = np.empty((nb, 3))
    for i in range(nb):                                   # ṫ_i = v_i + ω_i × t_i
        td[i, 0] = s[i, 3] + s[i, 1] * t[i, 2] - s[i, 2] * t[i, 1]
        td[i, 1] = s[i, 4] + s[i, 2] * t[i, 0] - s[i, 0] * t[i, 2]
        td[i, 2] = s[i, 5] + s[i, 0] * t[i, 1] - s[i, 1] * t[i, 0]
    Ld, x, inside = np.empty(6), np.empty(6), np.empty(nb, dtype=np.bool_)
    for c in range(L.shape[0]):
        bracket(s[rb.cbody[c]], L[c], Ld)
        subtree(rb, rb.cbody[c], inside)
        for i in range(rb.cbody[c], nb):
            if inside[i]:
                line_at(Ld, t[i], local, x)
                if local:                                 # + ω_c × ṫ_i
                    x[3] += L[c, 1] * td[i, 2] - L[c, 2] * td[i, 1]
                    x[4] += L[c, 2] * td[i, 0] - L[c, 0] * td[i, 2]
                    x[5] += L[c, 0] * td[i, 1] - L[c, 1] * td[i, 0]
                add_column(J, i, c, x, rb)


# ------------------------------------------------------------------ batch drivers
def _drivers():
    """Serial and parallel batch loops over the one-state kernels."""
    def rnea_derivatives(Q, Em, V, A, pk, dq, dv):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            rnea_derivatives1(Q[b], Em[b], V[b], A[b], rb, dq[b], dv[b])

    def gravity_derivative(Q, Em, pk, dg):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            gravity_derivative1(Q[b], Em[b], rb, dg[b])

    def forward_derivatives(Q, Em, V, Tau, pk, dq, dv, Minv, diag):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            diag[b, 0], diag[b, 1] = forward_derivatives1(Q[b], Em[b], V[b], Tau[b], rb, dq[b], dv[b], Minv[b])

    def hamiltonian_blocks(Q, Em, P, pk, Minv, K, dg, kin, rho, rho_v, diag):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            diag[b, 0], diag[b, 1] = hamiltonian_blocks1(Q[b], Em[b], P[b], rb, Minv[b], K[b], dg[b],
                                                         kin[b], rho[b], rho_v[b])

    def jacobians(Q, Em, pk, local, J):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            jacobians1(Q[b], Em[b], rb, local, J[b])

    def jacobians_dot(Q, Em, V, pk, local, J):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            jacobians_dot1(Q[b], Em[b], V[b], rb, local, J[b])

    fns = dict(rnea_derivatives=rnea_derivatives, gravity_derivative=gravity_derivative,
               forward_derivatives=forward_derivatives, hamiltonian_blocks=hamiltonian_blocks,
               jacobians=jacobians, jacobians_dot=jacobians_dot)
    return compiled(fns, __name__)


SERIAL, PARALLEL = _drivers()

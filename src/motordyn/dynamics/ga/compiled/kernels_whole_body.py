"""Compiled (numba) kernels of the whole-body terms: frame Jacobians, ``Ag`` and contact dynamics.

The numpy reference is :mod:`motordyn.dynamics.ga.frames`, :mod:`~motordyn.dynamics.ga.centroidal` and
the contract's Delassus solve (:func:`motordyn.dynamics.contract.contacts.kkt_solve`); the
symbols are theirs (``docs/theory.md``).  Per state, on the kinematics of
:func:`~motordyn.dynamics.ga.compiled.kernels.body_kinematics` (world motors ``oD_i`` and lines ``L_c``):

- a frame's world motor ``X_f = oD_b H_f`` (its home motor ``H_f`` on body ``b``), origin ``p``
  and axes ``R``; the columns ``c`` that move ``b`` give its Jacobian, each line ``L_c = [ω; v_O]``
  (``v_O`` the velocity of the point at the world origin, Eq. 47) becoming the row pair
  ``[v_O; ω]`` ("world"), ``[v_O + ω × p; ω]`` ("local_world_aligned", Eq. 17's translator
  ``translator(-p)``) or ``Rᵀ`` of that ("local");
- ``Ag``'s column ``c`` is the momentum line ``℘_c = N^c_body(c) L_c = [j_O; p]`` (Eq. 49 summed
  over the subtree, §7) carried to the centre of mass ``c = Σ h_i / m``: ``[p; j_O - c × p]``;
- the contact dynamics stack the contacts' local-world-aligned rows ``J`` and drifts
  ``γ = J̇ v`` (the frames' accelerations at ``q̈ = 0``, without gravity: ``ṡ_b = ṡ^g_b + G``,
  since the rates of Eq. 48 start from ``ṡ = -G`` at the root; a 3d contact's origin
  ``p̈ = a_O + ω̇ × p + ω × (v_O + ω × p)``, a 6d contact's ``[a_O + ω̇ × p; ω̇]``), then solve
  ``M q̈ = τ - h + Jᵀ λ``, ``J q̈ = b - γ`` by two Cholesky factors, of ``M = U Uᵀ`` and of the
  Delassus matrix ``S = J M⁻¹ Jᵀ = Zᵀ Z`` (``Z = U⁻¹ Jᵀ``, one triangular solve a row), as the
  reference does, and report both diagonals' ranges for the rule of
  :mod:`motordyn.dynamics.contract.solve`.

Rows are Pinocchio's, linear then angular.  A frame is passed as a float row
``[body, reference or size, H_f (8)]`` (:data:`WORLD`, :data:`LOCAL_WORLD_ALIGNED`, :data:`LOCAL`;
body ``-1``: fixed to the world).  The drivers come serial and ``prange``-parallel, as those of
:mod:`motordyn.dynamics.ga.compiled.kernels_derivatives`; each kernel is tested equal to the
reference to 1e-12 relative (``tests/test_kernels_whole_body.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from motordyn.dynamics.ga.compiled.kernels import body_kinematics, columns, composite
from motordyn.dynamics.ga.compiled.kernels_algebra import (JIT, MOTOR, SLIDE, TURN, add_into, apply_N, bracket,
                                                           cholesky_factor,
                                                           cholesky_subst, compiled, copy_into, gp, group_motor,
                                                           line_motor, moved_line, rotation_translation, upper_solve,
                                                           upper_t_solve, zero2)
from motordyn.dynamics.ga.compiled.kernels_robot import robot

#: the references of a frame's rows
WORLD, LOCAL_WORLD_ALIGNED, LOCAL = 0, 1, 2


@njit(inline="always", **JIT)
def frame_axes(D, row, X, R, p):
    """``X_f = oD_b H_f`` (``H_f`` itself on the world), its axes ``R`` and origin ``p``; returns ``b``."""
    b = int(row[0])
    if b >= 0:
        gp(D[b], row[2:10], X)
    else:
        copy_into(X, row[2:10])
    rotation_translation(X, R, p)
    return b


@njit(inline="always", **JIT)
def frame_rows(L, rb, b, R, p, ref, J, r0, n):
    """``J[r0:r0 + n] +=`` the first ``n`` rows of the frame's Jacobian in ``ref``, reduced by G."""
    x = np.empty(6)
    i = b
    while i >= 0:                                               # the columns that move body b
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            w0, w1, w2, v0, v1, v2 = L[c, 0], L[c, 1], L[c, 2], L[c, 3], L[c, 4], L[c, 5]
            if ref != WORLD:                                    # v_O + ω × p
                v0, v1, v2 = v0 + w1 * p[2] - w2 * p[1], v1 + w2 * p[0] - w0 * p[2], v2 + w0 * p[1] - w1 * p[0]
            if ref == LOCAL:                                    # Rᵀ: into the frame's axes
                x[0] = R[0, 0] * v0 + R[1, 0] * v1 + R[2, 0] * v2
                x[1] = R[0, 1] * v0 + R[1, 1] * v1 + R[2, 1] * v2
                x[2] = R[0, 2] * v0 + R[1, 2] * v1 + R[2, 2] * v2
                x[3] = R[0, 0] * w0 + R[1, 0] * w1 + R[2, 0] * w2
                x[4] = R[0, 1] * w0 + R[1, 1] * w1 + R[2, 1] * w2
                x[5] = R[0, 2] * w0 + R[1, 2] * w1 + R[2, 2] * w2
            else:
                x[0], x[1], x[2], x[3], x[4], x[5] = v0, v1, v2, w0, w1, w2
            for m in range(n):
                J[r0 + m, rb.gi[c]] += rb.gm[c] * x[m]
        i = rb.parent[i]


@njit(**JIT)
def frame_jacobian1(q, Em, row, rb, J):
    """The frame ``row``'s Jacobian (6, nv) in the reference ``row[1]``, on the kinematics of the
    frame's supporting chain only (Eqs. 7, 17: root first along the path to its body)."""
    zero2(J)
    b = int(row[0])
    if b < 0:
        return
    nb = rb.parent.shape[0]
    path, n = np.empty(nb, dtype=np.int64), 0
    i = b
    while i >= 0:
        path[n], n, i = i, n + 1, rb.parent[i]
    L, D, E, T, Q = np.empty((rb.cbody.shape[0], 6)), np.empty((nb, 8)), np.empty(8), np.empty(8), np.empty(8)
    X, R, p = np.empty(8), np.empty((3, 3)), np.empty(3)
    for k in range(n - 1, -1, -1):
        i = path[k]
        kind = rb.kind[i]                                       # as body_kinematics, inline (a shared
        if kind == MOTOR:                                       # helper made body_kinematics 30 % slower)
            copy_into(E, Em[rb.motor[i]])
        elif kind == TURN or kind == SLIDE:
            line_motor(kind, rb.jmu[i] * q[rb.jq[i]] + rb.joff[i], rb.screws[rb.cstart[i]], E)     # Eq. 9
        else:
            group_motor(kind, q, rb.jq[i], rb.frames[i], T, Q, E)
        if rb.parent[i] < 0:
            copy_into(D[i], E)
        else:
            gp(D[rb.parent[i]], E, D[i])
        rotation_translation(D[i], R, p)
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            moved_line(R, p, rb.screws[c], L[c])
    frame_axes(D, row, X, R, p)
    frame_rows(L, rb, b, R, p, int(row[1]), J, 0, 6)


@njit(**JIT)
def centroidal_map1(q, Em, rb, Ag):
    """``Ag`` (6, nv): the columns ``℘_c = N^c L_c`` about the centre of mass, linear rows first."""
    _, L, h, Io = body_kinematics(q, Em, rb)
    mc, hc, Ioc = composite(rb, h, Io)
    m, c = 0.0, np.zeros(3)
    for i in range(rb.parent.shape[0]):                         # the roots' subtrees: the whole robot
        if rb.parent[i] < 0:
            m += mc[i]
            for k in range(3):
                c[k] += hc[i, k]
    for k in range(3):
        c[k] /= m
    zero2(Ag)
    F = np.empty(6)
    for b in range(L.shape[0]):
        j = rb.cbody[b]
        apply_N(mc[j], hc[j], Ioc[j], L[b], F)                  # ℘ = [j_O; p]
        g, u = rb.gi[b], rb.gm[b]
        Ag[0, g] += u * F[3]
        Ag[1, g] += u * F[4]
        Ag[2, g] += u * F[5]
        Ag[3, g] += u * (F[0] - (c[1] * F[5] - c[2] * F[4]))   # j_O - c × p
        Ag[4, g] += u * (F[1] - (c[2] * F[3] - c[0] * F[5]))
        Ag[5, g] += u * (F[2] - (c[0] * F[4] - c[1] * F[3]))


@njit(inline="always", **JIT)
def contact_drift(s, a, p, six, out, r0):
    """``γ`` of one contact at ``out[r0:]`` from its body's twist ``s`` and rate ``a`` (no gravity)."""
    w0, w1, w2 = s[0], s[1], s[2]
    d0, d1, d2 = a[0], a[1], a[2]
    g0 = a[3] + d1 * p[2] - d2 * p[1]                           # a_O + ω̇ × p
    g1 = a[4] + d2 * p[0] - d0 * p[2]
    g2 = a[5] + d0 * p[1] - d1 * p[0]
    if six:
        out[r0 + 3], out[r0 + 4], out[r0 + 5] = d0, d1, d2
    else:                                                       # + ω × v_p, v_p = v_O + ω × p
        u0, u1, u2 = s[3] + w1 * p[2] - w2 * p[1], s[4] + w2 * p[0] - w0 * p[2], s[5] + w0 * p[1] - w1 * p[0]
        g0, g1, g2 = g0 + w1 * u2 - w2 * u1, g1 + w2 * u0 - w0 * u2, g2 + w0 * u1 - w1 * u0
    out[r0], out[r0 + 1], out[r0 + 2] = g0, g1, g2


@njit(**JIT)
def dof_parents(rb):
    """``λ(k)``: the coordinate before ``k`` on its path to the root (``-1`` at a root), where ``G = 1``.

    ``M_ik = 0`` unless ``i`` and ``k`` lie on one path, so the leaves-first factor ``U`` has the
    same pattern (branch-induced sparsity, Featherstone's LTL factorization): ``U_ik ≠ 0`` only
    for ``i`` on the path of ``k``.  Where mimic joints couple the columns (``G ≠ 1``) the pattern
    does not hold and this returns ``[-2]``: the dense factorization then runs.  On talos (two
    6d contacts) the tree factorization took the contact dynamics from 33 to 16 µs a state.
    """
    if not rb.ident:
        return np.full(1, -2, dtype=np.int64)
    nc = rb.cbody.shape[0]
    lam = np.empty(nc, dtype=np.int64)
    for c in range(nc):
        i = rb.cbody[c]
        if c > rb.cstart[i]:
            lam[c] = c - 1
        elif rb.parent[i] >= 0:
            lam[c] = rb.cstart[rb.parent[i] + 1] - 1
        else:
            lam[c] = -1
    return lam


@njit(inline="always", **JIT)
def tree_factor(M, lam, U):
    """:func:`~motordyn.dynamics.ga.compiled.kernels_algebra.cholesky_factor` on the pattern of
    :func:`dof_parents`: ``O(n d²)`` for paths ``d`` long, not ``O(n³)``.  Only the pattern of ``U``
    is written (and read by :func:`tree_solve`, :func:`tree_t_solve`)."""
    n = M.shape[0]
    for k in range(n):
        i = k
        while i >= 0:
            U[i, k] = M[i, k]
            i = lam[i]
    dmin, dmax = np.inf, 0.0
    for k in range(n - 1, -1, -1):
        d = U[k, k]
        if not d > 0.0:
            return 0.0, 1.0
        d = np.sqrt(d)
        U[k, k] = d
        dmin, dmax = min(dmin, d), max(dmax, d)
        i = lam[k]
        while i >= 0:
            U[i, k] /= d
            i = lam[i]
        i = lam[k]
        while i >= 0:                                           # the Schur complement on k's path
            a = U[i, k]
            j = i
            while j >= 0:
                U[j, i] -= a * U[j, k]
                j = lam[j]
            i = lam[i]
    return dmin, dmax


@njit(inline="always", **JIT)
def tree_solve(U, lam, b, x):
    """``x = U⁻¹ b`` on the pattern of :func:`tree_factor` (``b`` is overwritten)."""
    for k in range(U.shape[0] - 1, -1, -1):
        x[k] = b[k] / U[k, k]
        if x[k] != 0.0:
            i = lam[k]
            while i >= 0:
                b[i] -= U[i, k] * x[k]
                i = lam[i]


@njit(inline="always", **JIT)
def tree_t_solve(U, lam, x):
    """``x ← U⁻ᵀ x`` in place, on the pattern of :func:`tree_factor`."""
    for k in range(U.shape[0]):
        acc = x[k]
        i = lam[k]
        while i >= 0:
            acc -= U[i, k] * x[i]
            i = lam[i]
        x[k] = acc / U[k, k]


@njit(**JIT)
def contact_dynamics1(q, Em, v, tau, bacc, rows, rb, tree, M, h, qdd, lam, diag):
    """``(q̈, λ)`` of the contacts ``rows`` (``row[1]`` its size, 3 or 6), given ``M`` and
    ``h = τ(q, v, 0)`` (the batch kernels' own); ``diag``: the Cholesky diagonal ranges ``(lo, hi)``
    of ``M`` and of ``S``.  A refused ``M`` or ``S`` leaves ``q̈, λ``.  ``tree``: :func:`dof_parents`
    (``M`` factored on its pattern), or ``[-2]`` (dense).  The kinematics run on the contacts'
    chains only: motors and lines (Eqs. 7, 17), twists ``s_i = s_λ + Σ_c v_c L_c`` and rates at
    ``q̈ = 0`` without gravity, ``ṡ_i = ṡ_λ + [s_i, Σ_c v_c L_c]`` (Eq. 48)."""
    nv, nm, nb = qdd.shape[0], lam.shape[0], rb.parent.shape[0]
    U = np.empty((nv, nv))
    sparse = tree[0] != -2
    diag[0], diag[1] = tree_factor(M, tree, U) if sparse else cholesky_factor(M, U)
    diag[2], diag[3] = 0.0, 1.0
    if not diag[0] > 0.0:
        return
    need = np.zeros(nb, dtype=np.bool_)                         # the contacts' bodies and their ancestors
    for k in range(rows.shape[0]):
        i = int(rows[k, 0])
        while i >= 0 and not need[i]:
            need[i], i = True, rb.parent[i]
    vc = columns(v, rb)
    L, D, s, sd = np.empty((rb.cbody.shape[0], 6)), np.empty((nb, 8)), np.empty((nb, 6)), np.empty((nb, 6))
    E, T, Qm, X, R, p, u, br = np.empty(8), np.empty(8), np.empty(8), np.empty(8), np.empty((3, 3)), \
        np.empty(3), np.empty(6), np.empty(6)
    for i in range(nb):
        if not need[i]:
            continue
        kind, pa = rb.kind[i], rb.parent[i]                     # as frame_jacobian1, inline
        if kind == MOTOR:
            copy_into(E, Em[rb.motor[i]])
        elif kind == TURN or kind == SLIDE:
            line_motor(kind, rb.jmu[i] * q[rb.jq[i]] + rb.joff[i], rb.screws[rb.cstart[i]], E)     # Eq. 9
        else:
            group_motor(kind, q, rb.jq[i], rb.frames[i], T, Qm, E)
        if pa < 0:
            copy_into(D[i], E)
        else:
            gp(D[pa], E, D[i])
        rotation_translation(D[i], R, p)
        for m in range(6):
            s[i, m] = s[pa, m] if pa >= 0 else 0.0
            sd[i, m] = sd[pa, m] if pa >= 0 else 0.0
            u[m] = 0.0
        for c in range(rb.cstart[i], rb.cstart[i + 1]):
            moved_line(R, p, rb.screws[c], L[c])
            for m in range(6):
                u[m] += vc[c] * L[c, m]
        add_into(s[i], u)
        bracket(s[i], u, br)                                    # Σ_c v_c L̇_c = [s_i, Σ_c v_c L_c]
        add_into(sd[i], br)
    J, gam = np.zeros((nm, nv)), np.empty(nm)
    r = 0
    for k in range(rows.shape[0]):
        n = int(rows[k, 1])
        b = frame_axes(D, rows[k], X, R, p)
        if b >= 0:
            frame_rows(L, rb, b, R, p, LOCAL_WORLD_ALIGNED, J, r, n)
            contact_drift(s[b], sd[b], p, n == 6, gam, r)
        else:
            for m in range(n):
                gam[r + m] = 0.0
        r += n
    # with M = U Uᵀ: Z = U⁻¹ Jᵀ, S = J M⁻¹ Jᵀ = Zᵀ Z, z = U⁻¹ (τ - h), q̈ = U⁻ᵀ (z + Z λ)
    rhs, Z, z = np.empty(nv), np.empty((nm, nv)), np.empty(nv)
    for j in range(nv):
        rhs[j] = tau[j] - h[j]
    if sparse:
        tree_solve(U, tree, rhs, z)
        for i in range(nm):
            tree_solve(U, tree, J[i], Z[i])                     # by rows: Zᵀ (J is spent)
    else:
        upper_solve(U, rhs, z)
        for i in range(nm):
            upper_solve(U, J[i], Z[i])
    S, US, t = np.empty((nm, nm)), np.empty((nm, nm)), np.empty(nm)
    for i in range(nm):
        for k in range(i + 1):
            acc = 0.0
            for j in range(nv):
                acc += Z[i, j] * Z[k, j]
            S[i, k] = S[k, i] = acc                             # J M⁻¹ Jᵀ
        acc = bacc[i] - gam[i]
        for j in range(nv):
            acc -= Z[i, j] * z[j]
        t[i] = acc                                              # b - γ - J M⁻¹ (τ - h)
    diag[2], diag[3] = cholesky_factor(S, US)
    if not diag[2] > 0.0:
        return
    cholesky_subst(US, t, lam)
    for j in range(nv):
        acc = z[j]
        for i in range(nm):
            acc += Z[i, j] * lam[i]
        qdd[j] = acc
    if sparse:                                                  # M⁻¹ (τ - h + Jᵀ λ)
        tree_t_solve(U, tree, qdd)
    else:
        upper_t_solve(U, qdd)


# ------------------------------------------------------------------ batch drivers
def _drivers():
    """Serial and parallel batch loops over the one-state kernels."""
    def frame_jacobian(Q, Em, row, pk, J):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            frame_jacobian1(Q[b], Em[b], row, rb, J[b])

    def centroidal_map(Q, Em, pk, Ag):
        rb = robot(pk)
        for b in prange(Q.shape[0]):
            centroidal_map1(Q[b], Em[b], rb, Ag[b])

    def contact_dynamics(Q, Em, V, Tau, Bacc, rows, Ms, Hs, pk, qdd, lam, diag):
        rb = robot(pk)
        tree = dof_parents(rb)
        for b in prange(Q.shape[0]):
            contact_dynamics1(Q[b], Em[b], V[b], Tau[b], Bacc[b], rows, rb, tree, Ms[b], Hs[b], qdd[b], lam[b], diag[b])

    return compiled(dict(frame_jacobian=frame_jacobian, centroidal_map=centroidal_map,
                         contact_dynamics=contact_dynamics), __name__)


SERIAL, PARALLEL = _drivers()

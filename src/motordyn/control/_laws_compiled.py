"""The controller laws of :mod:`motordyn.control.controllers`, transcribed for numba, one state at a time.

Each controller class names its transcription here (its ``compiled_law``, a key of
:data:`CODES`) and lists the gains it takes (its ``compiled_gains``), beside its numpy law;
numba is an optional extra, so the transcriptions live in this module of their own.  The
numpy classes are the specification; each function here names the law it mirrors and
keeps its operations in the same order (``e @ K.T`` is ``Σ_j e_j K_ij``), so that the
compiled rollout (:mod:`motordyn.control.rollout`) reproduces the Python path to rounding.
Only a :class:`~motordyn.control.references.Constant` reference is transcribed
(``q̇_d = q̈_d = 0``: the terms in ``q̇_d``, ``q̈_d`` vanish).  The model's terms come from
the compiled GA kernels (:mod:`motordyn.dynamics.ga.compiled.kernels`), never re-derived.  Compiled
without fused multiply-adds, as numpy computes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from motordyn.dynamics.ga.compiled.kernels import coriolis1, energies1, hamilton1, momenta1, rnea1

#: the laws' codes in the compiled rollout
BANGBANG, MOMENTUM_PD, SLIDING_MODE, COMPUTED_TORQUE, ISMC, PD_GRAVITY, LQR = range(7)
#: the codes by the name a controller gives in its ``compiled_law``
CODES = {"bang_bang": BANGBANG, "momentum_pd": MOMENTUM_PD, "sliding_mode": SLIDING_MODE,
         "computed_torque": COMPUTED_TORQUE, "ismc": ISMC, "pd_gravity": PD_GRAVITY, "lqr": LQR}
#: compile options of the laws: numpy's arithmetic (no contraction into FMAs)
LAW_JIT = dict(error_model="numpy", nogil=True)


@njit(inline="always", **LAW_JIT)
def matvec_add(K, e, out):
    """``out += e @ K.T``, i.e. ``out_i += Σ_j e_j K_ij`` (``K`` may have more columns than ``out``)."""
    for i in range(out.shape[0]):
        acc = 0.0
        for j in range(e.shape[0]):
            acc += e[j] * K[i, j]
        out[i] += acc


@njit(inline="always", **LAW_JIT)
def _gravity(q, Em, rb, g):
    """``g(q) = τ(q, 0, 0)``, as :meth:`FastGADynamics._gravity`."""
    z = np.zeros(q.shape[0])
    rnea1(q, Em, z, z, rb, g)


@njit(inline="always", **LAW_JIT)
def bang_bang(q, v, qd, u_max, b, E0, Em, rb, u):
    """:class:`~motordyn.control.controllers.HamiltonianBangBang`: relay on ``H_j ± b_j e_j``.

    ``H`` is the model's telescoping split with ``frozen="inner"`` at ``(e, q̇)``
    (:meth:`Dynamics._telescoping`: prefix ``k`` keeps joints ``>= n - k``, the others at
    ``0`` and at rest); ``E0`` is the energy with every joint frozen (:func:`frozen_energy`).
    """
    n, nb = q.shape[0], rb.parent.shape[0]
    e = q - qd
    E = np.empty(n + 1)
    E[0] = E0                                                # every joint frozen: a constant
    qs, vs, T, V = np.empty(n), np.empty(n), np.empty(nb), np.empty(nb)
    for k in range(1, n + 1):
        for j in range(n):
            kept = j >= n - k
            qs[j] = e[j] if kept else 0.0
            vs[j] = v[j] * (1.0 if kept else 0.0)
        energies1(qs, Em, vs, rb, T, V)
        acc = T[0] + V[0]
        for i in range(1, nb):
            acc += T[i] + V[i]
        E[k] = acc
    for k in range(n + 1):
        E[k] = E[k] - E0
    for j in range(n):
        H = E[n - j] - E[n - j - 1]                          # d[:, ::-1]
        H1, H2 = H - b[j] * e[j], H + b[j] * e[j]            # Eqs. 82-85
        u[j] = -u_max[j] if H2 > H1 else u_max[j]            # Eq. 72


@njit(inline="always", **LAW_JIT)
def frozen_energy(n, Em, rb):
    """``Σ_j (T_j + V_j)`` at ``q = q̇ = 0``: the first term of :func:`bang_bang`'s split."""
    nb = rb.parent.shape[0]
    T, V = np.empty(nb), np.empty(nb)
    energies1(np.zeros(n), Em, np.zeros(n), rb, T, V)
    acc = T[0] + V[0]
    for i in range(1, nb):
        acc += T[i] + V[i]
    return acc


@njit(inline="always", **LAW_JIT)
def momentum_terms(q, v, qd, Em, rb):
    """:meth:`~motordyn.control.controllers.MomentumPD._momentum_terms`: ``θ̃``, ``p̃``, ``∂H/∂q``.

    ``ṗ_d = 0`` for a constant reference.  ``∂H/∂q`` (Eq. 88) comes from the Hamiltonian
    kernel at ``p = M q̇`` (one kinematics pass instead of the ``M, C, g`` passes; equal to
    ``g - Cᵀq̇`` to rounding), or as ``g - Cᵀq̇`` where that kernel's Cholesky factor fails.
    """
    n = q.shape[0]
    p, dHdq, rate, vel = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    momenta1(q, Em, v, rb, p)
    lo, _ = hamilton1(q, Em, p, rb, dHdq, rate, vel)
    if not lo > 0.0:
        C, g = np.empty((n, n)), np.empty(n)
        coriolis1(q, Em, v, rb, C)
        _gravity(q, Em, rb, g)
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += C[j, i] * v[j]
            dHdq[i] = g[i] - acc                             # Eq. 88: g - Cᵀq̇
    ep = np.empty(n)
    for i in range(n):
        ep[i] = 0.0 - p[i]                                   # p_d - p, p_d = M q̇_d = 0
    return qd - q, ep, dHdq


@njit(inline="always", **LAW_JIT)
def momentum_pd(q, v, qd, kp, kv, Em, rb, u):
    """:class:`~motordyn.control.controllers.MomentumPD` (Eq. 90): ``K_p θ̃ + K_v p̃ + ṗ_d + ∂H/∂q``."""
    eq, ep, dHdq = momentum_terms(q, v, qd, Em, rb)
    u[:] = 0.0
    matvec_add(kp, eq, u)
    matvec_add(kv, ep, u)
    for i in range(u.shape[0]):
        u[i] += dHdq[i]


@njit(inline="always", **LAW_JIT)
def sliding_mode(q, v, qd, k, ks, printed, Em, rb, u):
    """:class:`~motordyn.control.controllers.SlidingMode` (Eq. 91): ``K sign(S) + K_S S + θ̃̇ + ṗ_d + ∂H/∂q``."""
    eq, ep, dHdq = momentum_terms(q, v, qd, Em, rb)
    S = eq + ep
    u[:] = 0.0
    matvec_add(k, np.sign(S), u)
    matvec_add(ks, S, u)
    for i in range(u.shape[0]):
        ev = eq[i] if printed else 0.0 - v[i]
        u[i] = (u[i] + ev) + dHdq[i]


@njit(inline="always", **LAW_JIT)
def pd_errors(q, v, qd, kp, kd):
    """``e1 = q_d - q``, ``e2 = q̇_d - q̇`` and ``K_p e1 + K_d e2`` (:meth:`ComputedTorque._u0`, :class:`PDGravity`)."""
    e1, e2 = qd - q, 0.0 - v
    fb = np.zeros(q.shape[0])
    matvec_add(kp, e1, fb)
    tmp = np.zeros(q.shape[0])
    matvec_add(kd, e2, tmp)
    return e1, e2, fb + tmp


@njit(inline="always", **LAW_JIT)
def computed_torque(q, v, qd, kp, kd, Em, rb, u):
    """:class:`~motordyn.control.controllers.ComputedTorque` (Eq. 124): ``τ(q, q̇, q̈_d + K_p e1 + K_d e2)``;
    returns ``e1``, ``e2``, the feedback."""
    e1, e2, fb = pd_errors(q, v, qd, kp, kd)
    rnea1(q, Em, v, fb, rb, u)                               # a_d = q̈_d + fb, q̈_d = 0
    return e1, e2, fb


@njit(inline="always", **LAW_JIT)
def ismc_reset(q, v, qd, lam, z, w):
    """:meth:`~motordyn.control.controllers.IntegralSlidingMode.reset`: ``z = -Λ e1 - e2`` (Eq. 132), ``w = 0``."""
    e1, e2 = qd - q, 0.0 - v
    le = np.zeros(q.shape[0])
    matvec_add(lam, e1, le)
    for i in range(q.shape[0]):
        z[i] = -le[i] - e2[i]
        w[i] = 0.0


@njit(inline="always", **LAW_JIT)
def ismc(q, v, qd, kp, kd, a1, a2, lam, dt, z, w, Em, rb, u):
    """:class:`~motordyn.control.controllers.IntegralSlidingMode` (Eqs. 123-136): ``u0 + u1``,
    then ``z`` and ``w`` advanced by explicit Euler over the control period ``dt``."""
    n = q.shape[0]
    e1, e2, fb = computed_torque(q, v, qd, kp, kd, Em, rb, u)
    le = np.zeros(n)
    matvec_add(lam, e1, le)
    s = (le + e2) + z                                        # Eq. 130
    sg = np.sign(s)
    u1 = np.zeros(n)
    matvec_add(a1, np.sqrt(np.abs(s)) * sg, u1)              # Eq. 134
    u1 += w
    le2 = np.zeros(n)
    matvec_add(lam, e2, le2)
    st = np.zeros(n)
    matvec_add(a2, sg, st)
    for i in range(n):
        z[i] = z[i] + dt * (fb[i] - le2[i])                  # Eq. 132 (corrected)
        w[i] = w[i] + dt * st[i]
        u[i] = u[i] + u1[i]


@njit(inline="always", **LAW_JIT)
def pd_gravity(q, v, qd, kp, kd, Em, rb, u):
    """:class:`~motordyn.control.controllers.PDGravity`: ``K_p e1 + K_d e2 + g(q)``."""
    _, _, fb = pd_errors(q, v, qd, kp, kd)
    _gravity(q, Em, rb, u)
    for i in range(u.shape[0]):
        u[i] = fb[i] + u[i]


@njit(inline="always", **LAW_JIT)
def lqr(q, v, qd, K, tau_ref, u):
    """:class:`~motordyn.control.controllers.LQR`: ``τ_d - K x``, ``x = (q - q_d, q̇ - q̇_d)``;
    ``K`` and ``τ_d`` computed in Python."""
    n = q.shape[0]
    x = np.empty(2 * n)
    for i in range(n):
        x[i] = -(qd[i] - q[i])
        x[n + i] = -(0.0 - v[i])
    Kx = np.zeros(n)
    matvec_add(K, x, Kx)
    for i in range(n):
        u[i] = tau_ref[i] - Kx[i]


@njit(inline="always", **LAW_JIT)
def law(code, q, v, qd, mats, vecs, K, tau_ref, flag, dt, z, w, E0, Em, rb, u):
    """The torque ``u`` of law ``code`` at the measured ``(q, q̇)``; gains packed by :func:`motordyn.control.rollout.pack` from the controller's ``compiled_gains``."""
    if code == BANGBANG:
        bang_bang(q, v, qd, vecs[0], vecs[1], E0, Em, rb, u)
    elif code == MOMENTUM_PD:
        momentum_pd(q, v, qd, mats[0], mats[1], Em, rb, u)
    elif code == SLIDING_MODE:
        sliding_mode(q, v, qd, mats[0], mats[1], flag, Em, rb, u)
    elif code == COMPUTED_TORQUE:
        computed_torque(q, v, qd, mats[0], mats[1], Em, rb, u)
    elif code == ISMC:
        ismc(q, v, qd, mats[0], mats[1], mats[2], mats[3], mats[4], dt, z, w, Em, rb, u)
    elif code == PD_GRAVITY:
        pd_gravity(q, v, qd, mats[0], mats[1], Em, rb, u)
    else:
        lqr(q, v, qd, K, tau_ref, u)

"""The controllers of Section 7: convergence, closed-loop equations, documented reductions.

Convergence runs use the planar 2-DOF arm on the Pinocchio backend (explicit Euler at 1 ms,
as the article), from rest at ``q = 0`` to ``q_d = (20°, 10°)`` (the article's absolute
``θd = (20°, 30°)``): an initial error of 22.4°.
"""

import numpy as np
import pytest

import motordyn
from motordyn.control import controllers as C
from motordyn.control import references as R
from motordyn.control.disturbances import matched
from motordyn.control.simulate import simulate

QD = np.radians([20.0, 10.0])
TOL = np.radians(0.1)                      # 1.75e-3 rad


@pytest.fixture(scope="module")
def arm():
    return motordyn.load("planar_2dof", backend="pinocchio")


@pytest.fixture(scope="module", params=["ga", "pinocchio"])
def robots(request):
    """The 2-DOF arm and the regularized 4-DOF pendulum on each backend."""
    return [motordyn.load(r, backend=request.param)
            for r in ("planar_2dof", "spherical_4dof_regularized")]


def final_error(tr):
    return float(np.linalg.norm(tr.error[-1, 0]))


# -------------------------------------------------------------------------------- convergence
# Tolerance 0.1° (1.75e-3 rad), 224× below the initial error.  Durations are chosen from
# the nominal closed loops: ComputedTorque / ISMC with ω = 5 rad/s critically damped leave
# (1 + ω t) e^{-ω t} ≈ 5e-4 of the error at 2 s (measured 0.011°); MomentumPD
# (K_v = 20 1/s) 0.0026°; PDGravity (100, 20) 0.0021°; LQR with Q = diag(400, 400, 20, 20)
# has a slow pair at Re λ ≈ -1.5 1/s and is at 0.049° after 3 s.
CONVERGING = {
    "MomentumPD": (lambda m, r: C.MomentumPD(m, r, kp=150.0, kv=20.0), 2.0),
    "ComputedTorque": (lambda m, r: C.ComputedTorque(m, r, kp=25.0, kd=10.0), 2.0),
    "IntegralSlidingMode": (lambda m, r: C.IntegralSlidingMode(m, r, kp=25.0, kd=10.0,
                                                               alpha1=3.0, alpha2=0.3), 2.0),
    "PDGravity": (lambda m, r: C.PDGravity(m, r, kp=100.0, kd=20.0), 2.0),
    "LQR": (lambda m, r: C.LQR(m, r, Q=np.diag([400.0, 400.0, 20.0, 20.0])), 3.0),
}


@pytest.mark.parametrize("name", list(CONVERGING))
def test_law_reaches_the_target_on_the_2dof(arm, name):
    make, t_final = CONVERGING[name]
    tr = simulate(arm, make(arm, R.Constant(QD)), np.zeros(2), t_final=t_final, progress=False)
    assert not tr.diverged.any()
    assert final_error(tr) < TOL
    assert np.linalg.norm(tr.v[-1, 0]) < 10 * TOL               # and at rest (rad/s)


def test_momentum_pd_with_the_article_gains(arm):
    """Sect. 7.2.1's K_p = 150, K_v = 50: overdamped, slow pole ~ K_p/(K_v λ_max(M)) ≈ 1.4 1/s."""
    tr = simulate(arm, C.MomentumPD(arm, R.Constant(QD), kp=150.0, kv=50.0), np.zeros(2),
                  t_final=5.0, progress=False)
    assert final_error(tr) < TOL                                  # measured 0.014°
    err = np.linalg.norm(tr.error[:, 0], axis=1)
    assert np.all(np.diff(err[100:]) < 0)                         # no overshoot after 0.1 s


def test_sliding_mode_reaches_the_surface_then_the_error_decreases(arm):
    """Eq. 91: Ṡ = -K sign(S) - K_S S reaches S = 0 in finite time; on it M q̇ = -q."""
    q0 = np.array([np.radians(45.0), np.radians(-35.0)])          # article's x1(0), absolute (45°, 10°)
    ctrl = C.SlidingMode(arm, R.Constant(np.zeros(2)), k=1.0, ks=50.0)
    tr = simulate(arm, ctrl, q0, t_final=3.0, progress=False)
    S = np.abs(tr.signals["S"][:, 0]).max(axis=1)
    # With the control held for dt, sign(S) chatters in a band ~ K dt = 1e-3 (measured 1.1e-3).
    band = 2e-3
    reach = int(np.argmax(S < band))
    assert S[0] > 0.5 and 0 < tr.t[reach] < 0.2                    # measured 0.071 s
    assert S[reach:].max() < band                                  # stays on the surface
    err = np.linalg.norm(tr.error[:, 0], axis=1)
    assert np.all(np.diff(err[reach:]) < 0)                        # monotone decrease after reaching
    assert err[-1] < 0.25 * err[reach]


def test_ismc_rejects_a_matched_disturbance_better_than_computed_torque(arm):
    """Same u0 (K_p = 25, K_d = 10); the super-twisting u1 cancels d, the PD part alone cannot."""
    ref = R.Constant(QD)
    d = matched(2)                          # 0.3 N·m step at 1 s + 0.2 N·m sine at 1 Hz
    ct = simulate(arm, C.ComputedTorque(arm, ref, 25.0, 10.0), np.zeros(2), t_final=3.0,
                  disturbance=d, progress=False)
    ismc = simulate(arm, C.IntegralSlidingMode(arm, ref, 25.0, 10.0, alpha1=3.0, alpha2=0.3),
                    np.zeros(2), t_final=3.0, disturbance=d, progress=False)
    e_ct, e_ismc = final_error(ct), final_error(ismc)             # measured 0.072, 1.9e-4 rad
    assert e_ismc < 0.05 * e_ct
    late = slice(1500, None)                                       # after the step has settled
    assert (np.linalg.norm(ismc.error[late, 0], axis=1).max()
            < 0.05 * np.linalg.norm(ct.error[late, 0], axis=1).max())
    # the surface stays near zero despite d: u1 takes the disturbance (Eq. 133)
    assert np.abs(ismc.signals["s"][late, 0]).max() < 0.05


def test_ismc_surface_starts_at_zero(arm):
    ctrl = C.IntegralSlidingMode(arm, R.Constant(QD), 25.0, 10.0, alpha1=3.0, alpha2=0.3)
    tr = simulate(arm, ctrl, np.array([0.3, -0.2]), np.array([0.1, 0.4]), t_final=0.01,
                  progress=False)
    np.testing.assert_allclose(tr.signals["s"][0, 0], 0.0, atol=1e-15)    # z(0), Eq. 132


# ---------------------------------------------------------------------- closed-loop equations
def random_states(n, rng, k=5):
    """States away from θ = 0 (the 4-DOF pendulum's azimuth axes are degenerate there)."""
    q = rng.uniform(0.2, 1.2, (k, n)) * rng.choice([-1, 1], (k, n))
    return q, rng.uniform(-1.0, 1.0, (k, n))


def test_computed_torque_error_obeys_the_designed_linear_dynamics(robots):
    """With a perfect model, ë1 = -K_p e1 - K_d e2 (e1 = q_d - q, e2 = q̇_d - q̇), Eqs. 125-129."""
    rng = np.random.default_rng(0)
    for dyn in robots:
        n = dyn.n
        ref = R.Sinusoid(rng.uniform(-0.3, 0.3, n), rng.uniform(0.1, 0.3, n),
                         rng.uniform(1, 3, n), rng.uniform(0, 3, n))
        kp, kd = np.diag(rng.uniform(10, 40, n)), np.diag(rng.uniform(5, 15, n))
        ctrl = C.ComputedTorque(dyn, ref, kp, kd)
        q, v = random_states(n, rng)
        for t in (0.0, 0.37, 1.3):
            qd, vd, ad = ref(t)
            u0 = ctrl(t, q, v)
            acc = dyn.forward_dynamics(q, v, u0)                   # the plant's q̈ under u0
            e1, e2 = qd - q, vd - v
            np.testing.assert_allclose(ad - acc, -e1 @ kp.T - e2 @ kd.T, rtol=0, atol=1e-9,
                                       err_msg=f"{dyn.source} ({dyn.backend}) at t = {t}")


def test_computed_torque_closed_loop_matrix_is_the_corrected_one(arm):
    """The linear map (e1, e2) ↦ (ė1, ė2) of the implemented law is [[0, I], [-K_p, -K_d]]."""
    kp, kd = 25.0, 10.0
    ctrl = C.ComputedTorque(arm, R.Constant(QD), kp, kd)
    q, v = QD + np.array([0.1, -0.05]), np.array([0.2, 0.3])
    acc = lambda q, v: arm.forward_dynamics(q, v, ctrl(0.0, q, v))  # noqa: E731
    h = 1e-6
    # e1 = q_d - q, e2 = -q̇: d(ė2)/de1 = +∂q̈/∂q, d(ė2)/de2 = +∂q̈/∂q̇
    A21 = np.array([(acc(q + h * e, v) - acc(q - h * e, v)) / (2 * h) for e in np.eye(2)]).T
    A22 = np.array([(acc(q, v + h * e) - acc(q, v - h * e)) / (2 * h) for e in np.eye(2)]).T
    np.testing.assert_allclose(A21, -kp * np.eye(2), atol=1e-6)
    np.testing.assert_allclose(A22, -kd * np.eye(2), atol=1e-6)


def test_eq126_as_printed_is_unstable_and_the_corrected_sign_is_stable():
    """Eq. 126 prints a_d = ẍd - K_p e1 - K_d e2, giving Eq. 128's ė2 = K_p e1 + K_d e2.

    With the article's K_p = 25 I, K_d = 10 I the printed error system [[0, I], [K_p, K_d]]
    has eigenvalues 5 ± 5√2 (one positive: unstable); the corrected a_d = ẍd + K_p e1 +
    K_d e2 gives [[0, I], [-K_p, -K_d]], a double eigenvalue at -5 (critically damped,
    Eq. 129 with ω = 5).
    """
    n = 4
    I, Z = np.eye(n), np.zeros((n, n))
    Kp, Kd = 25.0 * I, 10.0 * I
    printed = np.linalg.eigvals(np.block([[Z, I], [Kp, Kd]]))
    corrected = np.linalg.eigvals(np.block([[Z, I], [-Kp, -Kd]]))
    assert printed.real.max() > 0
    np.testing.assert_allclose(np.sort(printed.real), np.repeat([5 - 5 * np.sqrt(2), 5 + 5 * np.sqrt(2)], n),
                               atol=1e-9)
    assert corrected.real.max() < 0
    np.testing.assert_allclose(corrected.real, -5.0, atol=1e-6)   # defective: ~sqrt(eps) spread


def test_bang_bang_reduces_to_a_relay_on_the_error(robots):
    """Eqs. 82-85 differ only in ±b_j e_j, so u = -u_max sign(e), e = q - q_ref (Eq. 72)."""
    rng = np.random.default_rng(1)
    for dyn in robots:
        n = dyn.n
        qref = rng.uniform(-0.5, 0.5, n)
        u_max = rng.uniform(0.5, 5.0, n)
        ctrl = C.HamiltonianBangBang(dyn, R.Constant(qref), u_max=u_max, b=rng.uniform(0.1, 2, n))
        q, v = random_states(n, rng, k=20)
        u = ctrl(0.0, q, v)
        np.testing.assert_array_equal(u, -u_max * np.sign(q - qref))
        H = ctrl.signals
        assert np.all(H["H_max"] >= H["H_min"])


def test_pd_gravity_and_lqr_hold_the_target_at_rest(arm):
    """At the target and at rest both laws output exactly the gravity torque."""
    for ctrl in (C.PDGravity(arm, R.Constant(QD), 50.0, 10.0), C.LQR(arm, R.Constant(QD))):
        np.testing.assert_allclose(ctrl(0.0, QD[None], np.zeros((1, 2)))[0], arm.gravity(QD),
                                   rtol=1e-12)


def test_disturbances_have_the_shape_of_v_on_a_floating_base():
    """On a floating base nq = nv + 1: a torque is an nv-vector, whatever q's width."""
    from motordyn.control.disturbances import Sine, Step, matched

    dyn = motordyn.load("solo12", fast=False)
    q = dyn.random_configuration(seed=0, size=3)
    v = np.zeros((3, dyn.nv))
    amp = np.arange(1.0, dyn.nv + 1)
    for d in (Step(amp, t0=0.5), Sine(amp, omega=2.0), matched(dyn.nv), Step(amp) + Sine(1.0, omega=1.0)):
        tau = d(1.0, q, v)
        assert tau.shape == (3, dyn.nv), d
        np.testing.assert_array_equal(tau, np.broadcast_to(d.sampled([1.0], dyn.nv)[0], (3, dyn.nv)))
    with pytest.raises(ValueError, match=f"amplitude has {dyn.nq} entries, the robot has n = {dyn.nv} velocity"):
        Step(np.ones(dyn.nq))(0.0, q, v)

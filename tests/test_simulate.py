"""The simulator: integrators, coordinates, zero-order hold, batches, divergence, options, I/O.

The plant is the planar 2-DOF arm on the Pinocchio backend (fast); one test runs the GA
backend as plant against a Pinocchio model.  Every run is deterministic (noise is seeded).
"""

import warnings

import numpy as np
import pytest

import motordyn
from motordyn.control import controllers as C
from motordyn.control import references as R
from motordyn.control.simulate import SimulationDiverged, Trajectory, simulate

Q0 = np.array([0.6, -0.4])               # a generic state of the double pendulum (rad)
V0 = np.array([0.0, 0.5])                # rad/s
QD = np.radians([20.0, 10.0])


@pytest.fixture(scope="module")
def arm():
    return motordyn.load("planar_2dof", backend="pinocchio")


class Zero(C.Controller):
    """No torque: the plant is conservative, H is a constant of motion."""

    def __init__(self, model):
        super().__init__(model, R.Constant(np.zeros(model.n)))

    def __call__(self, t, q, v):
        return np.zeros_like(q)


class Counting(C.PDGravity):
    """PD + gravity that counts its samples."""

    calls = 0

    def __call__(self, t, q, v):
        self.calls += 1
        return super().__call__(t, q, v)


def free(arm, integrator, dt, t_final=0.5, coords="canonical"):
    return simulate(arm, Zero(arm), Q0, V0, t_final=t_final, dt=dt, integrator=integrator,
                    coords=coords, progress=False)


@pytest.fixture(scope="module")
def fine(arm):
    """RK4 at dt = 1/3200 s: its own error (≈ 1e-13 rad) is far below every error compared."""
    return free(arm, "rk4", 1 / 3200).q[-1, 0]


# ------------------------------------------------------------------------------- integrators
def test_rk4_conserves_energy(arm):
    tr = free(arm, "rk4", 1e-3, t_final=1.0)
    H = tr.H[:, 0]
    assert np.all(np.isfinite(H))
    assert np.abs(H - H[0]).max() < 1e-9            # J; measured 2e-12 (|H| ≈ 7.7 J)


@pytest.mark.parametrize("coords", ["canonical", "joint"])
@pytest.mark.parametrize("integrator, order, dts", [
    ("rk4", 4, (1 / 100, 1 / 200)),
    ("euler", 1, (1 / 400, 1 / 800)),
    ("symplectic", 1, (1 / 400, 1 / 800)),
])
def test_convergence_order(arm, fine, coords, integrator, order, dts):
    """Halving dt divides the final-state error by 2**order (16 for RK4, 2 for Euler)."""
    err = [np.abs(free(arm, integrator, dt, coords=coords).q[-1, 0] - fine).max() for dt in dts]
    ratio = err[0] / err[1]
    # measured: RK4 16.05-16.2, Euler 1.84-1.92, symplectic 2.00
    assert 2**order * 0.85 < ratio < 2**order * 1.15, (err, ratio)


@pytest.mark.slow
def test_symplectic_energy_error_is_bounded_and_first_order(arm):
    """Symplectic Euler: no energy drift over 10 s and an O(dt) bound; explicit Euler drifts."""
    def energy_error(integrator, dt):
        H = free(arm, integrator, dt, t_final=10.0).H[:, 0]
        e = np.abs(H - H[0])
        half = len(e) // 2
        return e[:half].max(), e[half:].max()

    first, second = energy_error("symplectic", 4e-3)
    assert second < 1.1 * first                      # measured 0.00659, 0.00687 J
    coarse = max(energy_error("symplectic", 8e-3))
    assert 1.6 < coarse / second < 2.4               # first order in dt (measured ≈ 2)
    e_first, e_second = energy_error("euler", 4e-3)
    assert e_second > 2 * e_first                    # explicit Euler: 0.249 -> 0.565 J
    assert e_first > 10 * first


def test_canonical_and_joint_coordinates_agree_with_rk4(arm):
    ctrl = lambda: C.PDGravity(arm, R.Constant(QD), kp=50.0, kd=10.0)  # noqa: E731
    a = simulate(arm, ctrl(), Q0, V0, t_final=0.5, integrator="rk4", coords="canonical",
                 progress=False)
    b = simulate(arm, ctrl(), Q0, V0, t_final=0.5, integrator="rk4", coords="joint",
                 progress=False)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)      # measured 4e-12 rad
    np.testing.assert_allclose(a.v, b.v, rtol=0, atol=1e-8)      # measured 3e-11 rad/s
    np.testing.assert_allclose(a.p, b.p, rtol=0, atol=1e-8)


@pytest.mark.parametrize("coords", ["canonical", "joint"])
@pytest.mark.parametrize("integrator", ["euler", "symplectic", "rk4"])
def test_recorded_state_is_consistent(arm, coords, integrator):
    """p = M(q) q̇, H = T + V and H = Σ H_j at every recorded step, against the plant's own calls.

    In canonical coordinates p is the integrated state and q̇ = M⁻¹ p comes from the step's
    Hamiltonian gradient (reused by the next step); in joint coordinates p is computed.
    """
    tr = simulate(arm, C.PDGravity(arm, R.Constant(QD), kp=50.0, kd=10.0), Q0, V0, t_final=0.3,
                  integrator=integrator, coords=coords, progress=False)
    q, v = tr.q[:, 0], tr.v[:, 0]
    p = arm.momenta(q, v)
    np.testing.assert_allclose(tr.p[:, 0], p, rtol=0, atol=1e-12 * np.abs(p).max())
    T, V = arm.kinetic_energy(q, v), arm.potential_energy(q)
    np.testing.assert_allclose(tr.H[:, 0], T + V, rtol=1e-12)
    np.testing.assert_allclose(tr.H_local[:, 0].sum(-1), tr.H[:, 0], rtol=1e-12)
    np.testing.assert_allclose(tr.H[:, 0], arm.total_energies(q, v).sum(-1), rtol=1e-12)


# ------------------------------------------------------------------------ sampling & batches
def test_zero_order_hold_samples_once_per_control_period(arm):
    ctrl = Counting(arm, R.Constant(QD), kp=50.0, kd=10.0)
    dt, every = 1e-3, 5
    tr = simulate(arm, ctrl, Q0, t_final=0.1, dt=dt, control_dt=every * dt, progress=False)
    steps = len(tr.t) - 1
    assert steps == 100
    assert ctrl.calls == steps // every + 1                     # samples at 0, 5 dt, ..., 100 dt
    held = tr.tau[(np.arange(steps + 1) // every) * every]
    np.testing.assert_array_equal(tr.tau, held)                  # constant within each period
    assert np.all(np.diff(tr.tau[::every, 0, 0]) != 0)           # and new at every sample


def test_control_period_must_be_a_multiple_of_dt(arm):
    with pytest.raises(ValueError, match="control_dt"):
        simulate(arm, Zero(arm), Q0, t_final=0.1, dt=1e-3, control_dt=2.5e-3, progress=False)


def test_batch_equals_single_runs(arm):
    q0 = np.array([[0.0, 0.0], [0.3, -0.2], [-0.5, 0.4]])
    v0 = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, -0.3]])
    make = lambda: C.MomentumPD(arm, R.Constant(QD), kp=150.0, kv=20.0)  # noqa: E731
    batch = simulate(arm, make(), q0, v0, t_final=0.3, progress=False)
    assert batch.q.shape == (301, 3, 2)
    for b in range(3):
        one = simulate(arm, make(), q0[b], v0[b], t_final=0.3, progress=False)
        for name in ("q", "v", "p", "tau", "H"):
            np.testing.assert_allclose(getattr(batch, name)[:, b], getattr(one, name)[:, 0],
                                       rtol=0, atol=1e-12, err_msg=name)


# ------------------------------------------------------------------------------- divergence
def positive_feedback(arm):
    """PD with the wrong signs: the target is an unstable equilibrium."""
    return C.PDGravity(arm, R.Constant(QD), kp=-200.0, kd=-20.0)


def test_divergence_stops_the_run_with_a_warning(arm):
    with pytest.warns(SimulationDiverged, match="diverged"):
        tr = simulate(arm, positive_feedback(arm), QD + 0.05, t_final=5.0, progress=False)
    assert tr.diverged.tolist() == [True]
    assert 0 < tr.diverged_at[0] < 5.0
    assert tr.t[-1] < 5.0 and len(tr.t) == len(tr.q)
    assert tr.t[-1] == pytest.approx(tr.diverged_at[0] - 1e-3)   # up to the last good step
    for name in ("q", "v", "p", "tau", "H"):
        assert np.all(np.isfinite(getattr(tr, name))), name
    assert "returned up to that point" in tr.message


def test_divergence_in_a_batch_keeps_the_other_runs(arm):
    q0 = np.stack([QD, QD + 0.05])            # run 0 sits exactly on the (unstable) equilibrium
    with pytest.warns(SimulationDiverged, match="1 of 2"):
        tr = simulate(arm, positive_feedback(arm), q0, t_final=1.0, progress=False)
    assert tr.diverged.tolist() == [False, True]
    assert tr.t[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(tr.q[:, 0], np.broadcast_to(QD, tr.q[:, 0].shape), atol=1e-12)
    k = int(round(tr.diverged_at[1] / 1e-3))
    assert np.all(np.isfinite(tr.q[:k, 1])) and np.all(np.isnan(tr.q[k:, 1]))


def test_a_divergence_caused_by_the_step_says_so(arm):
    """A stiff PD at dt = 50 ms diverges; at 5 ms it does not: the warning and the reason say to
    use a smaller step, and name the step that worked."""
    stiff = C.PDGravity(arm, R.Constant(QD), kp=2e3, kd=50.0)
    with pytest.warns(SimulationDiverged, match=r"at dt = 0\.005 s it runs past t = 0\.2 s without diverging: "
                                                r"the step dt = 0\.05 s is too large for these dynamics"):
        tr = simulate(arm, stiff, QD - 0.2, t_final=3.0, dt=0.05, progress=False)
    assert tr.status.tolist() == ["diverged"] and "use a smaller dt" in tr.reason[0]
    ok = simulate(arm, stiff, QD - 0.2, t_final=3.0, dt=0.005, progress=False)   # what the hint claims
    assert ok.status.tolist() == ["ok"]


def test_a_divergence_of_the_closed_loop_is_not_blamed_on_the_step(arm):
    with pytest.warns(SimulationDiverged, match=r"diverges at dt = 0\.0001 s \(t = [0-9.]+ s\) and 1e-05 s "
                                                r"\(t = [0-9.]+ s\) too: the closed loop itself diverges"):
        tr = simulate(arm, positive_feedback(arm), QD + 0.05, t_final=5.0, progress=False)
    assert "smaller dt" not in tr.message


def test_diagnose_false_runs_nothing_again(arm):
    with pytest.warns(SimulationDiverged) as caught:
        tr = simulate(arm, positive_feedback(arm), QD + 0.05, t_final=5.0, progress=False, diagnose=False)
    assert "step" not in str(caught[0].message) and tr.reason[0].startswith("diverged at t = ")


def test_stable_run_does_not_warn(arm):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tr = simulate(arm, C.PDGravity(arm, R.Constant(QD), 100.0, 20.0), Q0, t_final=0.2,
                      progress=False)
    assert not tr.diverged.any() and tr.message == ""


# ---------------------------------------------------------------------------------- options
def test_measurement_noise_is_seeded_and_only_seen_by_the_controller(arm):
    make = lambda: C.PDGravity(arm, R.Constant(QD), 100.0, 20.0)  # noqa: E731
    run = lambda **kw: simulate(arm, make(), Q0, t_final=0.2, progress=False, **kw)  # noqa: E731
    clean = run()
    a, b, c = run(noise_std=0.01, seed=1), run(noise_std=0.01, seed=1), run(noise_std=0.01, seed=2)
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.allclose(a.tau, clean.tau) and not np.allclose(a.tau, c.tau)
    # the recorded state is the true one (the first sample is the exact initial state);
    # only the torque computed from the noisy measurement differs
    np.testing.assert_array_equal(a.q[0], clean.q[0])
    assert np.abs(a.tau[0, 0] - clean.tau[0, 0]).max() > 0


def test_saturation_clips_every_torque(arm):
    ctrl = C.PDGravity(arm, R.Constant(QD), kp=500.0, kd=50.0)
    tr = simulate(arm, ctrl, np.zeros(2), t_final=0.3, saturation=[2.0, 1.0], progress=False)
    assert np.all(np.abs(tr.tau[..., 0]) <= 2.0) and np.all(np.abs(tr.tau[..., 1]) <= 1.0)
    assert np.abs(tr.tau[..., 0]).max() == 2.0 and np.abs(tr.tau[..., 1]).max() == 1.0  # active
    free = simulate(arm, C.PDGravity(arm, R.Constant(QD), kp=500.0, kd=50.0), np.zeros(2),
                    t_final=0.3, progress=False)
    assert np.abs(free.tau).max() > 50                           # unsaturated: 500 * 0.35 rad


def test_disturbance_enters_as_a_torque(arm):
    """A constant disturbance d on a plant held by u = g(q) - d stays at rest."""
    d = np.array([0.3, -0.2])

    class Hold(C.Controller):
        def __call__(self, t, q, v):
            return self.model.gravity(q) - d

    tr = simulate(arm, Hold(arm, R.Constant(QD)), QD, t_final=0.2, progress=False,
                  disturbance=lambda t, q, v: np.broadcast_to(d, q.shape))
    np.testing.assert_allclose(tr.q[:, 0], np.broadcast_to(QD, tr.q[:, 0].shape), atol=1e-12)


# -------------------------------------------------------------------------------------- I/O
@pytest.fixture(scope="module")
def smc_run(arm):
    ctrl = C.SlidingMode(arm, R.Constant(np.zeros(2)), k=1.0, ks=50.0)
    return simulate(arm, ctrl, np.array([[0.3, -0.1], [0.1, 0.2]]), t_final=0.05, progress=False)


def test_save_npz_round_trips(smc_run, tmp_path):
    path = tmp_path / "run.npz"
    smc_run.save(path)
    with np.load(path) as f:
        for name, x in smc_run.arrays().items():
            np.testing.assert_array_equal(f[name], x, err_msg=name)
        assert "signal_S" in f.files
        assert str(f["message"]) == ""


def test_save_csv_round_trips(smc_run, tmp_path):
    path = tmp_path / "run.csv"
    smc_run.save(path)
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    T, B, n = smc_run.q.shape
    assert data.shape == (T * B, len(header))
    col = {name: data[:, i] for i, name in enumerate(header)}
    np.testing.assert_allclose(col["t"], np.repeat(smc_run.t, B), rtol=1e-15)
    np.testing.assert_array_equal(col["run"], np.tile(np.arange(B), T))
    for name in ("q", "v", "p", "tau", "q_ref", "H_local"):
        for j in range(n):
            np.testing.assert_allclose(col[f"{name}{j + 1}"], getattr(smc_run, name)[:, :, j].ravel(),
                                       rtol=1e-15, atol=1e-300, err_msg=f"{name}{j + 1}")
    np.testing.assert_allclose(col["H"], smc_run.H.ravel(), rtol=1e-15)
    np.testing.assert_allclose(col["S1"], smc_run.signals["S"][:, :, 0].ravel(), rtol=1e-15)


def test_save_rejects_other_suffixes(smc_run, tmp_path):
    with pytest.raises(ValueError, match=".npz or .csv"):
        smc_run.save(tmp_path / "run.txt")


# ----------------------------------------------------------------------- backends & checks
def test_plant_and_model_on_different_backends_agree():
    ga = motordyn.load("planar_2dof", backend="ga")
    pin = motordyn.load("planar_2dof", backend="pinocchio")
    ref = R.Constant(QD)
    a = simulate(ga, C.ComputedTorque(ga, ref, 25.0, 10.0), Q0, V0, t_final=0.3, progress=False)
    b = simulate(ga, C.ComputedTorque(pin, ref, 25.0, 10.0), Q0, V0, t_final=0.3, progress=False)
    c = simulate(pin, C.ComputedTorque(ga, ref, 25.0, 10.0), Q0, V0, t_final=0.3, progress=False)
    for x, y in ((a, b), (a, c)):
        np.testing.assert_allclose(x.q, y.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(x.tau, y.tau, rtol=0, atol=1e-9)


@pytest.mark.parametrize("kw, match", [
    (dict(integrator="leapfrog"), "integrator"),
    (dict(coords="polar"), "coords"),
    (dict(dt=-1e-3), "dt"),
    (dict(dt=1.0, t_final=0.5), "dt"),
])
def test_bad_options(arm, kw, match):
    kw = {"t_final": 0.1, **kw}
    with pytest.raises(ValueError, match=match):
        simulate(arm, Zero(arm), Q0, progress=False, **kw)


def test_trajectory_error_is_against_the_reference(arm):
    ref = R.Sinusoid([0.1, 0.2], [0.2, 0.1], [2.0, 3.0], [0.0, 1.0])
    tr = simulate(arm, C.ComputedTorque(arm, ref, 25.0, 10.0), Q0, t_final=0.05, progress=False)
    assert isinstance(tr, Trajectory)
    np.testing.assert_allclose(tr.q_ref[:, 0], np.stack([ref(t)[0] for t in tr.t]), rtol=1e-15)
    np.testing.assert_array_equal(tr.error, tr.q - tr.q_ref)


@pytest.mark.parametrize("integrator", ["euler", "symplectic", "rk4"])
@pytest.mark.parametrize("coords", ["canonical", "joint"])
def test_a_run_blowing_up_in_a_batch_does_not_disturb_the_others(arm, coords, integrator):
    """Run 1 receives an infinite torque at t = 0.05 s; run 0 must match its solo run."""
    def kick(t, q, v):
        d = np.zeros(q.shape)
        if t >= 0.05 and len(q) == 2:
            d[1] = np.inf
        return d

    make = lambda: C.PDGravity(arm, R.Constant(QD), 100.0, 20.0)  # noqa: E731
    q0 = np.stack([Q0, Q0 + 0.1])
    with pytest.warns(SimulationDiverged, match="run 1 at t = 0.05"):
        both = simulate(arm, make(), q0, t_final=0.2, coords=coords, integrator=integrator,
                        disturbance=kick, progress=False)
    solo = simulate(arm, make(), Q0, t_final=0.2, coords=coords, integrator=integrator,
                    progress=False)
    assert both.diverged.tolist() == [False, True]
    for name in ("q", "v", "p", "tau"):
        np.testing.assert_allclose(getattr(both, name)[:, 0], getattr(solo, name)[:, 0],
                                   rtol=0, atol=1e-12, err_msg=name)

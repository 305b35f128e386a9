"""The simulator's per-run outcomes and guards (issue 13): a singular M stops one run only,
an unconverged symplectic step is flagged, the recorded trace is bounded, bad arguments
are refused by name."""

import re
import warnings

import numpy as np
import pytest

import motordyn
from motordyn.control import controllers as C
from motordyn.app import presets as E
from motordyn.control import references as R
from motordyn.control import records
from motordyn.control import simulate as S
from motordyn.control.simulate import SimulationDiverged, SymplecticNotConverged, simulate

QD = np.radians([20.0, 10.0])
#: issue 13 item 2: run 0 reaches θ1 = 0 (a singular M of the point-mass pendulum)
SING_Q0 = [[0.1, 0.001, 0.2, 0.5], [0.1, 0.5, 0.2, 0.5]]
SING_V0 = [[0.0, -1.0, 0.0, 0.0], [0.0] * 4]


@pytest.fixture(scope="module")
def arm():
    return motordyn.load("planar_2dof", backend="pinocchio")


@pytest.fixture(scope="module")
def pendulum():
    return motordyn.load("spherical_4dof", backend="ga")


def hold(dyn):
    return C.PDGravity(dyn, R.Constant(np.zeros(dyn.n)), 1.0, 0.1)


def run_recording(*args, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tr = simulate(*args, progress=False, **kw)
    return tr, caught


# ------------------------------------------------------------------------- singular M
@pytest.mark.parametrize("coords", ["joint", "canonical"])
def test_a_singular_mass_matrix_freezes_only_its_run(pendulum, coords):
    tr, caught = run_recording(pendulum, hold(pendulum), SING_Q0, SING_V0, t_final=0.2, coords=coords)
    assert [w.category for w in caught] == [SimulationDiverged]            # warned once
    assert "singular" in str(caught[0].message) and "1 of 2" in str(caught[0].message)
    assert tr.status.tolist() == ["singular", "ok"] and tr.diverged.tolist() == [True, False]
    assert re.match(r"singular M in the step from t = \S+ s to \S+ s: .*mass matrix singular",
                    tr.reason[0]) and tr.reason[1] == ""
    assert tr.t[-1] == pytest.approx(0.2) and tr.q.shape == (201, 2, 4)
    k = int(round(tr.diverged_at[0] / 1e-3))                                # first missing sample
    assert 0 < k < 5
    assert np.all(np.isfinite(tr.q[:k, 0])) and np.all(np.isnan(tr.q[k:, 0]))
    solo = simulate(pendulum, hold(pendulum), SING_Q0[1], SING_V0[1], t_final=0.2, coords=coords,
                    progress=False)
    for name in ("q", "v", "p", "tau", "H"):                               # run 1 is untouched
        np.testing.assert_array_equal(getattr(tr, name)[:, 1], getattr(solo, name)[:, 0], err_msg=name)


def test_every_run_singular_returns_what_was_reached(pendulum):
    q0 = [SING_Q0[0], SING_Q0[0]]
    tr, caught = run_recording(pendulum, hold(pendulum), q0, [SING_V0[0]] * 2, t_final=0.2,
                               coords="joint")
    assert len(caught) == 1 and "2 of 2" in str(caught[0].message)
    assert tr.status.tolist() == ["singular"] * 2
    assert len(tr.t) == int(round(tr.diverged_at[0] / 1e-3)) and np.all(np.isfinite(tr.q))


# ------------------------------------------------------------------------ symplectic cap
def test_symplectic_iteration_cap_warns_and_flags_the_run(arm, monkeypatch):
    """pd_2dof at dt = 50 ms, the cap lowered to 3: Newton solves p' of the step from rest
    within it, not the next ones (at the default cap of 50 it converges)."""
    monkeypatch.setattr(S, "SYMPLECTIC_MAX_ITER", 3)
    exp = E.get("pd_2dof", backend="pinocchio")
    with pytest.warns(SymplecticNotConverged, match="did not converge"):
        tr = exp.run(dt=0.05, t_final=0.2, integrator="symplectic")
    assert tr.status.tolist() == ["unconverged"] and not tr.diverged.any()
    first = float(re.search(r"first from t = (\S+) s", tr.reason[0]).group(1))
    # the residual of p' = p + dt (τ - ∂H/∂q(q, p')) of each step: rounding level before
    # the flagged step, not at it
    q, p, u = tr.q[:, 0], tr.p[:, 0], tr.tau[:, 0]
    dHdq = np.array([exp.plant.hamiltonian_gradient(q[k], p[k + 1])[0] for k in range(len(q) - 1)])
    res = np.abs(p[1:] - p[:-1] - 0.05 * (u[:-1] - dHdq)).max(axis=1) / (1 + np.abs(p[1:]).max(axis=1))
    k = int(round(first / 0.05))
    assert res[:k].max() < 1e-12 and res[k] > 1e-9, res


def test_converged_symplectic_steps_do_not_warn(arm):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tr = E.get("pd_2dof", backend="pinocchio").run(dt=0.01, t_final=0.2, integrator="symplectic")
    assert tr.status.tolist() == ["ok"] and tr.reason.tolist() == [""]


# ------------------------------------------------------------------------ the record
def pd(arm):
    return C.PDGravity(arm, R.Constant(QD), 100.0, 20.0)


def test_record_every_keeps_every_kth_step_and_the_last(arm):
    full = simulate(arm, pd(arm), [0.1, 0.2], t_final=0.0105, progress=False)
    a = simulate(arm, pd(arm), [0.1, 0.2], t_final=0.0105, record_every=4, progress=False)
    b = simulate(arm, pd(arm), [0.1, 0.2], t_final=0.0105, record_dt=4e-3, progress=False)
    np.testing.assert_allclose(a.t, [0, 0.004, 0.008, 0.010], rtol=1e-15)
    idx = [0, 4, 8, 10]
    for name in ("t", "q", "v", "p", "tau", "H"):
        np.testing.assert_array_equal(getattr(a, name), getattr(full, name)[idx], err_msg=name)
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)


def test_a_stopped_batch_records_its_last_state(arm):
    unstable = lambda: C.PDGravity(arm, R.Constant(QD), -200.0, -20.0)  # noqa: E731
    with pytest.warns(SimulationDiverged):
        full = simulate(arm, unstable(), QD + 0.05, t_final=5.0, progress=False)
    with pytest.warns(SimulationDiverged):
        sparse = simulate(arm, unstable(), QD + 0.05, t_final=5.0, record_every=7, progress=False)
    assert len(full.t) % 7 != 1                   # the last state is not on the 7-step grid
    assert sparse.t[-1] == full.t[-1]
    np.testing.assert_array_equal(sparse.q[-1], full.q[-1])
    np.testing.assert_array_equal(sparse.q[:-1], full.q[:-1:7])


def test_a_trace_too_large_is_refused_before_running(arm, monkeypatch):
    with pytest.raises(ValueError, match=r"record_every, record_dt: recording 5000000001 samples .* 633 GiB"):
        simulate(arm, pd(arm), [0.1, 0.2], t_final=5.0, dt=1e-9, progress=False)
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", S.record_bytes(101, 1, 2))
    with pytest.raises(ValueError, match="record every 3 steps") as err:
        simulate(arm, pd(arm), [0.1, 0.2], t_final=0.2, progress=False)
    every = int(re.search(r"record every (\d+) steps", str(err.value)).group(1))
    tr = simulate(arm, pd(arm), [0.1, 0.2], t_final=0.2, record_every=every, progress=False)
    assert len(tr.t) == 68 and tr.t[-1] == pytest.approx(0.2)
    assert S.record_bytes(len(tr.t), 1, 2) <= records.MAX_RECORD_BYTES


# ---------------------------------------------------------------------- bad arguments
class Returns(C.Controller):
    def __init__(self, model, out):
        super().__init__(model, R.Constant(QD))
        self.out = out

    def __call__(self, t, q, v):
        return self.out(q)


@pytest.mark.parametrize("kw, match", [
    (dict(saturation=-1.0), "^saturation: expected a positive limit"),
    (dict(saturation=[1.0, 2.0, 3.0]), r"^saturation: .*shape \(2,\)"),
    (dict(saturation="a"), "^saturation: expected real numbers"),
    (dict(max_velocity=np.nan), "^max_velocity: expected a positive bound"),
    (dict(max_velocity=0.0), "^max_velocity"),
    (dict(noise_std=-0.1), "^noise_std: expected a non-negative"),
    (dict(noise_std=[0.1, 0.1, 0.1]), "^noise_std"),
    (dict(noise_std=np.nan), "^noise_std"),
    (dict(control_dt=np.nan), "^control_dt: expected a positive multiple of dt"),
    (dict(control_dt=-1e-3), "^control_dt"),
    (dict(seed=-1), "^seed: expected a non-negative integer"),
    (dict(seed=1.5), "^seed"),
    (dict(record_every=0), "^record_every: expected a positive integer"),
    (dict(record_dt=2.5e-3), "^record_dt: expected a positive multiple of dt"),
    (dict(record_every=2, record_dt=2e-3), "^record_every, record_dt: give one"),
])
def test_bad_arguments_are_refused_by_name(arm, kw, match):
    with pytest.raises(ValueError, match=match):
        simulate(arm, pd(arm), [0.1, 0.2], t_final=0.01, progress=False, **kw)


@pytest.mark.parametrize("out, match", [
    (lambda q: 1.0, r"shape \(1, 2\) \(the batch\), got float"),
    (lambda q: None, "got None"),
    (lambda q: np.zeros(3), r"got ndarray of shape \(3,\)"),
    (lambda q: np.zeros((1, 3)), r"got ndarray of shape \(1, 3\)"),
    (lambda q: np.zeros_like(q) + 0j, "complex"),
    (lambda q: [["a", "b"]], "got list"),
])
def test_bad_controller_output_is_refused(arm, out, match):
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # a ValueError, not a warning per step
        with pytest.raises(ValueError, match="^controller: .*" + match):
            simulate(arm, Returns(arm, out), [0.1, 0.2], t_final=0.01, progress=False)


def test_a_single_run_may_return_one_torque_vector(arm):
    a = simulate(arm, Returns(arm, lambda q: np.full(2, 0.1)), [0.1, 0.2], t_final=0.01, progress=False)
    b = simulate(arm, Returns(arm, lambda q: np.full((1, 2), 0.1)), [0.1, 0.2], t_final=0.01, progress=False)
    np.testing.assert_array_equal(a.q, b.q)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):       # but not for a batch
        simulate(arm, Returns(arm, lambda q: np.full(2, 0.1)), [[0.1, 0.2]] * 2, t_final=0.01,
                 progress=False)

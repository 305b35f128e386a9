"""The compiled closed loop (motordyn.control.rollout) against the Python loop, the reference."""

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("numba")

from motordyn.app import sweep  # noqa: E402
from motordyn.control import controllers as ctl  # noqa: E402
from motordyn.control import rollout  # noqa: E402
from motordyn.control import simulate as sim  # noqa: E402
from motordyn.control.references import Constant  # noqa: E402
from motordyn import load  # noqa: E402

RTOL = 1e-9
SCENARIOS = ("nominal", "matched", "mass_0.8", "noise", "saturation")


def assert_same(fast, slow, names=("q", "v", "tau", "p")):
    """Equal to ``RTOL`` relative (to the array's scale), NaN exactly where the reference has NaN."""
    for name in names:
        a, b = getattr(fast, name), getattr(slow, name)
        assert a.shape == b.shape, name
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        scale = np.abs(b[ok]).max(initial=1.0)
        assert np.abs(a[ok] - b[ok]).max(initial=0.0) <= RTOL * scale, name


@pytest.mark.parametrize("robot", list(sweep.ROBOTS))
@pytest.mark.parametrize("controller", sweep.CONTROLLERS)
def test_cell_trajectories_match_python_loop(robot, controller):
    for scenario in SCENARIOS:
        cell = dict(robot=robot, controller=controller, scenario=scenario, seeds=3, t_final=0.2, seed=1)
        fast = sweep.simulate_cell(**cell, compiled=True)
        slow = sweep.simulate_cell(**cell, compiled=False)
        assert np.isnan(fast.H).all() and np.isfinite(slow.H).all()      # the compiled path ran
        assert_same(fast, slow)
        np.testing.assert_array_equal(fast.t, slow.t)
        np.testing.assert_array_equal(fast.q_ref, slow.q_ref)
        np.testing.assert_array_equal(fast.diverged, slow.diverged)


def test_cell_metrics_match_python_loop():
    for controller in sweep.CONTROLLERS:
        cell = dict(robot="spherical_4dof_regularized", controller=controller, scenario="noise",
                    seeds=4, t_final=0.5)
        fast, slow = sweep.run_cell(**cell, compiled=True), sweep.run_cell(**cell, compiled=False)
        for key, ref in slow.items():
            if key == "wall_s":
                continue
            got = fast[key]
            if isinstance(ref, float) and math.isfinite(ref):
                assert got == pytest.approx(ref, rel=RTOL, abs=1e-12), (controller, key)
            else:
                assert got == ref or (math.isnan(got) and math.isnan(ref)), (controller, key)


def _diverging(kp):
    plant = load("planar_2dof", backend="ga")
    c = ctl.PDGravity(plant, Constant(np.array([0.3, 0.2])), kp=kp, kd=0.0)
    q0 = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.2]])
    return plant, c, q0


def test_diverged_runs_stop_as_in_python_loop():
    plant, c, q0 = _diverging(np.array([[4e4, 0.0], [0.0, 4e4]]))
    args = dict(t_final=0.3, max_velocity=50.0)
    with warnings.catch_warnings(record=True) as w_fast:
        warnings.simplefilter("always")
        fast = rollout.simulate(plant, c, q0, **args)
    with warnings.catch_warnings(record=True) as w_slow:
        warnings.simplefilter("always")
        slow = sim.simulate(plant, c, q0, **args)
    assert slow.diverged[:2].all() and not slow.diverged[2]                # the case is what it claims
    assert not fast.signals and np.isfinite(fast.H[0]).all()
    assert_same(fast, slow, ("q", "v", "tau", "p", "H"))
    np.testing.assert_array_equal(fast.diverged_at, slow.diverged_at)
    np.testing.assert_array_equal(fast.status, slow.status)
    assert [str(x.message) for x in w_fast] == [str(x.message) for x in w_slow]


def test_all_runs_diverged_shortens_the_trace_as_in_python_loop():
    plant, c, q0 = _diverging(4e4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = rollout.simulate(plant, c, q0[:2], t_final=0.5, max_velocity=50.0)
        slow = sim.simulate(plant, c, q0[:2], t_final=0.5, max_velocity=50.0)
    assert slow.diverged.all() and len(slow.t) < 501
    np.testing.assert_array_equal(fast.t, slow.t)
    assert_same(fast, slow)


def test_unsupported_settings_run_the_python_loop():
    plant = load("planar_2dof", backend="ga")
    c = ctl.SlidingMode(plant, Constant(np.array([0.3, 0.2])), k=1.0, ks=50.0)
    assert rollout.unsupported(plant, c) == ""
    assert "integrator" in rollout.unsupported(plant, c, integrator="rk4")
    assert "disturbance" in rollout.unsupported(plant, c, disturbance=lambda t, q, v: q)
    assert "controller" in rollout.unsupported(plant, ctl.Passive(plant))
    fast = rollout.simulate(plant, c, np.zeros(2), t_final=0.05, integrator="rk4")
    slow = sim.simulate(plant, c, np.zeros(2), t_final=0.05, integrator="rk4")
    assert set(fast.signals) == {"S"}                                      # the Python loop's own
    np.testing.assert_array_equal(fast.q, slow.q)

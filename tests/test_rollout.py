"""The compiled step implementation (simulate(..., compiled=True), motordyn.control.rollout) against the
Python loop, the reference."""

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
        assert fast.stepper == "compiled" and slow.stepper == "python"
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
        fast = sim.simulate(plant, c, q0, compiled=True, **args)
    with warnings.catch_warnings(record=True) as w_slow:
        warnings.simplefilter("always")
        slow = sim.simulate(plant, c, q0, **args)
    assert slow.diverged[:2].all() and not slow.diverged[2]                # the case is what it claims
    assert fast.stepper == "compiled" and not fast.signals and np.isfinite(fast.H[0]).all()
    assert_same(fast, slow, ("q", "v", "tau", "p", "H"))
    np.testing.assert_array_equal(fast.diverged_at, slow.diverged_at)
    np.testing.assert_array_equal(fast.status, slow.status)
    assert [str(x.message) for x in w_fast] == [str(x.message) for x in w_slow]


def test_all_runs_diverged_shortens_the_trace_as_in_python_loop():
    plant, c, q0 = _diverging(4e4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = sim.simulate(plant, c, q0[:2], t_final=0.5, max_velocity=50.0, compiled=True)
        slow = sim.simulate(plant, c, q0[:2], t_final=0.5, max_velocity=50.0)
    assert slow.diverged.all() and len(slow.t) < 501 and fast.stepper == "compiled"
    np.testing.assert_array_equal(fast.t, slow.t)
    assert_same(fast, slow)


def _plan(**kw):
    opts = dict(dt=1e-3, steps=10, control_every=1, record_every=1, integrator="euler", coords="canonical",
                disturbance=None, noise=np.zeros(2), saturation=None, seed=0, max_velocity=1e3, passive=False,
                progress=False)
    return sim.Plan(**dict(opts, **kw))


def test_unsupported_settings_run_the_python_loop():
    plant = load("planar_2dof", backend="ga")
    c = ctl.SlidingMode(plant, Constant(np.array([0.3, 0.2])), k=1.0, ks=50.0)
    assert rollout.unsupported(plant, c, _plan()) == ""
    assert "integrator" in rollout.unsupported(plant, c, _plan(integrator="rk4"))
    assert "disturbance" in rollout.unsupported(plant, c, _plan(disturbance=lambda t, q, v: q))
    assert "passive" in rollout.unsupported(plant, c, _plan(passive=True))
    assert "period" in rollout.unsupported(plant, c, _plan(record_every=2))
    assert "controller" in rollout.unsupported(plant, ctl.Passive(plant), _plan())
    fast = sim.simulate(plant, c, np.zeros(2), t_final=0.05, integrator="rk4", compiled=True)
    slow = sim.simulate(plant, c, np.zeros(2), t_final=0.05, integrator="rk4")
    assert fast.stepper == "python" and set(fast.signals) == {"S"}          # the Python loop's own
    np.testing.assert_array_equal(fast.q, slow.q)


class _Softer(ctl.PDGravity):
    """A subclass that changes the law without naming a compiled one."""

    def __call__(self, t, q, v):
        return 0.5 * super().__call__(t, q, v)


def test_a_subclass_runs_its_own_law_not_its_parents_compiled_one():
    plant = load("planar_2dof", backend="ga")
    c = _Softer(plant, Constant(np.array([0.3, 0.2])), kp=10.0, kd=1.0)
    assert rollout.law_code(c) is None and "compiled law" in rollout.unsupported(plant, c, _plan())
    fast = sim.simulate(plant, c, np.zeros(2), t_final=0.05, compiled=True)
    slow = sim.simulate(plant, c, np.zeros(2), t_final=0.05)
    assert fast.stepper == "python"
    np.testing.assert_array_equal(fast.tau, slow.tau)


def _random_controllers(model, rng):
    """Every controller with a compiled law, with random gains and target."""
    n, ref = model.nv, Constant(rng.uniform(-0.5, 0.5, model.nv))
    g = lambda lo, hi: rng.uniform(lo, hi, n)  # noqa: E731
    return [ctl.HamiltonianBangBang(model, ref, u_max=g(1, 5), b=g(0.5, 2)),
            ctl.MomentumPD(model, ref, kp=g(5, 50), kv=g(1, 10)),
            ctl.SlidingMode(model, ref, k=g(0.5, 2), ks=g(5, 50)),
            ctl.SlidingMode(model, ref, k=g(0.5, 2), ks=g(5, 50), printed=True),
            ctl.ComputedTorque(model, ref, kp=g(10, 100), kd=g(2, 20)),
            ctl.IntegralSlidingMode(model, ref, kp=g(10, 100), kd=g(2, 20), alpha1=g(1, 5), alpha2=g(1, 5),
                                    lam=g(1, 5)),
            ctl.PDGravity(model, ref, kp=g(10, 100), kd=g(1, 10)),
            ctl.LQR(model, ref)]


def test_each_compiled_law_equals_its_numpy_law_at_random_states():
    """Every controller's compiled law against its ``__call__``: the torques of the first two control
    steps (the law at 16 random states, then after one step of its internal state), gains random."""
    rng = np.random.default_rng(7)
    plant = load("spherical_4dof", backend="ga", fast=True)
    q0, v0 = rng.uniform(-1, 1, (16, plant.nq)), rng.uniform(-1, 1, (16, plant.nv))
    codes = set()
    for c in _random_controllers(plant, rng):
        codes.add(rollout.law_code(c))
        kw = dict(t_final=2e-3, dt=1e-3, max_velocity=np.inf, diagnose=False)
        fast = sim.simulate(plant, c, q0, v0, compiled=True, **kw)
        slow = sim.simulate(plant, c, q0, v0, **kw)
        assert fast.stepper == "compiled", type(c).__name__
        scale = np.abs(slow.tau[:2]).max()
        assert np.abs(fast.tau[:2] - slow.tau[:2]).max() <= RTOL * scale, type(c).__name__
    assert codes == set(range(7))                                         # every compiled law was checked

"""The per-cell work of the sweep, bit for bit: batched metrics, per-joint chattering,
sampled disturbances and the experiment built once per process."""

import math

import numpy as np
import pytest

from motordyn.app import sweep
from motordyn.control import metrics as m
from motordyn.control import disturbances as dist


def _same(a, b):
    """Equal bit for bit (NaN == NaN), same shape."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def _errors(T=401, B=6, n=3, seed=0):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.5, 1.5, T)) * 1e-3
    e = rng.standard_normal((T, B, n)) * np.exp(-np.linspace(0, 5, T))[:, None, None]
    e[0, 1, 0] = 0.0                                   # a joint without a direction
    return t, e, rng.standard_normal((T, B, n))


@pytest.mark.parametrize("layout", ["c", "fancy"])
def test_summary_is_its_metrics_bit_for_bit(layout):
    t, e, u = _errors()
    if layout == "fancy":                              # as the sweep passes the runs that ended
        e, u = e[:, np.arange(5)], u[:, np.arange(5)]
    s = m.summary(t, e, u)
    assert _same(s["final_error"], m.error_norm(e)[-1])
    for k in ("rms_error", "settling_time", "steady_state_error", "iae"):
        assert _same(s[k], getattr(m, k)(t, e)), k
    for k in ("max_error", "overshoot"):
        assert _same(s[k], getattr(m, k)(e)), k
    for k in ("control_effort", "chattering"):
        assert _same(s[k], getattr(m, k)(t, u)), k
    assert _same(s["max_abs_u"], m.max_abs_u(u))


def test_overshoot_is_the_largest_excursion_past_zero_exactly():
    _, e, _ = _errors()
    e0 = e[0]
    past = np.where(e0 != 0, -np.sign(e0) * e, np.abs(e)).max(axis=0).clip(min=0)
    ref = 100.0 * np.max(past / np.where(e0 != 0, np.abs(e0), 1.0), axis=-1)
    assert _same(m.overshoot(e), ref)
    assert _same(m.overshoot(e[:, 1]), ref[1])


def test_per_joint_chattering_is_each_joint_on_its_own():
    t, _, u = _errors(T=5001, B=4, n=2)
    got = m.chattering(t, u, per_joint=True)
    assert got.shape == (4, 2)
    assert _same(got, [[m.chattering(t, u[:, b, j:j + 1]) for j in range(2)] for b in range(4)])
    assert _same(m.chattering(t, u[:, 2], per_joint=True), got[2])
    assert np.allclose(got.sum(axis=-1), m.chattering(t, u), rtol=1e-12)


class _Traj:
    def __init__(self, t, tau):
        self.t, self.tau = t, tau


def test_joint_chattering_of_a_cell():
    t, _, tau = _errors(T=300, B=5, n=2)
    tau[150:, 1] = np.nan                              # diverged: not recorded after it stopped
    tau[1:, 3] = np.nan                                # a single finite sample: no variation
    tau[200:, 4] = np.nan                              # non-finite torques, not flagged diverged
    div = np.array([False, True, False, False, False])
    got = sweep._joint_chattering(_Traj(t, tau), div)
    assert sorted(got) == [f"chattering_j{j}" for j in range(1, sweep.MAX_JOINTS + 1)]
    for b in range(5):
        k = 200 if b == 4 else len(t)
        for j in range(sweep.MAX_JOINTS):
            want = (math.nan if j >= 2 else math.inf if b in (1, 3)
                    else m.chattering(t[:k], tau[:k, b, j:j + 1]))
            assert _same(got[f"chattering_j{j + 1}"][b], want), (b, j)


@pytest.mark.parametrize("d", [dist.matched(3), dist.matched(3, 0.7) + dist.Step([1.0, -2.0, 0.5]),
                               dist.Sine(0.4, omega=[3.0, 4.0, 5.0], phase=0.1),
                               dist.Sum(dist.Step(1.0, t0=0.2), lambda t, q, v: np.full(q.shape, t))],
                         ids=["matched", "sum", "sine", "callable"])
def test_sampled_disturbance_is_its_calls(d):
    times = np.arange(2500) * 1e-3
    zeros = np.zeros((1, 3))
    assert _same(d.sampled(times, 3), [d(t, zeros, zeros)[0] for t in times])


def test_sampled_disturbance_refuses_another_width():
    with pytest.raises(ValueError, match="amplitude has 3 entries"):
        dist.Step([1.0, 2.0, 3.0]).sampled(np.arange(4.0), 2)


def test_experiment_is_built_once_and_left_as_built():
    exp = sweep._experiment("planar_2dof")
    q0, gains, law = exp.q0.copy(), dict(exp.gains), exp.controller
    a = sweep.run_cell("planar_2dof", "LQR", "mass_0.8", seeds=3, t_final=0.2)
    b = sweep.run_cell("planar_2dof", "LQR", "mass_0.8", seeds=3, t_final=0.2)
    assert sweep._experiment("planar_2dof") is exp
    assert _same(exp.q0, q0) and exp.gains == gains and exp.controller is law
    a.pop("wall_s"), b.pop("wall_s")
    assert a.keys() == b.keys() and all(_same(a[k], b[k]) if isinstance(a[k], float) else a[k] == b[k]
                                        for k in a)


def test_compiled_cell_leaves_energies_nan_and_read_only():
    traj = sweep.simulate_cell("planar_2dof", "PDGravity", "nominal", seeds=2, t_final=0.05)
    T, B, _ = traj.q.shape
    assert traj.H.shape == (T, B) and traj.H_local.shape[:2] == (T, B)
    assert np.isnan(traj.H).all() and np.isnan(traj.H_local).all()
    assert not traj.H.flags.writeable

"""The momentum observer (motordyn.control.MomentumObserver): identities that need no reference.

* With no external torque the residual stays at zero: to rounding on a plant integrated by
  explicit Euler in ``(q, p)`` (the observer's Euler scheme is then the plant's own step),
  on fixed and floating bases.
* With a constant external torque from ``t = 0``, ``r(t) → (1 − e^{−K t}) τ_ext``: exactly the
  discrete response ``(1 − (1 − K dt)^k) τ_ext`` on the Euler plant; against the continuous
  response on an RK4 plant in joint coordinates (forward dynamics, independent of ``Cᵀ v``),
  first order for the Euler scheme and second order for the trapezoid rule (halving dt).
* GA and Pinocchio observers agree on the same recorded run; a batch equals its rows.

Each verdict is a ``check_*`` function returning its measured error; ``test_mutation_fails``
reruns it on a mutated observer (``Cᵀv`` dropped, ``C v`` for ``Cᵀ v``, ``+g``, no ``r`` in
the integral, the trapezoid's drift on the left rectangle, the GA's ``C`` transposed, rows
mixed in a batch) and requires it to fail.  Seeded randomness throughout.
"""

import copy

import numpy as np
import pytest

import motordyn
from motordyn.control import MomentumObserver
from motordyn.control import controllers as ctl
from motordyn.control import observer as obs_mod
from motordyn.control.references import Constant
from motordyn.control.simulate import simulate
from motordyn.dynamics.contract.base import NotProvidedError

#: verdict tolerances
ZERO_RTOL, AGREE_RTOL, BATCH_ATOL = 1e-9, 1e-9, 1e-12
GAIN = 20.0
#: an external torque on every joint of a fixed-base robot (N·m), scaled per robot
TAU_EXT = {"planar_2dof": [0.6, -0.4], "ur5": [2.0, -3.0, 1.5, 0.5, -0.4, 0.3]}


@pytest.fixture(scope="module")
def robots():
    cache = {}

    def get(name, backend="ga"):
        if (name, backend) not in cache:
            cache[name, backend] = motordyn.load(name, backend=backend)
        return cache[name, backend]
    return get


def _start(dyn, seed):
    r = np.random.default_rng(seed)
    q0 = dyn.integrate(dyn.neutral(), 0.4 * r.standard_normal(dyn.nv), 1.0)
    return q0, 0.5 * r.standard_normal(dyn.nv)


def _controller(dyn, q0):
    """A PD with gravity compensation to a pose off the start (fixed base), else no torque."""
    if dyn.floating_base:
        return ctl.Passive(dyn)
    return ctl.PDGravity(dyn, Constant(q0 + 0.3), kp=30.0, kd=4.0)


def _run(dyn, t_final, dt, seed=0, tau_ext=None, integrator="euler", coords="canonical"):
    q0, v0 = _start(dyn, seed)
    # a constant torque from t = 0, of the shape of v (a Step takes the shape of q: nq ≠ nv on a floating base)
    d = None if tau_ext is None else (lambda t, q, v: np.broadcast_to(np.asarray(tau_ext, float), v.shape).copy())
    return simulate(dyn, _controller(dyn, q0), q0, v0, t_final=t_final, dt=dt, disturbance=d,
                    integrator=integrator, coords=coords)


# ------------------------------------------------------------------------------ the checks
def check_zero(dyn, t_final=0.3, dt=1e-3, scheme="euler"):
    """max |r| / max(1, |τ|, |p|) over an Euler-in-(q, p) run with no external torque."""
    tr = _run(dyn, t_final, dt)
    r = MomentumObserver(dyn, GAIN, dt, scheme=scheme).run(tr.q, tr.v, tr.tau)
    return np.abs(r).max() / max(1.0, np.abs(tr.tau).max(), np.abs(tr.p).max())


def check_discrete_response(dyn, tau_ext, dt=1e-3, t_final=0.3):
    """max |r_k − (1 − (1 − K dt)^k) τ_ext| / max |τ_ext| on the Euler plant, Euler scheme."""
    tr = _run(dyn, t_final, dt, tau_ext=tau_ext)
    r = MomentumObserver(dyn, GAIN, dt).run(tr.q, tr.v, tr.tau)[:, 0]
    k = np.arange(len(tr.t))
    expect = (1 - (1 - GAIN * dt) ** k)[:, None] * np.asarray(tau_ext)
    return np.abs(r - expect).max() / np.abs(tau_ext).max()


def check_continuous_response(dyn, tau_ext, dt, scheme, t_final=0.3):
    """max |r(t) − (1 − e^{−K t}) τ_ext| / max |τ_ext| on an RK4 plant in joint coordinates."""
    tr = _run(dyn, t_final, dt, tau_ext=tau_ext, integrator="rk4", coords="joint")
    r = MomentumObserver(dyn, GAIN, dt, scheme=scheme).run(tr.q, tr.v, tr.tau)[:, 0]
    expect = (1 - np.exp(-GAIN * tr.t))[:, None] * np.asarray(tau_ext)
    return np.abs(r - expect).max() / np.abs(tau_ext).max()


def check_order(dyn, tau_ext, scheme, dt=2e-3):
    """The observed order log2(e(dt) / e(dt/2)) of the continuous response."""
    e1, e2 = (check_continuous_response(dyn, tau_ext, h, scheme) for h in (dt, dt / 2))
    return np.log2(e1 / e2)


def check_agree(ga, pin, seed=0, T=200, dt=1e-3):
    """max |r_GA − r_Pin| / max(1, |r|) on one recorded run (Pinocchio's), a random torque on top."""
    tr = _run(pin, T * dt, dt, seed=seed)
    tau = tr.tau + np.random.default_rng(seed).normal(size=tr.tau.shape) * pin.actuated
    r_ga, r_pin = (MomentumObserver(d, GAIN, dt, scheme="trapezoid").run(tr.q, tr.v, tau) for d in (ga, pin))
    return np.abs(r_ga - r_pin).max() / max(1.0, np.abs(r_pin).max())


def check_batch(dyn, B=3, T=60, dt=1e-3, seed=0):
    """max |batch − each row alone| over B seeded runs, stepped sample by sample."""
    trs = [_run(dyn, T * dt, dt, seed=seed + b) for b in range(B)]
    q, v, tau = (np.concatenate([getattr(tr, k) for tr in trs], axis=1) for k in ("q", "v", "tau"))
    tau = tau + np.random.default_rng(seed).normal(size=tau.shape) * dyn.actuated
    batch = MomentumObserver(dyn, GAIN, dt)
    rb = np.stack([batch.step(q[k], v[k], tau[k]) for k in range(len(q))])
    alone = np.stack([MomentumObserver(dyn, GAIN, dt).run(q[:, b], v[:, b], tau[:, b]) for b in range(B)], axis=1)
    return np.abs(rb - alone).max()


# ------------------------------------------------------------------------------ the verdicts
@pytest.mark.parametrize("name", ["planar_2dof", "ur5", "solo12"])
@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_no_external_torque_no_residual(robots, name, backend):
    assert check_zero(robots(name, backend)) <= ZERO_RTOL


@pytest.mark.parametrize("name", ["planar_2dof", "ur5"])
def test_constant_torque_discrete_response(robots, name):
    assert check_discrete_response(robots(name), TAU_EXT[name]) <= ZERO_RTOL


@pytest.mark.parametrize("scheme, order, err_1ms", [("euler", 1, 1e-2), ("trapezoid", 2, 5e-5)])
@pytest.mark.parametrize("name", ["planar_2dof", "ur5"])
def test_constant_torque_first_order_response(robots, name, scheme, order, err_1ms):
    """r(t) = (1 − e^{−Kt}) τ_ext up to the scheme's order: the error falls 2^order-fold as dt halves."""
    dyn = robots(name, "pinocchio")
    assert check_continuous_response(dyn, TAU_EXT[name], 1e-3, scheme) <= err_1ms
    assert check_order(dyn, TAU_EXT[name], scheme) == pytest.approx(order, abs=0.15)


def test_floating_base_order(robots):
    """solo12 falling freely (Passive) with an external force on its base and torques on its joints."""
    dyn = robots("solo12", "pinocchio")
    tau_ext = np.r_[1.0, -2.0, 3.0, 0.02, -0.01, 0.03, np.linspace(-0.05, 0.05, 12)]     # N, N·m (light legs)
    assert check_continuous_response(dyn, tau_ext, 1e-3, "trapezoid") <= 5e-5
    assert check_order(dyn, tau_ext, "trapezoid") == pytest.approx(2, abs=0.15)


@pytest.mark.parametrize("name", ["planar_2dof", "ur5", "solo12"])
def test_ga_and_pinocchio_agree(robots, name):
    assert check_agree(robots(name, "ga"), robots(name, "pinocchio")) <= AGREE_RTOL


@pytest.mark.parametrize("name", ["ur5", "solo12"])
def test_batch_equals_each_state(robots, name):
    assert check_batch(robots(name)) <= BATCH_ATOL


def test_one_state_and_run_equal_steps(robots):
    dyn = robots("ur5")
    tr = _run(dyn, 0.05, 1e-3)
    stepper = MomentumObserver(dyn, [10.0, 20, 30, 40, 50, 60], 1e-3, scheme="trapezoid")
    steps = [stepper.step(tr.q[k, 0], tr.v[k, 0], tr.tau[k, 0]) for k in range(len(tr.t))]
    assert steps[0].shape == (6,) and not steps[0].any()
    run = MomentumObserver(dyn, [10.0, 20, 30, 40, 50, 60], 1e-3, scheme="trapezoid").run(tr.q[:, 0], tr.v[:, 0],
                                                                                          tr.tau[:, 0])
    np.testing.assert_array_equal(np.array(steps), run)
    stepper.reset()
    assert stepper.residual is None and stepper.steps == 0


# ------------------------------------------------------------------------------ the errors
def test_bad_arguments_are_named(robots):
    dyn = robots("planar_2dof")
    for gain, match in [(-1.0, "gain: every entry"), ([1.0, 2.0, 3.0], r"gain: expected .*shape \(3,\)"),
                        ([1.0, 0.0], "gain: every entry"), (np.nan, "gain: every entry"),
                        ([[1.0, 2.0], [0.0, 1.0]], "symmetric"), ([[1.0, 2.0], [2.0, 1.0]], "positive definite"),
                        (np.ones((2, 2, 2)), "gain: expected")]:
        with pytest.raises(ValueError, match=match):
            MomentumObserver(dyn, gain, 1e-3)
    for dt in (0.0, -1e-3, np.inf, "0.1"):
        with pytest.raises(ValueError, match="dt: expected"):
            MomentumObserver(dyn, 1.0, dt)
    with pytest.raises(ValueError, match="scheme: expected"):
        MomentumObserver(dyn, 1.0, 1e-3, scheme="rk4")
    with pytest.raises(ValueError, match="K dt < 2"):
        MomentumObserver(dyn, 3000.0, 1e-3)
    MomentumObserver(dyn, 3000.0, 1e-3, scheme="trapezoid")       # A-stable
    obs = MomentumObserver(dyn, 1.0, 1e-3)
    with pytest.raises(ValueError, match="tau"):
        obs.step(np.zeros(2), np.zeros(2), np.zeros(3))
    obs.step(np.zeros((2, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="batch size 3 does not match the run's 2"):
        obs.step(np.zeros((3, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="q, v, tau: expected shapes"):
        obs.run(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((4, 2)))


def test_backend_without_coriolis_is_named(robots):
    dyn = copy.copy(robots("planar_2dof", "pinocchio"))
    dyn.capabilities = frozenset()                    # as a backend that does not declare "coriolis"
    with pytest.raises(NotProvidedError, match="backend 'pinocchio'.*capability 'coriolis'"):
        MomentumObserver(dyn, 1.0, 1e-3)


def test_mujoco_floating_base_lacks_coriolis():
    pytest.importorskip("mujoco")
    dyn = motordyn.load("solo12", backend="mujoco")
    assert not dyn.provides("coriolis")
    with pytest.raises(NotProvidedError, match="backend 'mujoco'.*capability 'coriolis'"):
        MomentumObserver(dyn, 1.0, 1e-3)


# ------------------------------------------------------------------------------ the mutations
def _transposed_C(dyn):
    """The GA model with its Coriolis matrix transposed (a mutation of what the agreement checks)."""
    class Mutant(type(dyn)):
        def coriolis_matrix(self, q, v, out=None):
            return np.swapaxes(super().coriolis_matrix(q, v), -1, -2)
    m = Mutant.__new__(Mutant)
    m.__dict__.update(dyn.__dict__)
    return m


def _trapezoid_on_left_rectangle(self, p, drift, tau, lead):
    """The trapezoid scheme with its drift taken at the left end of the step: first order."""
    r = ORIGINAL_ADVANCE(self, p, self._last[0] if self.steps else drift, tau, lead)
    self._last = (drift,) + self._last[1:]
    return r


ORIGINAL_ADVANCE = MomentumObserver._advance


def _no_r_in_integral(self, p, drift, tau, lead):
    if self.steps:
        self._last = (self._last[0], self._last[1], np.zeros_like(self._last[2]))
    return ORIGINAL_ADVANCE(self, p, drift, tau, lead)


def _rows_mixed(self, q, v):
    p, drift = ORIGINAL_TERMS(self, q, v)
    return np.broadcast_to(p.mean(0), p.shape), drift


ORIGINAL_TERMS = MomentumObserver.terms

MUTATIONS = {
    # name: (what is patched, replacement, the failing check)
    "drop_CTv": ("_drift", lambda C, v, g: -g, lambda rb: check_zero(rb("ur5")) > ZERO_RTOL),
    "C_v_for_CTv": ("_drift", lambda C, v, g: np.einsum("bij,bj->bi", C, v) - g,
                    lambda rb: check_continuous_response(rb("ur5", "pinocchio"), TAU_EXT["ur5"], 1e-3,
                                                         "trapezoid") > 5e-5),
    "plus_g": ("_drift", lambda C, v, g: np.einsum("bji,bj->bi", C, v) + g,
               lambda rb: check_zero(rb("solo12")) > ZERO_RTOL),
    "no_r_in_integral": ("_advance", _no_r_in_integral,
                         lambda rb: check_discrete_response(rb("planar_2dof"), TAU_EXT["planar_2dof"]) > ZERO_RTOL),
    "trapezoid_left_rectangle": ("_advance", _trapezoid_on_left_rectangle,
                                 lambda rb: abs(check_order(rb("ur5", "pinocchio"), TAU_EXT["ur5"], "trapezoid")
                                                - 2) > 0.15),
    "ga_C_transposed": (None, None,
                        lambda rb: check_agree(_transposed_C(rb("ur5", "ga")), rb("ur5", "pinocchio")) > AGREE_RTOL),
    "batch_rows_mixed": ("terms", _rows_mixed, lambda rb: check_batch(rb("ur5")) > BATCH_ATOL),
}


@pytest.mark.parametrize("name", MUTATIONS)
def test_mutation_fails(robots, monkeypatch, name):
    target, replacement, fails = MUTATIONS[name]
    if target == "_drift":
        monkeypatch.setattr(obs_mod, "_drift", replacement)
    elif target is not None:
        monkeypatch.setattr(MomentumObserver, target, replacement)
    assert fails(robots)

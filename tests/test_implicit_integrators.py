"""The implicit integrators: symplectic Euler and the implicit midpoint rule, solved by Newton.

Their order of convergence, the bounded energy error of a passive robot over 10⁵ steps, and
Newton's convergence in at most four iterations at 1 ms on the bundled robots.
"""

import numpy as np
import pytest

from motordyn.control._stepper import Stepper, take
from motordyn.control.controllers import Passive
from motordyn.control.simulate import SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL, simulate
from motordyn import load

BACKENDS = ("ga", "pinocchio")
ROBOTS = ("planar_2dof", "spherical_4dof", "spherical_4dof_ball")


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    if request.param == "pinocchio":
        pytest.importorskip("pinocchio")
    return request.param


def _state(dyn, rng, B):
    """Random positions (``M`` well conditioned, away from the 4-dof chain's singularity) and
    velocities of about 1 rad/s."""
    q = np.empty((B, dyn.nq))
    k = 0
    while k < B:
        x = dyn.cspace.random(rng, 1)
        if np.linalg.cond(dyn.mass_matrix(x[0])) < 1e4:
            q[k], k = x[0], k + 1
    return q, rng.standard_normal((B, dyn.nv))


# ------------------------------------------------------------------------ Newton's iterations
def _steps(dyn, integrator, q, v, u, reuse, steps=5, dt=1e-3):
    """``steps`` steps of a batch: the final ``(q, p)`` and each step's iteration count."""
    st = Stepper(dyn, integrator, "canonical", dt, None, q.copy(), SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL)
    st.newton.reuse = reuse
    x, used = st.initial(q, v), []
    for k in range(steps):
        q, x, _, slow = take(st, k * dt, q, x, u)
        assert slow is None
        used.append(st.newton.iterations)
    return q, x, used


@pytest.mark.parametrize("integrator", ["symplectic", "midpoint"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_newton_converges_within_four_iterations_at_1ms(robot, integrator, backend):
    """From 8 random states, passive and under random torques: Newton's method (the exact
    Jacobian at every iterate) converges to the simulator's tolerance within 4 iterations in
    each of 5 steps; the default solver (the Jacobian kept, Broyden-updated) reaches the same
    states."""
    dyn = load(robot, backend)
    rng = np.random.default_rng(7)
    q, v = _state(dyn, rng, 8)
    u = np.concatenate([np.zeros((4, dyn.nv)), 0.1 * rng.standard_normal((4, dyn.nv))])
    q1, p1, used = _steps(dyn, integrator, q, v, u, reuse=False)
    assert max(used) <= 4, used
    q2, p2, kept = _steps(dyn, integrator, q, v, u, reuse=True)
    assert max(kept) <= SYMPLECTIC_MAX_ITER // 5, kept
    assert np.allclose(dyn.batch.difference(q1, q2), 0.0, atol=1e-12)
    assert np.allclose(p2, p1, rtol=1e-11, atol=1e-12)


def test_newton_solves_the_implicit_equations():
    """The returned step satisfies its defining equations to rounding (midpoint, ball joints)."""
    dyn = load("spherical_4dof_ball", "ga")
    q, v = _state(dyn, np.random.default_rng(3), 3)
    dt, u = 1e-3, np.zeros((3, dyn.nv))
    st = Stepper(dyn, "midpoint", "canonical", dt, None, q.copy(), SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL)
    p = st.initial(q, v)
    q1, p1, _, _ = take(st, 0.0, q, p, u)
    xi = dyn.batch.difference(q, q1)
    qm, pm = dyn.batch.integrate(q, xi, 0.5), 0.5 * (p + p1)
    assert np.allclose(xi, dt * dyn.batch.velocities(qm, pm), rtol=1e-9, atol=1e-12)
    assert np.allclose(p1, p + dt * dyn.batch.momentum_rate(qm, pm, u), rtol=1e-9, atol=1e-12)


def test_without_derivatives_the_iteration_is_the_fixed_point(monkeypatch):
    """A plant without the capability "derivatives" is stepped by J = I: the same step."""
    dyn = load("planar_2dof", "ga")
    q, v = _state(dyn, np.random.default_rng(5), 4)
    u = np.zeros((4, dyn.nv))
    out = {}
    for exact in (True, False):
        st = Stepper(dyn, "midpoint", "canonical", 1e-3, None, q.copy(), SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL)
        st.newton.exact = exact
        out[exact] = take(st, 0.0, q, st.initial(q, v), u)[:2], st.newton
    assert out[False][1].jacobians == 0 and out[True][1].jacobians == 1
    assert out[False][1].iterations > out[True][1].iterations
    for a, b in zip(out[True][0], out[False][0]):
        assert np.allclose(a, b, rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("integrator", ["symplectic", "midpoint"])
def test_mujoco_without_derivatives_and_joint_coordinates_take_the_same_step(integrator):
    """MuJoCo (no capability "derivatives": the fixed point) and joint coordinates (through
    p = M q̇) reproduce the canonical Newton run on the GA backend."""
    mujoco = pytest.importorskip("mujoco")  # noqa: F841
    ga, mj = load("planar_2dof", "ga"), load("planar_2dof", "mujoco")
    assert "derivatives" not in mj.capabilities
    runs = [simulate(d, Passive(d), [0.5, 0.3], [1.0, -1.0], t_final=0.1, dt=1e-3,
                     integrator=integrator, coords=c, progress=False)
            for d, c in ((ga, "canonical"), (mj, "canonical"), (ga, "joint"))]
    assert all(r.status.tolist() == ["ok"] for r in runs)
    for r in runs[1:]:
        assert np.allclose(r.q, runs[0].q, rtol=1e-9, atol=1e-12)
        assert np.allclose(r.v, runs[0].v, rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------------ order of convergence
def _final(dyn, q0, v0, integrator, dt, t_final=0.2):
    tr = simulate(dyn, Passive(dyn), q0, v0, t_final=t_final, dt=dt, integrator=integrator,
                  record_every=int(round(t_final / dt)), progress=False)
    assert tr.status.tolist() == ["ok"] * len(q0)
    return tr.q[-1], tr.p[-1]


@pytest.mark.parametrize("robot", ["planar_2dof", pytest.param("spherical_4dof_ball", marks=pytest.mark.slow)])
def test_order_of_convergence(robot, backend):
    """Error at t = 0.2 s against RK4 at 0.1 ms as dt halves from 4 ms: slope 1 and 2."""
    dyn = load(robot, backend)
    q0, v0 = _state(dyn, np.random.default_rng(11), 2)
    q_ref, p_ref = _final(dyn, q0, v0, "rk4", 1e-4)
    dts = 4e-3 / 2 ** np.arange(4)
    for integrator, order in (("symplectic", 1), ("midpoint", 2)):
        err = []
        for dt in dts:
            q, p = _final(dyn, q0, v0, integrator, dt)
            err.append(max(np.abs(dyn.batch.difference(q_ref, q)).max(), np.abs(p - p_ref).max()))
        slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
        assert abs(slope - order) < 0.2, (integrator, slope, err)


# ------------------------------------------------------------------------ energy
def _energy_windows(integrator, steps, dt=0.01, window=10_000):
    dyn = load("planar_2dof", "ga")
    tr = simulate(dyn, Passive(dyn), [0.5, 0.3], [1.0, -1.0], t_final=steps * dt, dt=dt,
                  integrator=integrator, progress=False)
    dH = np.abs(tr.H[:, 0] - tr.H[0, 0])
    return dH[:window + 1].max(), dH[-window:].max(), abs(tr.H[0, 0])


def _bounded(integrator, order, steps):
    """The energy check: the error of the last 10⁴ steps is no larger than that of the first
    10⁴ (within a factor 1.5), and both are below ``dt^order (1 + |H0|)``."""
    first, last, H0 = _energy_windows(integrator, steps)
    return last <= 1.5 * first and max(first, last) <= 0.01 ** order * (1 + H0), (first, last, H0)


@pytest.mark.slow
def test_midpoint_energy_error_stays_bounded_over_1e5_steps():
    """Passive planar arm, dt = 10 ms, 10⁵ steps (1000 s)."""
    ok, numbers = _bounded("midpoint", 2, 100_000)
    assert ok, numbers


@pytest.mark.slow
def test_symplectic_euler_energy_error_stays_bounded_over_1e5_steps():
    ok, numbers = _bounded("symplectic", 1, 100_000)
    assert ok, numbers


def test_explicit_euler_fails_the_energy_check():
    """The same check (first order) fails for explicit Euler, over 3·10⁴ steps."""
    ok, numbers = _bounded("euler", 1, 30_000)
    assert not ok, numbers

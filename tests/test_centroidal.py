"""Centre of mass and centroidal momentum: against Pinocchio called directly, and by identities.

Pinocchio's ``computeTotalMass``, ``centerOfMass`` (with ``v``: ``data.vcom``),
``jacobianCenterOfMass``, ``ccrba``, ``computeCentroidalMomentum`` and ``dccrba`` on
``pin.buildModelFromUrdf`` of the same file; identities with no reference: ``hg = Ag v``,
``J_c = Ag_lin / m``, ``ċ = J_c v`` and the rate of ``c`` by central differences,
``Ȧg = d/dt Ag(q(t))`` and ``ḣg = Ag a + Ȧg v`` by central differences along
``q(t) = integrate(q, t v)``, ``v(t) = v + t a``; the total mass against the file's masses.
"""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import example_backend
import motordyn
from motordyn.dynamics.contract.base import NotProvidedError
from pin_support import pin_layout, pinocchio_model, urdf_links

RTOL = 1e-9
ROBOTS = ("ur5", "go1", "talos", "solo12", "panda", "baxter")
H = 1e-6
STATES = 3


def _load(name, backend="ga"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return motordyn.load(name, backend, **({"fast": False} if backend == "ga" else {}))


def _rel(x, ref):
    return np.abs(np.asarray(x) - ref).max() / max(1.0, np.abs(ref).max())


def _state(dyn, seed=8):
    rng = np.random.default_rng(seed)
    q = dyn.random_configuration(seed=seed, size=STATES)
    v, a = rng.standard_normal((2, STATES, dyn.nv))
    return q, v, a


@pytest.fixture(scope="module", params=ROBOTS)
def pinocchio_reference(request):
    """Pinocchio's terms at seeded states, computed on a fresh ``Data`` each."""
    name = request.param
    dyn = _load(name)
    pm = pinocchio_model(name)
    q, v, _ = _state(dyn)
    ref = {k: [] for k in ("c", "vc", "Jc", "Ag", "hg", "dAg")}
    for b in range(STATES):
        qp, vp, G = pin_layout(dyn, pm, q[b], v[b])
        d = pm.createData()
        ref["c"].append(pin.centerOfMass(pm, d, qp).copy())
        pin.centerOfMass(pm, d, qp, vp)
        ref["vc"].append(d.vcom[0].copy())
        ref["Jc"].append(pin.jacobianCenterOfMass(pm, d, qp) @ G)
        ref["Ag"].append(pin.ccrba(pm, d, qp, vp) @ G)
        ref["hg"].append(pin.computeCentroidalMomentum(pm, d, qp, vp).vector.copy())
        ref["dAg"].append(pin.dccrba(pm, d, qp, vp) @ G)
    return name, pin.computeTotalMass(pm), q, v, {k: np.array(x) for k, x in ref.items()}


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_terms_equal_pinocchios(pinocchio_reference, backend):
    name, mass, q, v, ref = pinocchio_reference
    dyn = _load(name, backend)
    ours = {"c": lambda q, v: dyn.center_of_mass(q), "vc": dyn.com_velocity, "Jc": lambda q, v: dyn.com_jacobian(q),
            "Ag": lambda q, v: dyn.centroidal_momentum_matrix(q), "hg": dyn.centroidal_momentum,
            "dAg": dyn.centroidal_map_time_derivative}
    assert abs(dyn.total_mass - mass) <= RTOL * mass
    for key, f in ours.items():
        assert _rel(f(q, v), ref[key]) <= RTOL, (name, backend, key, "batch")
        assert _rel(f(q[2], v[2]), ref[key][2]) <= RTOL, (name, backend, key, "one state")


@pytest.mark.parametrize("name", ROBOTS)
def test_total_mass_is_the_files(name):
    """Every ``<mass>`` of the file but the links on the world (all of them on a floating base)."""
    links = urdf_links(name)
    moving = sum(m for m, _, world in links.values() if not world)
    assert abs(_load(name).total_mass - moving) <= 1e-12 * moving
    if name in ("go1", "talos", "solo12"):
        assert abs(_load(name).total_mass - sum(m for m, _, _ in links.values())) <= 1e-12 * moving


@pytest.fixture(scope="module", params=["go1", "spherical_4dof_ball", "baxter", "ur5"])
def robot(request):
    return {b: _load(request.param, b) for b in ("ga", "pinocchio")}


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_identities(robot, backend):
    dyn = robot[backend]
    q, v, a = _state(dyn, seed=4)
    m = dyn.total_mass
    Ag, hg = dyn.centroidal_momentum_matrix(q), dyn.centroidal_momentum(q, v)
    Jc, c = dyn.com_jacobian(q), dyn.center_of_mass(q)
    assert _rel(hg, np.einsum("bij,bj->bi", Ag, v)) <= 1e-12                     # hg = Ag v
    assert _rel(Jc, Ag[:, :3] / m) <= 1e-12                                       # J_c = Ag_lin / m
    assert _rel(dyn.com_velocity(q, v), np.einsum("bij,bj->bi", Jc, v)) <= 1e-12
    assert _rel(hg[:, :3], m * dyn.com_velocity(q, v)) <= 1e-12
    up, down = dyn.integrate(q, v, H), dyn.integrate(q, v, -H)
    assert _rel(dyn.com_velocity(q, v), (dyn.center_of_mass(up) - dyn.center_of_mass(down)) / (2 * H)) <= 1e-7
    dAg = dyn.centroidal_map_time_derivative(q, v)
    fd = (dyn.centroidal_momentum_matrix(up) - dyn.centroidal_momentum_matrix(down)) / (2 * H)
    assert _rel(dAg, fd) <= 1e-7                                                  # Ȧg = d/dt Ag(q(t))
    hg_dot = (dyn.centroidal_momentum(up, v + H * a) - dyn.centroidal_momentum(down, v - H * a)) / (2 * H)
    rate = np.einsum("bij,bj->bi", Ag, a) + np.einsum("bij,bj->bi", dAg, v)
    assert _rel(rate, hg_dot) <= 1e-7                                             # ḣg = Ag a + Ȧg v
    assert c.shape == (STATES, 3) and Ag.shape == (STATES, 6, dyn.nv)


def test_the_angular_momentum_is_about_the_centre_of_mass():
    """A body moving on a line through the centre of mass has no angular momentum about it."""
    dyn = _load("go1")
    q = dyn.random_configuration(seed=2)
    v = np.zeros(dyn.nv)
    v[:3] = [0.3, -0.2, 0.5]                                  # base translation only: every body at one velocity
    hg = dyn.centroidal_momentum(q, v)
    R = dyn.frame_placement(q, "base")[:3, :3]
    np.testing.assert_allclose(hg[:3], dyn.total_mass * R @ v[:3], rtol=1e-12)
    np.testing.assert_allclose(hg[3:], 0, atol=1e-12)
    P = dyn.body_momenta(q, v).sum(0)                          # about the world origin: c × p
    np.testing.assert_allclose(P[:3], np.cross(dyn.center_of_mass(q), hg[:3]), rtol=1e-10, atol=1e-12)


def test_pinocchio_backend_ignores_a_stale_vcom():
    """Pinocchio 4.1.0's computeCentroidalMapTimeVariation reads ``data.vcom[0]`` as it finds it: the
    backend sets it first, so a call at another state in between changes nothing."""
    dyn = _load("ur5", "pinocchio")
    q, v, _ = _state(dyn)
    first = dyn.centroidal_map_time_derivative(q, v)
    dyn.com_velocity(q[::-1], 3 * v)                         # leaves another vcom in the thread's Data
    np.testing.assert_array_equal(dyn.centroidal_map_time_derivative(q, v), first)
    pm = pinocchio_model("ur5")
    fresh = pin.computeCentroidalMapTimeVariation(pm, pm.createData(), q[0], v[0])
    Ag_lin, cdot = dyn.centroidal_momentum_matrix(q[0])[:3], dyn.com_velocity(q[0], v[0])
    if not np.allclose(fresh, first[0], rtol=1e-9):          # on a fresh Data: without Ag_lin × ċ
        np.testing.assert_allclose(fresh[3:] + np.cross(Ag_lin.T, cdot).T, first[0][3:], rtol=1e-9, atol=1e-12)


def test_errors_and_what_is_not_provided():
    dyn = _load("ur5")
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(B, 6\), got \(5,\)"):
        dyn.center_of_mass(np.zeros(5))
    with pytest.raises(ValueError, match="v: batch size 2 does not match 3"):
        dyn.centroidal_momentum(np.zeros((3, 6)), np.zeros((2, 6)))
    closed = example_backend.ClosedFormArm()
    for call in (lambda: closed.total_mass, lambda: closed.center_of_mass([0.0, 0.0]),
                 lambda: closed.centroidal_map_time_derivative([0.0, 0.0], [0.0, 0.0])):
        with pytest.raises(NotProvidedError, match="'closed_form' does not provide"):
            call()


def test_a_massless_robot_has_no_centre_of_mass(tmp_path):
    path = tmp_path / "massless.urdf"
    path.write_text('<robot name="m"><link name="a"/><link name="b"/><joint name="j" type="continuous">'
                    '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>')
    for backend in ("ga", "pinocchio"):
        dyn = motordyn.load(path, backend)
        assert dyn.total_mass == 0
        with pytest.raises(ValueError, match="the moving bodies have no mass .* the centre of mass is undefined"):
            dyn.center_of_mass([0.1])
        with pytest.raises(ValueError, match="centroidal momentum matrix is undefined"):
            dyn.centroidal_momentum_matrix([0.1])


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("name", ["solo12", "go1"])
def test_momentum_is_conserved_in_free_flight_without_gravity(name, backend):
    """No gravity, no joint torque, no contact: the centroidal momentum does not change,
    ḣg = Ag q̈ + Ȧg v = 0 at every state, with q̈ the free forward dynamics; and it stays
    constant along a simulated flight (RK4, to the integrator's error)."""
    dyn = motordyn.load(name, backend, gravity=(0.0, 0.0, 0.0))
    rng = np.random.default_rng(11)
    q = dyn.random_configuration(rng, STATES)
    v = rng.uniform(-1, 1, (STATES, dyn.nv))
    qdd = dyn.forward_dynamics(q, v, np.zeros_like(v))
    hg = dyn.centroidal_momentum(q, v)
    rate = (np.einsum("bij,bj->bi", dyn.centroidal_momentum_matrix(q), qdd)
            + np.einsum("bij,bj->bi", dyn.centroidal_map_time_derivative(q, v), v))
    assert np.abs(rate).max() <= 1e-12 * max(1.0, np.abs(hg).max(), np.abs(qdd).max())   # measured 2.5e-16, 5.3e-16
    # the same along a flight: 100 RK4 steps of 1 ms
    f = lambda q, v: (v, dyn.forward_dynamics(q, v, np.zeros_like(v)))          # noqa: E731
    x, dt = (q, v), 1e-3
    for _ in range(100):
        k1 = f(*x)
        k2 = f(dyn.integrate(x[0], k1[0], dt / 2), x[1] + dt / 2 * k1[1])
        k3 = f(dyn.integrate(x[0], k2[0], dt / 2), x[1] + dt / 2 * k2[1])
        k4 = f(dyn.integrate(x[0], k3[0], dt), x[1] + dt * k3[1])
        x = (dyn.integrate(x[0], (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]) / 6, dt),
             x[1] + dt * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]) / 6)
    assert np.abs(dyn.centroidal_momentum(*x) - hg).max() <= 1e-7 * max(1.0, np.abs(hg).max())   # measured 3.4e-9, 1.6e-9

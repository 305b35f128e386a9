"""The backend contract: one base, one registry; every backend, the example included, passes it."""

import threading
import warnings

import numpy as np
import pytest

import motordyn
from motordyn.dynamics.contract import registry as backends
from motordyn.dynamics.contract.conformance import check_backend
from motordyn.dynamics import Dynamics, NotProvidedError

import example_backend


@pytest.fixture(autouse=True, scope="module")
def closed_form():
    backends.register("closed_form", example_backend.make)
    yield
    backends._FACTORIES.pop("closed_form", None)


ROBOTS = ["planar_2dof", "spherical_4dof_regularized", "spherical_4dof_ball", "solo12", "baxter"]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("source", ROBOTS)
def test_builtin_backends_conform(backend, source):
    assert check_backend(motordyn.load(source, backend)) == []


def test_example_backend_conforms_and_agrees():
    dyn = motordyn.load("planar_2dof", "closed_form")
    assert type(dyn).__name__ == "ClosedFormArm" and dyn.backend == "closed_form"
    assert check_backend(dyn) == []
    ref = motordyn.load("planar_2dof", "pinocchio")
    q, v = np.random.default_rng(0).uniform(-2, 2, (2, 5, 2))
    p = ref.momenta(q, v)
    for got, want in [(dyn.mass_matrix(q), ref.mass_matrix(q)), (dyn.coriolis_matrix(q, v), ref.coriolis_matrix(q, v)),
                      (dyn.hamiltonian_gradient(q, p)[0], ref.hamiltonian_gradient(q, p)[0]),
                      (dyn.momentum_rate(q, p, v), ref.momentum_rate(q, p, v))]:
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_example_backend_reports_what_it_lacks():
    dyn = motordyn.load("planar_2dof", "closed_form")
    with pytest.raises(NotProvidedError, match="'closed_form' does not provide frame placements"):
        dyn.frame_placements([0.1, 0.2])
    assert not dyn.provides("energies") and dyn.provides("coriolis")
    with pytest.raises(ValueError, match="capability: expected one of"):
        dyn.provides("jacobians")


def test_the_conformance_check_can_fail():
    """A backend whose C is off (its τ still right) fails both C identities; a scaled M, Ṁ = C + Cᵀ."""
    class WrongC(example_backend.ClosedFormArm):
        def _coriolis(self, q, v):
            return super()._coriolis(q, v) + 0.1 * np.eye(2)

        def _rnea(self, q, v, a):
            return example_backend.ClosedFormArm._rnea(example_backend.ClosedFormArm(), q, v, a)

    class WrongM(example_backend.ClosedFormArm):
        def _mass(self, q):
            return super()._mass(q) * 1.001
    assert {"C v = τ(q, v, 0) - g", "Ṁ = C + Cᵀ (central differences)"} <= set(check_backend(WrongC()))
    assert "Ṁ = C + Cᵀ (central differences)" in check_backend(WrongM())     # M no longer fits C


def test_registry_names_and_errors():
    assert backends.names()[:2] == ("ga", "pinocchio")
    with pytest.raises(ValueError, match=r"^backend: expected one of \('ga', 'pinocchio'"):
        motordyn.load("planar_2dof", "nope")


def test_a_backend_must_write_the_required_terms():
    class Incomplete(Dynamics):
        def _mass(self, q):
            return np.zeros((len(q), 0, 0))
    with pytest.raises(TypeError, match="abstract"):
        Incomplete((), "", [])


def test_entry_point_group_is_read(monkeypatch):
    """A package's ``motordyn.dynamics.registry`` entry point becomes a backend name."""
    from importlib.metadata import EntryPoint
    ep = EntryPoint("closed_form_ep", "example_backend:make", backends.ENTRY_POINT_GROUP)
    monkeypatch.setattr(backends, "entry_points", lambda group: [ep] if group == backends.ENTRY_POINT_GROUP else [])
    assert "closed_form_ep" in backends.names()
    assert motordyn.load("planar_2dof", "closed_form_ep").backend == "closed_form"
    backends._FACTORIES.pop("closed_form_ep", None)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("backend", ["ga", "pinocchio", "closed_form"])
def test_threads_give_the_serial_results_bitwise(backend):
    """N threads on one backend object: bitwise the serial results (one pin.Data per thread)."""
    import sys
    dyn = motordyn.load("planar_2dof", backend)
    rng = np.random.default_rng(1)
    qs = [rng.uniform(-3, 3, (20, 2)) for _ in range(8)]
    calls = [lambda q: dyn.mass_matrix(q), lambda q: dyn.inverse_dynamics(q, q, q),
             lambda q: dyn.forward_dynamics(q, q, q)]
    if dyn.provides("placements"):
        calls.append(lambda q: dyn.body_placements(q))
    if dyn.provides("frames"):
        calls.append(lambda q: dyn.frame_placements(q))
        calls.append(lambda q: dyn.frame_jacobian(q, "link2", "local"))
    serial = [[f(q) for f in calls] for q in qs]
    out = [None] * len(qs)
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        def work(k):
            for _ in range(5):
                out[k] = [f(qs[k]) for f in calls]
        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(qs))]
        [t.start() for t in threads]
        [t.join() for t in threads]
    finally:
        sys.setswitchinterval(old)
    for s, o in zip(serial, out):
        for x, y in zip(s, o):
            assert np.array_equal(x, y)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("backend, fast", [("ga", False), ("ga", None), ("pinocchio", None), ("closed_form", None)])
def test_terms_in_one_pass_equal_the_single_methods(backend, fast):
    dyn = motordyn.load("planar_2dof", backend, **({} if fast is None else {"fast": fast}))
    q, v = np.random.default_rng(4).uniform(-2, 2, (2, 6, 2))
    got = dyn.terms(q, v, ("M", "C", "g", "p", "bias"))
    want = {"M": dyn.mass_matrix(q), "C": dyn.coriolis_matrix(q, v), "g": dyn.gravity(q),
            "p": dyn.momenta(q, v), "bias": dyn.bias(q, v)}
    for k in want:
        assert np.array_equal(got[k], want[k]), k
    assert dyn.terms(q[0], v[0], ("M",))["M"].shape == (2, 2)
    with pytest.raises(ValueError, match="^names: expected some of"):
        dyn.terms(q, v, ("J",))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_mujoco_backend_is_thread_safe_too():
    """The concurrency test for the third backend: bitwise the serial results from 8 threads."""
    pytest.importorskip("mujoco")
    import sys
    dyn = motordyn.load("ur5", "mujoco")
    rng = np.random.default_rng(2)
    qs = [rng.uniform(-3, 3, (10, 6)) for _ in range(8)]
    serial = [(dyn.mass_matrix(q), dyn.inverse_dynamics(q, q, q)) for q in qs]
    out = [None] * len(qs)
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        def work(k):
            for _ in range(3):
                out[k] = (dyn.mass_matrix(qs[k]), dyn.inverse_dynamics(qs[k], qs[k], qs[k]))
        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(qs))]
        [t.start() for t in threads]
        [t.join() for t in threads]
    finally:
        sys.setswitchinterval(old)
    for s, o in zip(serial, out):
        assert all(np.array_equal(x, y) for x, y in zip(s, o))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("theta", [1.0e-6, 1.5e-6, 2.0e-6, 3.0e-6, 1e-3])
def test_one_singularity_rule_for_every_backend(theta):
    """spherical_4dof near θ1 = 0: every backend refuses exactly the same states (one rule,
    motordyn.dynamics.contract.solve); before, GA refused θ in (1.10e-6, 2.12e-6) and Pinocchio accepted."""
    from motordyn.dynamics import SingularMassMatrixError
    q = np.array([0.3, theta, 0.2, 0.5])
    verdicts = []
    for backend, kw in (("ga", {}), ("ga", {"fast": False}), ("pinocchio", {})):
        dyn = motordyn.load("spherical_4dof", backend, **kw)
        try:
            dyn.forward_dynamics(q, np.zeros(4), np.zeros(4))
            verdicts.append("accepted")
        except SingularMassMatrixError:
            verdicts.append("refused")
    assert len(set(verdicts)) == 1, verdicts

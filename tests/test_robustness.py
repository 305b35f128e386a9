"""Nothing lost, nothing silent: large batches in chunks, empty robots and batches, inputs that
are not numbers, overflowing inputs, huge angles and axes."""
import datetime
import tracemalloc
import warnings

import numpy as np
import pytest

import motordyn
import motordyn.dynamics.contract.base as base
from motordyn.dynamics.contract.base import Dynamics, NotProvidedError

INERTIA = 'ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"'
FIXED_ONLY = ('<robot name="f"><link name="a"/><link name="b"><inertial><mass value="1"/>'
              f'<inertia {INERTIA}/></inertial></link><joint name="j" type="fixed"><parent link="a"/>'
              '<child link="b"/></joint></robot>')
#: the three implementations of every term: numpy reference, compiled kernels, Pinocchio
KINDS = {"numpy": dict(fast=False), "fast": dict(fast=True), "pinocchio": dict(backend="pinocchio")}


@pytest.fixture(scope="module", params=KINDS, ids=KINDS)
def ur5(request):
    return motordyn.load("ur5", **KINDS[request.param])


def calls(dyn, q, v):
    """Every public method on one (q, v): name → result."""
    methods = {
        "inverse_dynamics": (q, v, v), "mass_matrix": (q,), "coriolis_matrix": (q, v), "gravity": (q,),
        "bias": (q, v), "forward_dynamics": (q, v, v), "momenta": (q, v), "velocities": (q, v),
        "body_twists": (q, v), "body_momenta": (q, v), "body_placements": (q,), "body_coms": (q,),
        "kinetic_energy": (q, v), "potential_energy": (q,), "hamiltonian": (q, v),
        "hamiltonian_gradient": (q, v), "momentum_rate": (q, v, v), "local_hamiltonians": (q, v),
        "telescoping_hamiltonians": (q, v), "integrate": (q, v), "difference": (q, q)}
    return {m: getattr(dyn, m)(*args) for m, args in methods.items()}


def shapes(results):
    return {m: tuple(x.shape for x in r) if isinstance(r, tuple) else r.shape for m, r in results.items()}


# ------------------------------------------------------------------ item 4: batches in chunks
def states(dyn, B, seed=0):
    rng = np.random.default_rng(seed)
    return dyn.random_configuration(rng, B), rng.standard_normal((B, dyn.nv))


def test_chunk_size_from_budget(monkeypatch):
    dyn = motordyn.load("ur5", fast=False)
    size = dyn.chunk_states()
    monkeypatch.setattr(base, "CHUNK_BYTES", base.CHUNK_BYTES * 4)
    assert dyn.chunk_states() == pytest.approx(4 * size, abs=4)
    assert dyn.chunk_states(dyn.nv + 1) < dyn.chunk_states() / dyn.nv
    monkeypatch.setattr(base, "CHUNK_BYTES", 1)
    assert dyn.chunk_states() == 1


def test_chunked_equals_unchunked_bitwise(ur5, monkeypatch):
    q, v = states(ur5, 150)
    monkeypatch.setattr(base, "CHUNK_BYTES", 1 << 40)
    whole = calls(ur5, q, v)
    monkeypatch.setattr(base, "CHUNK_BYTES", 1)                 # chunks of one state
    one = calls(ur5, q, v)
    size = 70
    monkeypatch.setattr(base, "CHUNK_BYTES", 0)
    monkeypatch.setattr(Dynamics, "chunk_states", lambda self, weight=1: size)
    seventy = calls(ur5, q, v)                                 # 70 + 70 + 10: a short last chunk
    for m, ref in whole.items():
        for got in (one[m], seventy[m]):
            for x, y in zip(*(((got,), (ref,)) if not isinstance(ref, tuple) else (got, ref))):
                assert x.shape == y.shape and np.array_equal(x, y), m


def working_memory(fn, *inputs):
    """Peak traced memory of ``fn()`` beyond its result and its inputs."""
    tracemalloc.start()
    try:
        out = fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak - out.nbytes - sum(x.nbytes for x in inputs)


@pytest.mark.parametrize("method", ["coriolis_matrix", "telescoping_hamiltonians"])
def test_peak_memory_independent_of_batch(monkeypatch, method):
    dyn = motordyn.load("ur5", fast=False)
    monkeypatch.setattr(base, "CHUNK_BYTES", 2 ** 20)
    chunk = dyn.chunk_states(dyn.nv + 1 if method == "telescoping_hamiltonians" else 1)
    q2, v2 = states(dyn, 2 * chunk)
    q8, v8 = states(dyn, 8 * chunk)
    run = getattr(dyn, method)
    w2 = working_memory(lambda: run(q2, v2), q2, v2)
    w8 = working_memory(lambda: run(q8, v8), q8, v8)
    assert w8 <= 1.2 * w2, (w2, w8)
    monkeypatch.setattr(base, "CHUNK_BYTES", 1 << 40)          # unchunked: it grows with B
    assert working_memory(lambda: run(q8, v8), q8, v8) > 3 * w2


# ------------------------------------------------------------------ item 13: n = 0 and B = 0
@pytest.fixture(scope="module")
def fixed_only(tmp_path_factory):
    path = tmp_path_factory.mktemp("fixed") / "fixed.urdf"
    path.write_text(FIXED_ONLY)
    return path


@pytest.mark.parametrize("B", [None, 0, 3])
def test_robot_without_moving_joint(fixed_only, B):
    results = {}
    for kind, kw in KINDS.items():
        dyn = motordyn.load(fixed_only, **kw)
        assert (dyn.nq, dyn.nv, dyn.n_bodies) == (0, 0, 0)
        q = np.zeros((0,) if B is None else (B, 0))
        results[kind] = calls(dyn, q, q)
    lead = () if B is None else (B,)
    expected = {m: lead + tail for m, tail in [
        ("mass_matrix", (0, 0)), ("coriolis_matrix", (0, 0)), ("body_twists", (0, 6)),
        ("body_momenta", (0, 6)), ("body_placements", (0, 4, 4)), ("body_coms", (0, 3)),
        ("kinetic_energy", ()), ("potential_energy", ()), ("hamiltonian", ())]}
    for kind, res in results.items():
        got = shapes(res)
        for m, shape in got.items():
            want = expected.get(m, (lead + (0,),) * 2 if m == "hamiltonian_gradient" else lead + (0,))
            assert shape == want, (kind, m)
        for m in ("kinetic_energy", "potential_energy", "hamiltonian"):
            assert np.all(res[m] == 0), (kind, m)


def test_empty_batch_same_shapes_everywhere(ur5):
    q = np.zeros((0, ur5.nq))
    got = shapes(calls(ur5, q, q))
    n = ur5.nv
    assert got["mass_matrix"] == (0, n, n) and got["body_twists"] == (0, ur5.n_bodies, 6)
    assert got["hamiltonian"] == (0,) and got["telescoping_hamiltonians"] == (0, n)
    assert got == shapes(calls(motordyn.load("ur5", backend="pinocchio"), q, q))


def test_check_reports_robot_without_moving_joint(fixed_only, capsys):
    from motordyn.cli import main
    assert main(["check", str(fixed_only)]) == 0
    assert "no moving joint" in capsys.readouterr().out


# ------------------------------------------------------------------ a declared term must exist
def test_declared_but_unimplemented_term_raises():
    class Forgetful(type(motordyn.load("planar_2dof", fast=False))):
        _body_coms = Dynamics._body_coms
    dyn = Forgetful(motordyn.load("planar_2dof", fast=False).model)
    with pytest.raises(NotProvidedError, match="declares capability 'placements' but does not implement"):
        dyn.body_coms(np.zeros(2))


def test_ga_body_coms_match_pinocchio(ur5):
    pin = motordyn.load("ur5", backend="pinocchio")
    q = states(ur5, 5)[0]
    np.testing.assert_allclose(ur5.body_coms(q), pin.body_coms(q), rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------ item 16: not numbers
NOT_NUMBERS = {
    "strings": (np.array(["0.1"] * 6), "expected real numbers, got an array of dtype <U3"),
    "list-with-string": ([0.1] * 5 + ["0.1"], "expected real numbers"),
    "datetime64": (np.array(["2020-01-01"] * 6, dtype="datetime64[D]"), "dtype datetime64"),
    "timedelta": (np.array([datetime.timedelta(seconds=1)] * 6), "dtype object"),
    "masked": (np.ma.array(np.zeros(6), mask=[1, 0, 0, 0, 0, 0]), "masked arrays are not accepted"),
    "complex": (np.zeros(6) + 0j, "complex values are not accepted"),
    "objects": (np.array([0.1] * 6, dtype=object), "dtype object"),
}


@pytest.mark.parametrize("bad, reason", NOT_NUMBERS.values(), ids=NOT_NUMBERS.keys())
@pytest.mark.parametrize("arg", ["q", "v"])
def test_not_numbers_refused(ur5, bad, reason, arg):
    args = {"q": np.zeros(6), "v": np.zeros(6)} | {arg: bad}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=f"^{arg}: .*{reason}"):
            ur5.coriolis_matrix(**args)


# ------------------------------------------------------------------ items 8, 18: huge inputs
def test_finite_input_whose_sum_overflows_is_silent(ur5):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        M = ur5.mass_matrix(np.full(6, 1e308))
    assert np.all(np.isfinite(M))


@pytest.mark.parametrize("scale", [1e3, 1e6, 1e12, 1e160, 1e300])
def test_large_angles_agree_with_pinocchio(ur5, scale):
    pin = motordyn.load("ur5", backend="pinocchio")
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, (3, 6)) * scale
    v, tau = rng.standard_normal((2, 3, 6))
    for method, args in [("mass_matrix", (q,)), ("inverse_dynamics", (q, v, tau)),
                         ("forward_dynamics", (q, v, tau)), ("frame_placements", (q,))]:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = getattr(ur5, method)(*args)
        ref = getattr(pin, method)(*args)
        assert np.abs(got - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), method


def test_large_angle_keeps_the_motor_not_only_the_rotation():
    """Whole turns of the half angle leave the joint motor unchanged; an odd turn of q negates it."""
    dyn = motordyn.load("planar_2dof", fast=False)
    q = np.array([[0.3, -1.2]])
    E = dyn._joint_motors(q)
    np.testing.assert_allclose(dyn._joint_motors(q + 4 * np.pi * np.array([[1e5, 2.0]])), E, atol=1e-9)
    np.testing.assert_allclose(dyn._joint_motors(q + 2 * np.pi * np.array([[1e5 + 1, 3.0]])), -E, atol=1e-9)


# ------------------------------------------------------------------ item 9: a huge axis
def axis_robot(tmp_path, axis):
    path = tmp_path / "axis.urdf"
    path.write_text('<robot name="t"><link name="l1"/><link name="l2"><inertial><origin xyz="0.2 0.1 0"/>'
                    f'<mass value="1"/><inertia {INERTIA}/></inertial></link><joint name="j" type="continuous">'
                    f'<axis xyz="{axis}"/><parent link="l1"/><child link="l2"/></joint></robot>')
    return path


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("axis", ["1e200 1e200 0", "1e155 0 0", "1e-160 0 0", "1e-300 0 0"])
def test_axis_whose_norm_overflows_is_refused(tmp_path, backend, axis):
    """Pinocchio reads these as a zero (or wrong) axis: refused, so no backend is silently wrong."""
    path = axis_robot(tmp_path, axis)
    with pytest.raises(motordyn.URDFError, match=r"joint 'j'/axis: axis .* squared norm .* not a normal float"):
        motordyn.load(path, backend)


@pytest.mark.parametrize("axis", ["1e154 0 0", "3e-154 0 0", "1e-150 1e-150 0"])
def test_large_and_small_axes_are_unit_axes(tmp_path, axis):
    unit = [float(x) != 0 for x in axis.split()]
    path = axis_robot(tmp_path, axis)
    ref = axis_robot(tmp_path / "..", " ".join(str(int(u)) for u in unit))
    q = np.array([0.7])
    M = motordyn.load(path).mass_matrix(q)
    assert M[0, 0] > 0
    np.testing.assert_allclose(M, motordyn.load(ref).mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(M, motordyn.load(path, "pinocchio").mass_matrix(q), rtol=1e-12)

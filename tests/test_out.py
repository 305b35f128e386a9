"""``out=``: the batch terms write into a caller's array, in place, chunk by chunk, on every backend."""
import numpy as np
import pytest

import motordyn
import motordyn.dynamics.contract.base as base
from motordyn.dynamics.ga.compiled import driver as fast_module

KINDS = {"numpy": dict(fast=False), "fast": dict(fast=True), "pinocchio": dict(backend="pinocchio")}
#: the methods that take out=, with their arguments (q, v) → args, and the per-state shape (nv) → shape
METHODS = {
    "inverse_dynamics": (lambda q, v: (q, v, v), lambda n: (n,)),
    "mass_matrix": (lambda q, v: (q,), lambda n: (n, n)),
    "coriolis_matrix": (lambda q, v: (q, v), lambda n: (n, n)),
    "gravity": (lambda q, v: (q,), lambda n: (n,)),
    "forward_dynamics": (lambda q, v: (q, v, v), lambda n: (n,)),
    "momenta": (lambda q, v: (q, v), lambda n: (n,)),
}


@pytest.fixture(scope="module", params=KINDS, ids=KINDS)
def solo(request):
    return motordyn.load("solo12", **KINDS[request.param])


def states(dyn, B, seed=0):
    rng = np.random.default_rng(seed)
    return dyn.random_configuration(rng, B), rng.standard_normal((B, dyn.nv))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("B", [None, 1, 90])
def test_out_receives_the_result(solo, method, B):
    args, shape = METHODS[method]
    q, v = states(solo, 1 if B is None else B)
    if B is None:
        q, v = q[0], v[0]
    ref = getattr(solo, method)(*args(q, v))
    out = np.full(ref.shape, np.nan)                      # garbage in: every entry must be written
    got = getattr(solo, method)(*args(q, v), out=out)
    assert got is out
    assert np.array_equal(out, ref)


@pytest.mark.parametrize("method", ["inverse_dynamics", "mass_matrix", "forward_dynamics"])
def test_out_in_chunks(method, monkeypatch):
    """Chunks of one state (numpy reference) and whole batches (kernels) fill ``out`` alike."""
    args, _ = METHODS[method]
    numpy_, fast = motordyn.load("solo12", fast=False), motordyn.load("solo12")
    q, v = states(numpy_, 25)
    ref = getattr(fast, method)(*args(q, v))
    monkeypatch.setattr(base, "CHUNK_BYTES", 1)
    for dyn in (numpy_, fast):
        out = np.full(ref.shape, np.nan)
        getattr(dyn, method)(*args(q, v), out=out)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_kernels_run_a_batch_in_one_call(monkeypatch):
    """The compiled terms' scratch is per block of states: no chunks (each one cost a copy)."""
    fast = motordyn.load("solo12")
    q, v = states(fast, 40)
    ref = fast.mass_matrix(q)
    monkeypatch.setattr(base, "CHUNK_BYTES", 1)

    def refuse(*a, **k):
        raise AssertionError("a compiled term was chunked")
    monkeypatch.setattr(base, "_chunked", refuse)
    assert np.array_equal(fast.mass_matrix(q), ref)
    assert np.array_equal(fast.inverse_dynamics(q, v, v), fast.inverse_dynamics(q, v, v, out=np.empty_like(v)))


def test_large_mass_matrix_is_streamed(monkeypatch):
    """Above ``STREAM_BYTES`` the kernel builds each block in scratch and streams it into the
    output (``kernels_stream.stream_copy``).  Every entry is written: a caller's ``out`` full of
    NaN, and 8 bytes off numpy's alignment (plain stores up to a 32-byte boundary), gets the
    same bits as a fresh result and as chunks small enough to be written directly; both equal
    the numpy reference.  A new result above ``FRESH_PAGES_BYTES`` is written directly, a
    caller's ``out`` of that size streamed: the same bits."""
    talos, ref_dyn = motordyn.load("talos"), motordyn.load("talos", fast=False)
    n = talos.nv
    B = fast_module.STREAM_BYTES // (8 * n * n) + 17            # the last block is partial
    assert B % 16
    q, _ = states(talos, B)
    streamed = []
    run = fast_module.FastGADynamics._run

    def spy(self, name, q, inputs, outputs, pk=None):
        if name == "mass_matrix":
            streamed.append(outputs[-1])
        return run(self, name, q, inputs, outputs, pk)
    monkeypatch.setattr(fast_module.FastGADynamics, "_run", spy)
    M = talos.mass_matrix(q)
    out = np.full(B * n * n + 1, np.nan)[1:].reshape(B, n, n)
    assert out.ctypes.data % 32 and out.flags.c_contiguous
    talos.mass_matrix(q, out=out)
    direct = np.concatenate([talos.mass_matrix(q[k:k + 100]) for k in range(0, B, 100)])
    assert streamed == [True, True] + [False] * len(range(0, B, 100))
    assert np.array_equal(M, out) and np.array_equal(M, direct)
    ref = ref_dyn.mass_matrix(q[::97])
    np.testing.assert_allclose(M[::97], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    B = fast_module.FRESH_PAGES_BYTES // (8 * n * n) + 1    # a new result from fresh pages: direct
    q, _ = states(talos, B)
    streamed.clear()
    M = talos.mass_matrix(q)
    out = np.full_like(M, np.nan)
    talos.mass_matrix(q, out=out)
    assert streamed == [False, True] and np.array_equal(M, out)


@pytest.mark.parametrize("bad, why", [
    (np.empty((3, 18)), "expected shape (4, 18)"),
    (np.empty((4, 18), dtype=np.float32), "float64"),
    (np.empty((4, 36))[:, ::2], "C-contiguous"),
    ([[0.0] * 18] * 4, "float64 ndarray"),
])
def test_bad_out_is_refused_by_name(bad, why):
    dyn = motordyn.load("solo12")
    q, v = states(dyn, 4)
    with pytest.raises(ValueError, match="out") as e:
        dyn.inverse_dynamics(q, v, v, out=bad)
    assert why in str(e.value)


def test_read_only_out_is_refused():
    dyn = motordyn.load("solo12")
    q, _ = states(dyn, 2)
    out = np.empty((2, dyn.nv, dyn.nv))
    out.flags.writeable = False
    with pytest.raises(ValueError, match="out: must be C-contiguous and writable"):
        dyn.mass_matrix(q, out=out)


def test_one_state_out_has_the_state_shape():
    dyn = motordyn.load("solo12")
    q, v = states(dyn, 1)
    with pytest.raises(ValueError, match=r"out: expected shape \(18,\)"):
        dyn.gravity(q[0], out=np.empty((1, 18)))
    out = np.empty(18)
    assert dyn.gravity(q[0], out=out) is out and np.array_equal(out, dyn.gravity(q[0]))

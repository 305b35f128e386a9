"""Every backend's Dynamics pickles, copies, and runs in worker processes (issue #24, goal 4).

A Dynamics pickles as the recipe that rebuilds it (:meth:`motordyn.Dynamics.__reduce__`: its class
and its immutable model), never as its per-thread scratch.  Each test compares the copy's
``inverse_dynamics`` and ``mass_matrix`` on a seeded batch (and on one state, the lean path of the
compiled backend) to the original's, bit for bit: the copy is the same model run by the same code.
"""

import copy
import logging
import multiprocessing
import pickle
import threading

import numpy as np
import pytest

import motordyn
from motordyn.dynamics.contract.base import rebuild

pytestmark = pytest.mark.filterwarnings("ignore:.*mimic joints loaded as independent")

#: backend id → (registry name, load options)
BACKENDS = {"ga-compiled": ("ga", {"fast": True}), "ga-numpy": ("ga", {"fast": False}),
            "pinocchio": ("pinocchio", {}), "mujoco": ("mujoco", {})}
#: robot id → (source, load options, mass scale): fixed base, floating base (solo12, and ur5 on a
#: free flyer under another gravity), a mimic joint (panda's finger), a robot built in code, a
#: mass-scaled copy
ROBOTS = {"ur5": ("ur5", {}, None), "solo12": ("solo12", {}, None),
          "ur5-floating": ("ur5", {"floating_base": True, "gravity": (0.0, -9.81, 0.0)}, None),
          "panda-mimic": ("panda", {}, None), "ball-builder": ("spherical_4dof_ball", {}, None),
          "ur5-scaled": ("ur5", {}, 1.7), "solo12-scaled": ("solo12", {}, 0.6)}


def _needs(backend):
    if backend == "ga-compiled":
        pytest.importorskip("numba")
    if backend == "mujoco":
        pytest.importorskip("mujoco")


def _load(backend, robot):
    _needs(backend)
    name, options = BACKENDS[backend]
    source, kw, scale = ROBOTS[robot]
    dyn = motordyn.load(source, name, **options, **kw)
    return dyn if scale is None else dyn.with_mass_scale(scale)


def _batch(dyn, seed=0, B=3):
    rng = np.random.default_rng(seed)
    return dyn.random_configuration(rng, B), rng.standard_normal((B, dyn.nv)), rng.standard_normal((B, dyn.nv))


def values(dyn, q, v, a):
    """The compared terms: τ and M on the batch, and on its first state."""
    return (dyn.inverse_dynamics(q, v, a), dyn.mass_matrix(q), dyn.inverse_dynamics(q[0], v[0], a[0]),
            dyn.mass_matrix(q[0]))


def _assert_same(got, want):
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)


def _assert_same_robot(copied, dyn):
    assert type(copied) is type(dyn) and copied is not dyn
    assert (copied.joint_names, copied.body_names, copied.mimic, copied.source, copied.floating_base) == \
           (dyn.joint_names, dyn.body_names, dyn.mimic, dyn.source, dyn.floating_base)


#: every backend on every robot it can read (MuJoCo reads URDF files: not a robot built in code)
PAIRS = [(b, r) for b in BACKENDS for r in ROBOTS if not (b == "mujoco" and ROBOTS[r][0] == "spherical_4dof_ball")]


@pytest.mark.parametrize("backend, robot", PAIRS)
def test_pickle_and_deepcopy_round_trip(backend, robot):
    dyn = _load(backend, robot)
    q, v, a = _batch(dyn)
    want = values(dyn, q, v, a)
    data = pickle.dumps(dyn)
    assert b"_thread._local" not in data
    for copied in (pickle.loads(data), copy.deepcopy(dyn), copy.copy(dyn)):
        _assert_same_robot(copied, dyn)
        _assert_same(values(copied, q, v, a), want)
    _assert_same(values(dyn, q, v, a), want)                        # the original is untouched


@pytest.mark.parametrize("backend", list(BACKENDS))
def test_the_pickle_is_the_rebuild_recipe_not_the_scratch(backend):
    """``__reduce__`` gives the module-level rebuild and the constructor's arguments; the copy
    makes its own per-thread scratch."""
    dyn = _load(backend, "ur5")
    q, v, a = _batch(dyn)
    values(dyn, q, v, a)                                            # scratch made, lean calls primed
    fn, (cls, args, kwargs) = dyn.__reduce__()
    assert fn is rebuild and cls is type(dyn)
    assert not any(isinstance(x, type(threading.local())) for x in (*args, *kwargs.values()))
    copied = pickle.loads(pickle.dumps(dyn))
    if hasattr(dyn, "_local"):
        assert copied._local is not dyn._local and copied.data is not dyn.data
    if backend == "ga-compiled":
        assert "_one_rnea" in vars(dyn) and "_one_rnea" not in vars(copied)   # rebuilt on first use


def test_a_backend_without_a_recipe_pickles_its_state():
    """A third-party backend (tests/example_backend.py) that gives no ``_rebuild_args`` pickles as before."""
    from example_backend import ClosedFormArm

    dyn = ClosedFormArm()
    q, v, a = np.array([[0.1, 0.2]]), np.array([[0.3, -0.1]]), np.array([[1.0, 2.0]])
    copied = pickle.loads(pickle.dumps(dyn))
    assert type(copied) is ClosedFormArm
    _assert_same(values(copied, q, v, a), values(dyn, q, v, a))


def _cases():
    """(backend, robot) pairs run in the worker processes: every backend, fixed and floating base."""
    return [(b, r) for b in BACKENDS for r in ("ur5", "solo12-scaled", "ball-builder")
            if not (b == "mujoco" and r == "ball-builder")]


def _loaded_cases():
    out = []
    for b, r in _cases():
        try:
            _needs(b)
        except pytest.skip.Exception:
            continue
        dyn = _load(b, r)
        q, v, a = _batch(dyn, seed=1)
        out.append(((b, r), dyn, (q, v, a), values(dyn, q, v, a)))
    return out


@pytest.mark.slow
def test_process_pool_spawn():
    """A fresh interpreter (``spawn``) unpickles each Dynamics and computes the parent's bits."""
    from concurrent.futures import ProcessPoolExecutor

    cases = _loaded_cases()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        futures = [(case, pool.submit(values, dyn, *args), want) for case, dyn, args, want in cases]
        for case, fut, want in futures:
            _assert_same(fut.result(timeout=600), want)
    assert len(cases) >= 6


@pytest.mark.slow
def test_dask_local_cluster():
    """A Dask worker process unpickles each Dynamics (scattered once) and computes the parent's bits."""
    distributed = pytest.importorskip("distributed")

    cases = _loaded_cases()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as client:
        for case, dyn, (q, v, a), want in cases:
            remote = client.scatter(dyn)
            # two tasks on the worker's two threads: each gets its own scratch
            f1 = client.submit(type(dyn).inverse_dynamics, remote, q, v, a, pure=False)
            f2 = client.submit(type(dyn).mass_matrix, remote, q, pure=False)
            np.testing.assert_array_equal(f1.result(timeout=600), want[0])
            np.testing.assert_array_equal(f2.result(timeout=600), want[1])
    assert len(cases) >= 6

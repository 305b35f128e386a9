"""The background compile mode (motordyn.dynamics.ga.compiled.background): a kernel that is not in
numba's cache is compiled by a background process, the numpy reference answering meanwhile.

Each test runs fresh processes with ``MOTORDYN_COMPILE=background`` and their own empty
``NUMBA_CACHE_DIR`` (the suite itself compiles in the foreground: tests/conftest.py).
"""

import contextlib
import fcntl
import json
import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from motordyn.dynamics.ga.compiled import background

SRC = str(Path(__file__).resolve().parents[1] / "src")

#: the terms the child process computes: τ, M, q̈ and the momenta of a seeded batch of 3, τ of one state
TERMS = {"tau": "dyn.inverse_dynamics(q, v, a)", "M": "dyn.mass_matrix(q)", "qdd": "dyn.forward_dynamics(q, v, a)",
         "p": "dyn.momenta(q, v)", "tau1": "dyn.inverse_dynamics(q[0], v[0], a[0])"}
# A process that loads ur5 and prints, as JSON: the terms named in its second argument (by
# default τ, M and q̈ of the batch and τ of one state), the warnings it saw, and the terms still
# compiling.
CHILD = textwrap.dedent("""
    import json, sys, warnings
    import numpy as np
    import motordyn
    from motordyn.dynamics.ga.compiled import background
    dyn = motordyn.load("ur5")
    q = dyn.random_configuration(seed=0, size=3)
    v, a = np.random.default_rng(1).standard_normal((2, 3, dyn.nv))
    terms = json.loads(sys.argv[2])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = {k: eval(call).tolist() for k, call in terms.items()}
        if sys.argv[1] == "wait":
            out["waited"] = background.wait(timeout=900)
            out["tau1_after"] = dyn.inverse_dynamics(q[0], v[0], a[0]).tolist()
            from motordyn.dynamics.ga.compiled import driver_one
            out["one_ready"] = driver_one._ENTRY.get("rnea_state_one") is not None
    out["warnings"] = [f"{type(w.message).__name__}: {w.message}" for w in caught]
    out["compiling"] = background.compiling()
    print(json.dumps(out))
""")


def _run(cache, arg="once", terms=("tau", "M", "qdd", "tau1"), timeout=900):
    env = dict(os.environ, MOTORDYN_COMPILE="background", NUMBA_CACHE_DIR=str(cache),
               PYTHONPATH=os.pathsep.join([SRC, *filter(None, [os.environ.get("PYTHONPATH")])]))
    r = subprocess.run([sys.executable, "-c", CHILD, arg, json.dumps({k: TERMS[k] for k in terms})], env=env,
                       capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


def _reference():
    import motordyn

    dyn = motordyn.load("ur5", fast=False)
    q = dyn.random_configuration(seed=0, size=3)
    v, a = np.random.default_rng(1).standard_normal((2, 3, dyn.nv))
    scope = {"dyn": dyn, "q": q, "v": v, "a": a}
    return {k: eval(call, scope) for k, call in TERMS.items()}


def _folders(cache):
    return [p for p in Path(cache).iterdir() if p.is_dir()]


@pytest.fixture
def held(tmp_path):
    """An empty ``NUMBA_CACHE_DIR`` whose drivers' folder has its compiler's lock held (a compiler
    "running"): nothing is compiled or started there.  Yields the cache and that folder."""
    env_cache = tmp_path / "cache"
    # the folder numba caches the drivers in under this NUMBA_CACHE_DIR (named after their sources' folder)
    probe = subprocess.run(
        [sys.executable, "-c", "from motordyn.dynamics.ga.compiled import driver; "
         "print(driver._DRIVERS['rnea'][1].stats.cache_path)"],
        env=dict(os.environ, NUMBA_CACHE_DIR=str(env_cache),
                 PYTHONPATH=os.pathsep.join([SRC, *filter(None, [os.environ.get("PYTHONPATH")])])),
        capture_output=True, text=True, check=True)
    folder = Path(probe.stdout.strip())
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "motordyn-compile.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield env_cache, folder


def test_a_cold_call_is_answered_by_the_reference_and_asks_the_background_compiler(held):
    """Every term comes from the numpy reference, bit for bit, with one warning, and each kernel is asked for."""
    env_cache, folder = held
    out = _run(env_cache)
    ref = _reference()
    for k in ("tau", "M", "qdd", "tau1"):
        np.testing.assert_array_equal(np.array(out[k]), ref[k], err_msg=k)  # the reference itself
    compiling = [w for w in out["warnings"] if w.startswith("KernelsCompilingWarning")]
    assert len(compiling) == 1 and str(folder) in compiling[0], out["warnings"]
    assert {"rnea", "mass_matrix", "rnea_state_one"} <= set(out["compiling"]), out["compiling"]
    wants = [pickle.loads(p.read_bytes()) for p in folder.glob("motordyn-want-*")]
    where = {w["where"] for w in wants}
    assert ("motordyn.dynamics.ga.compiled.driver", "_DRIVERS", "rnea", 1) in where, where
    assert ("motordyn.dynamics.ga.compiled.kernels_one", "SERIAL", "rnea_state_one") in where, where
    assert not list(folder.glob("motordyn-ready-*"))
    assert not [p for p in folder.iterdir() if p.suffix in (".nbi", ".nbc")]   # nothing compiled


def test_a_cold_check_passes_on_the_reference_and_says_so(held):
    env_cache, folder = held
    env = dict(os.environ, MOTORDYN_COMPILE="background", NUMBA_CACHE_DIR=str(env_cache),
               PYTHONPATH=os.pathsep.join([SRC, *filter(None, [os.environ.get("PYTHONPATH")])]))
    r = subprocess.run([sys.executable, "-m", "motordyn.cli.main", "check", "ur5", "--states", "2"], env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "1/1 robots pass every term" in r.stdout
    assert "compiled kernels were not in numba's cache yet" in r.stdout, r.stdout[-800:]
    assert "KernelsCompilingWarning" not in r.stderr and "is compiling in the background" in r.stderr


ROLLOUT = textwrap.dedent("""
    import json, warnings
    import numpy as np
    from motordyn.app import presets as experiments
    from motordyn.control import rollout
    exp = experiments.get("pd_2dof", backend="ga")
    q0 = exp.q0 + np.random.default_rng(0).uniform(-0.1, 0.1, (2, exp.n))
    kw = dict(q0=q0, v0=np.zeros_like(q0), t_final=0.01, dt=1e-3, seed=0, progress=False, energies=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fast, slow = exp.run(compiled=True, **kw), exp.run(compiled=False, **kw)
    print(json.dumps({"same": bool(np.array_equal(fast.q, slow.q) and np.array_equal(fast.tau, slow.tau)),
                      "compiled": bool(rollout._KERNEL.signatures),
                      "warnings": [type(w.message).__name__ for w in caught]}))
""")


def test_a_cold_compiled_rollout_runs_the_python_loop_meanwhile(tmp_path):
    """The compiled closed loop asked for while its kernel is compiling: the Python loop's run, bit
    for bit, nothing compiled in the process."""
    env = dict(os.environ, MOTORDYN_COMPILE="background", NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join([SRC, *filter(None, [os.environ.get("PYTHONPATH")])]))
    probe = subprocess.run(
        [sys.executable, "-c", "from motordyn.control import rollout; from motordyn.dynamics.ga.compiled import driver; "
         "print(rollout._KERNEL.stats.cache_path); print(driver._DRIVERS['rnea'][1].stats.cache_path)"],
        env=env, capture_output=True, text=True, check=True)
    folders = [Path(p) for p in probe.stdout.split()]
    with contextlib.ExitStack() as stack:
        for folder in folders:                          # a compiler "running" on each folder
            folder.mkdir(parents=True, exist_ok=True)
            fcntl.flock(stack.enter_context(open(folder / "motordyn-compile.lock", "a")), fcntl.LOCK_EX | fcntl.LOCK_NB)
        r = subprocess.run([sys.executable, "-c", ROLLOUT], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["same"] and not out["compiled"] and "KernelsCompilingWarning" in out["warnings"], out
    assert any("rollout" in pickle.loads(p.read_bytes())["where"][0] for p in folders[0].glob("motordyn-want-*"))


def test_foreground_is_the_suite_mode_and_bad_values_are_named(monkeypatch):
    assert background.mode() == "foreground"          # tests/conftest.py
    monkeypatch.setenv("MOTORDYN_COMPILE", "later")
    with pytest.raises(ValueError, match="MOTORDYN_COMPILE: expected one of background, foreground, got 'later'"):
        background.mode()
    monkeypatch.setenv("MOTORDYN_COMPILE", "Background")
    assert background.mode() == "background"
    with background.foreground():
        assert background.mode() == "foreground"
    assert os.environ["MOTORDYN_COMPILE"] == "Background"


def _want(folder, where, key="0" * 20):
    (folder / f"motordyn-want-{key}").write_bytes(pickle.dumps({"where": where, "sig": (), "key": key}))
    return folder / f"motordyn-want-{key}"


def test_the_compiler_marks_what_it_cannot_compile_as_failed(tmp_path):
    want = _want(tmp_path, ("motordyn.no_such_module", "SERIAL", "x"))
    background._compile(tmp_path, want)
    failed = tmp_path / f"motordyn-failed-{'0' * 20}"
    assert failed.exists() and "motordyn.no_such_module" in failed.read_text()
    assert not want.exists() and not list(tmp_path.glob("motordyn-trying-*"))


def test_the_compiler_gives_up_on_a_kernel_it_died_on_twice(tmp_path):
    key = "1" * 20
    want = _want(tmp_path, ("motordyn.dynamics.ga.compiled.kernels_one", "SERIAL", "rnea_state_one"), key)
    (tmp_path / f"motordyn-trying-{key}").write_text("2")           # two compilers died on it
    background._compile(tmp_path, want)
    assert (tmp_path / f"motordyn-failed-{key}").read_text() == "the compiler process died on it twice"
    assert not want.exists()


def test_the_compiler_leaves_when_another_holds_the_folder(tmp_path):
    want = _want(tmp_path, ("motordyn.no_such_module", "SERIAL", "x"))
    with open(tmp_path / "motordyn-compile.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        background.main(tmp_path)
    assert want.exists() and not list(tmp_path.glob("motordyn-failed-*"))
    background.main(tmp_path)                          # the lock free: served
    assert not want.exists() and list(tmp_path.glob("motordyn-failed-*"))


@pytest.mark.slow
def test_the_background_compiler_fills_the_cache_and_the_next_calls_run_compiled(tmp_path):
    """End to end on an empty cache: the first process is answered by the reference, waits for the
    background compiler, then runs compiled; a second process finds every kernel ready: no warning.
    Two of the quickest kernels to compile: a batch driver (the momenta) and the lean one-state τ."""
    cache, terms = tmp_path / "cache", ("p", "tau1")
    ref = _reference()
    first = _run(cache, "wait", terms)
    assert first["waited"] is True and first["one_ready"] is True and first["compiling"] == []
    np.testing.assert_array_equal(np.array(first["tau1"]), ref["tau1"])
    np.testing.assert_allclose(np.array(first["tau1_after"]), ref["tau1"], rtol=1e-12,
                               atol=1e-12 * np.abs(ref["tau1"]).max())
    (folder,) = _folders(cache)
    assert not list(folder.glob("motordyn-want-*")) and not list(folder.glob("motordyn-failed-*"))
    log = (folder / "motordyn-compile.log").read_text()
    assert log.count("rnea_state_one") == 1, log        # compiled once, by one compiler
    assert log.count("momenta") == 1, log
    second = _run(cache, "once", terms)
    assert second["warnings"] == [] and second["compiling"] == [], second
    for k in terms:
        np.testing.assert_allclose(np.array(second[k]), ref[k], rtol=1e-12, atol=1e-12 * np.abs(ref[k]).max(),
                                   err_msg=k)

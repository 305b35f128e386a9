"""How the compiled kernels are compiled: one signature per driver, no disk cache, failures.

- inputs reach the kernels canonical (C-contiguous, writable float64): read-only or
  strided arrays do not compile new signatures;
- without a writable numba cache the kernels compile in the process, with one warning
  (a fresh interpreter on a copy of the package where no cache location is writable);
- a kernel that fails to compile leaves the term to the numpy reference, with one warning;
  a numba that cannot be imported leaves the robot to the numpy reference.
"""

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

import motordyn  # noqa: E402
from motordyn.dynamics.ga.compiled import driver as fast_module  # noqa: E402
from motordyn.dynamics.ga import backend as ga_backend  # noqa: E402
from motordyn.dynamics.ga.compiled.driver import FastGADynamics, KernelFallbackWarning  # noqa: E402
from motordyn.dynamics.ga.reference import GADynamics  # noqa: E402

SRC = Path(motordyn.__file__).resolve().parents[1]
#: the kernels' folder, where numba caches them in the tree
KERNELS = Path(fast_module.__file__).resolve().parent.relative_to(SRC)


def _signatures():
    """Compiled signatures of every driver's one-state (0), serial (1) and parallel (2) compilation."""
    return {(k, i): len(d.signatures) for k, ds in fast_module._DRIVERS.items() for i, d in enumerate(ds)}


@pytest.mark.filterwarnings("error::motordyn.dynamics.ga.compiled.driver.KernelFallbackWarning")
def test_read_only_and_strided_inputs_do_not_recompile():
    dyn = motordyn.load("solo12")
    rng = np.random.default_rng(0)
    q = dyn.cspace.random(rng, 70)
    v, a = rng.uniform(-1, 1, (2, 70, dyn.nv))
    calls = [lambda q, v, a: dyn.inverse_dynamics(q, v, a), lambda q, v, a: dyn.mass_matrix(q),
             lambda q, v, a: dyn.forward_dynamics(q, v, a), lambda q, v, a: dyn.hamiltonian_gradient(q, v)]
    expected = [[f(q[:B], v[:B], a[:B]) for B in (1, 70)] for f in calls]   # serial and parallel drivers
    before = _signatures()
    assert all(before[k, 2] == 1 for k in ("rnea", "mass_matrix", "forward", "hamilton"))    # B = 70: parallel
    frozen = [x.copy() for x in (q, v, a)]
    for x in frozen:
        x.flags.writeable = False
    strided = [np.asfortranarray(np.repeat(x, 2, axis=0)[::2]) for x in (q, v, a)]
    assert not strided[0].flags.c_contiguous
    for f, want in zip(calls, expected):
        for args in (frozen, strided):
            for B, w in zip((1, 70), want):
                got = f(*(x[:B] for x in args))
                for g, e in zip(got if isinstance(got, tuple) else (got,), w if isinstance(w, tuple) else (w,)):
                    np.testing.assert_array_equal(g, e)
    after = _signatures()                            # a one-state driver may compile now, once
    assert all(n <= 1 for n in after.values()) and all(after[k] == n for k, n in before.items() if n)


_NO_CACHE = """
import warnings
warnings.simplefilter("always")
import numpy as np
with warnings.catch_warnings(record=True) as w:
    import motordyn
    from motordyn.dynamics.ga.compiled import kernels_algebra
    from motordyn.dynamics.ga.reference import GADynamics
    dyn = motordyn.load("ur5")
    q = np.linspace(-1, 1, 6)
    tau = dyn.inverse_dynamics(q, q, q)
ref = GADynamics(dyn.model).inverse_dynamics(q, q, q)
print(type(dyn).__name__, kernels_algebra.CACHE, float(np.abs(tau - ref).max()))
print(sum("cannot be cached" in str(x.message) for x in w), len(w))
"""


@pytest.mark.slow
def test_no_writable_cache_compiles_in_process_with_one_warning(tmp_path):
    """A copy of the package where numba finds no cache location: in-tree ``__pycache__`` is a
    file (and the tree read-only for a normal user), no ``NUMBA_CACHE_DIR``, ``HOME`` unusable."""
    pkg = tmp_path / "src"
    shutil.copytree(SRC / "motordyn", pkg / "motordyn", ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / KERNELS / "__pycache__").write_text("not a directory")
    for d, _, files in os.walk(pkg):
        os.chmod(d, 0o555)
        for f in files:
            os.chmod(os.path.join(d, f), 0o444)
    env = {k: x for k, x in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME="/dev/null", PYTHONPATH=str(pkg), PYTHONDONTWRITEBYTECODE="1")
    try:
        r = subprocess.run([sys.executable, "-c", _NO_CACHE], capture_output=True, text=True, env=env,
                           timeout=600)
    finally:
        for d, _, _ in os.walk(pkg):
            os.chmod(d, 0o755)
    assert r.returncode == 0, r.stderr[-3000:]
    kind, cache, err, n_cache_warnings, n_warnings = r.stdout.split()
    assert (kind, cache) == ("FastGADynamics", "False")
    assert float(err) <= 1e-12
    assert (n_cache_warnings, n_warnings) == ("1", "1"), r.stdout


class _Broken:
    """Stands for a driver whose compilation fails."""

    signatures = []

    def __call__(self, *args):
        from numba.core.errors import TypingError
        raise TypingError("simulated compile failure")


def test_compile_failure_falls_back_to_reference_with_one_warning(monkeypatch):
    monkeypatch.setattr(fast_module, "_FAILED", {})
    monkeypatch.setitem(fast_module._DRIVERS, "rnea", (_Broken(),) * 3)    # one-state, serial, parallel
    dyn = motordyn.load("ur5")
    q = np.stack([np.linspace(-1, 1, 6)] * 2)        # a batch: the general path (one state, or a batch of
    with pytest.warns(KernelFallbackWarning, match="'rnea' failed to compile") as rec:   # one: driver_one.py)
        tau = dyn.inverse_dynamics(q, q, q)
        tau2 = dyn.inverse_dynamics(q, 2 * q, q)
    assert len(rec) == 1
    ref = GADynamics(dyn.model)
    np.testing.assert_array_equal(tau, ref.inverse_dynamics(q, q, q))
    np.testing.assert_array_equal(tau2, ref.inverse_dynamics(q, 2 * q, q))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        M = dyn.mass_matrix(q)                       # the other kernels still run compiled
    np.testing.assert_allclose(M, ref.mass_matrix(q), rtol=1e-12, atol=1e-12)
    assert "mass_matrix" not in fast_module._FAILED


def test_numba_unusable_falls_back_to_reference(monkeypatch):
    monkeypatch.setattr(ga_backend, "_WARNED", set())
    monkeypatch.setitem(sys.modules, "motordyn.dynamics.ga.compiled.driver", None)      # import fails
    with pytest.warns(RuntimeWarning, match="compiled GA kernels are unavailable") as rec:
        a, b = motordyn.load("solo12"), motordyn.load("ur5")
    assert len(rec) == 1
    assert type(a) is GADynamics and type(b) is GADynamics


def test_every_joint_type_loads_compiled_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for source in ("solo12", "spherical_4dof_ball", "ur5"):
            assert isinstance(motordyn.load(source), FastGADynamics)
    assert type(motordyn.load("solo12", fast=False)) is GADynamics

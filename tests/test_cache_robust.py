"""numba's on-disk cache of the compiled kernels, under stress (issue 24, goal 8).

- Two processes that start cold on one empty cache at once (two Dask workers, say) both
  compile, both succeed, and agree to the bit.
- A cache entry that cannot be read (truncated, or garbage) is recompiled, with one
  :class:`~motordyn.dynamics.ga.compiled.kernel_cache.CacheRepairWarning`, and rewritten: the next
  process loads it without a warning.  Without the repair the kernel would fall back to the
  numpy reference for good, with a :class:`~motordyn.dynamics.ga.compiled.driver.KernelFallbackWarning`.

(A cache location that cannot be written is tested in ``tests/test_fast_compile.py``.)
Every step runs in a fresh process with ``NUMBA_CACHE_DIR`` set to a temporary folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

pytestmark = pytest.mark.slow

#: one compiled term on a batch (one driver: the parallel ``momenta``, the quickest to compile: 16 s
#: cold against 62 s for the parallel ``rnea``, benchmarks/bench_cold_start.py; the cache's
#: handling is the same for every driver), its result as hex floats, the class and message of
#: every warning raised, and whether the compiled kernel served it
_RUN = """
import json, warnings
import numpy as np
warnings.simplefilter("always")
import motordyn
from motordyn.dynamics.ga.compiled import driver
dyn = motordyn.load("ur5")
q = dyn.random_configuration(seed=3, size=100)
v = np.random.default_rng(3).standard_normal((100, dyn.nv))
with warnings.catch_warnings(record=True) as w:
    g = dyn.momenta(q, v)
print(json.dumps({"g": [x.hex() for x in g.ravel()], "compiled": "momenta" not in driver._FAILED,
                  "warnings": [[type(x.message).__name__, str(x.message)] for x in w]}))
"""


def _start(cache):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    return subprocess.Popen([sys.executable, "-c", _RUN], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def _result(proc):
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def _entries(cache, suffix):
    return sorted(Path(cache).rglob(f"*{suffix}"))


def test_concurrent_cold_compiles_then_a_corrupt_entry_is_recompiled(tmp_path):
    cache = tmp_path / "numba-cache"
    first, second = _start(cache), _start(cache)                 # both cold, on one empty cache
    a, b = _result(first), _result(second)
    assert a["compiled"] and b["compiled"]
    assert a["warnings"] == [] and b["warnings"] == []
    assert a["g"] == b["g"]
    assert _entries(cache, ".nbi") and _entries(cache, ".nbc")

    loaded = _result(_start(cache))                               # a third process loads it
    assert loaded["compiled"] and loaded["warnings"] == [] and loaded["g"] == a["g"]

    for i, data in enumerate(_entries(cache, ".nbc")):            # corrupt every data entry
        blob = data.read_bytes()
        data.write_bytes(blob[: len(blob) // 3] if i % 2 == 0 else bytes(len(blob)))
    repaired = _result(_start(cache))
    assert repaired["compiled"], "a corrupt entry must be recompiled, not replaced by the reference"
    assert [k for k, _ in repaired["warnings"]] == ["CacheRepairWarning"], repaired["warnings"]
    assert "'momenta'" in repaired["warnings"][0][1] and str(cache) in repaired["warnings"][0][1]
    assert repaired["g"] == a["g"]

    again = _result(_start(cache))                                # the entry was rewritten
    assert again["compiled"] and again["warnings"] == [] and again["g"] == a["g"]


def test_a_corrupt_index_is_recompiled(tmp_path):
    cache = tmp_path / "numba-cache"
    good = _result(_start(cache))
    for index in _entries(cache, ".nbi"):
        blob = index.read_bytes()
        index.write_bytes(blob[:40] + b"\xff" * 64)
    repaired = _result(_start(cache))
    assert repaired["compiled"]
    assert [k for k, _ in repaired["warnings"]] == ["CacheRepairWarning"], repaired["warnings"]
    assert repaired["g"] == good["g"]
    again = _result(_start(cache))
    assert again["warnings"] == [] and again["g"] == good["g"]

"""Measurements in a fresh interpreter: cold numba compile and peak memory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from motordyn.app.bench._config import MEMORY_BATCH, OPS


def _subprocess(code, payload, env=None, timeout=1800):
    """Run ``code`` (reading ``json`` from argv[1]) in a fresh interpreter; parse its last line."""
    src = str(Path(__file__).resolve().parents[3])
    e = dict(os.environ if env is None else env)
    e["PYTHONPATH"] = src + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    r = subprocess.run([sys.executable, "-c", code, json.dumps(payload)], capture_output=True,
                       text=True, env=e, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"benchmark subprocess failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


_WARMUP_CODE = """
import json, sys, time
t0 = time.perf_counter()
from motordyn.app import bench
imp = time.perf_counter() - t0
a = json.loads(sys.argv[1])
w = bench.warmup(tuple(a["ops"]))
w["import_s"] = imp
print(json.dumps(w))
"""


def compile_times(ops=OPS, cold=True):
    """Warm-up cost in a fresh interpreter: numba compile (``cold``) or cache load.

    Parameters
    ----------
    ops : sequence of str
    cold : bool
        ``True``: with ``NUMBA_CACHE_DIR`` pointing to an empty directory, so every
        driver is compiled; ``False``: with motordyn's own numba cache (normally a load).

    Returns
    -------
    dict
        What :func:`warmup` returns, plus ``import_s`` (importing motordyn) and ``cold``.
    """
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="motordyn-numba-") as d:
        if cold:
            env["NUMBA_CACHE_DIR"] = d
        out = _subprocess(_WARMUP_CODE, {"ops": list(ops)}, env=env)
    out["cold"] = bool(cold)
    return out


_MEMORY_CODE = """
import json, resource, sys, warnings
import numpy as np
a = json.loads(sys.argv[1])
import motordyn
from motordyn.app.bench import _measure
def status_kib(key):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None
def maxrss_kib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    dyn = motordyn.load(a["source"], "ga")
B, n = a["B"], dyn.n
rng = np.random.default_rng(0)
q, v = rng.uniform(-np.pi, np.pi, (2, B, n))
S = dict(q=q, v=v, a=v, tau=v, p=v)
from motordyn.dynamics.ga.compiled.driver import PARALLEL_BATCH
for b in sorted({1, min(B, PARALLEL_BATCH)}):       # load the serial and parallel drivers first
    _measure._ga_call(a["op"], dyn, {k: x[:b] for k, x in S.items()})()
f = _measure._ga_call(a["op"], dyn, S)
reset = True
try:                                                # reset VmHWM, the peak RSS (Linux >= 4.0)
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")
except OSError:
    reset = False
rss0, hwm0, max0 = status_kib("VmRSS"), status_kib("VmHWM"), maxrss_kib()
out = f()
hwm1, max1 = status_kib("VmHWM"), maxrss_kib()
reset = reset and None not in (rss0, hwm0, hwm1) and hwm0 <= rss0 + 1024
if reset:       # VmHWM: this process's own peak, reset just before the call
    inc = hwm1 - rss0
else:           # ru_maxrss: a high-water mark that may include the parent's RSS at fork
    inc = max1 - (rss0 if rss0 is not None else max0)
res = out if isinstance(out, tuple) else (out,)
print(json.dumps(dict(op=a["op"], B=B, n=n, rss_before_kib=rss0, vmhwm_before_kib=hwm0,
                      vmhwm_after_kib=hwm1, maxrss_before_kib=max0, maxrss_after_kib=max1,
                      peak_reset=reset, increase_bytes=max(0, inc) * 1024,
                      output_bytes=int(sum(r.nbytes for r in res)),
                      input_bytes=int(q.nbytes + v.nbytes), backend=type(dyn).__name__)))
"""


def peak_memory(source, op, B=MEMORY_BATCH):
    """Peak RSS increase of one batched GA call, measured in a fresh interpreter.

    The child loads the robot, draws ``B`` states, calls ``op`` on 1 and
    ``motordyn.dynamics.ga.compiled.driver.PARALLEL_BATCH`` states (so the compiled drivers are loaded), resets its peak-RSS mark (``/proc/self/clear_refs``),
    notes its current RSS, calls ``op`` on the ``B`` states and reads the peak again.  The
    increase ``peak(after) - RSS(before)`` covers the output, every temporary and numba's
    thread pool.  The peak is ``VmHWM`` of ``/proc/self/status`` when the reset worked;
    otherwise ``getrusage(RUSAGE_SELF).ru_maxrss``, which on Linux also carries the
    parent's RSS at fork over ``exec``, so that the increase is then an upper bound.
    Both readings are returned.

    Parameters
    ----------
    source : str or Path
    op : str
    B : int

    Returns
    -------
    dict
        ``increase_bytes``, ``output_bytes``, ``input_bytes``, the raw readings (KiB:
        ``rss_before``, ``vmhwm_before/after``, ``maxrss_before/after``) and ``peak_reset``
        (whether the ``VmHWM`` reading was used).
    """
    return _subprocess(_MEMORY_CODE, {"source": str(source), "op": op, "B": int(B)})

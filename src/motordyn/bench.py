"""Benchmark of the GA backend against Pinocchio, as ratios measured in the same run.

Every number is a cost per state (GA: one batched call through the public
:class:`~motordyn.Dynamics` interface, divided by the batch size ``B``) or per call
(Pinocchio: the raw ``pin.*`` functions called in a Python loop over the same ``B``
states, divided by ``B``), measured back to back in one process, so that the
*ratio* ``ga / pin`` is meaningful on a shared, noisy machine where absolute times
are not.  Each time is the minimum over repeats (``timeit``; the repeats of the two
sides are interleaved); numba is warmed up first and the compile / cache-load time is
reported separately.

What the Pinocchio side times, per state (``model, data`` from
``pin.buildModelFromUrdf``; ``q`` in Pinocchio's configuration format, prepared
before timing; results are not copied out, which favours Pinocchio):

=======================  ==================================================================
``inverse_dynamics``     ``pin.rnea(model, data, q, v, a)``
``mass_matrix``          ``pin.crba(model, data, q)`` (upper triangle, not symmetrized)
``coriolis_matrix``      ``pin.computeCoriolisMatrix(model, data, q, v)``
``forward_dynamics``     ``pin.aba(model, data, q, v, tau)``
``hamiltonian_gradient`` ``pin.crba``; ``pin.cholesky.decompose``; ``qd = pin.cholesky.solve(p)``;
                         ``g = pin.computeGeneralizedGravity``; ``C = pin.computeCoriolisMatrix(q, qd)``;
                         ``g - C.T @ qd``  (``∂H/∂q = g - Cᵀ q̇``, ``∂H/∂p = q̇``)
=======================  ==================================================================

The same run also times ``motordyn.load(src, "pinocchio")`` (the Pinocchio backend behind
the ``Dynamics`` interface, with its conversions; up to ``iface_max_batch`` states) and,
for the record, the numpy reference recursion (``fast=False``) on one state of ``ur5``.

Example
-------
>>> from motordyn import bench
>>> result = bench.run(quick=True, out_dir="bench-out")     # doctest: +SKIP
>>> print(bench.format_report(result))                      # doctest: +SKIP
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import timeit
import warnings
from pathlib import Path

import numpy as np

__all__ = ["OPS", "FULL_ROBOTS", "QUICK_ROBOTS", "FULL_BATCHES", "QUICK_BATCHES", "GOALS",
           "run", "warmup", "compile_times", "peak_memory", "slopes", "evaluate_goals",
           "machine", "format_table", "format_report", "write_outputs", "plot"]

#: the timed terms, by their ``Dynamics`` method names
OPS = ("inverse_dynamics", "mass_matrix", "coriolis_matrix", "forward_dynamics",
       "hamiltonian_gradient")
#: numba batch driver behind each op (``motordyn.kernels.SERIAL`` / ``PARALLEL``)
KERNEL = {"inverse_dynamics": "rnea", "mass_matrix": "mass_matrix", "coriolis_matrix": "coriolis",
          "forward_dynamics": "forward", "hamiltonian_gradient": "dH", "momenta": "momenta"}
#: robots of the full run: names are robot sources, integers random revolute chains
FULL_ROBOTS = ("ur5", "panda", 2, 4, 8, 16, 32, 64)
QUICK_ROBOTS = ("ur5", 8, 16, 32, 64)
FULL_BATCHES = (1, 100, 10000)
QUICK_BATCHES = (1, 100, 1000)
#: largest batch of the quick run
QUICK_MAX_BATCH = 1000
#: chains whose sizes the scaling slopes are fitted on
FIT_RANGE = (8, 64)
#: memory measurement: batch size and chain size
MEMORY_BATCH, MEMORY_N = 10000, 64
MEMORY_OPS = ("mass_matrix", "coriolis_matrix")
GIB = 2 ** 30

#: (key, description, goal, stretch goal): every goal is "value <= goal"
GOALS = (
    ("ratio:ur5:inverse_dynamics:large", "ur5 inverse_dynamics, large batch: GA/Pin", 1.0, 0.5),
    ("ratio:ur5:mass_matrix:large", "ur5 mass_matrix, large batch: GA/Pin", 1.0, 0.5),
    ("ratio:ur5:inverse_dynamics:1", "ur5 inverse_dynamics, one state: GA/Pin", 15.0, 3.0),
    ("slope:inverse_dynamics", "GA slope of inverse_dynamics vs n", 1.2, None),
    ("slope:forward_dynamics", "GA slope of forward_dynamics vs n", 1.2, None),
    ("slope:mass_matrix", "GA slope of mass_matrix vs n", 2.2, None),
    ("memory:mass_matrix", "peak RSS increase, mass_matrix B=10000 n=64 (GiB)", 2.0, None),
    ("memory:coriolis_matrix", "peak RSS increase, coriolis_matrix B=10000 n=64 (GiB)", 2.0, None),
)

COLUMNS = ("robot", "n", "op", "B", "ga_us_per_state", "pin_us_per_call", "ratio",
           "ga1_us_per_state", "ratio1", "pin_iface_us_per_state", "ga_numpy_us_per_state",
           "rel_err", "load1")


# ---------------------------------------------------------------------------- robots & states
class _Robot:
    """One benchmarked robot: both backends and Pinocchio's raw model."""

    def __init__(self, label, source, numpy_reference=False):
        import motordyn
        self.label, self.source = label, str(source)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")       # panda's mimic finger joint
            self.ga = motordyn.load(source, "ga")
            self.pin = motordyn.load(source, "pinocchio")
            self.ga_numpy = motordyn.load(source, "ga", fast=False) if numpy_reference else None
        self.n = self.ga.n
        self.model, self.data = self.pin.model, self.pin.data
        joints = [self.model.joints[self.model.getJointId(nm)] for nm in self.ga.joint_names]
        self.iq = [j.idx_q for j in joints]                  # motordyn joint k -> Pinocchio q index
        self.iv = np.array([j.idx_v for j in joints])        # ... and v index
        self.rubz = [j.nq == 2 for j in joints]              # continuous joints: (cos, sin)

    def pin_q(self, q):
        """Configurations ``(B, n)`` → Pinocchio's ``(B, nq)`` (continuous: ``cos, sin``)."""
        out = np.zeros((len(q), self.model.nq))
        for k, (i, c) in enumerate(zip(self.iq, self.rubz)):
            if c:
                out[:, i], out[:, i + 1] = np.cos(q[:, k]), np.sin(q[:, k])
            else:
                out[:, i] = q[:, k]
        return out

    def pin_v(self, v):
        """Velocity-like ``(B, n)`` → Pinocchio's ``(B, nv)`` order."""
        out = np.zeros((len(v), self.model.nv))
        out[:, self.iv] = v
        return out


def _robot_specs(robots, tmp, seed):
    """``(label, source)`` of each entry: a robot source, or ``n`` / ``"chainN"`` for a chain."""
    from .random_urdf import write_random_urdf
    out = []
    for r in robots:
        s = str(r)
        if isinstance(r, (int, np.integer)) or (s.startswith("chain") and s[5:].isdigit()):
            n = int(r) if not isinstance(r, str) else int(s[5:])
            path = write_random_urdf(Path(tmp) / f"chain{n}.urdf", np.random.default_rng([seed, n]),
                                     n, joint_types=("revolute",), name=f"chain{n}")
            out.append((f"chain{n}", path))
        else:
            out.append((s, s))
    return out


def _states(robot, B, seed):
    """Seeded GA-format states (q, v, a, tau, p) of shape (B, n) and Pinocchio-format rows."""
    rng = np.random.default_rng([seed, robot.n, B])
    q, v, a = rng.uniform(-np.pi, np.pi, (3, B, robot.n))
    tau = rng.uniform(-10.0, 10.0, (B, robot.n))
    p = robot.ga.momenta(q, v)
    ga = dict(q=q, v=v, a=a, tau=tau, p=p)
    pq = robot.pin_q(q)
    pin_rows = dict(q=list(pq), v=list(robot.pin_v(v)), a=list(robot.pin_v(a)),
                    tau=list(robot.pin_v(tau)), p=list(robot.pin_v(p)))
    return ga, pin_rows


def _ga_call(op, dyn, S):
    """A no-argument callable evaluating ``op`` on the whole batch ``S`` through ``dyn``."""
    q, v, a, tau, p = S["q"], S["v"], S["a"], S["tau"], S["p"]
    return {
        "inverse_dynamics": lambda: dyn.inverse_dynamics(q, v, a),
        "mass_matrix": lambda: dyn.mass_matrix(q),
        "coriolis_matrix": lambda: dyn.coriolis_matrix(q, v),
        "forward_dynamics": lambda: dyn.forward_dynamics(q, v, tau),
        "hamiltonian_gradient": lambda: dyn.hamiltonian_gradient(q, p),
    }[op]


def _pin_hg(model, data, q, p):
    """Pinocchio-side ``(∂H/∂q, ∂H/∂p) = (g - Cᵀ q̇, q̇)`` with ``q̇ = M⁻¹ p`` (one state)."""
    import pinocchio as pin
    pin.crba(model, data, q)
    pin.cholesky.decompose(model, data)
    qd = pin.cholesky.solve(model, data, p)
    g = pin.computeGeneralizedGravity(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, qd)
    return g - C.T @ qd, qd


def _pin_loop(op, model, data, P):
    """A no-argument callable: the raw Pinocchio call of ``op`` in a Python loop over ``P``."""
    import pinocchio as pin
    Q, V, A, T, Pm = P["q"], P["v"], P["a"], P["tau"], P["p"]
    rnea, crba, cor, aba = pin.rnea, pin.crba, pin.computeCoriolisMatrix, pin.aba
    grav, dec, sol = pin.computeGeneralizedGravity, pin.cholesky.decompose, pin.cholesky.solve

    def inverse_dynamics():
        for q, v, a in zip(Q, V, A):
            rnea(model, data, q, v, a)

    def mass_matrix():
        for q in Q:
            crba(model, data, q)

    def coriolis_matrix():
        for q, v in zip(Q, V):
            cor(model, data, q, v)

    def forward_dynamics():
        for q, v, t in zip(Q, V, T):
            aba(model, data, q, v, t)

    def hamiltonian_gradient():
        for q, p in zip(Q, Pm):
            crba(model, data, q)
            dec(model, data)
            qd = sol(model, data, p)
            g = grav(model, data, q)
            C = cor(model, data, q, qd)
            g - C.T @ qd

    return locals()[op]


def _pin_one(op, robot, P, k=0):
    """Pinocchio's result for state ``k``, in motordyn's joint order (for the agreement check)."""
    import pinocchio as pin
    m, d, iv = robot.model, robot.data, robot.iv
    q, v, a, t, p = (P[x][k] for x in ("q", "v", "a", "tau", "p"))
    if op == "inverse_dynamics":
        return pin.rnea(m, d, q, v, a).copy()[iv]
    if op == "mass_matrix":
        M = pin.crba(m, d, q).copy()
        return (np.triu(M) + np.triu(M, 1).T)[np.ix_(iv, iv)]
    if op == "coriolis_matrix":
        return pin.computeCoriolisMatrix(m, d, q, v).copy()[np.ix_(iv, iv)]
    if op == "forward_dynamics":
        return pin.aba(m, d, q, v, t).copy()[iv]
    dq, qd = _pin_hg(m, d, q, p)
    return np.concatenate([dq[iv], qd[iv]])


def _rel_err(op, robot, S, P):
    """``max |ga - pin| / max(1, max |pin|)`` at the first state."""
    one = {k: x[:1] for k, x in S.items()}
    ga = _ga_call(op, robot.ga, one)()
    ga = np.concatenate([ga[0][0], ga[1][0]]) if op == "hamiltonian_gradient" else ga[0]
    ref = _pin_one(op, robot, P)
    return float(np.abs(ga - ref).max() / max(1.0, np.abs(ref).max()))


# ---------------------------------------------------------------------------- timing
def _calibrate(fn, min_time):
    """Calls of ``fn`` per repeat so that one repeat lasts at least ``min_time``.

    The first call is a warm-up and is not counted.
    """
    t = timeit.timeit(fn, number=1)                   # warm-up (and a first estimate)
    number = 1
    if t < min_time:
        number = max(1, int(math.ceil(min_time / max(t, 1e-7))))
        t = timeit.timeit(fn, number=number)
        while t < min_time:
            number *= 2
            t = timeit.timeit(fn, number=number)
    return number


def _best(fns, min_time, repeat):
    """Seconds per call of each of ``fns``: the min over ``repeat`` repeats.

    The repeats of the callables are interleaved (``a b a b ...``), so that a change of
    the machine's load hits both sides of a ratio alike.
    """
    numbers = [_calibrate(f, min_time) for f in fns]
    best = [math.inf] * len(fns)
    for _ in range(repeat):
        for k, (f, number) in enumerate(zip(fns, numbers)):
            best[k] = min(best[k], timeit.timeit(f, number=number) / number)
    return best


def _threads():
    """numba's thread count and the batch size from which the GA uses its parallel drivers."""
    if importlib.util.find_spec("numba") is None:
        return 1, math.inf
    import numba

    from .fast import PARALLEL_BATCH
    return numba.get_num_threads(), PARALLEL_BATCH


def _one_thread(fn):
    """``fn`` run with numba limited to one thread (the per-core cost of the parallel drivers)."""
    import numba

    def call():
        n = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            fn()
        finally:
            numba.set_num_threads(n)
    return call


def _load1():
    """The 1-minute load average (``None`` where the OS has none)."""
    return round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None


def _parallel_active():
    """Whether numba's threading layer has been started (a ``parallel=True`` driver ran)."""
    try:
        import numba
        return numba.threading_layer()
    except (ImportError, ValueError):
        return None


def warmup(ops=OPS, source="planar_2dof"):
    """Compile or load from cache every numba driver the benchmark uses, and time it.

    Each op is called once with one state (the serial driver) and once with
    ``motordyn.fast.PARALLEL_BATCH`` states (the ``prange`` driver).  The first call of
    a driver in a process compiles it or loads it from numba's cache: its wall time is
    that cost (a later call of the same size costs microseconds).

    Parameters
    ----------
    ops : sequence of str
    source : str
        Robot to warm up on (the compiled code does not depend on the robot).

    Returns
    -------
    dict
        ``{"numba": bool, "total_s": float, "ops": {op: {"serial_s", "parallel_s",
        "cache_hits", "cache_misses"}}, "threading_layer": str or None,
        "parallel_batch": int, "threads": int}``; the threading layer is ``None`` when no
        parallel driver actually started threads.
    """
    import motordyn
    t0 = time.perf_counter()
    dyn = motordyn.load(source, "ga")
    out = {"numba": type(dyn).__name__ == "FastGADynamics", "ops": {}}
    if not out["numba"]:
        out.update(total_s=time.perf_counter() - t0, threading_layer=None)
        return out
    from . import kernels as K
    from .fast import PARALLEL_BATCH
    per = {}
    for op in ("momenta",) + tuple(ops):
        row = {}
        for key, B in (("serial_s", 1), ("parallel_s", PARALLEL_BATCH)):
            rng = np.random.default_rng(0)
            q, v = rng.uniform(-1, 1, (2, B, dyn.n))
            S = dict(q=q, v=v, a=v, tau=v, p=v)
            t = time.perf_counter()
            if op == "momenta":
                dyn.momenta(q, v)
            else:
                _ga_call(op, dyn, S)()
            row[key] = time.perf_counter() - t
        name = KERNEL[op]
        hits = sum(K.SERIAL[name].stats.cache_hits.values()) + sum(K.PARALLEL[name].stats.cache_hits.values())
        miss = (sum(K.SERIAL[name].stats.cache_misses.values())
                + sum(K.PARALLEL[name].stats.cache_misses.values()))
        row.update(cache_hits=hits, cache_misses=miss)
        per[op] = row
    import numba
    out.update(ops=per, total_s=time.perf_counter() - t0, threading_layer=_parallel_active(),
               parallel_batch=PARALLEL_BATCH, threads=numba.get_num_threads())
    return out


def _subprocess(code, payload, env=None, timeout=1800):
    """Run ``code`` (reading ``json`` from argv[1]) in a fresh interpreter; parse its last line."""
    src = str(Path(__file__).resolve().parents[1])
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
from motordyn import bench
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
from motordyn import bench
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
from motordyn.fast import PARALLEL_BATCH
for b in sorted({1, min(B, PARALLEL_BATCH)}):       # load the serial and parallel drivers first
    bench._ga_call(a["op"], dyn, {k: x[:b] for k, x in S.items()})()
f = bench._ga_call(a["op"], dyn, S)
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
    ``motordyn.fast.PARALLEL_BATCH`` states (so the compiled drivers are loaded), resets its peak-RSS mark (``/proc/self/clear_refs``),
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


# ---------------------------------------------------------------------------- analysis
def _fit_batch(rows):
    """The batch size the slopes are fitted on: the largest measured ≥ 100, else the largest."""
    Bs = sorted({r["B"] for r in rows})
    big = [b for b in Bs if b >= 100]
    return (big or Bs or [None])[-1]


def slopes(rows, fit_range=FIT_RANGE, B=None):
    """Log-log slopes of cost per state vs ``n`` over the random chains.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run`.
    fit_range : (int, int)
        Chains with ``fit_range[0] <= n <= fit_range[1]`` enter the fit.
    B : int, optional
        Batch size to fit on (default: the chains' largest measured batch ≥ 100).

    Returns
    -------
    dict
        ``{"B": int, "n": [...], "ops": {op: {"ga": slope, "pin": slope}}}``; a slope is
        ``None`` with fewer than two chain sizes.
    """
    B = _fit_batch([r for r in rows if r["robot"].startswith("chain")]) if B is None else B
    out = {"B": B, "n": [], "ops": {}}
    for op in dict.fromkeys(r["op"] for r in rows):
        sel = sorted((r for r in rows if r["op"] == op and r["B"] == B and r["robot"].startswith("chain")
                      and fit_range[0] <= r["n"] <= fit_range[1]), key=lambda r: r["n"])
        out["n"] = [r["n"] for r in sel] or out["n"]
        res = {}
        for side, key in (("ga", "ga_us_per_state"), ("pin", "pin_us_per_call")):
            if len(sel) < 2:
                res[side] = None
                continue
            x = np.log([r["n"] for r in sel])
            y = np.log([r[key] for r in sel])
            res[side] = float(np.polyfit(x, y, 1)[0])
        out["ops"][op] = res
    return out


def _ratio_at(rows, robot, op, B):
    for r in rows:
        if r["robot"] == robot and r["op"] == op and r["B"] == B:
            return r["ratio"]
    return None


def evaluate_goals(result):
    """Check the issue's goals against a result of :func:`run`.

    Parameters
    ----------
    result : dict

    Returns
    -------
    list of dict
        One per entry of :data:`GOALS`: ``key``, ``description``, ``value``, ``goal``,
        ``stretch``, ``status`` (``"PASS (stretch)"``, ``"PASS"``, ``"FAIL"`` or ``"n/a"``
        when not measured; the large-batch goals need ``B = 10000``, the quick run's
        largest batch is only noted) and ``note``.
    """
    rows = result["rows"]
    ur5_B = sorted({r["B"] for r in rows if r["robot"] == "ur5"})
    out = []
    for key, desc, goal, stretch in GOALS:
        kind, *rest = key.split(":")
        value, note = None, ""
        if kind == "ratio" and ur5_B:
            robot, op, which = rest
            B = ur5_B[-1] if which == "large" else int(which)
            value = _ratio_at(rows, robot, op, B)
            note = f"B={B}"
            if which == "large" and B < FULL_BATCHES[-1]:     # not the batch the goal is stated at
                note = (f"goal is stated at B={FULL_BATCHES[-1]}; measured at B={B} only"
                        + (f": {value:.3f}" if value is not None else ""))
                value = None
        elif kind == "slope":
            s = result.get("slopes", {})
            value = s.get("ops", {}).get(rest[0], {}).get("ga")
            if value is not None:
                pin_s = s["ops"][rest[0]]["pin"]
                note = f"B={s['B']}, n={s['n']}; Pinocchio {pin_s:.2f}"
        elif kind == "memory":
            m = (result.get("memory") or {}).get(rest[0])
            if m:
                value = m["increase_bytes"] / GIB
                note = (f"B={m['B']}, n={m['n']}; output {m['output_bytes'] / GIB:.3f} GiB"
                        + ("" if m.get("peak_reset") else "; upper bound (peak not reset)"))
        if value is None:
            status = "n/a"
        elif stretch is not None and value <= stretch:
            status = "PASS (stretch)"
        else:
            status = "PASS" if value <= goal else "FAIL"
        out.append(dict(key=key, description=desc, value=value, goal=goal, stretch=stretch,
                        status=status, note=note))
    return out


def machine():
    """The machine and library versions, for the record.

    Returns
    -------
    dict
    """
    import pinocchio as pin
    info = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "cpu_count": os.cpu_count(),
            "numpy": np.__version__, "pinocchio": pin.__version__}
    if hasattr(os, "sched_getaffinity"):
        info["cpus_available"] = len(os.sched_getaffinity(0))
    try:
        with open("/proc/cpuinfo") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        if names:
            info["cpu_model"] = names[0]
    except OSError:
        pass
    if importlib.util.find_spec("numba") is not None:
        import numba
        info.update(numba=numba.__version__, numba_threads=numba.config.NUMBA_NUM_THREADS,
                    numba_threading_layer_config=numba.config.THREADING_LAYER)
    else:
        info["numba"] = None
    if importlib.util.find_spec("threadpoolctl") is not None:
        import threadpoolctl
        info["threadpoolctl"] = [{k: d.get(k) for k in ("internal_api", "num_threads", "version")}
                                 for d in threadpoolctl.threadpool_info()]
    else:
        info["threadpoolctl"] = "not installed"
    if hasattr(os, "getloadavg"):
        info["loadavg"] = [round(x, 2) for x in os.getloadavg()]
    return info


# ---------------------------------------------------------------------------- run
def run(robots=None, batches=None, ops=OPS, quick=False, out_dir=None, *, seed=0, repeat=None,
        min_time=None, iface_max_batch=100, numpy_reference=("ur5",), memory=None,
        cold_compile=None, progress=None):
    """Time the GA backend against Pinocchio; return rows of per-state costs and ratios.

    Parameters
    ----------
    robots : sequence of (str or int), optional
        Robot sources (``"ur5"``, ``"panda"``, bundled names, URDF paths) and random
        revolute chains, given as their joint count ``n`` or ``"chainN"`` (written by
        :func:`motordyn.random_urdf.write_random_urdf` to a temporary directory, seeded).
        Default :data:`FULL_ROBOTS`, or :data:`QUICK_ROBOTS` when ``quick``.
    batches : sequence of int, optional
        Batch sizes ``B``.  Default :data:`FULL_BATCHES`, or :data:`QUICK_BATCHES` when
        ``quick`` (which also caps every batch at ``QUICK_MAX_BATCH`` = 1000).
    ops : sequence of str
        Subset of :data:`OPS`.
    quick : bool
        Fewer robots, smaller batches, fewer and shorter repeats, no memory and no cold
        compile measurement.
    out_dir : str or Path, optional
        If given, write the markdown report, CSV, JSON and PNG plot there
        (:func:`write_outputs`).
    seed : int
        Seed of the random chains and states.
    repeat : int, optional
        ``timeit.repeat`` repeats (min taken); default 5, or 3 when ``quick``.
    min_time : float, optional
        Each repeat runs the call enough times to last at least this long (s); default
        0.2, or 0.01 when ``quick``.
    iface_max_batch : int
        The Pinocchio backend behind the ``Dynamics`` interface (a Python loop with
        conversions) is timed for ``B <= iface_max_batch`` only.
    numpy_reference : sequence of str
        Robots whose numpy reference recursion (``fast=False``) is timed at ``B = 1``.
    memory : bool, optional
        Measure the peak RSS increase of ``mass_matrix`` and ``coriolis_matrix`` on
        10,000 states of a 64-joint chain, each in a fresh interpreter (:func:`peak_memory`).
        Default: ``not quick``.
    cold_compile : bool, optional
        Also measure the numba compile time in a fresh interpreter with an empty cache
        (:func:`compile_times`; a minute or more).  Default: ``not quick``.
    progress : callable, optional
        Called with a message string as each robot is done (e.g. ``print``).

    Returns
    -------
    dict
        ``rows``: list of dict with keys ``robot, n, op, B, ga_us_per_state,
        pin_us_per_call, ratio`` (``= ga_us_per_state / pin_us_per_call``),
        ``ga1_us_per_state`` and ``ratio1`` (the GA with numba limited to one thread, for
        batches that use the parallel drivers: the per-core comparison),
        ``pin_iface_us_per_state`` and ``ga_numpy_us_per_state`` (``None`` where not
        timed), ``rel_err`` (GA vs raw Pinocchio at the first state) and ``load1`` (the
        machine's 1-minute load average after the measurement);
        ``slopes`` (:func:`slopes`); ``memory`` (``{op: dict}`` of :func:`peak_memory`, or
        ``None``); ``warmup`` (:func:`warmup` in this process), ``compile``
        (:func:`compile_times` cold, or ``None``); ``goals`` (:func:`evaluate_goals`);
        ``machine`` (:func:`machine`); ``config``; ``elapsed_s``; ``files`` (written paths).
    """
    t_start = time.perf_counter()
    ops = tuple(ops)
    bad = [op for op in ops if op not in OPS]
    if bad:
        raise ValueError(f"ops: unknown {bad}; expected a subset of {OPS}")
    robots = tuple(robots) if robots is not None else (QUICK_ROBOTS if quick else FULL_ROBOTS)
    batches = tuple(batches) if batches is not None else (QUICK_BATCHES if quick else FULL_BATCHES)
    if quick:
        batches = tuple(dict.fromkeys(min(int(b), QUICK_MAX_BATCH) for b in batches))
    if not batches or min(batches) < 1:
        raise ValueError(f"batches: expected positive batch sizes, got {batches}")
    repeat = repeat or (3 if quick else 5)
    min_time = min_time if min_time is not None else (0.01 if quick else 0.2)
    memory = (not quick) if memory is None else memory
    cold_compile = (not quick) if cold_compile is None else cold_compile
    say = progress or (lambda msg: None)

    info = machine()
    warm = warmup(ops)
    threads, parallel_batch = _threads()
    say(f"warm-up {warm['total_s']:.2f} s (numba: {warm['numba']})")
    rows, mem = [], None
    Bmax = max(batches)
    with tempfile.TemporaryDirectory(prefix="motordyn-bench-") as tmp:
        for label, source in _robot_specs(robots, tmp, seed):
            t_robot = time.perf_counter()
            robot = _Robot(label, source, numpy_reference=label in numpy_reference)
            S_all, P_all = _states(robot, Bmax, seed)
            for op in ops:
                err = _rel_err(op, robot, S_all, P_all)
                for B in sorted(batches):
                    S = {k: x[:B] for k, x in S_all.items()}
                    P = {k: x[:B] for k, x in P_all.items()}
                    fns = [_ga_call(op, robot.ga, S), _pin_loop(op, robot.model, robot.data, P)]
                    one = threads > 1 and B >= parallel_batch
                    if one:
                        fns.append(_one_thread(fns[0]))
                    if B <= iface_max_batch:
                        fns.append(_ga_call(op, robot.pin, S))
                    ga, pn, *extra = (t / B for t in _best(fns, min_time, repeat))
                    ga1 = extra.pop(0) if one else None
                    iface = extra[0] if extra else None
                    ref = None
                    if robot.ga_numpy is not None and B == 1:
                        ref = _best([_ga_call(op, robot.ga_numpy, S)], min_time, repeat)[0] / B
                    rows.append(dict(robot=label, n=robot.n, op=op, B=B, ga_us_per_state=ga * 1e6,
                                     pin_us_per_call=pn * 1e6, ratio=ga / pn,
                                     ga1_us_per_state=None if ga1 is None else ga1 * 1e6,
                                     ratio1=None if ga1 is None else ga1 / pn,
                                     pin_iface_us_per_state=None if iface is None else iface * 1e6,
                                     ga_numpy_us_per_state=None if ref is None else ref * 1e6,
                                     rel_err=err, load1=_load1()))
            say(f"{label} (n={robot.n}) {time.perf_counter() - t_robot:.1f} s")
            del S_all, P_all, robot
        if memory:
            path = _robot_specs((MEMORY_N,), tmp, seed)[0][1]
            mem = {}
            for op in MEMORY_OPS:
                mem[op] = peak_memory(path, op, MEMORY_BATCH)
                say(f"memory {op}: {mem[op]['increase_bytes'] / GIB:.3f} GiB")
    comp = None
    if cold_compile:
        comp = compile_times(ops, cold=True)
        say(f"cold compile {comp['total_s']:.1f} s")
    info["loadavg_end"] = machine().get("loadavg")
    result = dict(rows=rows, slopes=slopes(rows), memory=mem, warmup=warm, compile=comp,
                  machine=info, config=dict(robots=[str(r) for r in robots], batches=list(batches),
                                            ops=list(ops), quick=quick, seed=seed, repeat=repeat,
                                            min_time=min_time, iface_max_batch=iface_max_batch),
                  files=[])
    result["goals"] = evaluate_goals(result)
    result["elapsed_s"] = time.perf_counter() - t_start
    if out_dir is not None:
        result["files"] = write_outputs(result, out_dir)
    return result


# ---------------------------------------------------------------------------- output
def _f(x, fmt="{:.3g}"):
    return "–" if x is None else fmt.format(x)


def format_table(rows):
    """Markdown table of the rows (µs per state / per call; ratio = GA / Pinocchio).

    Parameters
    ----------
    rows : list of dict
        ``run(...)["rows"]``.

    Returns
    -------
    str
    """
    head = ("robot", "n", "op", "B", "GA µs/state", "Pin µs/call", "ratio GA/Pin",
            "GA 1-thread µs/state", "ratio 1-thread", "Pin iface µs/state", "GA numpy µs/state",
            "rel err", "load")
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        lines.append("| " + " | ".join([
            r["robot"], str(r["n"]), r["op"], str(r["B"]), _f(r["ga_us_per_state"]),
            _f(r["pin_us_per_call"]), _f(r["ratio"], "{:.2f}"), _f(r.get("ga1_us_per_state")),
            _f(r.get("ratio1"), "{:.2f}"), _f(r["pin_iface_us_per_state"]),
            _f(r["ga_numpy_us_per_state"]), _f(r["rel_err"], "{:.0e}"),
            _f(r.get("load1"), "{:.2f}")]) + " |")
    return "\n".join(lines)


def _ratio_pivot(rows):
    """Compact table: one line per robot and op, one ratio column per batch size.

    Batches that ran the parallel drivers get a second column, the GA on one thread.
    """
    Bs = sorted({r["B"] for r in rows})
    cols = []
    for b in Bs:
        cols.append((f"B={b}", b, "ratio"))
        if any(r["B"] == b and r.get("ratio1") is not None for r in rows):
            cols.append((f"B={b}, 1 thread", b, "ratio1"))
    keys = list(dict.fromkeys((r["robot"], r["n"], r["op"]) for r in rows))
    by = {(r["robot"], r["op"], r["B"]): r for r in rows}
    lines = ["| robot | n | op | " + " | ".join(c[0] for c in cols) + " |",
             "|---|---|---|" + "|".join("---" for _ in cols) + "|"]
    for robot, n, op in keys:
        vals = [by.get((robot, op, b), {}).get(key) for _, b, key in cols]
        lines.append(f"| {robot} | {n} | {op} | " + " | ".join(_f(v, "{:.2f}") for v in vals) + " |")
    return "\n".join(lines)


def _parallel_note(result):
    """Whether the GA ``prange`` drivers really ran on several threads in this run."""
    w = result.get("warmup") or {}
    if not w.get("numba"):
        return "GA backend: numpy reference recursion (numba not installed)."
    layer, pb = w.get("threading_layer"), w.get("parallel_batch")
    if layer:
        return (f"GA backend: numba kernels; batches B ≥ {pb} (`motordyn.fast.PARALLEL_BATCH`) ran "
                f"on numba's `{layer}` threading layer with {w.get('threads')} threads, smaller ones serial.")
    return (f"GA backend: numba kernels; **the B ≥ {pb} (`parallel=True`) drivers ran single-threaded** "
            "(numba's threading layer was never started in this run).")


def _load_note(result):
    """The highest load average seen during the run, against the number of CPUs."""
    loads = [r["load1"] for r in result["rows"] if r.get("load1") is not None]
    if not loads:
        return ""
    cpus = result.get("machine", {}).get("cpu_count")
    note = f"1-minute load average during the run: {min(loads):.2f} to {max(loads):.2f} ({cpus} CPUs)."
    if cpus and max(loads) > cpus:
        note += (" **The machine was oversubscribed at times**: other processes competed for the "
                 "cores, which slows the multi-threaded GA drivers most (see `load1` in the CSV).")
    return note


def format_report(result):
    """The whole result as markdown: ratios, full table, slopes, memory, warm-up, goals, machine.

    Parameters
    ----------
    result : dict
        From :func:`run`.

    Returns
    -------
    str
    """
    rows = result["rows"]
    out = ["# motordyn benchmark: GA backend vs Pinocchio", "",
           "Ratios GA/Pinocchio (< 1: GA faster): GA per state through the `Dynamics` interface "
           "vs Pinocchio's raw call in a Python loop, same run, min over repeats.  \"1 thread\": "
           "the GA with numba limited to one thread (Pinocchio's loop is single-threaded).", "",
           _parallel_note(result) + " " + _load_note(result), "", _ratio_pivot(rows), "", "## All timings", "", format_table(rows), ""]
    s = result.get("slopes")
    if s and s["ops"] and s["n"]:
        out += [f"## Scaling: log-log slope of cost per state vs n (chains n = {s['n']}, B = {s['B']})",
                "", "| op | GA slope | Pinocchio slope |", "|---|---|---|"]
        out += [f"| {op} | {_f(v['ga'], '{:.2f}')} | {_f(v['pin'], '{:.2f}')} |" for op, v in s["ops"].items()]
        out.append("")
    m = result.get("memory")
    if m:
        out += ["## Memory: peak RSS increase of one batched GA call (fresh interpreter)", "",
                "| op | B | n | increase GiB | output GiB | peak reset |", "|---|---|---|---|---|---|"]
        out += [f"| {op} | {d['B']} | {d['n']} | {d['increase_bytes'] / GIB:.3f} | "
                f"{d['output_bytes'] / GIB:.3f} | {d['peak_reset']} |" for op, d in m.items()]
        out.append("")
    out += ["## Warm-up (numba), seconds", ""]
    for title, w in (("first calls in this process (cache load if the numba cache is warm)",
                      result.get("warmup")), ("cold compile, fresh interpreter, empty cache",
                                              result.get("compile"))):
        if not w:
            continue
        out.append(f"{title}: total {w['total_s']:.2f} s"
                   + (f" (import {w['import_s']:.2f} s)" if "import_s" in w else "")
                   + f"; parallel threading layer started: {w.get('threading_layer')}")
        if w.get("ops"):
            out += ["", f"| driver | serial (B=1) s | parallel (B={w.get('parallel_batch')}) s | "
                    "cache hits | cache misses |",
                    "|---|---|---|---|---|"]
            out += [f"| {op} | {d['serial_s']:.3f} | {d['parallel_s']:.3f} | {d['cache_hits']} | "
                    f"{d['cache_misses']} |" for op, d in w["ops"].items()]
        out.append("")
    g = result.get("goals") or evaluate_goals(result)
    out += ["## Goals", "", "| goal | value | target (stretch) | status | note |", "|---|---|---|---|---|"]
    out += [f"| {x['description']} | {_f(x['value'], '{:.3f}')} | ≤ {x['goal']:g}"
            + (f" (≤ {x['stretch']:g})" if x["stretch"] is not None else "")
            + f" | {x['status']} | {x['note']} |" for x in g]
    mi = result.get("machine", {})
    out += ["", "## Machine", "", "; ".join(f"{k}: {v}" for k, v in mi.items()), "",
            f"elapsed {result.get('elapsed_s', 0.0):.1f} s; config {result.get('config')}"]
    return "\n".join(out)


def plot(result, path):
    """Log-log plot of cost per state vs ``n`` over the chains, GA vs Pinocchio.

    One panel per op; lines for the smallest and the largest measured batch.

    Parameters
    ----------
    result : dict
    path : str or Path
        PNG file to write.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter
    rows = [r for r in result["rows"] if r["robot"].startswith("chain")]
    ops = list(dict.fromkeys(r["op"] for r in rows))
    Bs = sorted({r["B"] for r in rows})
    Bs = [Bs[0], Bs[-1]] if len(Bs) > 1 else Bs
    cols = min(3, max(1, len(ops)))
    nrows = max(1, math.ceil(len(ops) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.4 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    for k, op in enumerate(ops):
        ax = fig.add_subplot(nrows, cols, k + 1)
        for B, style in zip(Bs, ("--", "-")):
            sel = sorted((r for r in rows if r["op"] == op and r["B"] == B), key=lambda r: r["n"])
            n = [r["n"] for r in sel]
            ax.loglog(n, [r["ga_us_per_state"] for r in sel], "o" + style, color="C0", label=f"GA B={B}")
            ax.loglog(n, [r["pin_us_per_call"] for r in sel], "s" + style, color="C1",
                      label=f"Pinocchio B={B}")
        ns = sorted({r["n"] for r in rows})
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(op)
        ax.set_xlabel("joints n")
        ax.set_ylabel("µs per state")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("cost per state vs n (random revolute chains), GA vs Pinocchio raw calls")
    fig.savefig(path, dpi=110)


def write_outputs(result, out_dir):
    """Write ``bench[_quick].{md,csv,json,png}`` to ``out_dir``; return the paths.

    Parameters
    ----------
    result : dict
    out_dir : str or Path

    Returns
    -------
    list of str
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_quick" if result.get("config", {}).get("quick") else "bench"
    md, cs, js, png = (out / f"{stem}.{ext}" for ext in ("md", "csv", "json", "png"))
    files = [str(p) for p in (md, cs, js, png)]
    result["files"] = files
    md.write_text(format_report(result) + "\n")
    with open(cs, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in result["rows"]:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in COLUMNS})
    js.write_text(to_json(result) + "\n")
    if any(r["robot"].startswith("chain") for r in result["rows"]):
        plot(result, png)
    else:
        files.remove(str(png))
    return files


def to_json(result):
    """The result as JSON text (non-finite numbers as ``null``)."""
    def clean(x):
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if isinstance(x, (float, np.floating)):
            return float(x) if math.isfinite(x) else None
        if isinstance(x, np.integer):
            return int(x)
        return x
    return json.dumps(clean(result), indent=1, ensure_ascii=False)

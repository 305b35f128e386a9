"""The GA kernels against Pinocchio's own batch API and its per-call loop (issue 12), one run.

``python benchmarks/bench_batch_api.py [--robots ur5 panda solo12 talos] [--repeat 7] [--rss]
[--asm] [--out docs/bench/batch_api.md]``

Per robot, at B = 10⁴ (µs per state, best of ``--repeat``; the GA and Pinocchio calls of one
row alternate, so a change of load hits both sides of a ratio alike):

- ``τ``: ``motordyn.load(robot).inverse_dynamics`` against ``pin.rneaInParallel(threads,
  pin.ModelPool, q, v, a, τ_out)`` (batches column-major, nq × B; the pool and the arrays are
  :class:`motordyn.app.bench._batch_api.PinBatch`, the anchor of ``motordyn bench``) at the same thread count,
  1 and 2 threads (``numba.set_num_threads``), and against the ``pin.rnea`` Python loop;
- forward dynamics: ``forward_dynamics`` against ``pin.abaInParallel`` likewise;
- ``M`` and the Coriolis matrix: Pinocchio has no batch function; the anchor is the
  ``pin.crba`` / ``pin.computeCoriolisMatrix`` Python loop (one thread);
- one state: the public GA call against the raw Pinocchio call (``timeit``).

``--rss``: peak RSS of ``τ``, ``M`` and ``C`` on 10⁶ states of ur5, each in a fresh
interpreter (``VmHWM`` of ``/proc/self/status``, and ``ru_maxrss``).  ``--asm``: counts the
packed (``ymm``/``zmm``) and scalar double-precision instructions in the assembly of the
batch-SIMD drivers (:mod:`motordyn.dynamics.ga.compiled.kernels_simd`) against the per-state ``forward``
driver, the evidence that the blocks vectorize across states.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
import timeit
import warnings
from pathlib import Path

import numpy as np

try:
    import motordyn
except ImportError:                                          # a checkout, not installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import motordyn
import numba
import pinocchio as pin

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app.bench._batch_api import PinBatch, has_batch_api

B = 10_000


def _best(fns, repeat):
    """Best wall time of each of ``fns`` over ``repeat`` interleaved rounds, µs per state."""
    for f in fns:
        f()
    best = [np.inf] * len(fns)
    for _ in range(repeat):
        for k, f in enumerate(fns):
            t = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t)
    return [b / B * 1e6 for b in best]


def batch_rows(name, repeat):
    """The B = 10⁴ ratios of one robot: a dict of µs per state and ratios."""
    ga, pr = motordyn.load(name), motordyn.load(name, "pinocchio")
    q = ga.random_configuration(0, B)
    v, a = np.random.default_rng(1).uniform(-1, 1, (2, B, ga.nv))
    tau = ga.inverse_dynamics(q, v, a)
    qp, vp, ap, tp = pr._qs(q), pr._vs(v), pr._vs(a), pr._vs(tau)
    m, d = pr.model, pr.model.createData()
    batch = PinBatch(m, qp, vp, ap, tp)                      # pool of 2, column-major (nq, B) / (nv, B)

    def loop(fn, *xs):
        def run():
            for args in zip(*xs):
                fn(m, d, *args)
        return run

    r = {}
    loops = [loop(pin.rnea, qp, vp, ap), loop(pin.crba, qp), loop(pin.computeCoriolisMatrix, qp, vp)]
    for th in (1, 2):
        numba.set_num_threads(th)
        fd_ok = has_batch_api("forward_dynamics", bool(ga.model.mimic_names))   # not for a mimic robot
        fns = [batch.call("inverse_dynamics", th), lambda: ga.inverse_dynamics(q, v, a),
               lambda: ga.mass_matrix(q), lambda: ga.coriolis_matrix(q, v)]
        if fd_ok:
            fns += [batch.call("forward_dynamics", th), lambda: ga.forward_dynamics(q, v, tau)]
        res = _best(fns + (loops if th == 1 else []), repeat)    # the loops interleaved with the 1-thread GA
        r[f"tau_api{th}"], r[f"tau_ga{th}"], r[f"M_ga{th}"], r[f"C_ga{th}"] = res[:4]
        if fd_ok:
            r[f"fd_api{th}"], r[f"fd_ga{th}"] = res[4:6]
        if th == 1:
            r["tau_loop"], r["M_loop"], r["C_loop"] = res[-3:]
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return r


def one_state(name):
    """µs per call of one state: the public GA method and the raw Pinocchio call."""
    ga, pr = motordyn.load(name), motordyn.load(name, "pinocchio")
    q = ga.random_configuration(0)
    v, a = np.random.default_rng(1).uniform(-1, 1, (2, ga.nv))
    qp, vp, ap = pr._qs(q[None])[0], pr._vs(v[None])[0], pr._vs(a[None])[0]
    m, d = pr.model, pr.model.createData()
    cases = {"tau": (lambda: ga.inverse_dynamics(q, v, a), lambda: pin.rnea(m, d, qp, vp, ap)),
             "M": (lambda: ga.mass_matrix(q), lambda: pin.crba(m, d, qp))}
    if not ga.model.mimic_names:
        cases["fd"] = (lambda: ga.forward_dynamics(q, v, a), lambda: pin.aba(m, d, qp, vp, ap))
    out = {}
    for op, (g, p) in cases.items():
        g()
        tg, tp = np.inf, np.inf
        for _ in range(7):                                   # interleaved
            tg = min(tg, timeit.timeit(g, number=2000) / 2000 * 1e6)
            tp = min(tp, timeit.timeit(p, number=2000) / 2000 * 1e6)
        out[op] = (tg, tp)
    return out


_RSS = """
import resource, sys, numpy as np, warnings
warnings.simplefilter("ignore")
import motordyn
op, n = sys.argv[1], int(sys.argv[2])
ga = motordyn.load("ur5")
q = ga.random_configuration(0, n)
v = np.random.default_rng(1).uniform(-1, 1, (n, ga.nv))
ga.inverse_dynamics(q[:64], v[:64], v[:64]); ga.mass_matrix(q[:64]); ga.coriolis_matrix(q[:64], v[:64])
hwm = lambda: int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM")).split()[1]) * 1024
before = hwm()
r = {"tau": lambda: ga.inverse_dynamics(q, v, v), "M": lambda: ga.mass_matrix(q),
     "C": lambda: ga.coriolis_matrix(q, v)}[op]()
print(before, hwm(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, r.nbytes)
"""


def peak_rss(op, n=1_000_000):
    """Peak RSS (bytes) of one GA call on ``n`` states of ur5 in a fresh interpreter."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(motordyn.__file__).parents[1]),
                                                       os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", _RSS, op, str(n)], capture_output=True, text=True, env=env,
                       check=True)
    before, peak, maxrss, out = map(int, r.stdout.split())
    return dict(before=before, peak=peak, ru_maxrss=maxrss, output=out)


def asm_counts():
    """Double-precision arithmetic instructions in the block drivers' assembly, by width.

    The drivers are compiled afresh and serial (``prange`` as ``range``: numba shows no assembly
    of cached code, and the parallel one's loop body is a separate function); counted are
    the lines of ``vadd/vsub/vmul/vfmadd…`` with ``pd`` (packed, by register: ``zmm`` 8
    doubles, ``ymm`` 4, ``xmm`` 2) and ``sd`` (one double).
    """
    from numba import njit
    from motordyn.dynamics.ga.compiled.driver import _DRIVERS
    from motordyn.dynamics.ga.compiled.kernels_simd import BLOCK_JIT
    ga = motordyn.load("ur5")
    x = ga._inputs(q=ga.random_configuration(0, 2), v=np.zeros((2, ga.nv)), a=np.zeros((2, ga.nv)))[0]
    n, ops = ga.nv, re.compile(r"^\s*v(?:add|sub|mul|fn?madd\d*|fn?msub\d*)(pd|sd)\s+(.*)$")
    args = {"rnea": (x[0], ga._motors(x[0]), x[1], x[2], ga._pk, np.empty((2, n))),
            "mass_matrix": (x[0], ga._motors(x[0]), ga._pk, np.empty((2, n, n)), False),
            "coriolis": (x[0], ga._motors(x[0]), x[1], ga._pk, np.empty((2, n, n))),
            "forward": (x[0], ga._motors(x[0]), x[1], x[2], ga._pk, np.empty((2, n)), np.empty((2, 2)))}
    out = {}
    for name, a in args.items():
        fresh = njit(**BLOCK_JIT)(_DRIVERS[name][2].py_func)        # the block driver, compiled serial
        fresh(*a)
        c = dict.fromkeys(("zmm", "ymm", "xmm", "sd"), 0)
        for line in fresh.inspect_asm(fresh.signatures[0]).splitlines():
            m = ops.match(line)
            if m:
                c["sd" if m[1] == "sd" else next((r for r in ("zmm", "ymm") if r in m[2]), "xmm")] += 1
        out[name] = c
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", default=["ur5", "panda", "solo12", "talos"])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--rss", action="store_true")
    ap.add_argument("--asm", action="store_true")
    ap.add_argument("--out", help="also write the markdown report to this file (e.g. docs/bench/batch_api.md)")
    args = ap.parse_args(argv)
    lines = []

    def emit(text):
        print(text)
        lines.append(text)

    warnings.simplefilter("ignore")
    emit(f"{os.cpu_count()} CPUs, numba {numba.__version__} (threading layer after the first "
          f"parallel call), pinocchio {pin.__version__}; load average at start {os.getloadavg()}")
    emit("\n| robot | τ loop | τ API 1T | τ GA 1T | ratio 1T | τ API 2T | τ GA 2T | ratio 2T | "
          "M loop | M GA 1T | ratio | M GA 2T | C loop | C GA 1T | ratio | C GA 2T | "
          "fd API 1T | fd GA 1T | ratio | fd API 2T | fd GA 2T | ratio | load |")
    emit("|" + "---|" * 23)
    for name in args.robots:
        r = batch_rows(name, args.repeat)
        f = lambda k: f"{r[k]:.3f}" if k in r else "–"                                     # noqa: E731
        q = lambda a, b: f"{r[a] / r[b]:.2f}" if a in r and b in r else "–"               # noqa: E731
        emit(f"| {name} | {f('tau_loop')} | {f('tau_api1')} | {f('tau_ga1')} | **{q('tau_ga1', 'tau_api1')}** | "
              f"{f('tau_api2')} | {f('tau_ga2')} | **{q('tau_ga2', 'tau_api2')}** | {f('M_loop')} | "
              f"{f('M_ga1')} | **{q('M_ga1', 'M_loop')}** | {f('M_ga2')} | {f('C_loop')} | {f('C_ga1')} | "
              f"**{q('C_ga1', 'C_loop')}** | {f('C_ga2')} | {f('fd_api1')} | {f('fd_ga1')} | "
              f"{q('fd_ga1', 'fd_api1')} | {f('fd_api2')} | {f('fd_ga2')} | {q('fd_ga2', 'fd_api2')} | "
              f"{os.getloadavg()[0]:.1f} |")
    emit(f"\nthreading layer: {numba.threading_layer()}")
    emit("\n| robot | one state | GA (µs) | Pinocchio (µs) | ratio |\n|---|---|---|---|---|")
    for name in args.robots[:3]:
        for op, (g, p) in one_state(name).items():
            emit(f"| {name} | {op} | {g:.2f} | {p:.2f} | **{g / p:.2f}** |")
    if args.rss:
        emit("\n| ur5, 10⁶ states | peak RSS (GiB) | RSS before (GiB) | ru_maxrss (GiB) | output (GiB) |\n"
             "|---|---|---|---|---|")
        for op in ("tau", "M", "C"):
            x = {k: v / 2 ** 30 for k, v in peak_rss(op).items()}
            emit(f"| {op} | {x['peak']:.2f} | {x['before']:.2f} | {x['ru_maxrss']:.2f} | {x['output']:.2f} |")
    if args.asm:
        emit("\n| serial driver | packed zmm (8 doubles) | packed ymm (4) | packed xmm (2) | scalar sd |\n"
             "|---|---|---|---|---|")
        for name, c in asm_counts().items():
            emit(f"| {name} | {c['zmm']} | {c['ymm']} | {c['xmm']} | {c['sd']} |")
    emit(f"\nload average at the end {os.getloadavg()}")
    if args.out:
        Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

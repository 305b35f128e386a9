"""O(n) forward dynamics (issue 12): the world-frame ABA against the Cholesky route, and Pinocchio.

``PYTHONPATH=src python benchmarks/bench_aba.py [--quick | --anchors]``; prints markdown tables
(µs per state); ``--anchors`` runs part 2 only.

1. Random revolute chains (``motordyn.app.random_urdf``, seeded as ``motordyn bench``'s),
   n = 8 … 256 (and a finer grid for the crossover): the compiled ABA kernel
   (``kernels_aba``) against the compiled Cholesky route (``kernels_simd_solve``), both called
   through ``FastGADynamics._run`` (no interface overhead), on 1 thread; the numpy ABA
   (``ga.aba.articulated_accelerations``) against the numpy Cholesky route
   (``Dynamics._forward``).  Each cell picks ``B`` so that one call lasts ≥ 0.1 s and keeps
   the best of 3 calls.  Log-log slopes are least-squares fits over n = 8 … 256.
2. ur5, panda, solo12 at B = 10⁴: the public ``forward_dynamics`` (which takes the ABA from
   ``ABA_MIN_DOF_COMPILED``) and both routes forced, against ``pin.aba`` in a Python loop and
   Pinocchio's batch API (``pin.abaInParallel`` on a ``pin.ModelPool``, column-major
   ``nq × B`` batches), at 1 and 2 threads (``numba.set_num_threads``).
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
warnings.simplefilter("ignore")

import numba  # noqa: E402
import pinocchio as pin  # noqa: E402

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
import motordyn  # noqa: E402
from motordyn.app.bench._measure import _Robot, _robot_specs, _states  # noqa: E402
from motordyn.dynamics.contract.base import Dynamics  # noqa: E402
from motordyn.dynamics.ga.compiled.driver import FastGADynamics  # noqa: E402
from motordyn.dynamics.ga.reference import GADynamics  # noqa: E402
from motordyn.dynamics.ga.aba import ABA_MIN_DOF_NUMPY, articulated_accelerations  # noqa: E402
from motordyn.dynamics.ga.compiled.tuning import ABA_MIN_DOF_COMPILED  # noqa: E402

QUICK = "--quick" in sys.argv
MIN_TIME = 0.02 if QUICK else 0.1


def best(fn, repeats=3):
    """Best wall time of ``fn()`` over ``repeats`` calls (after one warm-up)."""
    fn()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts)


def per_state(make, B0=8, B_max=20000):
    """µs per state of ``make(B)()``: ``B`` doubled from ``B0`` until one call lasts ``MIN_TIME``."""
    B = B0
    while True:
        fn = make(B)
        t = best(fn, 1)
        if t >= MIN_TIME or B >= B_max:
            return best(fn) / B * 1e6, B
        B = min(B_max, max(2 * B, int(B * 1.2 * MIN_TIME / max(t, 1e-9))))


def chain_states(dyn, B, seed=0):
    rng = np.random.default_rng([seed, dyn.nv, B])
    q, v = rng.uniform(-np.pi, np.pi, (2, B, dyn.nv))
    return q, v, rng.uniform(-10, 10, (B, dyn.nv))


def raw(fd, name):
    """The batch driver ``name`` through ``FastGADynamics._run`` (no validation)."""
    def make(B):
        q, v, t = chain_states(fd, B)
        out, diag = np.empty((B, fd.nv)), np.empty((B, 2))
        return lambda: fd._run(name, q, (v, t), (out, diag))
    return make


def numpy_route(ref, aba):
    def make(B):
        q, v, t = chain_states(ref, B)
        if aba:
            return lambda: articulated_accelerations(ref, q, v, t)
        return lambda: Dynamics._forward(ref, q, v, t)
    return make


def slope(ns, us):
    return float(np.polyfit(np.log(ns), np.log(us), 1)[0])


def chains(tmp, ns, numpy_too=True):
    rows = {}
    for label, path in _robot_specs(ns, tmp, 0):
        model = motordyn.read_urdf(path)
        fd, ref = FastGADynamics(model), GADynamics(model)
        n = model.nv
        r = {"aba": per_state(raw(fd, "aba")), "chol": per_state(raw(fd, "forward"))}
        if numpy_too:
            r["np_aba"] = per_state(numpy_route(ref, True), B_max=max(64, 400000 // n ** 2))
            r["np_chol"] = per_state(numpy_route(ref, False), B_max=max(64, 400000 // n ** 2))
        rows[n] = r
        print(f"  n={n}: " + ", ".join(f"{k} {x:.3g} µs (B={b})" for k, (x, b) in r.items()), flush=True)
    return rows


def crossover(rows, fast, slow):
    """Smallest n of the grid from which ``fast`` is below ``slow`` at every larger n."""
    ns = sorted(rows)
    for k, n in enumerate(ns):
        if all(rows[m][fast][0] < rows[m][slow][0] for m in ns[k:]):
            return n
    return None


def anchors(B=10000):
    print(f"\n## ur5, panda, solo12 forward dynamics at B = {B} (µs per state)\n")
    print("| robot | nv | threads | GA public | GA ABA | GA Cholesky | pin.aba loop | pin batch API | "
          "public / loop | public / batch API | load avg |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in ("ur5", "panda", "solo12"):
        rb = _Robot(name, name)
        S, P = _states(rb, B, 0)
        q, v, tau = S["q"], S["v"], S["tau"]
        fd = rb.ga
        out, diag = np.empty((B, fd.nv)), np.empty((B, 2))
        m, d = rb.model, rb.data
        Q, V, T = P["q"], P["v"], P["tau"]

        def loop():
            for x, y, z in zip(Q, V, T):
                pin.aba(m, d, x, y, z)
        qF, vF, tF = (np.asfortranarray(np.array(X).T) for X in (Q, V, T))
        aF = np.asfortranarray(np.empty_like(vF))
        for th in (1, 2):
            numba.set_num_threads(th)
            pool = pin.ModelPool(m, th)
            t_pub = best(lambda: fd.forward_dynamics(q, v, tau))
            t_aba = best(lambda: fd._run("aba", q, (v, tau), (out, diag))) if fd._Gc is None else float("nan")
            t_chol = best(lambda: fd._run("forward", q, (v, tau), (out, diag)))
            t_loop = best(loop)
            t_batch = best(lambda: pin.abaInParallel(th, pool, qF, vF, tF, aF))
            us = [x / B * 1e6 for x in (t_pub, t_aba, t_chol, t_loop, t_batch)]
            print(f"| {name} | {fd.nv} | {th} | " + " | ".join(f"{x:.3f}" for x in us)
                  + f" | {us[0] / us[3]:.2f} | {us[0] / us[4]:.2f} | {os.getloadavg()[0]:.2f} |", flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def main():
    print(f"numba threads available: {numba.config.NUMBA_NUM_THREADS}; load average {os.getloadavg()}")
    print(f"ABA_MIN_DOF_NUMPY = {ABA_MIN_DOF_NUMPY}, ABA_MIN_DOF_COMPILED = {ABA_MIN_DOF_COMPILED}")
    if "--anchors" in sys.argv:
        return anchors()
    numba.set_num_threads(1)
    grid = (8, 16, 32, 64) if QUICK else (8, 16, 32, 64, 128, 256)
    fine = () if QUICK else (2, 3, 4, 5, 6, 7, 10, 12, 14, 20, 24)
    with tempfile.TemporaryDirectory() as tmp:
        print("\nrandom revolute chains, 1 thread:")
        rows = chains(tmp, grid)
        print("\nfiner grid for the crossover:")
        rows_all = {**rows, **chains(tmp, fine)}
    ns = np.array(sorted(rows))
    print("\n## Random revolute chains, 1 thread (µs per state)\n")
    print("| n | kernel ABA | kernel Cholesky | Cholesky / ABA | numpy ABA | numpy Cholesky | Cholesky / ABA |")
    print("|---|---|---|---|---|---|---|")
    for n in sorted(rows_all):
        r = rows_all[n]
        print(f"| {n} | {r['aba'][0]:.3g} | {r['chol'][0]:.3g} | {r['chol'][0] / r['aba'][0]:.2f} | "
              f"{r['np_aba'][0]:.3g} | {r['np_chol'][0]:.3g} | {r['np_chol'][0] / r['np_aba'][0]:.2f} |")
    print()
    for key in ("aba", "chol", "np_aba", "np_chol"):
        print(f"log-log slope {key} over n = {ns[0]}…{ns[-1]}: {slope(ns, [rows[n][key][0] for n in ns]):.3f}")
    print(f"crossover (kernel): ABA faster from n = {crossover(rows_all, 'aba', 'chol')}")
    print(f"crossover (numpy): ABA faster from n = {crossover(rows_all, 'np_aba', 'np_chol')}")
    print(f"load average {os.getloadavg()}")
    anchors(2000 if QUICK else 10000)
    print(f"\nload average {os.getloadavg()}")


if __name__ == "__main__":
    main()

"""Speed goals of the analytical derivatives (issue 10): GA kernels against Pinocchio's own algorithms.

- ur5 and panda at ``B`` = 10⁴: GA ``inverse_dynamics_derivatives`` and ``forward_dynamics_derivatives``
  on the batch (µs per state, 1 and 2 numba threads) against ``pin.computeRNEADerivatives`` /
  ``pin.computeABADerivatives`` called in a Python loop on ``pin.Model``/``pin.Data``;
- one state: the GA public method on one state against one raw Pinocchio call;
- scaling: GA ``∂τ`` (``inverse_dynamics_derivatives``) and ``∂q̈`` (``forward_dynamics_derivatives``),
  and Pinocchio's ``computeABADerivatives`` loop, on random revolute chains n = 8, 16, 32, 64, 1 thread,
  with the log-log slope of each in n.

Best of ``--repeats`` per number; the ratios are from the same run.  Prints the numba thread
counts and ``os.getloadavg()`` (other processes share the cores: state them with the ratios).

    python benchmarks/bench_derivatives.py [--batch 10000] [--repeats 5] [--robots ur5 panda]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import timeit
import warnings
from pathlib import Path

import numpy as np

try:
    import motordyn
except ImportError:                                   # a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import motordyn
import numba
import pinocchio as pin

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app.random_urdf import write_random_urdf


def best(f, repeats, per):
    """Best wall time of ``f()`` over ``repeats`` runs (after one warm-up), in µs per ``per``."""
    f()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts) / per * 1e6


def one_call(f, repeats):
    """Best µs of one call of ``f`` (timeit, a loop of calls per repeat)."""
    f()
    n = max(1, int(0.05 / max(timeit.timeit(f, number=1), 1e-7)))
    return min(timeit.repeat(f, number=n, repeat=repeats)) / n * 1e6


def states(ga, pr, B, seed=0):
    """Seeded states in motordyn's layout and in Pinocchio's (``_qs``, ``_vs``)."""
    rng = np.random.default_rng(seed)
    q = ga.random_configuration(rng, B)
    v, a, tau = rng.uniform(-np.pi, np.pi, (3, B, ga.nv))
    return (q, v, a, tau), (pr._qs(q), pr._vs(v), pr._vs(a), pr._vs(tau))


def batch_rows(name, B, repeats, threads):
    """GA and Pinocchio µs per state for ∂τ and ∂q̈ at batch ``B``."""
    ga, pr = motordyn.load(name, "ga"), motordyn.load(name, "pinocchio")
    (q, v, a, tau), (qp, vp, ap, tp) = states(ga, pr, B)
    m, d = pr.model, pr.model.createData()

    def pin_rnea():
        for x, y, z in zip(qp, vp, ap):
            pin.computeRNEADerivatives(m, d, x, y, z)

    def pin_aba():
        for x, y, z in zip(qp, vp, tp):
            pin.computeABADerivatives(m, d, x, y, z)

    row = dict(robot=name, B=B, pin_dtau=best(pin_rnea, repeats, B), pin_dqdd=best(pin_aba, repeats, B))
    for t in threads:
        numba.set_num_threads(t)
        row[f"ga_dtau_{t}t"] = best(lambda: ga.inverse_dynamics_derivatives(q, v, a), repeats, B)
        row[f"ga_dqdd_{t}t"] = best(lambda: ga.forward_dynamics_derivatives(q, v, tau), repeats, B)
    numba.set_num_threads(max(threads))
    # one state: the public method against one raw call
    q1, v1, a1, t1 = q[0], v[0], a[0], tau[0]
    x, y, z, w = qp[0], vp[0], ap[0], tp[0]
    row["one_ga_dtau"] = one_call(lambda: ga.inverse_dynamics_derivatives(q1, v1, a1), repeats)
    row["one_pin_dtau"] = one_call(lambda: pin.computeRNEADerivatives(m, d, x, y, z), repeats)
    row["one_ga_dqdd"] = one_call(lambda: ga.forward_dynamics_derivatives(q1, v1, t1), repeats)
    row["one_pin_dqdd"] = one_call(lambda: pin.computeABADerivatives(m, d, x, y, w), repeats)
    return row


def slope(ns, B, repeats, tmp):
    """µs per state on random revolute chains of GA ∂τ, GA ∂q̈ and Pinocchio's ∂q̈ loop, and the
    log-log slope of each in n: ``{name: (us, slope)}``."""
    us = {"GA ∂τ": [], "GA ∂q̈": [], "pin ∂q̈": []}
    for n in ns:
        path = write_random_urdf(Path(tmp) / f"chain{n}.urdf", np.random.default_rng([0, n]), n,
                                 joint_types=("revolute",), name=f"chain{n}")
        ga, pr = motordyn.load(str(path), "ga"), motordyn.load(str(path), "pinocchio")
        (q, v, a, tau), (qp, vp, _, tp) = states(ga, pr, B, seed=n)
        m, d = pr.model, pr.model.createData()

        def pin_aba():
            for x, y, z in zip(qp, vp, tp):
                pin.computeABADerivatives(m, d, x, y, z)

        us["GA ∂τ"].append(best(lambda: ga.inverse_dynamics_derivatives(q, v, a), repeats, B))
        us["GA ∂q̈"].append(best(lambda: ga.forward_dynamics_derivatives(q, v, tau), repeats, B))
        us["pin ∂q̈"].append(best(pin_aba, repeats, B))
    return {k: (u, float(np.polyfit(np.log(ns), np.log(u), 1)[0])) for k, u in us.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    ap.add_argument("--chains", nargs="+", type=int, default=[8, 16, 32, 64])
    ap.add_argument("--chain-batch", type=int, default=2000)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")                   # panda's mimic finger in Pinocchio
    threads = sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)})
    print(f"numba threads available {numba.config.NUMBA_NUM_THREADS}, measured with {threads}; "
          f"load average before {tuple(round(x, 2) for x in os.getloadavg())}")
    print(f"\n### B = {args.batch}: µs per state (ratio GA / Pinocchio loop)\n")
    cols = " | ".join(f"GA ∂τ {t}t | ratio" for t in threads) + " | " + \
        " | ".join(f"GA ∂q̈ {t}t | ratio" for t in threads)
    print(f"| robot | pin ∂τ | pin ∂q̈ | {cols} |")
    print("|---" * (3 + 4 * len(threads)) + "|")
    ones = []
    for name in args.robots:
        r = batch_rows(name, args.batch, args.repeats, threads)
        cells = [f"{r[f'ga_dtau_{t}t']:.2f} | {r[f'ga_dtau_{t}t'] / r['pin_dtau']:.2f}" for t in threads]
        cells += [f"{r[f'ga_dqdd_{t}t']:.2f} | {r[f'ga_dqdd_{t}t'] / r['pin_dqdd']:.2f}" for t in threads]
        print(f"| {name} | {r['pin_dtau']:.2f} | {r['pin_dqdd']:.2f} | " + " | ".join(cells) + " |")
        ones.append(r)
    print("\n### One state: µs per call (ratio GA public method / raw Pinocchio call)\n")
    print("| robot | GA ∂τ | pin ∂τ | ratio | GA ∂q̈ | pin ∂q̈ | ratio |\n|---|---|---|---|---|---|---|")
    for r in ones:
        print(f"| {r['robot']} | {r['one_ga_dtau']:.1f} | {r['one_pin_dtau']:.1f} | "
              f"{r['one_ga_dtau'] / r['one_pin_dtau']:.2f} | {r['one_ga_dqdd']:.1f} | "
              f"{r['one_pin_dqdd']:.1f} | {r['one_ga_dqdd'] / r['one_pin_dqdd']:.2f} |")
    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        rows = slope(args.chains, args.chain_batch, args.repeats, tmp)
    print(f"\n### Scaling on random revolute chains, B = {args.chain_batch}, 1 thread: µs per state\n")
    print("| n | " + " | ".join(map(str, args.chains)) + " | log-log slope |")
    print("|---" * (len(args.chains) + 2) + "|")
    for name, (us, k) in rows.items():
        print(f"| {name} | " + " | ".join(f"{u:.2f}" for u in us) + f" | {k:.2f} |")
    print(f"\nload average after {tuple(round(x, 2) for x in os.getloadavg())}")


if __name__ == "__main__":
    main()

"""Floating-base speed goal of the redesign: GA τ and M against Pinocchio's per-call loop, B = 10⁴.

``python benchmarks/bench_floating.py [robot ...]`` (default talos solo12), µs per state, the
best of ``--repeat`` rounds (default 9).  Each round times every variant once, one after the
other, so that a slow spell of the machine (a shared VM here) hits them alike; the ratios are
taken within the run, at 1 and at 2 threads (``numba.set_num_threads``; Pinocchio's loop is one
thread).  The load average is printed with them.

Variants:

- ``ga M``, ``ga tau``: the public call, which returns a new (B, nv, nv) or (B, nv) array;
- ``ga M out``, ``ga tau out``: the same call writing into a preallocated ``out=`` array (as
  ``pin.rneaInParallel`` writes into its preallocated ``out``);
- ``pin M``, ``pin tau``: the bare ``pin.crba`` / ``pin.rnea`` loop, which keeps no result
  (each call overwrites ``data.M`` / ``data.tau``, in cache): the anchor of the goal;
- ``pin M stored``: that loop copying each M into a preallocated (B, nv, nv) array.
"""
import argparse
import os
import sys
import time
import warnings

import numba
import numpy as np
import pinocchio as pin

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
import motordyn

warnings.simplefilter("ignore")


def run(name, B, repeat):
    ga = motordyn.load(name)
    pr = motordyn.load(name, "pinocchio")
    q = ga.random_configuration(0, B)
    v = np.random.default_rng(1).standard_normal((B, ga.nv))
    qp, vp = pr._qs(q), pr._vs(v)
    m, d = pr.model, pr.model.createData()
    Mo, To = np.empty((B, ga.nv, ga.nv)), np.empty((B, ga.nv))

    def pin_M():
        for x in qp:
            pin.crba(m, d, x)

    def pin_M_stored():
        for i, x in enumerate(qp):
            Mo[i] = pin.crba(m, d, x)

    def pin_tau():
        for x, y in zip(qp, vp):
            pin.rnea(m, d, x, y, y)

    fns = {"ga M": lambda: ga.mass_matrix(q), "ga M out": lambda: ga.mass_matrix(q, out=Mo),
           "pin M": pin_M, "pin M stored": pin_M_stored,
           "ga tau": lambda: ga.inverse_dynamics(q, v, v), "ga tau out": lambda: ga.inverse_dynamics(q, v, v, out=To),
           "pin tau": pin_tau}
    for th in (1, 2):
        numba.set_num_threads(th)
        for f in fns.values():
            f()
        best = dict.fromkeys(fns, np.inf)
        for _ in range(repeat):
            for k, f in fns.items():
                t = time.perf_counter()
                f()
                best[k] = min(best[k], (time.perf_counter() - t) / B * 1e6)
        ratio = {f"{k} / {a}": best[k] / best[a] for k, a in
                 [("ga M", "pin M"), ("ga M out", "pin M"), ("ga tau", "pin tau"), ("ga tau out", "pin tau")]}
        print(f"{name} threads={th} load={os.getloadavg()[0]:.2f}",
              {k: round(x, 3) for k, x in best.items()}, {k: round(x, 3) for k, x in ratio.items()}, flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=["talos", "solo12"])
    ap.add_argument("--states", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=9)
    a = ap.parse_args(argv)
    for name in a.robots:
        run(name, a.states, a.repeat)


if __name__ == "__main__":
    sys.exit(main())

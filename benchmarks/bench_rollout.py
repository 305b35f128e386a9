"""One sweep cell, Python loop against the compiled rollout, in the same process.

    PYTHONPATH=src python benchmarks/bench_rollout.py [--seeds 50] [--t-final 5]
        [--robot spherical_4dof_regularized] [--controller MomentumPD] [--scenario nominal]

Times :func:`motordyn.app.sweep.run_cell` both ways (the compiled one after a warm-up call, so
compilation or the cache load is not counted), prints the load average, the two wall times,
their ratio, and the largest relative difference of the cells' metrics.
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app import sweep

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--seeds", type=int, default=50)
parser.add_argument("--t-final", type=float, default=5.0)
parser.add_argument("--robot", default="spherical_4dof_regularized", choices=sweep.ROBOTS)
parser.add_argument("--controller", default="MomentumPD", choices=sweep.CONTROLLERS)
parser.add_argument("--scenario", default="nominal", choices=sweep.SCENARIOS)


def _rel(a, b):
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


if __name__ == "__main__":
    args = parser.parse_args()
    cell = dict(robot=args.robot, controller=args.controller, scenario=args.scenario, seeds=args.seeds,
                t_final=args.t_final)
    sweep.run_cell(**dict(cell, seeds=2, t_final=0.01), compiled=True)         # compile or load the cache
    print(f"load average before: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")
    t = time.perf_counter()
    fast = sweep.run_cell(**cell, compiled=True)
    t_fast = time.perf_counter() - t
    t = time.perf_counter()
    slow = sweep.run_cell(**cell, compiled=False)
    t_slow = time.perf_counter() - t
    diff = max(_rel(fast[k], slow[k]) for k in slow if isinstance(slow[k], float) and k != "wall_s")
    print(f"{args.robot} / {args.controller} / {args.scenario}, {args.seeds} seeds, {args.t_final:g} s: "
          f"Python loop {t_slow:.2f} s, compiled {t_fast:.2f} s ({t_slow / t_fast:.0f}x); "
          f"largest relative metric difference {diff:.3g}")
    print(f"load average after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")

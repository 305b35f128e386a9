"""A subset of the controller benchmark's cells as CSV, by the Python loop or the compiled rollout.

    PYTHONPATH=src python benchmarks/sweep_subset.py --scenarios matched --python --out /tmp/subset.csv

Then compare with a full run's CSV: ``benchmarks/compare_sweep.py /tmp/subset.csv <full>.csv``.
"""

from __future__ import annotations

import argparse

import os
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app import sweep

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--robots", nargs="*", default=None, choices=sweep.ROBOTS)
parser.add_argument("--controllers", nargs="*", default=None, choices=sweep.CONTROLLERS)
parser.add_argument("--scenarios", nargs="*", default=None, choices=sweep.SCENARIOS)
parser.add_argument("--seeds", type=int, default=50)
parser.add_argument("--python", action="store_true", help="the Python loop (default: compiled)")
parser.add_argument("--out", required=True)

if __name__ == "__main__":
    args = parser.parse_args()
    rows = sweep.run(args.robots, args.controllers, args.scenarios, seeds=args.seeds,
                     compiled=False if args.python else None)
    sweep.write_csv(rows, args.out)
    print(f"{len(rows)} cells, sum of their own times {sum(r['wall_s'] for r in rows):.0f} s; wrote {args.out}")

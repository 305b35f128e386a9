"""Compare two sweep CSVs (``benchmark_controllers.csv``) cell by cell, metric by metric.

    PYTHONPATH=src python benchmarks/compare_sweep.py docs/results/benchmark_controllers.csv /tmp/bench_full/benchmark_controllers.csv

Cells are matched by (robot, controller, scenario, seeds, t_final, dt, seed); every cell of
the reference must be in the other file (which may have more, e.g. a subset run in the Python
loop against a full compiled run), and every column
but ``wall_s`` must agree: counts exactly, finite numbers to ``--rtol`` relative (default
1e-9), ``inf`` and NaN exactly.  Prints the largest relative difference and the cells that
differ; exits 1 if any does.
"""

from __future__ import annotations

import argparse
import math
import sys

import os
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app import sweep

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("reference")
parser.add_argument("other")
parser.add_argument("--rtol", type=float, default=1e-9)
KEY = ("robot", "controller", "scenario", "seeds", "t_final", "dt", "seed")


def differences(ref_rows, rows, rtol):
    """``(largest relative difference, [(cell, column, reference, other), ...])`` over shared cells."""
    other = {tuple(r.get(k) for k in KEY): r for r in rows}
    worst, bad = 0.0, []
    for r in ref_rows:
        o = other.get(tuple(r.get(k) for k in KEY))
        if o is None:
            bad.append((r["robot"], r["controller"], r["scenario"], "missing"))
            continue
        for col, a in r.items():
            if col == "wall_s":
                continue
            b = o.get(col)
            if isinstance(a, float) and isinstance(b, (int, float)) and math.isfinite(a) and math.isfinite(b):
                rel = abs(a - b) / max(abs(a), abs(b), 1e-300) if a != b else 0.0
                worst = max(worst, rel)
                if rel > rtol:
                    bad.append(((r["robot"], r["controller"], r["scenario"]), col, a, b))
            elif not (a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))):
                bad.append(((r["robot"], r["controller"], r["scenario"]), col, a, b))
    return worst, bad


if __name__ == "__main__":
    args = parser.parse_args()
    worst, bad = differences(sweep.read_csv(args.reference), sweep.read_csv(args.other), args.rtol)
    print(f"largest relative difference of the metrics: {worst:.3g}; cells differing beyond "
          f"rtol = {args.rtol:g}: {len(bad)}")
    for b in bad[:20]:
        print("  ", b)
    sys.exit(1 if bad else 0)

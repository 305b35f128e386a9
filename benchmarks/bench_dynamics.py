"""Full benchmark of the GA backend against Pinocchio (issue 5): ratios, slopes, memory, goals.

Run from the repository (several minutes on a 2-core machine)::

    python benchmarks/bench_dynamics.py            # writes docs/bench/bench.{md,csv,json,png}
    python benchmarks/bench_dynamics.py --out DIR

Prints the ratio table, the scaling slopes, the memory peaks, each goal with PASS/FAIL and
the machine.  Progress goes to stderr.  See benchmarks/README.md for what is measured.
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
try:
    import motordyn  # noqa: F401
except ImportError:                       # running from a checkout without installing
    sys.path.insert(0, str(ROOT / "src"))

import os
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app import bench  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default=str(ROOT / "docs" / "bench"),
                    help="output directory (default: docs/bench/ of the repository)")
parser.add_argument("--quick", action="store_true", help="the quick configuration instead")
parser.add_argument("--no-cold-compile", action="store_true",
                    help="skip the numba compile-time measurement with an empty cache")
args = parser.parse_args()

result = bench.run(quick=args.quick, out_dir=args.out,
                   cold_compile=False if args.no_cold_compile else None,
                   progress=lambda msg: print(msg, file=sys.stderr, flush=True))
print(bench.format_report(result))
print("\nwritten: " + ", ".join(result["files"]))
failed = [g["description"] for g in result["goals"] if g["status"] == "FAIL"]
print(f"goals: {sum(g['status'].startswith('PASS') for g in result['goals'])} pass, "
      f"{len(failed)} fail, {sum(g['status'] == 'n/a' for g in result['goals'])} not measured")

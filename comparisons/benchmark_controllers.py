"""Benchmark every controller on both robots under six scenarios, and judge the article.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``); its claims on robustness, chattering and matched
perturbations (Sects. 7-8) are judged by ``motordyn.app.sweep.verdict``.

Runs :func:`motordyn.app.sweep.run` (7 controllers x 2 robots x 6 scenarios, ``--seeds``
seeded initial states per cell, one batched simulation per cell, cells in parallel) and
writes ``benchmark_controllers.md`` (settings, table, verdict), ``.csv`` (every metric,
median and 90th percentile) and ``.png`` (grouped bars, log scale) into ``--out``.

    PYTHONPATH=src python comparisons/benchmark_controllers.py --out docs/results
    PYTHONPATH=src python comparisons/benchmark_controllers.py --quick --out /tmp/bench
    python comparisons/benchmark_controllers.py --scheduler tcp://scheduler-host:8786 --log sweep.jsonl

``--scheduler`` runs the cells on an existing Dask cluster (``pip install "motordyn[dask]"``;
its workers need motordyn installed, see ``docs/sweep.md``); ``--log`` appends each finished
cell to a JSON-lines file and, on a re-run with the same file, skips the cells already there.

Definitions (scenarios, gains, failure criterion, verdict rules): ``motordyn.app.sweep``.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

from motordyn.app import sweep

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="docs/results", help="output directory (default docs/results)")
parser.add_argument("--quick", action="store_true",
                    help=f"at most {sweep.QUICK_SEEDS} seeds and {sweep.QUICK_T_FINAL:g} s (CI)")
parser.add_argument("--seeds", type=int, default=50, help="initial states per cell (default 50)")
parser.add_argument("--t-final", type=float, default=None, help="duration in s (default 5, quick 1)")
parser.add_argument("--workers", type=int, default=None,
                    help="worker processes (default os.cpu_count(); 0 = serial, in process)")
parser.add_argument("--seed", type=int, default=0, help="seed of the initial states and noise")
parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="address of a Dask scheduler (e.g. tcp://host:8786) to run the cells on")
parser.add_argument("--python", action="store_true",
                    help="run the Python loop (the reference) instead of the compiled closed loop")
parser.add_argument("--log", default=None, metavar="PATH",
                    help="JSON-lines log of finished cells; a re-run with it resumes (default none)")


if __name__ == "__main__":          # worker processes are spawned: keep the run behind the guard
    args = parser.parse_args()
    workers = os.cpu_count() if args.workers is None else args.workers
    client = None
    if args.scheduler:
        from distributed import Client
        client = Client(args.scheduler)
        executor, workers = client.get_executor(), None
    else:
        executor = "serial" if workers == 0 else ProcessPoolExecutor(
            workers, multiprocessing.get_context("spawn"))
    start = time.perf_counter()
    try:
        rows = sweep.run(seeds=args.seeds, t_final=args.t_final, quick=args.quick,
                         executor=executor, seed=args.seed, out=args.log,
                         compiled=False if args.python else None)
    finally:
        if client is not None:
            client.close()
        elif executor != "serial":
            executor.shutdown()
    wall = time.perf_counter() - start
    note = sweep.timing_note(wall, rows, workers if workers is None else workers or 1)
    paths = sweep.write_outputs(rows, args.out, note=note)
    print(sweep.format_table(rows))
    print("\n## Verdict\n")
    print(sweep.format_verdict(sweep.verdict(rows)))
    print()
    print(sweep.format_diverged(rows))
    if rows[0]["t_final"] <= 2.0:
        print("\n(short run: the verdict is a smoke test, not a result)")
    print(f"\n{note}\nwrote {', '.join(str(p) for p in paths.values())}")

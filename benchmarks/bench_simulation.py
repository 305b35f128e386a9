"""Simulation speed (issue 3): 10 s of ``ismc_4dof`` at 1 kHz on each backend, and a GA batch.

Goals: one run ≤ 1 s on Pinocchio and ≤ 3 s on GA; a batch of 100 runs on GA ≤ 10× one run.
Each run is timed warm (one short run first, so numba's cache is loaded), wall time; a single
run is reported as the best of ``--repeat`` runs, because the machines are shared and noisy.

    python benchmarks/bench_simulation.py [--runs 100] [--t-final 10] [--repeat 3]
"""

import argparse
import os
import time

import numpy as np

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn.app import presets as experiments

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--runs", type=int, default=100, help="batch size on the GA backend (default 100)")
parser.add_argument("--t-final", type=float, default=10.0, help="simulated time in s (default 10)")
parser.add_argument("--repeat", type=int, default=3, help="single runs per backend, best reported (default 3)")
args = parser.parse_args()

print(f"ismc_4dof, {args.t_final:g} s at dt = 1 ms, explicit Euler; load average {os.getloadavg()[0]:.2f}")
one = {}
for backend in ("pinocchio", "ga"):
    exp = experiments.get("ismc_4dof", backend=backend)
    exp.run(t_final=0.05, progress=False)                        # warm-up
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        traj = exp.run(t_final=args.t_final, progress=False)
        times.append(time.perf_counter() - t0)
    one[backend] = min(times)
    print(f"{backend:9s} one run: {one[backend]:.2f} s (runs: {', '.join(f'{x:.2f}' for x in times)})   final error "
          f"{experiments.summary(traj)['final_error']:.3e} rad")
exp = experiments.get("ismc_4dof", backend="ga")
q0 = exp.q0 + np.random.default_rng(0).uniform(-0.05, 0.05, (args.runs, exp.n))
t0 = time.perf_counter()
exp.run(t_final=args.t_final, q0=q0, progress=False)
batch = time.perf_counter() - t0
print(f"ga        batch of {args.runs}: {batch:.2f} s = {batch / one['ga']:.1f}x one run")
print(f"goals: pinocchio <= 1 s: {'PASS' if one['pinocchio'] <= 1 else 'FAIL'}; "
      f"ga <= 3 s: {'PASS' if one['ga'] <= 3 else 'FAIL'}; "
      f"batch <= 10x: {'PASS' if batch <= 10 * one['ga'] else 'FAIL'}; load average {os.getloadavg()[0]:.2f}")

"""Serial against prange-parallel numba drivers by batch size: the choice of ``PARALLEL_BATCH``.

For each batch size, ``momenta`` and ``inverse_dynamics_derivatives`` through the public
interface (terms of the per-state modules, whose batch drivers come serial and parallel),
timed on the serial drivers (``PARALLEL_BATCH`` above every batch) and on the parallel ones
(``PARALLEL_BATCH = 1``), best of 5 repeats of 200 calls each, in µs per batch.  The block
terms (τ, M, C, q̈, M⁻¹ b, ∂H) have one parallel batch driver, which compiles the threshold
in (:mod:`motordyn.dynamics.ga.compiled.tuning`) and runs a smaller batch on one thread.

    python benchmarks/bench_drivers.py [--robots spherical_4dof_regularized ur5]
"""

import argparse
import os
import timeit

import numba
import numpy as np

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
from motordyn import load
from motordyn.dynamics.ga.compiled import driver as fast_driver

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--robots", nargs="+", default=["spherical_4dof_regularized", "ur5"])
parser.add_argument("--batches", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256, 1024])
args = parser.parse_args()

print(f"numba {numba.__version__}, {numba.get_num_threads()} threads; load average {os.getloadavg()[0]:.2f}")
print("| robot | B | serial (µs) | parallel (µs) | parallel / serial |\n|---|---|---|---|---|")
for robot in args.robots:
    d = load(robot)
    for B in args.batches:
        rng = np.random.default_rng([0, B])
        q = d.random_configuration(rng, B)
        v = rng.uniform(-1, 1, (B, d.nv))

        def step():
            d.momenta(q, v)
            d.inverse_dynamics_derivatives(q, v, v)
        us = {}
        for driver, threshold in (("serial", 10 ** 12), ("parallel", 1)):
            fast_driver.PARALLEL_BATCH = threshold
            step()                                                   # load or compile
            us[driver] = min(timeit.repeat(step, number=200, repeat=5)) / 200 * 1e6
        print(f"| {robot} | {B} | {us['serial']:.1f} | {us['parallel']:.1f} | "
              f"{us['parallel'] / us['serial']:.2f} |")
print(f"load average {os.getloadavg()[0]:.2f}")

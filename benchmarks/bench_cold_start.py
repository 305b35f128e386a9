"""First-call seconds of each public term: compile (or cache-load) time, one robot.

Each term is called once on a batch of 100 states, then once on one state, in this fresh
process; with ``NUMBA_CACHE_DIR`` pointing at an empty folder this is the cold start of issue
24, with a filled cache the cache-load time.  Prints one row a term (wall seconds of the batch
call and its CPU seconds, wall seconds of the one-state call) and the total.

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_cold_start.py [robot] [term,term,...]

In the default ``MOTORDYN_COMPILE=background`` a kernel missing from the cache is asked of the
background compiler and the numpy reference answers (the first result a user gets); with
``MOTORDYN_COMPILE=foreground`` each first call compiles its kernels before it returns.
"""

import os
import sys
import time

t0 = time.perf_counter()
import numpy as np  # noqa: E402

import motordyn  # noqa: E402

robot = sys.argv[1] if len(sys.argv) > 1 else "ur5"
dyn = motordyn.load(robot)
print(f"import+load {time.perf_counter() - t0:.1f} s; NUMBA_CACHE_DIR={os.environ.get('NUMBA_CACHE_DIR')}; "
      f"MOTORDYN_COMPILE={os.environ.get('MOTORDYN_COMPILE', 'background')}",
      flush=True)
B = 100
q = dyn.random_configuration(seed=0, size=B)
v, a = np.random.default_rng(0).standard_normal((2, B, dyn.nv))
TERMS = {
    "tau": lambda q, v, a: dyn.inverse_dynamics(q, v, a),
    "M": lambda q, v, a: dyn.mass_matrix(q),
    "C": lambda q, v, a: dyn.coriolis_matrix(q, v),
    "g": lambda q, v, a: dyn.gravity(q),
    "qdd": lambda q, v, a: dyn.forward_dynamics(q, v, a),
    "dH": lambda q, v, a: dyn.hamiltonian_gradient(q, v),
    "momenta": lambda q, v, a: dyn.momenta(q, v),
    "energies": lambda q, v, a: (dyn.kinetic_energy(q, v), dyn.potential_energy(q)),
    "dtau": lambda q, v, a: dyn.inverse_dynamics_derivatives(q, v, a),
    "dqdd": lambda q, v, a: dyn.forward_dynamics_derivatives(q, v, a),
    "hess": lambda q, v, a: dyn.hamiltonian_hessian(q, v),
    "J": lambda q, v, a: dyn.jacobians(q),
    "Jdot": lambda q, v, a: dyn.jacobians_time_derivative(q, v),
}
only = sys.argv[2].split(",") if len(sys.argv) > 2 else list(TERMS)
total = 0.0
print("| term | batch of 100, s | its CPU s | one state, s |\n|---|---|---|---|")
for name in only:
    f = TERMS[name]
    t, c = time.perf_counter(), time.process_time()
    f(q, v, a)
    tb, cb = time.perf_counter() - t, time.process_time() - c
    t = time.perf_counter()
    f(q[0], v[0], a[0])
    t1 = time.perf_counter() - t
    total += tb + t1
    print(f"| {name} | {tb:.1f} | {cb:.1f} | {t1:.1f} |", flush=True)
print(f"\ntotal {total:.1f} s; load average {os.getloadavg()}")

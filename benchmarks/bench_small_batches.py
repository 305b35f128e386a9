"""Public calls on small batches: µs a call of ``τ``, ``M``, ``q̈`` and ``∂H`` by batch size.

One state (``q`` of shape ``(nq,)``: the lean call) and batches of 2 to 256, each call timed in
``timeit`` (2,000 calls below 64 states, 200 from there; best of 5), on the compiled GA backend.

    python benchmarks/bench_small_batches.py [robot]
"""

import os
import sys
import time
import timeit

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
import numba  # noqa: E402
import numpy as np  # noqa: E402

import motordyn  # noqa: E402

dyn = motordyn.load(sys.argv[1] if len(sys.argv) > 1 else "ur5")
t0 = time.perf_counter()
rows = []
for B in (1, 2, 8, 32, 63, 64, 256):
    rng = np.random.default_rng(B)
    q, v = dyn.random_configuration(rng, B), rng.standard_normal((B, dyn.nv))
    if B == 1:
        q, v = q[0], v[0]
    calls = (lambda: dyn.inverse_dynamics(q, v, v), lambda: dyn.mass_matrix(q),
             lambda: dyn.forward_dynamics(q, v, v), lambda: dyn.hamiltonian_gradient(q, v))
    us = []
    for f in calls:
        f()                                                         # load or compile
        n = 2000 if B < 64 else 200
        us.append(min(timeit.repeat(f, number=n, repeat=5)) / n * 1e6)
    rows.append((B, us))
print(f"{dyn.source}: numba {numba.__version__}, {numba.get_num_threads()} threads; "
      f"{time.perf_counter() - t0:.1f} s in all; load average {os.getloadavg()[0]:.2f}")
print("| B | τ | M | q̈ | ∂H |\n|---|---|---|---|---|")
for B, us in rows:
    print(f"| {B} | " + " | ".join(f"{x:.2f}" for x in us) + " |")

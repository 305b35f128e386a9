"""One controller step's model terms: four public calls (MomentumPD before) against one ``terms()`` call.

Best of 5 timings per row, in µs per call; run ``python benchmarks/bench_terms.py``.
"""
import time, numpy as np, warnings, sys
warnings.simplefilter("ignore")
import os
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference
import motordyn
def best(f, n=200):
    f(); ts=[]
    for _ in range(5):
        t=time.perf_counter()
        for _ in range(n): f()
        ts.append((time.perf_counter()-t)/n)
    return min(ts)*1e6
for name in ("spherical_4dof", "ur5"):
  for label, kw in (("ga numpy", dict(fast=False)), ("ga kernels", {}), ("pinocchio", None)):
    d = motordyn.load(name, "pinocchio") if kw is None else motordyn.load(name, **kw)
    for B in (1, 100):
        rng = np.random.default_rng(0); q = rng.uniform(-1,1,(B,d.nq)); v = rng.normal(size=(B,d.nv))
        four = lambda: (d.momenta(q,v), d.mass_matrix(q), d.coriolis_matrix(q,v), d.hamiltonian_gradient(q, d.momenta(q,v)))
        one = lambda: d.terms(q, v, ("M","C","g","p"))
        a, b = best(four, 50 if B>1 else 200), best(one, 50 if B>1 else 200)
        print(f"{name:15s} {label:11s} B={B:4d}: four calls {a:9.1f} us, terms() {b:9.1f} us, ratio {b/a:.2f}")

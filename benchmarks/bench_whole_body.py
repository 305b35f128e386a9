"""Speed of the whole-body terms: the compiled GA kernels against Pinocchio's per-call loop.

For each robot at batch ``B`` (10⁴ by default), µs per state of

- ``frame_jacobian`` (local-world-aligned) against ``pin.computeFrameJacobian``;
- ``centroidal_momentum_matrix`` against ``pin.ccrba``;
- ``contact_dynamics`` against ``pin.constraintDynamics`` (``RigidConstraintModel``, local-world-aligned,
  the proximal solver at one exact iteration, as the pinocchio backend calls it);

each Pinocchio call in a Python loop over ``pin.Model``/``pin.Data`` of the same file, with
motordyn's arrays passed unchanged (Pinocchio's joint order).  The GA side runs at 1 numba
thread (and 2 where available), so the 1-thread ratio compares one core with one core.
Best of ``--repeats`` rounds, each timing Pinocchio and the GA in turn, so the ratios come from
the same moments of the same run.  Prints the thread counts and
``os.getloadavg()``, and with ``--out`` writes the table as markdown.

    python benchmarks/bench_whole_body.py [--batch 10000] [--repeats 5] [--robots ur5 solo12 talos]
        [--out docs/bench/whole_body.md]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

try:
    import motordyn
except ImportError:                                   # a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import motordyn
import numba
import pinocchio as pin

os.environ.setdefault("MOTORDYN_COMPILE", "foreground")  # time the compiled kernels, not the numpy reference

#: each robot's frame for the Jacobian and its contacts
SETUPS = {
    "ur5": ("tool0", [("tool0", "3d")]),
    "panda": ("panda_hand", [("panda_hand", "3d")]),
    "solo12": ("FL_FOOT", [(f, "3d") for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]),
    "go1": ("FL_foot", [(f, "3d") for f in ("FL_foot", "FR_foot", "RL_foot", "RR_foot")]),
    "talos": ("left_sole_link", [("left_sole_link", "6d"), ("right_sole_link", "6d")]),
}
TERMS = ("frame_jacobian", "ccrba", "constraintDynamics")


def interleaved(calls, repeats, per):
    """Best wall time of each ``calls[k]()`` over ``repeats`` rounds, in µs per ``per``.

    Each round times every call once, in turn, so that a change in the machine's speed (other
    processes, frequency) reaches all of them alike and the ratios stay comparable.
    ``calls`` maps a name to ``(function, numba threads or None)``.
    """
    best = {}
    for k, (f, t) in calls.items():                   # warm-up
        if t:
            numba.set_num_threads(t)
        f()
    for _ in range(repeats):
        for k, (f, t) in calls.items():
            if t:
                numba.set_num_threads(t)
            t0 = time.perf_counter()
            f()
            best[k] = min(best.get(k, np.inf), time.perf_counter() - t0)
    return {k: x / per * 1e6 for k, x in best.items()}


def rows_of(name, B, repeats, threads):
    """GA and Pinocchio µs per state of the three terms at batch ``B``."""
    ga, pr = motordyn.load(name, "ga"), motordyn.load(name, "pinocchio")
    frame, spec = SETUPS[name]
    rng = np.random.default_rng(0)
    q = ga.random_configuration(rng, B)
    v, tau = rng.uniform(-1, 1, (2, B, ga.nv))
    contacts = [motordyn.Contact(f, k) for f, k in spec]
    m = pr.model
    d = m.createData()
    fid = m.getFrameId(frame)
    cms = pin.StdVec_RigidConstraintModel()
    for f, k in spec:
        fr = m.frames[m.getFrameId(f)]
        kind = pin.ContactType.CONTACT_3D if k == "3d" else pin.ContactType.CONTACT_6D
        cms.append(pin.RigidConstraintModel(kind, m, fr.parentJoint, fr.placement, pin.LOCAL_WORLD_ALIGNED))
    cds = pin.StdVec_RigidConstraintData([c.createData() for c in cms])
    pin.initConstraintDynamics(m, d, cms, cds)
    prox = pin.ProximalSettings(1e-14, 0.0, 1)
    pin_calls = {
        "frame_jacobian": lambda: [pin.computeFrameJacobian(m, d, x, fid, pin.LOCAL_WORLD_ALIGNED) for x in q],
        "ccrba": lambda: [pin.ccrba(m, d, x, y) for x, y in zip(q, v)],
        "constraintDynamics": lambda: [pin.constraintDynamics(m, d, x, y, t, cms, cds, prox)
                                       for x, y, t in zip(q, v, tau)],
    }
    ga_calls = {
        "frame_jacobian": lambda: ga.frame_jacobian(q, frame),
        "ccrba": lambda: ga.centroidal_momentum_matrix(q),
        "constraintDynamics": lambda: ga.contact_dynamics(q, v, tau, contacts),
    }
    out = []
    for term in TERMS:
        calls = {"pin": (pin_calls[term], None)} | {f"ga_{t}t": (ga_calls[term], t) for t in threads}
        out.append(dict(robot=name, term=term, B=B) | interleaved(calls, repeats, B))
    numba.set_num_threads(max(threads))
    return out


def table(rows, threads, load):
    head = ("| robot | term | Pinocchio loop µs | " + " | ".join(f"GA {t} thread{'s' * (t > 1)} µs" for t in threads)
            + " | ratio at 1 thread |")
    lines = [head, "|" + "---|" * (4 + len(threads))]
    for r in rows:
        lines.append(f"| {r['robot']} | {r['term']} | {r['pin']:.2f} | "
                     + " | ".join(f"{r[f'ga_{t}t']:.2f}" for t in threads) + f" | {r['ga_1t'] / r['pin']:.2f}× |")
    return "\n".join(lines) + f"\n\nB = {rows[0]['B']} states, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}.\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--robots", nargs="+", default=["ur5", "solo12", "talos"], choices=sorted(SETUPS))
    ap.add_argument("--out", type=Path, help="write the table here as markdown")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    threads = sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)})
    print(f"numba threads available {numba.config.NUMBA_NUM_THREADS}, measured with {threads}; "
          f"load average before {os.getloadavg()}", flush=True)
    rows = []
    for name in args.robots:
        for r in rows_of(name, args.batch, args.repeats, threads):
            rows.append(r)
            print(f"{name:7s} {r['term']:19s} pin {r['pin']:8.2f} µs  "
                  + "  ".join(f"ga {t}t {r[f'ga_{t}t']:8.2f}" for t in threads)
                  + f"  ratio {r['ga_1t'] / r['pin']:.2f}", flush=True)
    load = os.getloadavg()
    text = table(rows, threads, load)
    print(text)
    if args.out:
        args.out.write_text("# Whole-body terms: compiled GA against Pinocchio's per-call loop\n\n"
                            "Written by `python benchmarks/bench_whole_body.py --out docs/bench/whole_body.md` "
                            "(µs per state, best of the rounds; a ratio below 1 is faster than Pinocchio's C++ called "
                            "once per state from Python).\n\n" + text)


if __name__ == "__main__":
    main()

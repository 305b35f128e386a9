"""Command line: ``motordyn check``, ``simulate``, ``bench`` and ``reproduce``."""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

from .robots import BUNDLED

DEFAULT_ROBOTS = BUNDLED[:2]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line and exits with code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _check(args):
    from .consistency import compare, reports_json

    reports = []
    for source in args.sources or DEFAULT_ROBOTS:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                reports.append(compare(source, states=args.states, seed=args.seed))
        except ValueError as e:           # unreadable URDF, unknown robot name, ...
            print(f"motordyn check: {e}", file=sys.stderr)
            return 2
        if not args.json:
            for w in {str(w.message) for w in caught}:
                print(f"warning: {w}", file=sys.stderr)
    if args.json:
        print(reports_json(reports))
    else:
        print("\n\n".join(r.format() for r in reports))
        bad = [r.source for r in reports if not r.passed]
        print(f"\n{len(reports) - len(bad)}/{len(reports)} robots pass every term"
              + (f"; failing: {', '.join(bad)}" if bad else ""))
    return 0 if all(r.passed for r in reports) else 1


# ------------------------------------------------------------------------------ simulate
def _floats(text):
    """``"q1,q2,..."`` → list of floats (argparse type of ``--reference``)."""
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers (joint angles in rad), got {text!r}") from None
    if not all(math.isfinite(x) for x in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def _number(kind):
    def parse(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(x) or x < 0 or (kind == "positive" and x == 0):
            raise argparse.ArgumentTypeError(f"expected a {kind} number, got {text!r}")
        return x
    parse.__name__ = f"{kind} number"
    return parse


def _fmt(x, unit=""):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "never" if unit == "s" else "n/a"
    return f"{x:.4g}" + (f" {unit}" if unit else "")


def _plot(exp, traj, path):
    """Joint angles vs reference and torques vs time, written with the Agg canvas."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    names = exp.plant.joint_names
    for j, name in enumerate(names):
        line, = ax1.plot(traj.t, np.degrees(traj.q[:, 0, j]), label=f"{name}")
        ax1.plot(traj.t, np.degrees(traj.q_ref[:, 0, j]), "--", color=line.get_color(),
                 label=f"{name} reference")
        ax2.plot(traj.t, traj.tau[:, 0, j], lw=0.8, label=f"τ {name}")
    ax1.set_ylabel("joint angle (deg)")
    ax1.set_title(f"{exp.name}: {exp.description} ({exp.article}; plant {exp.backend}, "
                  f"model {exp.model_backend})", fontsize=9)
    ax1.legend(fontsize=7, ncol=2)
    ax1.grid(alpha=0.3)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("joint torque (N·m)")
    ax2.legend(fontsize=7, ncol=len(names))
    ax2.grid(alpha=0.3)
    fig.savefig(path, dpi=120)


def _simulate(args):
    import numpy as np

    from . import experiments
    from .metrics import to_json_safe

    prog = "motordyn simulate"
    try:
        if args.save is not None and Path(args.save).suffix not in (".npz", ".csv"):
            raise ValueError(f"--save: expected a .npz or .csv file name, got {args.save!r}")
        if args.plot is not None and Path(args.plot).suffix.lower() != ".png":
            raise ValueError(f"--plot: expected a .png file name, got {args.plot!r}")
        exp = experiments.get(args.name, backend=args.backend, model_backend=args.model_backend)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            traj = exp.run(reference=args.reference, disturbance=args.disturbance,
                           mass_scale=args.mass_scale, noise=args.noise,
                           saturation=args.saturation, t_final=args.t_final, dt=args.dt,
                           integrator=args.integrator, seed=args.seed)
        if args.save is not None:
            traj.save(args.save)
        if args.plot is not None:
            _plot(exp, traj, args.plot)
    except (ValueError, OSError) as e:      # bad values, unknown names, unwritable paths
        print(f"{prog}: error: {e}".replace("\n", " "), file=sys.stderr)
        return 2
    from .simulate import SimulationDiverged
    for w in dict.fromkeys(str(w.message) for w in caught
                           if args.json or not issubclass(w.category, SimulationDiverged)):
        print(f"warning: {w}", file=sys.stderr)        # (the summary reports a divergence)
    t_final = exp.t_final if args.t_final is None else args.t_final
    dt = exp.dt if args.dt is None else args.dt
    diverged = bool(traj.diverged.any())
    m = experiments.summary(traj)
    if args.json:
        out = {"experiment": exp.name, "backend": exp.backend, "model_backend": exp.model_backend,
               "t_final": t_final, "dt": dt, "diverged": diverged, "metrics": to_json_safe(m)}
        print(json.dumps(out, allow_nan=False))
    else:
        deg = lambda x: np.array2string(np.degrees(x), precision=3, suppress_small=True)  # noqa: E731
        print(f"{exp.name} ({exp.article}): {exp.description}")
        print(f"  {exp.controller.__name__} on {exp.robot}; plant {exp.backend}, model "
              f"{exp.model_backend}; {args.integrator or exp.integrator}, dt = {dt:g} s, "
              f"t_final = {t_final:g} s; disturbance {args.disturbance or 'none'}, "
              f"mass scale {args.mass_scale:g}, noise {args.noise:g}")
        print(f"  q(T)   = {deg(traj.q[-1, 0])} deg at T = {traj.t[-1]:g} s")
        print(f"  q_d(T) = {deg(traj.q_ref[-1, 0])} deg")
        print(f"  final error {_fmt(m['final_error'], 'rad')} ({_fmt(math.degrees(m['final_error']), 'deg')}), "
              f"rms {_fmt(m['rms_error'], 'rad')}, max {_fmt(m['max_error'], 'rad')}")
        print(f"  settling time {_fmt(m['settling_time'], 's')}, overshoot {_fmt(m['overshoot'], '%')}")
        print(f"  control effort {_fmt(m['control_effort'], 'N²·m²·s')}, chattering "
              f"{_fmt(m['chattering'], 'N·m/s')}, max |u| {_fmt(m['max_abs_u'], 'N·m')}")
        if diverged:
            print(f"  DIVERGED: {traj.message}")
        for path, what in ((args.save, "trajectory"), (args.plot, "plot")):
            if path is not None:
                print(f"  {what} written to {path}")
    return 1 if diverged else 0


def _add_simulate(sub):
    from .experiments import NAMES
    from .simulate import INTEGRATORS

    sim = sub.add_parser(
        "simulate", help="run one of the article's Section 7 experiments",
        description="Run a preset of the article's Section 7 (Figs. 3-9) and print its metrics.\n"
                    "Angles are joint angles in rad (the 2-DOF presets convert the article's\n"
                    "absolute angles: q = (θ1, θ2 - θ1)). Exit status 0 on a completed run,\n"
                    "1 if the run diverged, 2 on bad input.",
        epilog="presets: " + ", ".join(NAMES) + "\n\nexamples:\n"
               "  motordyn simulate pd_2dof\n"
               "  motordyn simulate ismc_4dof --backend pinocchio --disturbance matched --json\n"
               "  motordyn simulate pd_2dof --reference 0.5,-0.2 --plot pd.png --save pd.npz",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sim.add_argument("name", metavar="NAME", choices=NAMES,
                     help="preset: " + ", ".join(NAMES))
    sim.add_argument("--backend", choices=("ga", "pinocchio"), default="ga",
                     help="backend of the simulated plant (default ga)")
    sim.add_argument("--model-backend", choices=("ga", "pinocchio"), default=None,
                     help="backend of the controller's model (default: --backend)")
    sim.add_argument("--reference", type=_floats, default=None, metavar="Q1,Q2,...",
                     help="new target joint angles (rad), point-to-point presets only")
    sim.add_argument("--disturbance", choices=("none", "matched"), default=None,
                     help="matched disturbance torque (default none; 'matched' = 0.3 N·m step "
                          "at 1 s + 0.2 N·m sine at 1 Hz on every joint)")
    sim.add_argument("--mass-scale", type=_number("positive"), default=1.0, metavar="S",
                     help="scale the plant's masses (the model stays nominal; default 1)")
    sim.add_argument("--noise", type=_number("non-negative"), default=0.0, metavar="STD",
                     help="std of the measurement noise on q (rad) and q̇ (rad/s) (default 0)")
    sim.add_argument("--saturation", type=_number("positive"), default=None, metavar="U",
                     help="actuator limit |τ| <= U (N·m) (default none)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    sim.add_argument("--t-final", type=_number("positive"), default=None, metavar="T",
                     help="duration (s) (default: the preset's)")
    sim.add_argument("--dt", type=_number("positive"), default=None, metavar="DT",
                     help="integration step (s) (default: the preset's, 0.001)")
    sim.add_argument("--integrator", choices=INTEGRATORS, default=None,
                     help="default: the preset's (euler)")
    sim.add_argument("--plot", default=None, metavar="OUT.png",
                     help="write joint angles and torques vs time to a PNG")
    sim.add_argument("--save", default=None, metavar="TRAJ.npz|TRAJ.csv",
                     help="write the trajectory (.npz or .csv)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.set_defaults(run=_simulate)


# ------------------------------------------------------------------------------ bench
def _bench(args):
    from . import bench

    result = bench.run(quick=args.quick, out_dir=args.out,
                       progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(bench.to_json(result) if args.json else bench.format_report(result))
    return 0


def _add_bench(sub):
    """The ``bench`` subcommand: GA backend vs Pinocchio, as ratios (:mod:`motordyn.bench`)."""
    b = sub.add_parser(
        "bench", help="time the GA backend against Pinocchio (ratios measured in the same run)",
        description="Time every term of the GA backend against Pinocchio's raw calls in a Python "
                    "loop, in the same run, and print the ratios GA/Pinocchio, the scaling slopes "
                    "and the goals. --quick: a run of well under a minute (after compilation).",
        epilog="examples:\n  motordyn bench --quick\n  motordyn bench --quick --out bench-out --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("--quick", action="store_true",
                   help="fewer robots, batches up to 1000, no memory or cold-compile measurement")
    b.add_argument("--out", metavar="DIR", default=None,
                   help="write bench[_quick].{md,csv,json,png} to DIR")
    b.add_argument("--json", action="store_true", help="print the result as JSON")
    b.set_defaults(run=_bench)


# ------------------------------------------------------------------------------ reproduce
def _reproduce(args):
    from . import reproduce

    index = reproduce.run(args.out, quick=args.quick, executor="serial" if args.serial else None)
    print(f"wrote {index} (figures, tables and the benchmark verdict)")
    return 0


def _add_reproduce(sub):
    """The ``reproduce`` subcommand (:mod:`motordyn.reproduce`)."""
    r = sub.add_parser(
        "reproduce", help="regenerate every figure and table of comparisons/, with an index page",
        description="Run the six figure scripts of comparisons/ (the article's Figs. 3, 4, 5, 7, 8, 9, "
                    "GA and Pinocchio overlaid) and the controller benchmark, and write PNGs, "
                    "JSON/CSV/Markdown tables and an index.md linking them.",
        epilog="examples:\n  motordyn reproduce --out results\n  motordyn reproduce --quick --out /tmp/r",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--out", metavar="DIR", default="motordyn-results",
                   help="output directory (default motordyn-results)")
    r.add_argument("--quick", action="store_true",
                   help="short runs and few seeds: about a minute in all")
    r.add_argument("--serial", action="store_true",
                   help="run the benchmark cells in this process (default: a process pool)")
    r.set_defaults(run=_reproduce)


def main(argv=None):
    """Entry point of the ``motordyn`` command."""
    parser = _Parser(prog="motordyn", description="Motor-algebra robot dynamics, checked against Pinocchio.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    chk = sub.add_parser(
        "check", help="compare every GA term with Pinocchio at seeded random states",
        description="Compare every term of the motor-algebra dynamics with Pinocchio on each robot. "
                    "Exit status 0 if every term passes, 1 if any fails, 2 on bad input.",
        epilog="examples:\n  motordyn check\n  motordyn check ur5 panda --states 50\n"
               "  motordyn check path/to/robot.urdf --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    chk.add_argument("sources", nargs="*", metavar="SOURCE",
                     help="URDF path, bundled robot (" + ", ".join(BUNDLED) + ") or "
                          "example-robot-data name; default: " + " ".join(DEFAULT_ROBOTS))
    chk.add_argument("--states", type=int, default=20, help="random states per robot (default 20)")
    chk.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    chk.add_argument("--json", action="store_true", help="print the reports as JSON")
    chk.set_defaults(run=_check)
    _add_simulate(sub)
    _add_bench(sub)
    _add_reproduce(sub)
    args = parser.parse_args(argv)
    if getattr(args, "states", 1) < 1:
        parser.error("--states must be at least 1")
    return args.run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

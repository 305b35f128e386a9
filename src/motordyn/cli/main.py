"""Command line: ``motordyn check``, ``simulate``, ``bench`` and ``reproduce``.

Exit status of every command: :data:`EXIT_OK` (0) on success, :data:`EXIT_FAILED` (1) when
the work ran and a result failed (a term of ``check``, a diverged ``simulate`` run) and
:data:`EXIT_ERROR` (2) when it could not run (bad arguments, unreadable input, unwritable
output, a problem too large for the memory).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import warnings
from pathlib import Path

from motordyn.dynamics.contract import registry
from motordyn import __version__
from motordyn.cli._checks import (CannotRun, check_size, floats, integer, number, writable_dir,
                          writable_file)
from motordyn.model.robots import BUNDLED

DEFAULT_ROBOTS = BUNDLED[:2]
EXIT_OK, EXIT_FAILED, EXIT_ERROR = 0, 1, 2
EXIT_CODES = ("exit status: 0 success; 1 the command ran and a result failed (a check term, a "
              "diverged run); 2 it could not run (bad arguments or input, unwritable output, "
              "too large for the memory)")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line and exits with code 2."""

    def error(self, message):
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def _backends(text):
    """``--backends``: comma-separated registered backend names, at least two, distinct."""
    from motordyn.dynamics.contract import registry

    names = tuple(x.strip() for x in text.split(","))
    unknown = [x for x in names if x not in registry.names()]
    if unknown or len(names) < 2 or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected two or more distinct backends among {', '.join(registry.names())}, got {text!r}")
    return names


def _check(args):
    from motordyn.analysis.consistency import compare, reports_json
    from motordyn.analysis.crosscheck import compare_backends, multi_reports_json

    reports = []
    for source in args.sources or DEFAULT_ROBOTS:
        try:
            check_size(source, args.states)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                if args.backends is None:
                    reports.append(compare(source, states=args.states, seed=args.seed))
                else:
                    reports.append(compare_backends(source, args.backends, states=args.states, seed=args.seed))
        except (ValueError, CannotRun) as e:     # unreadable URDF, unknown robot, too large
            print(f"motordyn check: error: {e}", file=sys.stderr)
            return EXIT_ERROR
        except MemoryError:
            print(f"motordyn check: error: {source}: out of memory with --states {args.states}; "
                  "could not run", file=sys.stderr)
            return EXIT_ERROR
        if not args.json:
            for w in {str(w.message) for w in caught}:
                print(f"warning: {w}", file=sys.stderr)
    if args.json:
        print(reports_json(reports) if args.backends is None else multi_reports_json(reports))
    else:
        print("\n\n".join(r.format() for r in reports))
        bad = [r.source for r in reports if not r.passed]
        print(f"\n{len(reports) - len(bad)}/{len(reports)} robots pass every term"
              + (f"; failing: {', '.join(bad)}" if bad else ""))
        _note_compiling()
    return EXIT_OK if all(r.passed for r in reports) else EXIT_FAILED


def _note_compiling():
    """Say which GA terms the numpy reference computed while their kernels compile in the background."""
    background = sys.modules.get("motordyn.dynamics.ga.compiled.background")
    terms = background.compiling() if background is not None else []
    if terms:
        print(f"note: {len(terms)} of the GA backend's compiled kernels were not in numba's cache yet: the numpy "
              "reference computed their terms while a background process compiles them (minutes). Run "
              "motordyn check again then to check the compiled kernels too, or run it with "
              "MOTORDYN_COMPILE=foreground to wait for them")


# ------------------------------------------------------------------------------ simulate
def _fmt(x, unit=""):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "never" if unit == "s" else "n/a"
    return f"{x:.4g}" + (f" {unit}" if unit else "")


def _simulate(args):
    from motordyn.app import presets as experiments
    from motordyn.control.simulate import SimulationDiverged

    prog = "motordyn simulate"
    try:
        if args.plot == "":                  # --plot without a file name
            args.plot = f"{Path(args.name).stem}.png"
        if args.save is not None and Path(args.save).suffix not in (".npz", ".csv"):
            raise ValueError(f"--save: expected a .npz or .csv file name, got {args.save!r}")
        if args.plot is not None and Path(args.plot).suffix.lower() != ".png":
            raise ValueError(f"--plot: expected a .png file name, got {args.plot!r}")
        for path, option in ((args.save, "--save"), (args.plot, "--plot")):
            if path is not None:
                writable_file(path, option)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            exp, reference = _experiment(args, experiments)
            traj = exp.run(reference=reference, disturbance=args.disturbance,
                           mass_scale=args.mass_scale, noise=args.noise,
                           saturation=args.saturation, t_final=args.t_final, dt=args.dt,
                           integrator=args.integrator, seed=args.seed, record_dt=args.record_dt,
                           passive=args.passive)
        if args.save is not None:
            traj.save(args.save)
        if args.plot is not None:
            from motordyn.app.plots import run_figure
            run_figure(exp, traj, args.plot)
    except (ValueError, OSError, CannotRun) as e:   # bad values, unknown names, unwritable paths
        msg = re.sub(r"^(record_every, )?record_dt:", "--record-dt:", str(e)).replace("record_dt =", "--record-dt")
        print(f"{prog}: error: {msg}".replace("\n", " "), file=sys.stderr)
        return EXIT_ERROR
    for w in dict.fromkeys(str(w.message) for w in caught
                           if args.json or not issubclass(w.category, SimulationDiverged)):
        print(f"warning: {w}", file=sys.stderr)        # (the summary reports a divergence)
    _simulate_report(args, exp, traj)
    return EXIT_FAILED if traj.diverged.any() else EXIT_OK


def _experiment(args, experiments):
    """The run ``motordyn simulate`` asked for, and the target to pass to its ``run``.

    A preset name without ``--controller`` is the article's preset (``--gains`` overrides
    some of its gains, ``--target`` its target); anything else is a robot source run under
    ``--controller`` (default ``computed_torque``) by :func:`motordyn.app.custom.experiment`.
    """
    from motordyn.app import custom

    if args.name in experiments.NAMES and args.controller is None:
        if args.q0 is not None:
            raise ValueError("--q0: a preset starts from the article's state; give a robot "
                             "(e.g. planar_2dof) with --controller to choose the start")
        exp = experiments.get(args.name, backend=args.backend, model_backend=args.model_backend)
        if args.gains is not None:
            exp = exp.with_settings(gains=custom.parse_gains(args.gains, exp.controller, exp.gains))
        return exp, args.reference
    if args.name in experiments.NAMES:
        raise ValueError(f"--controller: {args.name} is a preset with its own controller; give a robot "
                         f"instead (e.g. {experiments.get(args.name).robot}) to choose the controller")
    exp = custom.experiment(args.name, args.controller or "computed_torque", args.gains,
                            target=args.reference, q0=args.q0,
                            t_final=2.0 if args.t_final is None else args.t_final,
                            dt=1e-3 if args.dt is None else args.dt,
                            backend=args.backend, model_backend=args.model_backend)
    return exp, None


def _simulate_report(args, exp, traj):
    """Print the metrics of a ``simulate`` run (text or one JSON object)."""
    import numpy as np

    from motordyn.app import presets as experiments
    from motordyn.control.metrics import UNITS, to_json_safe

    t_final = exp.t_final if args.t_final is None else args.t_final
    dt = exp.dt if args.dt is None else args.dt
    m = experiments.summary(traj)
    written = [(p, what) for p, what in ((args.save, "trajectory"), (args.plot, "plot")) if p is not None]
    if args.json:
        out = {"experiment": exp.name, "backend": exp.backend, "model_backend": exp.model_backend,
               "t_final": t_final, "dt": dt, "passive": bool(args.passive), "diverged": bool(traj.diverged.any()),
               "status": str(traj.status[0]), "metrics": to_json_safe(m),
               "units": {"t_final": "s", "dt": "s", **{k: UNITS[k] for k in m}}}
        print(json.dumps(out, allow_nan=False))
        for path, what in written:
            print(f"{what} written to {path}", file=sys.stderr)
        return
    from motordyn.app.custom import ARTICLE

    if exp.article == ARTICLE:        # any robot: its coordinates as they are (rad, m)
        unit = "(rad, m)"
        deg = lambda x: np.array2string(np.asarray(x), precision=4, suppress_small=True)  # noqa: E731
    else:
        unit = "deg"
        deg = lambda x: np.array2string(np.degrees(x), precision=3, suppress_small=True)  # noqa: E731
    print(f"{exp.name} ({exp.article}): {exp.description}")
    print(f"  {exp.controller.__name__} on {exp.robot}; plant {exp.backend}, model "
          f"{exp.model_backend}; {args.integrator or exp.integrator}, dt = {dt:g} s, "
          f"t_final = {t_final:g} s; disturbance {args.disturbance or 'none'}, "
          f"mass scale {args.mass_scale:g}, noise {args.noise:g}"
          + ("; passive damping and friction" if args.passive else ""))
    print(f"  q(T)   = {deg(traj.q[-1, 0])} {unit} at T = {traj.t[-1]:g} s")
    print(f"  q_d(T) = {deg(traj.q_ref[-1, 0])} {unit}")
    print(f"  final error {_fmt(m['final_error'], 'rad')} ({_fmt(math.degrees(m['final_error']), 'deg')}), "
          f"rms {_fmt(m['rms_error'], 'rad')}, max {_fmt(m['max_error'], 'rad')}")
    print(f"  settling time {_fmt(m['settling_time'], 's')}, overshoot {_fmt(m['overshoot'], '%')}")
    print(f"  control effort {_fmt(m['control_effort'], 'N²·m²·s')}, chattering "
          f"{_fmt(m['chattering'], 'N·m/s')}, max |u| {_fmt(m['max_abs_u'], 'N·m')}")
    if traj.diverged.any():
        print(f"  DIVERGED: {traj.message}")
    for path, what in written:
        print(f"  {what} written to {path}")


def _add_simulate(sub, detailed=True):
    """The ``simulate`` subcommand; its lists of presets, laws and integrators (which import the
    application layer and the simulator, 30 ms) only where it is the command run."""
    if detailed:
        from motordyn.app.custom import CONTROLLERS
        from motordyn.app.presets import NAMES
        from motordyn.control.simulate import INTEGRATORS
    else:
        CONTROLLERS, NAMES, INTEGRATORS = {}, (), None

    sim = sub.add_parser(
        "simulate", help="run an article preset, or any robot under a chosen controller",
        description="Run a preset of the article's Section 7 (Figs. 3-9), or any robot under a\n"
                    "controller of motordyn.control (--controller, --gains, --target, --q0), and\n"
                    "print its metrics. Angles are joint angles in rad (the 2-DOF presets convert\n"
                    "the article's absolute angles: q = (θ1, θ2 - θ1)). Exit status 0 on a completed run,\n"
                    "1 if the run diverged, 2 if it could not run (bad input, unwritable output,\n"
                    "a trace too large: see --record-dt).",
        epilog="presets: " + ", ".join(NAMES) + "\ncontrollers (--controller, and their default gains): "
               + "; ".join(k + (" (" + ", ".join(f"{g}={x:g}" for g, x in v[1].items()) + ")" if v[1] else "")
                           for k, v in CONTROLLERS.items()) + "\n\nexamples:\n"
               "  motordyn simulate pd_2dof\n"
               "  motordyn simulate pd_2dof --gains kp=300 --target 0.5,-0.2\n"
               "  motordyn simulate ur5 --controller computed_torque --gains kp=400,kd=40 \\\n"
               "      --target 0.5,-1,1,0,0.3,0 --t-final 1\n"
               "  motordyn simulate path/to/robot.urdf --controller pd_gravity --json\n"
               "  motordyn simulate path/to/robot.urdf --controller passive --passive --t-final 1\n"
               "  motordyn simulate ismc_4dof --backend pinocchio --disturbance matched --json\n"
               "  motordyn simulate pd_2dof --reference 0.5,-0.2 --plot pd.png --save pd.npz\n"
               "  motordyn simulate pd_2dof --plot            (writes pd_2dof.png)",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sim.add_argument("name", metavar="PRESET|ROBOT",
                     help="an article preset (" + ", ".join(NAMES) + "), or any robot source "
                          "(bundled or example-robot-data name, URDF path) run under --controller")
    sim.add_argument("--controller", default=None, metavar="LAW",
                     help="the law on a ROBOT (default computed_torque): " + ", ".join(CONTROLLERS))
    sim.add_argument("--gains", default=None, metavar="K=V,...",
                     help="gains of the law, e.g. kp=100,kd=20 (one value for every joint, or values "
                          "joined by ':', one a joint); default: the preset's, or the law's defaults")
    sim.add_argument("--q0", type=floats, default=None, metavar="Q1,Q2,...",
                     help="start configuration of a ROBOT run (default: its neutral configuration)")
    sim.add_argument("--backend", choices=registry.names(), default="ga",
                     help="backend of the simulated plant (default ga)")
    sim.add_argument("--model-backend", choices=registry.names(), default=None,
                     help="backend of the controller's model (default: --backend)")
    sim.add_argument("--target", "--reference", dest="reference", type=floats, default=None,
                     metavar="Q1,Q2,...",
                     help="target configuration (rad, m): a new target of a point-to-point preset, "
                          "or a ROBOT run's (default: its start)")
    sim.add_argument("--disturbance", choices=("none", "matched"), default=None,
                     help="matched disturbance torque (default none; 'matched' = 0.3 N·m step "
                          "at 1 s + 0.2 N·m sine at 1 Hz on every joint)")
    sim.add_argument("--mass-scale", type=number("positive"), default=1.0, metavar="S",
                     help="scale the plant's masses (the model stays nominal; default 1)")
    sim.add_argument("--noise", type=number("non-negative"), default=0.0, metavar="STD",
                     help="std of the measurement noise on q (rad) and q̇ (rad/s) (default 0)")
    sim.add_argument("--saturation", type=number("positive"), default=None, metavar="U",
                     help="actuator limit |τ| <= U (N·m) (default none)")
    sim.add_argument("--passive", action="store_true",
                     help="apply the plant's joint damping and Coulomb friction (URDF <dynamics>, MJCF "
                          "damping and frictionloss) as passive torques (default: rigid-body dynamics only)")
    sim.add_argument("--seed", type=integer("non-negative"), default=0,
                     help="seed of the noise, >= 0 (default 0)")
    sim.add_argument("--t-final", type=number("positive"), default=None, metavar="T",
                     help="duration (s) (default: the preset's)")
    sim.add_argument("--dt", type=number("positive"), default=None, metavar="DT",
                     help="integration step (s) (default: the preset's, 0.001)")
    sim.add_argument("--integrator", choices=INTEGRATORS, default=None,
                     help="default: the preset's (euler)")
    sim.add_argument("--record-dt", type=number("positive"), default=None, metavar="RDT",
                     help="record every RDT seconds, a multiple of --dt (default: every step); "
                          "bounds the trace of long fine-step runs")
    sim.add_argument("--plot", nargs="?", const="", default=None, metavar="OUT.png",
                     help="write joint angles and torques vs time to a PNG (default file name: "
                          "NAME.png, printed)")
    sim.add_argument("--save", default=None, metavar="TRAJ.npz|TRAJ.csv",
                     help="write the trajectory (.npz or .csv)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.set_defaults(run=_simulate)


# ------------------------------------------------------------------------------ bench
def _bench(args):
    from motordyn.app import bench

    if args.out is not None:
        writable_dir(args.out, "--out")
    result = bench.run(quick=args.quick, out_dir=args.out,
                       progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(bench.to_json(result) if args.json else bench.format_report(result))
    return EXIT_OK


def _add_bench(sub):
    """The ``bench`` subcommand: GA backend vs Pinocchio, as ratios (:mod:`motordyn.app.bench`)."""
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


# ------------------------------------------------------------------------------ warmup
def _warmup(args):
    import importlib.util
    if importlib.util.find_spec("numba") is None:
        raise CannotRun("numba is not installed: the numpy reference needs no compiling "
                        "(pip install 'motordyn[fast]' for the compiled kernels)")
    from motordyn.app import warmup

    def progress(task, seconds):
        print(f"  {task}: {seconds:.1f} s", flush=True)
    print(f"compiling the GA kernels into numba's cache ({len(warmup.TASKS)} groups, "
          f"{args.processes or 'one per CPU'} processes)", flush=True)
    res = warmup.warm(args.processes, progress=progress)
    print(f"done in {res['total_s']:.1f} s on {res['processes']} processes; later runs load them from the cache")
    return EXIT_OK


def _add_warmup(sub):
    """The ``warmup`` subcommand (:mod:`motordyn.app.warmup`)."""
    w = sub.add_parser(
        "warmup", help="compile every GA kernel into numba's cache (once, after installing)",
        description="Compile every numba kernel of the GA backend ahead of its first use, in "
                    "parallel worker processes, into numba's on-disk cache. Run once after "
                    "pip install: later processes load the kernels in well under a second each.",
        epilog="examples:\n  motordyn warmup\n  motordyn warmup --processes 1",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("--processes", type=integer("positive"), default=None,
                   help="worker processes (default: one per CPU available)")
    w.set_defaults(run=_warmup)


# ------------------------------------------------------------------------------ reproduce
def _reproduce(args):
    from motordyn.app import reproduce

    writable_dir(args.out, "--out")
    index = reproduce.run(args.out, quick=args.quick, executor="serial" if args.serial else None)
    print(f"wrote {index} (figures, tables and the benchmark verdict)")
    return EXIT_OK


def _add_reproduce(sub):
    """The ``reproduce`` subcommand (:mod:`motordyn.app.reproduce`)."""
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
    parser = _Parser(prog="motordyn", description="Motor-algebra robot dynamics, checked against Pinocchio.",
                     epilog=EXIT_CODES + ".")
    parser.add_argument("--version", action="version", version=f"motordyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    chk = sub.add_parser(
        "check", help="compare every GA term with Pinocchio at seeded random states",
        description="Compare every term of the motor-algebra dynamics with Pinocchio on each robot. "
                    "Exit status 0 if every term passes, 1 if any fails, 2 if it could not run "
                    "(bad input, unreadable URDF, too large for the memory).",
        epilog="examples:\n  motordyn check\n  motordyn check ur5 panda --states 50\n"
               "  motordyn check path/to/robot.urdf --json\n"
               "  motordyn check ur5 solo12 --backends ga,pinocchio,mujoco",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    chk.add_argument("sources", nargs="*", metavar="SOURCE",
                     help="URDF path, bundled robot (" + ", ".join(BUNDLED) + ") or "
                          "example-robot-data name; default: " + " ".join(DEFAULT_ROBOTS))
    chk.add_argument("--states", type=integer("positive"), default=20,
                     help="random states per robot, >= 1 (default 20)")
    chk.add_argument("--seed", type=integer("non-negative"), default=0,
                     help="seed of the random states, >= 0 (default 0)")
    chk.add_argument("--backends", type=_backends, default=None, metavar="A,B[,C...]",
                     help="compare these registered backends pairwise (one column per pair), e.g. "
                          "ga,pinocchio,mujoco (mujoco: pip install 'motordyn[mujoco]'); default: "
                          "GA against Pinocchio")
    chk.add_argument("--json", action="store_true", help="print the reports as JSON")
    chk.set_defaults(run=_check)
    words = sys.argv[1:] if argv is None else list(argv)
    _add_simulate(sub, detailed=bool(words) and words[0] == "simulate")
    _add_bench(sub)
    _add_reproduce(sub)
    _add_warmup(sub)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except CannotRun as e:
        print(f"motordyn {args.command}: error: {e}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

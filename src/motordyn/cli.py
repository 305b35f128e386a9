"""Command line: ``motordyn check``."""

from __future__ import annotations

import argparse
import sys
import warnings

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
    args = parser.parse_args(argv)
    if getattr(args, "states", 1) < 1:
        parser.error("--states must be at least 1")
    return args.run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

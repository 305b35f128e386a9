"""Checks of the command line's arguments before any work: argparse types, output paths,
and the memory a ``check`` needs (:mod:`motordyn.cli`)."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import warnings
from pathlib import Path


class CannotRun(Exception):
    """A command cannot run: reported as ``<prog>: error: <message>``, exit :data:`EXIT_ERROR`."""


def integer(kind):
    """argparse type: an integer, ``"positive"`` (>= 1) or ``"non-negative"`` (>= 0)."""
    def parse(text):
        try:
            x = int(text)
        except ValueError:
            try:                                 # "1e8": an integer in float notation
                f = float(text)
                x = int(f) if math.isfinite(f) and f == int(f) else None
            except ValueError:
                x = None
        if x is None or x < (1 if kind == "positive" else 0):
            raise argparse.ArgumentTypeError(f"expected a {kind} integer, got {text!r}")
        return x
    parse.__name__ = f"{kind} integer"
    return parse


def writable_dir(path, option):
    """Create ``path`` if needed and check that a file can be written into it."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise CannotRun(f"{option}: {path} exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=p):
            pass
    except OSError as e:
        raise CannotRun(f"{option}: cannot write into {path}: {e.strerror or e}") from None
    return p


def writable_file(path, option):
    """Check, before any work, that ``path`` can be created (its directory exists, is writable)."""
    parent = Path(path).parent
    if Path(path).is_dir():
        raise CannotRun(f"{option}: {path} is a directory")
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise CannotRun(f"{option}: cannot write {path}: directory {parent} "
                         + ("is not writable" if parent.is_dir() else "does not exist"))


def _available_memory():
    """Bytes of memory available (``MemAvailable`` of ``/proc/meminfo``), or ``None``."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_bytes(n, states):
    """Rough peak memory (bytes) of ``motordyn check`` on an ``n``-joint robot.

    Pinocchio's ``Data`` grows as ``n³`` (measured: 37, 264 and 2029 MiB at n = 100, 200
    and 400, about 32 n³ bytes); the compared terms take about ``16 n² + 256 n`` doubles per
    state (measured on ur5, 20000 states: 281 MiB above a one-state run; this gives 322).

    Parameters
    ----------
    n, states : int
        Joints and random states.

    Returns
    -------
    int
    """
    return 32 * n**3 + 8 * states * (16 * n * n + 256 * n)


def check_size(source, states):
    """Refuse, before any work, a ``check`` larger than the memory available (:class:`CannotRun`)."""
    from motordyn.model import builder
    from motordyn.model.robots import BUILT, resolve_with_flag
    from motordyn.model.mjcf import is_mjcf, read_mjcf
    from motordyn.model.urdf import read_urdf

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if str(source) in BUILT:
            n = getattr(builder, BUILT[str(source)])().robot_model().nv
        else:
            path, ff = resolve_with_flag(source)
            n = (read_mjcf(path) if is_mjcf(path) else read_urdf(path, floating_base=ff)).nv
    need, have = check_bytes(n, states), _available_memory()
    if have is not None and need > have:
        data = check_bytes(n, 0)
        raise CannotRun(f"{source}: {n} joints and --states {states} need about "
                         f"{need / 2**30:.3g} GiB ({data / 2**30:.3g} GiB of it for Pinocchio's "
                         f"data), more than the {have / 2**30:.3g} GiB available; "
                         + ("reduce --states" if need - data > data else "the robot is too large"))


def floats(text):
    """``"q1,q2,..."`` → list of floats (argparse type of ``--reference``)."""
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers (joint angles in rad), got {text!r}") from None
    if not all(math.isfinite(x) for x in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def number(kind):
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

"""Robot sources: bundled URDFs, example-robot-data names, or a path; and ``load``."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

__all__ = ["BUNDLED", "resolve", "load"]

_HERE = Path(__file__).resolve().parent
#: bundled URDFs: inside the wheel, or the repository's urdf/ in an editable install
URDF_DIR = _HERE / "urdf" if (_HERE / "urdf").is_dir() else _HERE.parents[1] / "urdf"
#: the article's robots, shipped with motordyn
BUNDLED = ("planar_2dof", "spherical_4dof", "spherical_4dof_regularized")
#: example-robot-data names whose loader entry points at another file (ur3 → ur5 upstream)
_ERD_FIX = {"ur3": ("ur_description", "urdf", "ur3_robot.urdf")}


def _erd_path(name):
    """URDF path of an example-robot-data robot, read from its loader table."""
    try:
        from example_robot_data.robots_loader import ROBOTS, getModelPath
    except ImportError as e:  # pragma: no cover - a dependency of motordyn
        raise ValueError(f"{name!r}: example-robot-data's loader is not installed ({e})") from None
    if name not in ROBOTS:
        return None
    L = ROBOTS[name]
    parts = _ERD_FIX.get(name, (L.path, L.urdf_subpath, L.urdf_filename))
    if not parts[2]:
        raise ValueError(f"{name!r}: example-robot-data describes it by SDF, not URDF")
    if getattr(L, "free_flyer", False):
        raise ValueError(f"{name!r}: a floating-base robot; motordyn models fixed-base trees")
    rel = os.path.join(*parts)
    return (Path(getModelPath(rel)) / rel).resolve()


def resolve(source):
    """Path of the URDF behind ``source``.

    Parameters
    ----------
    source : str or Path
        A URDF path, a bundled robot name (``"planar_2dof"``, ``"spherical_4dof"``,
        ``"spherical_4dof_regularized"``) or an example-robot-data name (``"ur5"``, ...).

    Returns
    -------
    Path
    """
    s = str(source)
    if s in BUNDLED:
        return URDF_DIR / f"{s}.urdf"
    p = Path(s)
    if p.suffix.lower() == ".urdf" or p.exists():
        if not p.is_file():
            from .urdf import URDFError
            raise URDFError(f"{s}: cannot read file: no such URDF file")
        return p
    found = _erd_path(s)
    if found is None:
        raise ValueError(f"{s!r}: not a URDF path, a bundled robot {BUNDLED} "
                         "or an example-robot-data robot name")
    return found


def load(source, backend="ga", *, mimic="warn", gravity=(0.0, 0.0, -9.81), fast=None):
    """Load a robot's dynamics behind the one :class:`~motordyn.Dynamics` interface.

    Parameters
    ----------
    source : str or Path
        See :func:`resolve`.
    backend : {"ga", "pinocchio"}
        ``"ga"``: motor-algebra recursion on motordyn's own reading of the URDF;
        ``"pinocchio"``: Pinocchio on the same file.  Both use the same joint order.
    mimic : {"warn", "error"}
        What to do with mimic joints (see :func:`motordyn.urdf.read_urdf`).
    gravity : array_like, shape (3,)
    fast : bool, optional
        GA backend only: use the compiled kernels (:class:`~motordyn.fast.FastGADynamics`,
        needs numba: ``pip install motordyn[fast]``) or the numpy reference recursion
        (:class:`~motordyn.ga_dynamics.GADynamics`).  Default: compiled if numba is
        installed.  Both give the same results to 1e-12.

    Returns
    -------
    Dynamics
    """
    from .ga_dynamics import GADynamics
    from .urdf import read_urdf

    if backend not in ("ga", "pinocchio"):
        raise ValueError(f"backend: expected 'ga' or 'pinocchio', got {backend!r}")
    path = resolve(source)
    model = read_urdf(path, mimic=mimic, gravity=gravity)
    if backend == "ga":
        if fast is None:
            fast = importlib.util.find_spec("numba") is not None
        if fast:
            from .fast import FastGADynamics
            return FastGADynamics(model)
        return GADynamics(model)
    from .pin_dynamics import PinocchioDynamics
    return PinocchioDynamics(path, joint_names=model.joint_names, gravity=gravity)

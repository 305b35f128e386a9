"""Robot sources: bundled URDFs, example-robot-data names, or a path.

Only where a robot comes from; :func:`motordyn.load` (:mod:`motordyn.dynamics.contract.loading`) builds its
dynamics.
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

__all__ = ["BUNDLED", "BUILT", "resolve", "resolve_with_flag", "robots"]

_HERE = Path(__file__).resolve().parent
#: bundled URDFs: inside the wheel, or the repository's urdf/ in an editable install
URDF_DIR = _HERE.parent / "urdf" if (_HERE.parent / "urdf").is_dir() else _HERE.parents[2] / "urdf"
#: the article's robots, shipped with motordyn (the last one built in code, :mod:`motordyn.model.builder`)
BUNDLED = ("planar_2dof", "spherical_4dof", "spherical_4dof_regularized", "spherical_4dof_ball")
#: bundled robots built in code: name → description factory
BUILT = {"spherical_4dof_ball": "double_spherical_pendulum"}
#: example-robot-data names whose loader entry points at another file (ur3 → ur5 upstream)
_ERD_FIX = {"ur3": ("ur_description", "urdf", "ur3_robot.urdf")}


def _erd_entry(name):
    """``(path, free_flyer)`` of an example-robot-data robot, read from its loader table, or None."""
    try:
        from example_robot_data.robots_loader import ROBOTS, getModelPath
    except ImportError as e:  # pragma: no cover - a dependency of motordyn
        raise ValueError(f"{name!r}: example-robot-data's loader is not installed ({e})") from None
    if name not in ROBOTS:
        return None
    L = ROBOTS[name]
    parts = _ERD_FIX.get(name, (L.path, L.urdf_subpath, L.urdf_filename))
    if not parts[2]:
        raise ValueError(f"{name!r}: example-robot-data describes it by SDF only ({L.path}), "
                         "and motordyn reads URDF; export it to URDF to load it")
    rel = os.path.join(*parts)
    return (Path(getModelPath(rel)) / rel).resolve(), bool(getattr(L, "free_flyer", False))


def robots():
    """The robot names :func:`motordyn.load` accepts besides a path.

    Returns
    -------
    tuple of str
        The bundled robots (:data:`BUNDLED`, the article's), then every example-robot-data robot
        described by URDF, sorted (those described by SDF only, such as cassie, are left out).

    Examples
    --------
    >>> import motordyn
    >>> "ur5" in motordyn.robots() and "planar_2dof" in motordyn.robots()
    True
    """
    from example_robot_data.robots_loader import ROBOTS
    return BUNDLED + tuple(sorted(n for n, L in ROBOTS.items() if L.urdf_filename))


def _unknown(s):
    """The error for a source that is neither a path nor a robot name, with the nearest names."""
    near = difflib.get_close_matches(s, robots(), n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(map(repr, near))}?" if near else ""
    return ValueError(f"{s!r}: not a URDF path, a bundled robot {BUNDLED} or an example-robot-data "
                      f"robot name (motordyn.robots() lists them){hint}")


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
    return resolve_with_flag(source)[0]


def resolve_with_flag(source):
    """:func:`resolve`, and the source's own free-flyer flag (example-robot-data's; else False).

    Parameters
    ----------
    source : str or Path

    Returns
    -------
    Path, bool
    """
    s = str(source)
    if s in BUILT:
        raise ValueError(f"{s!r} is built in code (motordyn.model.builder), not read from a URDF file")
    if s in BUNDLED:
        return URDF_DIR / f"{s}.urdf", False
    p = Path(s)
    if p.suffix.lower() in (".urdf", ".xml") or p.exists():
        if not p.is_file() and p.suffix.lower() == ".xml":
            from motordyn.model.mjcf import MJCFError
            raise MJCFError(f"{s}: cannot read file: no such MJCF file")
        if not p.is_file():
            from motordyn.model.urdf import URDFError
            raise URDFError(f"{s}: cannot read file: no such URDF file")
        return p, False
    found = _erd_entry(s)
    if found is None:
        raise _unknown(s)
    return found

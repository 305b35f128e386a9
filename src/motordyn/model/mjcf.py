"""MJCF reader for the GA backend, independent of MuJoCo and Pinocchio.

Reads MuJoCo's XML format (``<mujoco>``) through defusedxml: ``<include>``, ``<compiler>``
(angle, eulerseq, inertiafromgeom, settotalmass, boundmass, boundinertia, autolimits),
``<default>`` classes and ``childclass``, ``<option gravity>``, the bodies of ``<worldbody>``
with their frames, ``<inertial>`` or the geoms' inertia, their joints (hinge, slide, ball, free,
``<freejoint>``, several in one body) and linear ``<equality><joint>`` couplings, and builds a
:class:`~motordyn.model.robot_model.RobotModel` (``docs/conventions.md``, "MJCF").

The reading is one pass: :func:`read_bodies` parses the file into a list of :class:`MJCFBody`
(MuJoCo's bodies, in MuJoCo's order, with their compiled masses and inertias), :func:`read_mjcf`
walks that list into the rows of the shared builder, which makes the robot
(:func:`motordyn.model.assembly.build`, as for a URDF).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motordyn import algebra as ga
from motordyn.model._mjcf_bodies import MJCFBody, MJCFJoint, read_bodies
from motordyn.model._mjcf_xml import MJCFError
from motordyn.model.assembly import Row, TreeDescription, build
from motordyn.model.frames import FrameTable
from motordyn.model.joints import Continuous, Floating, Mimic, Prismatic, Revolute, Spherical

__all__ = ["MJCFError", "MJCFBody", "MJCFJoint", "read_bodies", "read_mjcf", "is_mjcf"]

def is_mjcf(path):
    """Whether ``path`` is an XML file whose root element is ``<mujoco>`` (read from its head).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bool
    """
    import re

    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    head = re.sub(rb"^\xef\xbb\xbf", b"", head)
    head = re.sub(rb"<\?.*?\?>|<!--.*?-->|<!DOCTYPE[^>]*>", b"", head, flags=re.S)
    return re.match(rb"\s*<mujoco[\s>/]", head) is not None


def read_mjcf(path, *, gravity=None):
    """Read an MJCF file into a :class:`~motordyn.model.robot_model.RobotModel`.

    Each MJCF joint is a body of the model, in document order (MuJoCo's): a body with several
    joints is a chain of massless bodies, one per joint, each anchored at its joint's ``pos``
    in the body frame, the last carrying the body's inertia.  A body without joints is welded
    to its parent (its inertia merged, as a URDF fixed link).  Every MJCF body, the world
    included, is a named frame.

    Parameters
    ----------
    path : str or Path
    gravity : array_like, shape (3,), optional
        Overrides the file's ``<option gravity>`` (default ``0 0 -9.81``).

    Returns
    -------
    RobotModel

    Raises
    ------
    MJCFError
        Malformed XML; a missing or cyclic include; an unknown joint type or default class; a
        missing attribute or a non-number; a repeated name; a negative mass or an inertia that
        is not positive semi-definite; a mesh geom the inertia would need; a nonlinear coupling.
    """
    path = Path(path)
    bodies, couplings, g, doc = read_bodies(path)
    if gravity is not None:
        g = np.asarray(gravity, dtype=float).reshape(3)
    rows, own = [], {0: -1}
    for k, b in enumerate(bodies[1:], start=1):
        up = own[b.parent]
        frame = b.base
        for j in b.joints:                         # each joint anchored where the ones before left it,
            frame = frame @ j.motion(-j.ref)       # its frame at q = 0 (its line unmoved by its own -ref)
            H = frame.copy()
            H[:3, 3] = frame[:3, :3] @ j.pos + frame[:3, 3]
            rows.append(Row(name=j.name, kind=_KIND[j.kind], joint=_joint_object(j), parent=up, home=H,
                            inertia=np.zeros((6, 6)), armature=j.armature, damping=j.damping,
                            frictionloss=j.frictionloss))
            up = len(rows) - 1
        own[k] = up
        if up >= 0 and b.mass > 0:
            R = b.home[:3, :3]
            rows[up].inertia = rows[up].inertia + ga.inertia(b.mass, R @ b.ipos + b.home[:3, 3], R @ b.inertia @ R.T)
    by_name = {r.name: r for r in rows}
    for f, leader, offset, multiplier in couplings:
        if f in by_name:
            by_name[f].mimic = Mimic(leader, multiplier, offset)
    home = np.array([r.home for r in rows]).reshape(-1, 4, 4)

    def fail(where, why):
        doc.fail(None, where, why)

    return build(TreeDescription(name=doc.root.get("model", path.stem), source=str(path), rows=rows,
                                 frames=_frames(bodies, own, home), gravity=g, fail=fail))


#: MJCF joint types as the builder names them (a hinge's limits make it revolute or continuous)
_KIND = {"hinge": "revolute", "slide": "prismatic", "ball": "spherical", "free": "floating"}


def _joint_object(j):
    if j.kind == "hinge":
        return Continuous(j.axis) if np.isnan(j.limits[0]) else Revolute(j.axis, *j.limits)
    if j.kind == "slide":
        return Prismatic(j.axis, *j.limits) if not np.isnan(j.limits[0]) else Prismatic(j.axis)
    return Spherical() if j.kind == "ball" else Floating()


def _frames(bodies, own, home):
    """Every MJCF body a named frame, on the model body of its last joint (or of its welded ancestor)."""
    names, on, P = [], [], []
    for k, b in enumerate(bodies):
        i = own[k]
        names.append(b.name)
        on.append(i)
        P.append(b.home if i < 0 else np.linalg.solve(home[i], b.home))
    return FrameTable(tuple(names), np.array(on, dtype=int), ga.from_matrix(np.array(P).reshape(-1, 4, 4)))

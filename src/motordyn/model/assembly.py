"""The shared builder: a parsed kinematic tree (:class:`TreeDescription`) into a :class:`RobotModel`.

Each reader parses its format and walks its own tree in its own order (the URDF reader in
urdfdom's, :mod:`motordyn.model.urdf`; the MJCF reader in MuJoCo's, :mod:`motordyn.model.mjcf`;
a :class:`~motordyn.model.builder.RobotDescription` depth first), and hands the result to
:func:`build`: one row per moving joint (a body of the model) with its joint, its parent row,
its world frame at ``q = 0``, the world spatial inertia it carries, and its file's mimic,
armature, damping and friction; and the named frames.  :func:`build` resolves the mimic
chains, checks what the readers share (finite numbers, leaders in the tree), and assembles the
model.  What a reader refuses is raised through its ``fail``, so the error names its file and
element.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motordyn import algebra as ga
from motordyn.model.joints import Floating, Mimic
from motordyn.model.notices import warn_model
from motordyn.model.robot_model import RobotModel

__all__ = ["Row", "TreeDescription", "build", "resolve_mimic", "COUPLABLE"]

#: the joint kinds a mimic joint may follow, and be
COUPLABLE = ("revolute", "continuous", "prismatic")


@dataclass
class Row:
    """One moving joint of the tree: a body of the model.

    Attributes
    ----------
    name : str
        The joint's name (the body's).
    kind : str
        ``"revolute"``, ``"continuous"``, ``"prismatic"``, ``"planar"``, ``"spherical"`` or
        ``"floating"``.
    joint : Joint
        Its joint model (:mod:`motordyn.model.joints`).
    parent : int
        The parent row, ``-1`` for the world.
    home : ndarray, shape (4, 4)
        The body's world frame at ``q = 0``.
    inertia : ndarray, shape (6, 6)
        The world spatial inertia it carries at ``q = 0`` (its links', merged).
    mimic : Mimic or None
        As the file gives it (chains are resolved by :func:`build`).
    armature, damping, frictionloss : ndarray, shape (joint.nv,)
    """

    name: str
    kind: str
    joint: object
    parent: int
    home: np.ndarray
    inertia: np.ndarray
    mimic: object = None
    armature: np.ndarray = None
    damping: np.ndarray = None
    frictionloss: np.ndarray = None


@dataclass
class TreeDescription:
    """A parsed kinematic tree, as a reader hands it to :func:`build`.

    Attributes
    ----------
    name, source : str
        The robot's name and its file.
    rows : list of Row
        In the model's body order.
    frames : FrameTable
        The named frames (:mod:`motordyn.model.frames`).
    gravity : ndarray, shape (3,)
    fail : callable
        ``fail(where, why)`` raises the reader's error, naming the file.
    kinds : dict of str → str
        Every joint of the file by name, fixed ones included, with its kind (what a mimic may
        name as its leader).
    independent_mimic : tuple of str
        Mimic joints loaded as independent joints.
    """

    name: str
    source: str
    rows: list
    frames: object
    gravity: np.ndarray
    fail: object
    kinds: dict = field(default_factory=dict)
    independent_mimic: tuple = ()


def build(desc):
    """The :class:`RobotModel` of a parsed tree.

    Parameters
    ----------
    desc : TreeDescription

    Returns
    -------
    RobotModel

    Raises
    ------
    Exception
        The reader's error (``desc.fail``): a placement or an inertia that is not finite, a mimic
        cycle, a mimic of a joint that is not revolute, continuous or prismatic, a leader that is
        not a moving joint of the tree.
    """
    rows = desc.rows
    for r in rows:                                 # huge finite numbers in a file can overflow
        if not (np.all(np.isfinite(r.home)) and np.all(np.isfinite(r.inertia))):
            desc.fail(f"joint '{r.name}'", "its placement or the inertia it carries is not finite "
                      "(overflow from a huge number in the file)")
    kinds = dict(desc.kinds, **{r.name: r.kind for r in rows})
    mimic = resolve_mimic(desc.fail, desc.source, [(r.name, r.kind, r.mimic) for r in rows], kinds)
    names = tuple(r.name for r in rows)
    for nm in names:
        m = mimic[nm]
        if m is not None and m.leader not in names:
            desc.fail(f"joint '{nm}'/mimic", f"leader joint '{m.leader}' is not a moving joint of the tree")
    home = np.array([r.home for r in rows]).reshape(-1, 4, 4)
    mass, com, inertia_com = ga.inertia_parts(np.array([r.inertia for r in rows]).reshape(-1, 6, 6))
    per_col = {key: np.concatenate([np.zeros(r.joint.nv) if getattr(r, key) is None else getattr(r, key)
                                    for r in rows] + [np.zeros(0)]) for key in ("armature", "damping", "frictionloss")}
    return RobotModel(
        name=desc.name, source=desc.source, body_names=names, joints=tuple(r.joint for r in rows),
        mimic=tuple(mimic[nm] for nm in names), parent=np.array([r.parent for r in rows], dtype=int),
        frames=ga.from_matrix(home), mass=mass, com=com, inertia_com=inertia_com,
        gravity=np.asarray(desc.gravity, dtype=float), floating_base=any(isinstance(r.joint, Floating) for r in rows),
        independent_mimic=desc.independent_mimic, named_frames=desc.frames, **per_col)


def resolve_mimic(fail, source, joints, kinds):
    """Mimic chains resolved to a leader with a coordinate: ``q = m q_L + o`` composed.

    Parameters
    ----------
    fail : callable
        ``fail(where, why)``, the reader's error.
    source : str
        The file, for the warnings.
    joints : list of (str, str, Mimic or None)
        Each moving joint's name, kind and mimic as the file gives it.
    kinds : dict of str → str
        Every joint of the file by name (fixed ones included), with its kind.

    Returns
    -------
    dict of str → Mimic or None
        By joint name.  A mimic whose leader does not exist loads as an independent joint,
        with a warning (urdfdom does not check it).
    """
    given = {name: m for name, _, m in joints}
    resolved = {}

    def leader(name, kind, seen):
        m = given.get(name)
        if m is None:
            return None
        if name in resolved:
            return resolved[name]
        where = f"joint '{name}'/mimic"
        if m.leader not in kinds:
            warn_model(f"{source}: {where}: leader joint '{m.leader}' does not exist; "
                       f"joint '{name}' loaded as an independent joint")
            given[name] = None
            return None
        if m.leader in seen:
            fail(where, f"mimic joints form a cycle ({' → '.join(seen + [m.leader])})")
        if kinds[m.leader] not in COUPLABLE:
            fail(where, f"leader joint '{m.leader}' is {kinds[m.leader]}: a mimic joint follows a "
                 "revolute, continuous or prismatic joint")
        if kind not in COUPLABLE:
            fail(where, f"a {kind} joint cannot mimic another")
        up = leader(m.leader, kinds[m.leader], seen + [m.leader])
        out = m if up is None else Mimic(up.leader, m.multiplier * up.multiplier, m.multiplier * up.offset + m.offset)
        resolved[name] = out
        return out

    return {name: leader(name, kind, [name]) for name, kind, _ in joints}

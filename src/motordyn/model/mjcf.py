"""MJCF reader for the GA backend, independent of MuJoCo and Pinocchio.

Reads MuJoCo's XML format (``<mujoco>``) through defusedxml: ``<include>``, ``<compiler>``
(angle, eulerseq, inertiafromgeom, settotalmass, boundmass, boundinertia, autolimits),
``<default>`` classes and ``childclass``, ``<option gravity>``, the bodies of ``<worldbody>``
with their frames, ``<inertial>`` or the geoms' inertia, their joints (hinge, slide, ball, free,
``<freejoint>``, several in one body) and linear ``<equality><joint>`` couplings, and builds a
:class:`~motordyn.model.robot_model.RobotModel` (``docs/conventions.md``, "MJCF").

The reading is one pass: :func:`read_bodies` parses the file into a list of :class:`MJCFBody`
(MuJoCo's bodies, in MuJoCo's order, with their compiled masses and inertias), and
:func:`read_mjcf` builds the robot from that list.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motordyn import algebra as ga
from motordyn.model._mjcf_inertia import geom_inertia
from motordyn.model._mjcf_xml import MJCFDocument, MJCFError
from motordyn.model.frames import FrameTable
from motordyn.model.joints import Continuous, Floating, Mimic, Prismatic, Revolute, Spherical
from motordyn.model.notices import warn_model
from motordyn.model.robot_model import RobotModel

__all__ = ["MJCFError", "MJCFBody", "MJCFJoint", "read_bodies", "read_mjcf", "is_mjcf"]

_TYPES = ("hinge", "slide", "ball", "free")
_NV = {"hinge": 1, "slide": 1, "ball": 3, "free": 6}
#: elements inside a body that would change the tree, refused rather than misread
_REFUSED = ("frame", "attach", "replicate", "composite", "flexcomp")


@dataclass
class MJCFJoint:
    """One MJCF joint: type, anchor and axis in its body's frame, limits and passive parameters."""

    name: str
    kind: str
    pos: np.ndarray
    axis: np.ndarray
    limits: tuple
    armature: np.ndarray
    damping: np.ndarray
    frictionloss: np.ndarray


@dataclass
class MJCFBody:
    """One MJCF body as MuJoCo compiles it.

    Attributes
    ----------
    name : str
    parent : int
        MuJoCo's body index of the parent (``0`` the world; this body's index is its place in
        the list returned by :func:`read_bodies`).
    home : ndarray, shape (4, 4)
        World placement at ``qpos0``-free home (every joint at zero; a free body at the origin).
    joints : list of MJCFJoint
    mass : float
    ipos : ndarray, shape (3,)
        Centre of mass in the body frame.
    inertia : ndarray, shape (3, 3)
        About the centre of mass, body-frame axes.
    """

    name: str
    parent: int
    home: np.ndarray
    joints: list = field(default_factory=list)
    mass: float = 0.0
    ipos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    error: str = None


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
    head = re.sub(rb"<\?.*?\?>|<!--.*?-->|<!DOCTYPE[^>]*>", b"", head, flags=re.S)
    return re.match(rb"\s*<mujoco[\s>/]", head) is not None


def read_bodies(path):
    """Parse an MJCF file into its bodies, its equality couplings and its gravity.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bodies : list of MJCFBody
        MuJoCo's bodies in MuJoCo's order (document order, depth first), the world first.
    couplings : list of (str, str, float, float)
        ``(follower, leader, offset, multiplier)`` of each active ``<equality><joint>``.
    gravity : ndarray, shape (3,)
    doc : MJCFDocument
    """
    doc = MJCFDocument(path)
    gravity = np.array([0.0, 0.0, -9.81])
    for el in doc.root.iter("option"):
        if el.get("gravity") is not None:
            gravity = doc.floats(el, "gravity", "<option>", 3)
    world = doc.root.findall("worldbody")
    bodies = [MJCFBody("world", -1, np.eye(4))]
    names = {"body": {"world"}, "joint": set()}
    for wb in world:
        for child in wb:
            if child.tag in _REFUSED:
                doc.fail(child, f"worldbody/<{child.tag}>", f"<{child.tag}> is not read by motordyn yet")
            if child.tag == "joint" or child.tag == "freejoint":
                doc.fail(child, f"worldbody/<{child.tag}>", "the world body cannot have joints")
        for el in wb.findall("body"):
            _body(doc, el, 0, np.eye(4), None, bodies, names, 1)
    _unnamed(bodies, names)
    _bounds(doc, bodies)
    return bodies, _couplings(doc, bodies), gravity, doc


def _body(doc, el, parent, oMp, childclass, bodies, names, depth):
    """One body and, depth first, its children (MuJoCo's body order)."""
    k = len(bodies)
    name = el.get("name")
    where = f"body '{name}'" if name else f"body #{k} (unnamed)"
    if name is not None:
        if name in names["body"]:
            doc.fail(el, where, "repeated body name")
        names["body"].add(name)
    for child in el:
        if child.tag in _REFUSED:
            doc.fail(child, f"{where}/<{child.tag}>", f"<{child.tag}> is not read by motordyn yet")
    childclass = el.get("childclass", childclass)
    if childclass is not None and childclass not in doc.classes:
        doc.fail(el, where, f"unknown default class {childclass!r} (childclass)")
    joints = []
    for j in el:
        if j.tag in ("joint", "freejoint"):
            joints.append(_joint(doc, j, where, childclass, names))
    if any(j.kind == "free" for j in joints):
        if len(joints) > 1:
            doc.fail(el, where, "a free joint must be the body's only joint")
        if depth > 1:
            doc.fail(el, where, "a free joint is allowed only in a body of <worldbody> (MuJoCo's rule)")
        home = np.eye(4)                               # the free joint's q is the world pose
    else:
        home = oMp @ doc.placement(el, where)
    b = MJCFBody(name, parent, home, joints)
    bodies.append(b)
    _inertia(doc, el, where, childclass, b)
    for c in el.findall("body"):
        _body(doc, c, k, home, childclass, bodies, names, depth + 1)


def _joint(doc, el, where, childclass, names):
    """One ``<joint>`` or ``<freejoint>``, defaults resolved."""
    name = el.get("name")
    jw = f"{where}/joint '{name}'" if name else f"{where}/joint (unnamed)"
    if el.tag == "freejoint":
        a = dict(el.attrib, type="free")
    else:
        a = doc.attributes(el, jw, childclass)
    kind = a.get("type", "hinge")
    if kind not in _TYPES:
        doc.fail(el, jw, f"unknown joint type {kind!r} (expected one of {', '.join(_TYPES)})")
    if name is not None:
        if name in names["joint"]:
            doc.fail(el, jw, "repeated joint name")
        names["joint"].add(name)
    if doc.floats(el, "ref", jw, 1, (0.0,), attrs=a)[0] != 0 and kind in ("hinge", "slide"):
        doc.fail(el, jw, "a nonzero 'ref' (a reference configuration other than 0) is not read yet")
    axis = doc.floats(el, "axis", jw, 3, (0.0, 0.0, 1.0), attrs=a)
    if kind in ("hinge", "slide"):
        if not np.linalg.norm(axis) > 1e-12:
            doc.fail(el, jw, f"zero axis {axis.tolist()}")
        axis = axis / np.linalg.norm(axis)
    pos = doc.floats(el, "pos", jw, 3, (0.0, 0.0, 0.0), attrs=a) if kind != "free" else np.zeros(3)
    limited = doc.keyword(el, "limited", jw, ("auto", "true", "false")) if "limited" in el.attrib else \
        a.get("limited", "auto")
    if limited not in ("auto", "true", "false"):
        doc.fail(el, jw, f"limited={limited!r}: expected one of auto, true, false")
    if limited == "auto":
        limited = "true" if (doc.compiler.autolimits and "range" in a) else "false"
    limits = (np.nan, np.nan)
    if limited == "true" and kind in ("hinge", "slide"):
        lo, hi = doc.floats(el, "range", jw, 2, (0.0, 0.0), attrs=a)
        if lo > hi:
            doc.fail(el, jw, f"range {lo} {hi}: the lower limit is above the upper one")
        limits = tuple(doc.compiler.angle([lo, hi])) if kind == "hinge" else (lo, hi)
    nv = _NV[kind]
    extra = {}
    for key in ("armature", "damping", "frictionloss"):
        v = doc.floats(el, key, jw, None, (0.0,), attrs=a if el.tag == "joint" else {})
        if len(v) not in (1, nv):
            doc.fail(el, jw, f"attribute {key}: expected 1 or {nv} numbers, got {len(v)}")
        if np.any(v < 0):
            doc.fail(el, jw, f"negative {key} {v.tolist()}")
        extra[key] = np.broadcast_to(v, (nv,)).astype(float)
    return MJCFJoint(name, kind, pos, axis, limits, **extra)


def _inertia(doc, el, where, childclass, b):
    """The body's mass, centre and inertia: its ``<inertial>``, or its geoms (``inertiafromgeom``)."""
    mode = doc.compiler.inertiafromgeom
    inertial = el.find("inertial")
    if inertial is not None and mode != "true":
        iw = where + "/inertial"
        b.mass = doc.floats(inertial, "mass", iw, 1)[0]
        if b.mass < 0:
            doc.fail(inertial, iw, f"negative mass {b.mass}")
        H = doc.placement(inertial, iw)
        if inertial.get("pos") is None:
            doc.fail(inertial, iw, "missing required attribute 'pos'")
        if "fullinertia" in inertial.attrib:
            if "diaginertia" in inertial.attrib:
                doc.fail(inertial, iw, "both diaginertia and fullinertia given")
            xx, yy, zz, xy, xz, yz = doc.floats(inertial, "fullinertia", iw, 6)
            I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        else:
            I = np.diag(doc.floats(inertial, "diaginertia", iw, 3))
        ev = np.linalg.eigvalsh(I)
        if ev[0] < -1e-12 * max(1.0, abs(ev[-1])):
            doc.fail(inertial, iw, f"inertia is not positive semi-definite (eigenvalues {ev.tolist()})")
        b.ipos, b.inertia = H[:3, 3], H[:3, :3] @ I @ H[:3, :3].T
        return
    if mode == "false":
        b.ipos = doc.floats(el, "pos", where, 3, (0.0, 0.0, 0.0))        # MuJoCo's quirk, below
        return
    lo, hi = doc.compiler.inertiagrouprange
    parts = []
    for g in el.findall("geom"):
        gname = g.get("name")
        gw = f"{where}/geom '{gname}'" if gname else f"{where}/geom #{len(parts)} (unnamed)"
        a = doc.attributes(g, gw, childclass)
        group = int(doc.floats(g, "group", gw, 1, (0.0,), attrs=a)[0])
        if not lo <= group <= hi:
            continue
        if a.get("type", "sphere") == "mesh":
            doc.fail(g, gw, f"mesh geom {a.get('mesh', '')!r}: the body's inertia would need the mesh, "
                     "which motordyn does not read yet; give the body an <inertial>")
        parts.append(geom_inertia(doc, g, gw, a))
    m = sum(p[0] for p in parts)
    if not parts:      # MuJoCo puts the centre of a body without inertial or geoms at the body's pos
        b.ipos = doc.floats(el, "pos", where, 3, (0.0, 0.0, 0.0))       # (felt once boundmass gives it mass)
        return
    if m <= 0:
        return
    c = sum(p[0] * p[1] for p in parts) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in parts:
        d = ci - c
        I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    b.mass, b.ipos, b.inertia = m, c, I


def _bounds(doc, bodies):
    """``boundmass`` and ``boundinertia`` on every body but the world, then ``settotalmass``."""
    cp = doc.compiler
    for b in bodies[1:]:
        b.mass = max(b.mass, cp.boundmass)
        if cp.boundinertia > 0:
            ev, V = np.linalg.eigh(b.inertia)
            b.inertia = V @ np.diag(np.maximum(ev, cp.boundinertia)) @ V.T
    if cp.settotalmass > 0:
        total = sum(b.mass for b in bodies[1:])
        if total > 0:
            s = cp.settotalmass / total
            for b in bodies[1:]:
                b.mass, b.inertia = b.mass * s, b.inertia * s


def _unnamed(bodies, names):
    """Deterministic names: ``body_<k>`` (MuJoCo's body index), ``joint_<k>`` (MuJoCo's joint index)."""
    k = 0
    for i, b in enumerate(bodies):
        if b.name is None:
            b.name = _fresh(f"body_{i}", names["body"])
        for j in b.joints:
            if j.name is None:
                j.name = _fresh(f"joint_{k}", names["joint"])
            k += 1


def _fresh(base, taken):
    name = base
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _couplings(doc, bodies):
    """Active ``<equality><joint>`` elements as ``(follower, leader, offset, multiplier)``."""
    joints = {j.name: j for b in bodies for j in b.joints}
    out = []
    for eq in doc.root.iter("equality"):
        for el in eq:
            where = f"equality/<{el.tag}>" + (f" '{el.get('name')}'" if el.get("name") else "")
            if el.tag != "joint":
                warn_model(f"{doc.file_of(el)}: {where}: equality constraints other than <joint> are not "
                           "part of the rigid-body terms (MuJoCo's M and bias do not see them either): ignored")
                continue
            if el.get("active", "true") == "false":
                continue
            j1, j2 = el.get("joint1"), el.get("joint2")
            if j1 is None:
                doc.fail(el, where, "missing required attribute 'joint1'")
            for nm in (j1, j2):
                if nm is not None and nm not in joints:
                    doc.fail(el, where, f"unknown joint {nm!r}")
            if j2 is None:
                doc.fail(el, where, f"joint '{j1}' held fixed (no joint2): not read yet")
            c = doc.floats(el, "polycoef", where, 5, (0.0, 1.0, 0.0, 0.0, 0.0))
            if np.any(c[2:] != 0):
                doc.fail(el, where, f"polycoef {c.tolist()}: only a linear coupling (c2 = c3 = c4 = 0) is read")
            for nm in (j1, j2):
                if joints[nm].kind not in ("hinge", "slide"):
                    doc.fail(el, where, f"joint '{nm}' is {joints[nm].kind}: a coupling joins hinge or slide joints")
            if any(o[0] == j1 for o in out):
                doc.fail(el, where, f"joint '{j1}' is joint1 of two couplings")
            out.append((j1, j2, float(c[0]), float(c[1])))
    return out


class _Adapter:
    """What :func:`motordyn.model.urdf._resolve_mimic` needs of a reader: the path and ``fail``."""

    def __init__(self, path):
        self.path = path

    def fail(self, where, why):
        raise MJCFError(f"{self.path}: {where}: {why}")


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
    rows, own, N = [], {0: -1}, []                 # rows: (joint, parent row, world frame 4x4)
    for k, b in enumerate(bodies[1:], start=1):
        up = own[b.parent]
        for j in b.joints:
            H = b.home.copy()
            H[:3, 3] = b.home[:3, :3] @ j.pos + b.home[:3, 3]
            rows.append((j, up, H))
            N.append(np.zeros((6, 6)))
            up = len(rows) - 1
        own[k] = up
        if up >= 0 and b.mass > 0:
            R = b.home[:3, :3]
            N[up] = N[up] + ga.inertia(b.mass, R @ b.ipos + b.home[:3, 3], R @ b.inertia @ R.T)
    names = tuple(r[0].name for r in rows)
    mim = {f: Mimic(l, mu, off) for f, l, off, mu in couplings}
    mim = _resolve(path, rows, mim)
    for nm, m in mim.items():
        if m.leader not in names:
            raise MJCFError(f"{path}: joint '{nm}': leader joint '{m.leader}' is not a joint of the tree")
    home = np.array([r[2] for r in rows]).reshape(-1, 4, 4)
    Ns = np.array(N).reshape(-1, 6, 6)
    mass = Ns[:, 3, 3]
    safe = np.where(mass > 0, mass, 1.0)
    com = np.stack([Ns[:, 2, 4], Ns[:, 0, 5], Ns[:, 1, 3]], axis=-1) / safe[:, None]
    inertia_com = Ns[:, :3, :3] - ga.inertia(mass, com, np.zeros((len(rows), 3, 3)))[:, :3, :3]
    per_col = {key: np.concatenate([getattr(r[0], key) for r in rows] + [np.zeros(0)])
               for key in ("armature", "damping", "frictionloss")}
    arm = [r[0].name for r in rows if np.any(r[0].armature)]
    if arm:
        warn_model(f"{path}: armature read and stored (RobotModel.armature) but not yet included in the "
                   f"dynamics terms: joints {', '.join(repr(a) for a in arm)}")
    frames = _frames(bodies, own, home)
    return RobotModel(
        name=doc.root.get("model", path.stem), source=str(path), body_names=names,
        joints=tuple(_joint_object(r[0]) for r in rows), mimic=tuple(mim.get(nm) for nm in names),
        parent=np.array([r[1] for r in rows], dtype=int), frames=ga.from_matrix(home),
        mass=mass, com=com, inertia_com=inertia_com, gravity=g,
        floating_base=any(r[0].kind == "free" for r in rows), named_frames=frames, **per_col)


def _resolve(path, rows, mim):
    """Coupling chains resolved to a leader with a coordinate (the URDF reader's rule)."""
    from motordyn.model.urdf import _resolve_mimic

    kind = {"hinge": "revolute", "slide": "prismatic", "ball": "spherical", "free": "floating"}
    js = [dict(name=r[0].name, kind=kind[r[0].kind], mimic=mim.get(r[0].name)) for r in rows]
    _resolve_mimic(_Adapter(path), js)
    return {j["name"]: j["mimic"] for j in js if j["mimic"] is not None}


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

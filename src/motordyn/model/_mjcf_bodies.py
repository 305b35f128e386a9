"""Parsing an MJCF file into MuJoCo's bodies: frames, joints, inertias, couplings (for :mod:`motordyn.model.mjcf`).

Each body's mass, centre and inertia are what MuJoCo's compiler makes of the file (its
``<inertial>``, or its geoms' by ``inertiafromgeom``, then ``boundmass``, ``boundinertia`` and
``settotalmass``), so that the tests compare them with ``body_mass``, ``body_ipos`` and
``body_inertia`` one by one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motordyn.model._mjcf_inertia import SHAPES, geom_inertia
from motordyn.model._mjcf_xml import MJCFDocument
from motordyn.model.notices import warn_model

__all__ = ["MJCFBody", "MJCFJoint", "read_bodies"]

_TYPES = ("hinge", "slide", "ball", "free")
_NV = {"hinge": 1, "slide": 1, "ball": 3, "free": 6}
#: elements inside a body that would change the tree, refused rather than misread
_REFUSED = ("frame", "attach", "replicate", "composite", "flexcomp")


@dataclass
class MJCFJoint:
    """One MJCF joint: type, anchor and axis in its body's frame, limits and passive parameters.

    Parameters
    ----------
    name : str
    kind : {"hinge", "slide", "ball", "free"}
    pos, axis : ndarray, shape (3,)
        Anchor and (unit) axis in the body frame.
    limits : (float, float)
        In radians or metres; ``nan`` where not limited.
    armature, damping, frictionloss : ndarray, shape (nv,)
        One per degree of freedom of the joint.
    ref : float
        A hinge's or slide's ``ref`` (radians or metres): its coordinate in the file's pose.
    """

    name: str
    kind: str
    pos: np.ndarray
    axis: np.ndarray
    limits: tuple
    armature: np.ndarray
    damping: np.ndarray
    frictionloss: np.ndarray
    ref: float = 0.0

    def motion(self, theta):
        """The joint's motion by ``theta`` in its body's frame.

        Parameters
        ----------
        theta : float
            Radians (hinge) or metres (slide).

        Returns
        -------
        ndarray, shape (4, 4)
            A turn about the axis through ``pos`` (hinge), a shift along it (slide); the
            identity for a ball or free joint.
        """
        H = np.eye(4)
        if self.kind == "hinge":
            a, c, s = self.axis, np.cos(theta), np.sin(theta)
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            H[:3, :3] = np.eye(3) + s * K + (1 - c) * K @ K
            H[:3, 3] = self.pos - H[:3, :3] @ self.pos
        elif self.kind == "slide":
            H[:3, 3] = theta * self.axis
        return H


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
        World placement at home: every hinge and slide at 0, every ball at the identity, and a
        free body at the world origin (its joint frame is the world: :func:`read_mjcf`).  Where a
        joint has a ``ref``, home is the file's pose moved by ``-ref`` (``base`` is the file's).
    base : ndarray, shape (4, 4)
        World placement with this body's joints at their ``ref`` (its parent at home): the
        frame its first joint is anchored in.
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
    base: np.ndarray = None
    mass: float = 0.0
    ipos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))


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
            _body(doc, el, 0, np.eye(4), None, bodies, names, 1, True)
    _unnamed(bodies, names)
    _bounds(doc, bodies)
    _moving_mass(doc, bodies)
    return bodies, _couplings(doc, bodies), gravity, doc


def _body(doc, el, parent, oMp, childclass, bodies, names, depth, static):
    """One body and, depth first, its children (MuJoCo's body order); ``static``: no joint above it."""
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
    for i, a in enumerate(joints):
        if a.kind == "ball" and any(b.kind in ("ball", "hinge") for b in joints[i + 1:]):
            doc.fail(el, where, f"ball joint '{a.name or '(unnamed)'}' followed by a rotation in the same body "
                     "(MuJoCo refuses it)")
    if any(j.kind == "free" for j in joints):
        if len(joints) > 1:
            doc.fail(el, where, "a free joint must be the body's only joint")
        if depth > 1:
            doc.fail(el, where, "a free joint is allowed only in a body of <worldbody> (MuJoCo's rule)")
        home = base = np.eye(4)                        # the free joint's q is the world pose
    else:
        home = base = oMp @ doc.placement(el, where)
        for j in joints:                               # q = 0 is the file's pose moved by -ref
            home = home @ j.motion(-j.ref)
    b = MJCFBody(name, parent, home, joints, base)
    bodies.append(b)
    static = static and not joints
    _inertia(doc, el, where, childclass, b, static)
    for c in el.findall("body"):
        _body(doc, c, k, home, childclass, bodies, names, depth + 1, static)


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
    ref = doc.floats(el, "ref", jw, 1, (0.0,), attrs=a)[0] if kind in ("hinge", "slide") else 0.0
    if kind == "hinge":
        ref = float(doc.compiler.angle(ref))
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
    return MJCFJoint(name, kind, pos, axis, limits, **extra, ref=float(ref))


def _inertia(doc, el, where, childclass, b, static):
    """The body's mass, centre and inertia: its ``<inertial>``, or its geoms (``inertiafromgeom``).

    A body welded to the world (``static``) whose inertia would need a geom not read here (a
    mesh, a plane, a shell) gets ``nan``: it plays no part in the dynamics (and ``settotalmass``
    then refuses the file).
    """
    mode = doc.compiler.inertiafromgeom
    inertial = el.find("inertial")
    if inertial is not None and mode != "true" or mode == "false":
        _check_geoms(doc, el, where, childclass)          # unused for the inertia, still checked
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
        if ev[0] + ev[1] < ev[2] - 1e-15:             # MuJoCo's rule (mjMINVAL); balanceinertia is not read
            doc.fail(inertial, iw, f"principal moments {ev.tolist()} break the triangle inequality "
                     "A + B >= C (MuJoCo refuses them too)")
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
        unread = (a.get("type", "sphere") not in (*SHAPES, "mesh")) or a.get("shellinertia", "false") == "true"
        if unread and static:
            b.mass, b.ipos, b.inertia = np.nan, np.full(3, np.nan), np.full((3, 3), np.nan)
            return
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


def _check_geoms(doc, el, where, childclass):
    """The primitive geoms of a body whose inertia does not come from them, checked as MuJoCo
    checks them (a size not positive, coinciding ``fromto`` points, a negative mass)."""
    for k, g in enumerate(el.findall("geom")):
        gname = g.get("name")
        gw = f"{where}/geom '{gname}'" if gname else f"{where}/geom #{k} (unnamed)"
        a = doc.attributes(g, gw, childclass)
        if a.get("type", "sphere") in SHAPES and a.get("shellinertia", "false") != "true":
            geom_inertia(doc, g, gw, a)


#: MuJoCo's smallest mass and principal inertia of a moving body (``mjMINVAL``)
MINVAL = 1e-15


def _weighs(b, children):
    """MuJoCo's rule on a body: its mass and principal inertias all at least :data:`MINVAL`, or a
    child welded to it (no joint) that passes the rule."""
    if not (np.isfinite(b.mass) and np.isfinite(b.inertia).all()):
        return True                                    # refused later, by the builder, with its reason
    if b.mass >= MINVAL and np.linalg.eigvalsh(b.inertia)[0] >= MINVAL:
        return True
    return any(not c.joints and _weighs(c, children) for c in children[id(b)])


def _moving_mass(doc, bodies):
    """Refuse a body with joints that weighs nothing by MuJoCo's rule (:func:`_weighs`), as MuJoCo does."""
    children = {id(b): [] for b in bodies}
    for b in bodies[1:]:
        children[id(bodies[b.parent])].append(b)
    for b in bodies[1:]:
        if b.joints and not np.isnan(b.mass) and not _weighs(b, children):
            doc.fail(None, f"body '{b.name}'", f"a moving body (joint '{b.joints[0].name}') whose mass {b.mass:g} "
                     f"or principal inertia is below {MINVAL:g}, with no welded child body that weighs more: its "
                     "motion is undefined (MuJoCo refuses it too: 'mass and inertia of moving bodies must be "
                     "larger than mjMINVAL'); give it an <inertial> or a geom")


def _bounds(doc, bodies):
    """``boundmass`` and ``boundinertia`` on every body but the world, then ``settotalmass``."""
    cp = doc.compiler
    for b in bodies[1:]:
        if np.isnan(b.mass):
            continue
        b.mass = max(b.mass, cp.boundmass)
        if cp.boundinertia > 0:
            ev, V = np.linalg.eigh(b.inertia)
            b.inertia = V @ np.diag(np.maximum(ev, cp.boundinertia)) @ V.T
    if cp.settotalmass > 0:
        unknown = [b.name for b in bodies[1:] if np.isnan(b.mass)]
        if unknown:
            doc.fail(None, "<compiler settotalmass>", f"the total mass needs the mass of body '{unknown[0]}', "
                     "whose inertia needs a geom motordyn does not read yet (a mesh?)")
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
            # MuJoCo's q1 - ref1 = c0 + c1 (q2 - ref2), in q (MuJoCo's qpos): q1 = c1 q2 + c0 + ref1 - c1 ref2
            out.append((j1, j2, float(c[0] + joints[j1].ref - c[1] * joints[j2].ref), float(c[1])))
    return out

"""URDF reader for the GA backend, independent of Pinocchio.

Reads links (inertial origin, mass, inertia) and joints (revolute, continuous, prismatic,
fixed: origin, axis, parent, child, limits, mimic) and builds a :class:`RobotModel`: a
kinematic tree whose bodies are the moving links, with every link hanging from a fixed
joint merged into its parent body.  All home-configuration quantities are in the world
frame (the root link's frame).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from defusedxml import ElementTree as ET
from defusedxml.common import DefusedXmlException

from . import algebra as ga

__all__ = ["URDFError", "RobotModel", "read_urdf", "rpy_matrix"]

MOVING = ("revolute", "continuous", "prismatic")
REFUSED = ("floating", "planar")
STANDARD_GRAVITY = 9.81


class URDFError(ValueError):
    """A URDF file that cannot be read: names the file, the element and the reason."""


@dataclass(frozen=True)
class RobotModel:
    """A fixed-base kinematic tree read from a URDF, at its home configuration ``q = 0``.

    Joints are numbered in depth-first order from the root (children in document order),
    so ``parent[i] < i``; body ``i`` is the child link of joint ``i`` together with every
    link fixed to it.  All vectors are in the world (root link) frame.

    Attributes
    ----------
    name, source : str
        Robot name and the file it was read from.
    joint_names, joint_types : tuple of str
        ``joint_types[i]`` is ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
    parent : ndarray of int, shape (n,)
        Parent joint of each joint, ``-1`` for the fixed base.
    screws : ndarray, shape (n, 6)
        Joint screw lines ``L_i(0)``, angular-first: ``[a; p × a]`` for a revolute joint
        with unit axis ``a`` through ``p``, ``[0; a]`` for a prismatic one.
    frames : ndarray, shape (n, 8)
        Motors of the body frames (the joint frames) at home, world frame.
    mass : ndarray, shape (n,)
    com : ndarray, shape (n, 3)
        Centre of mass of each body at home, world frame.
    inertia_com : ndarray, shape (n, 3, 3)
        Rotational inertia of each body about its centre of mass, world axes, at home.
    gravity : ndarray, shape (3,)
        Gravitational acceleration (default ``(0, 0, -9.81)``, Pinocchio's).
    lower, upper : ndarray, shape (n,)
        Joint limits, ``nan`` where the URDF gives none.
    mimic : tuple of str
        Joints the URDF declares as mimic joints (loaded as independent joints).
    """

    name: str
    source: str
    joint_names: tuple
    joint_types: tuple
    parent: np.ndarray
    screws: np.ndarray
    frames: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia_com: np.ndarray
    gravity: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    mimic: tuple = field(default=())

    @property
    def n(self):
        """Number of joints (= number of moving bodies)."""
        return len(self.joint_names)

    @property
    def ancestors(self):
        """Boolean matrix ``A[i, j]``: joint ``i`` is ``j`` or one of its ancestors."""
        A = np.eye(self.n, dtype=bool)
        for j in range(self.n):
            p = self.parent[j]
            if p >= 0:
                A[:, j] |= A[:, p]
        return A


def rpy_matrix(rpy):
    """URDF roll-pitch-yaw (fixed axes x, y, z) → rotation matrix ``Rz(y) Ry(p) Rx(r)``.

    Parameters
    ----------
    rpy : array_like, shape (3,)
        Roll, pitch, yaw (rad).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


class _Reader:
    """Attribute access that turns every failure into a :class:`URDFError`."""

    def __init__(self, path):
        self.path = path

    def fail(self, where, why):
        raise URDFError(f"{self.path}: {where}: {why}")

    def attr(self, el, key, where, default=None):
        val = el.get(key)
        if val is None:
            if default is None:
                self.fail(where, f"missing required attribute '{key}'")
            return default
        return val

    def floats(self, el, key, where, count, default=None):
        text = self.attr(el, key, where, None if default is None else "")
        if text == "" and default is not None:
            return np.array(default, dtype=float)
        try:
            vals = np.array([float(x) for x in text.split()])
        except ValueError:
            self.fail(where, f"attribute {key}={text!r} is not a list of {count} numbers")
        if vals.shape != (count,) or not np.all(np.isfinite(vals)):
            self.fail(where, f"attribute {key}={text!r} is not a list of {count} finite numbers")
        return vals

    def origin(self, el, where):
        """Homogeneous matrix of an optional ``<origin xyz rpy>`` child (identity if absent)."""
        o = el.find("origin")
        H = np.eye(4)
        if o is not None:
            H[:3, :3] = rpy_matrix(self.floats(o, "rpy", where + "/origin", 3, (0, 0, 0)))
            H[:3, 3] = self.floats(o, "xyz", where + "/origin", 3, (0, 0, 0))
        return H

    def inertial(self, link, where):
        """``(mass, com, I_com)`` of a link in its own frame; massless if no ``<inertial>``."""
        el = link.find("inertial")
        if el is None:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        where += "/inertial"
        H = self.origin(el, where)
        m_el = el.find("mass")
        if m_el is None:
            self.fail(where, "missing <mass>")
        m = self.floats(m_el, "value", where + "/mass", 1)[0]
        if m < 0:
            self.fail(where + "/mass", f"negative mass {m}")
        i_el = el.find("inertia")
        if i_el is None:
            self.fail(where, "missing <inertia>")
        xx, xy, xz, yy, yz, zz = (self.floats(i_el, k, where + "/inertia", 1)[0]
                                  for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        Ic = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        ev = np.linalg.eigvalsh(Ic)
        scale = max(1.0, np.abs(ev).max())
        if ev[0] < -1e-12 * scale:
            self.fail(where + "/inertia", f"inertia is not positive semi-definite (eigenvalues {ev})")
        if ev[0] + ev[1] < ev[2] - 1e-9 * scale:
            warnings.warn(f"{self.path}: {where}/inertia: principal moments {ev} break the "
                          "triangle inequality (not a physical rigid body); loaded as given",
                          stacklevel=4)
        R = H[:3, :3]
        return m, H[:3, 3], R @ Ic @ R.T


def _parse(path):
    try:
        return ET.parse(str(path)).getroot()
    except ET.ParseError as e:
        raise URDFError(f"{path}: malformed XML: {e}") from None
    except DefusedXmlException as e:
        raise URDFError(f"{path}: refused unsafe XML: {e!r}") from None
    except OSError as e:
        raise URDFError(f"{path}: cannot read file: {e.strerror}") from None


def read_urdf(path, *, mimic="warn", gravity=(0.0, 0.0, -STANDARD_GRAVITY)):
    """Read a fixed-base URDF into a :class:`RobotModel`.

    Parameters
    ----------
    path : str or Path
    mimic : {"warn", "error"}
        Mimic joints load as independent joints, as Pinocchio's reader does, with a warning
        naming them; ``"error"`` refuses them.
    gravity : array_like, shape (3,)
        Gravitational acceleration in the world frame.

    Returns
    -------
    RobotModel

    Raises
    ------
    URDFError
        Malformed XML; a floating, planar or unknown joint type; a missing attribute or a
        non-number; an unknown link; a link with two parents, a cycle or several roots; a
        negative mass or an inertia that is not positive semi-definite.
    """
    path = Path(path)
    rd = _Reader(path)
    root = _parse(path)
    if root.tag != "robot":
        rd.fail(f"<{root.tag}>", "root element is not <robot>")
    links = {}
    for el in root.findall("link"):
        name = rd.attr(el, "name", "<link>")
        if name in links:
            rd.fail(f"link '{name}'", "duplicate link name")
        links[name] = el
    joints, child_of = [], {}
    for el in root.findall("joint"):
        name = rd.attr(el, "name", "<joint>")
        where = f"joint '{name}'"
        kind = rd.attr(el, "type", where)
        if kind in REFUSED:
            rd.fail(where, f"joint type '{kind}' is not supported (fixed-base trees of "
                    "revolute, continuous, prismatic and fixed joints only)")
        if kind not in MOVING + ("fixed",):
            rd.fail(where, f"unknown joint type '{kind}'")
        ends = []
        for tag in ("parent", "child"):
            e = el.find(tag)
            if e is None:
                rd.fail(where, f"missing <{tag}>")
            link = rd.attr(e, "link", f"{where}/{tag}")
            if link not in links:
                rd.fail(f"{where}/{tag}", f"unknown link '{link}'")
            ends.append(link)
        if ends[1] in child_of:
            rd.fail(where, f"link '{ends[1]}' has two parents "
                    f"(joints '{child_of[ends[1]][0]}' and '{name}')")
        if kind == "fixed":
            axis = np.array([1.0, 0.0, 0.0])
        else:
            ax = el.find("axis")
            axis = (np.array([1.0, 0.0, 0.0]) if ax is None
                    else rd.floats(ax, "xyz", where + "/axis", 3))
            if np.linalg.norm(axis) < 1e-12:
                rd.fail(where + "/axis", "zero axis")
            axis = axis / np.linalg.norm(axis)
        lim = el.find("limit")
        lo, hi = np.nan, np.nan
        if lim is not None and kind in ("revolute", "prismatic"):
            lo = rd.floats(lim, "lower", where + "/limit", 1, (0.0,))[0]
            hi = rd.floats(lim, "upper", where + "/limit", 1, (0.0,))[0]
        is_mimic = el.find("mimic") is not None and kind != "fixed"
        child_of[ends[1]] = (name, len(joints))
        joints.append(dict(name=name, kind=kind, parent=ends[0], child=ends[1],
                           H=rd.origin(el, where), axis=axis, lo=lo, hi=hi, mimic=is_mimic))
    if not links:
        rd.fail("<robot>", "no <link> elements")
    roots = [name for name in links if name not in child_of]
    if len(roots) != 1:
        rd.fail("<robot>", f"expected one root link, found {len(roots)} "
                f"({', '.join(roots) if roots else 'every link has a parent: a cycle'})")
    mimics = tuple(j["name"] for j in joints if j["mimic"])
    if mimics and mimic == "error":
        rd.fail(f"joint '{mimics[0]}'", "mimic joints refused (mimic='error'): " + ", ".join(mimics))
    if mimics:
        warnings.warn(f"{path}: mimic joints loaded as independent joints: "
                      + ", ".join(f"joint '{m}'" for m in mimics),
                      stacklevel=2)
    return _build(rd, root.get("name", path.stem), links, joints, roots[0], gravity)


def _build(rd, name, links, joints, root, gravity):
    """Depth-first walk from the root: world home frames, screws and merged inertias."""
    children = {}
    for k, j in enumerate(joints):
        children.setdefault(j["parent"], []).append(k)
    body_N = []          # home world inertia map of each body (additive over merged links)
    rows = []
    stack = [(root, np.eye(4), None, -1)]
    seen = set()
    while stack:                      # pre-order: a body is numbered when first visited
        link, oMl, j, body = stack.pop()
        seen.add(link)
        if j is not None and j["kind"] != "fixed":
            a = oMl[:3, :3] @ j["axis"]
            L = np.r_[np.zeros(3), a] if j["kind"] == "prismatic" else np.r_[a, np.cross(oMl[:3, 3], a)]
            rows.append((j, body, L, oMl))
            body_N.append(np.zeros((6, 6)))
            body = len(rows) - 1
        m, c, Ic = rd.inertial(links[link], f"link '{link}'")
        R = oMl[:3, :3]
        if body >= 0:                 # links fixed to the base do not move: dropped
            body_N[body] += ga.inertia(m, R @ c + oMl[:3, 3], R @ Ic @ R.T)
        for k in reversed(children.get(link, [])):
            stack.append((joints[k]["child"], oMl @ joints[k]["H"], joints[k], body))
    unreached = [n for n in links if n not in seen]
    if unreached:
        rd.fail(f"link '{unreached[0]}'", "not reachable from the root (a cycle)")
    N = np.array(body_N).reshape(-1, 6, 6)
    mass = N[:, 3, 3]
    safe = np.where(mass > 0, mass, 1.0)
    com = np.stack([N[:, 2, 4], N[:, 0, 5], N[:, 1, 3]], axis=-1) / safe[:, None]
    inertia_com = N[:, :3, :3] - ga.inertia(mass, com, np.zeros((len(rows), 3, 3)))[:, :3, :3]
    return RobotModel(
        name=name, source=str(rd.path),
        joint_names=tuple(r[0]["name"] for r in rows),
        joint_types=tuple(r[0]["kind"] for r in rows),
        parent=np.array([r[1] for r in rows], dtype=int),
        screws=np.array([r[2] for r in rows]).reshape(-1, 6),
        frames=ga.from_matrix(np.array([r[3] for r in rows]).reshape(-1, 4, 4)),
        mass=mass, com=com, inertia_com=inertia_com,
        gravity=np.asarray(gravity, dtype=float),
        lower=np.array([r[0]["lo"] for r in rows]), upper=np.array([r[0]["hi"] for r in rows]),
        mimic=tuple(r[0]["name"] for r in rows if r[0]["mimic"]),
    )

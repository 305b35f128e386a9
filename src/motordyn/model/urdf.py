"""URDF reader for the GA backend, independent of Pinocchio.

Reads links (inertial origin, mass, inertia) and joints (revolute, continuous, prismatic,
planar, floating, fixed: origin, axis, parent, child, limits, mimic) in one pass over the file,
walks the tree in urdfdom's order, and hands it to the shared builder
(:func:`motordyn.model.assembly.build`), which makes the
:class:`~motordyn.model.robot_model.RobotModel`: a kinematic tree whose bodies are the moving
links, with every link hanging from a fixed joint merged into its parent body.  Every link is
kept as a named frame (:mod:`motordyn.model.frames`): its body, or the world, and its placement
on it.  All home-configuration quantities are in the world frame (the root link's frame).

What it tolerates, as urdfdom does: elements and attributes of other tools' namespaces
(``drake:acceleration``) are ignored; a robot without a moving joint loads with no bodies.
Numbers are read as urdfdom reads them (ASCII decimal, optional exponent).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motordyn import algebra as ga
from motordyn.model._urdf_xml import URDFError, _parse, _Reader, rpy_matrix
from motordyn.model.assembly import Row, TreeDescription, build
from motordyn.model.frames import from_links
from motordyn.model.joints import JOINT_TYPES, Floating, Mimic
from motordyn.model.notices import warn_model
from motordyn.model.robot_model import RobotModel

__all__ = ["URDFError", "RobotModel", "read_urdf", "rpy_matrix", "INERTIA_TOLERANCE"]

MOVING = ("revolute", "continuous", "prismatic", "planar", "floating")
STANDARD_GRAVITY = 9.81
#: a principal moment below ``-INERTIA_TOLERANCE × s``, ``s`` the largest principal moment of any
#: link of the robot, makes an inertia "not positive semi-definite"; smaller violations warn
INERTIA_TOLERANCE = 1e-6
def read_urdf(path, *, mimic="couple", gravity=(0.0, 0.0, -STANDARD_GRAVITY), floating_base=None,
              strict=True):
    """Read a URDF tree into a :class:`~motordyn.model.robot_model.RobotModel`.

    Parameters
    ----------
    path : str or Path
    mimic : {"couple", "independent", "error"}
        ``"couple"``: a mimic joint follows its leader, ``q = multiplier · q_leader +
        offset``, with no coordinate of its own (chains resolved); ``"independent"``: mimic
        joints load as independent joints, with a warning naming them; ``"error"`` refuses
        them.  ``"warn"`` is an alias of ``"independent"``.
    gravity : array_like, shape (3,)
        Gravitational acceleration in the world frame.
    floating_base : bool, optional
        Add a floating joint (named ``root_joint``, as Pinocchio's free-flyer) between the
        world and the root link.  Default: no (a URDF that declares its own floating joint
        is floating anyway).
    strict : bool
        Refuse an inertia that is not positive semi-definite (beyond
        :data:`INERTIA_TOLERANCE` relative to the robot's largest principal moment); with
        ``strict=False`` it loads with a warning.

    Returns
    -------
    RobotModel

    Raises
    ------
    URDFError
        Malformed XML; an unknown joint type; a missing attribute or a non-number; an
        unknown or duplicate link or joint name; a link with two parents, a cycle or several
        roots; a negative mass; an inertia that is not positive semi-definite (``strict``);
        a mimic joint whose leader is missing, fixed, multi-DOF or circular.
    """
    if mimic == "warn":
        mimic = "independent"
    if mimic not in ("couple", "independent", "error"):
        raise ValueError(f"mimic: expected 'couple', 'independent' or 'error', got {mimic!r}")
    path = Path(path)
    rd = _Reader(path)
    root = _parse(path)
    if root.tag != "robot":
        rd.fail(f"<{root.tag}>", "root element is not <robot>")
    rd.attr(root, "name", "<robot>")                   # urdfdom refuses a robot without a name
    links = {}
    for el in root.findall("link"):
        name = rd.attr(el, "name", "<link>")
        if name == "":
            rd.fail("<link>", "empty link name (urdfdom refuses it)")
        if name in links:
            rd.fail(f"link '{name}'", "duplicate link name")
        links[name] = rd.inertial(el, f"link '{name}'")          # (mass, centre, inertia), read once
    joints, child_of, names = [], {}, set()
    for el in root.findall("joint"):
        joints.append(_joint(rd, el, links, child_of, names))
    if not links:
        rd.fail("<robot>", "no <link> elements")
    roots = [name for name in links if name not in child_of]
    if len(roots) != 1:
        rd.fail("<robot>", f"expected one root link, found {len(roots)} "
                f"({', '.join(roots) if roots else 'every link has a parent: a cycle'})")
    mimics = [j for j in joints if j["mimic"] is not None]
    if mimics and mimic == "error":
        rd.fail(f"joint '{mimics[0]['name']}'", "mimic joints refused (mimic='error'): "
                + ", ".join(j["name"] for j in mimics))
    if mimics and mimic == "independent":
        warn_model(f"{path}: mimic joints loaded as independent joints: "
                      + ", ".join(f"joint '{j['name']}'" for j in mimics))
        for j in mimics:
            j["mimic"] = None
    rows, frames = _walk(rd, links, joints, roots[0], bool(floating_base), strict)
    return build(TreeDescription(
        name=root.get("name", path.stem), source=str(path), rows=rows, frames=frames, gravity=gravity,
        fail=rd.fail, kinds={j["name"]: j["kind"] for j in joints},
        independent_mimic=tuple(j["name"] for j in mimics) if mimic == "independent" else ()))


def _joint(rd, el, links, child_of, names):
    """One ``<joint>`` as a dict; checks names, type, ends, axis, limits and mimic."""
    name = rd.attr(el, "name", "<joint>")
    where = f"joint '{name}'"
    if name in names:
        rd.fail(where, "duplicate joint name")
    names.add(name)
    kind = rd.attr(el, "type", where)
    if kind not in MOVING + ("fixed",):
        rd.fail(where, f"unknown joint type '{kind}' (expected one of {', '.join(MOVING + ('fixed',))})")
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
        rd.fail(where, f"link '{ends[1]}' has two parents (joints '{child_of[ends[1]]}' and '{name}')")
    child_of[ends[1]] = name
    axis = rd.axis(el, where) if kind in ("revolute", "continuous", "prismatic", "planar") else None
    if kind == "planar" and abs(abs(axis[2]) - 1.0) > 1e-12:
        warn_model(f"{rd.path}: {where}: planar axis {axis.tolist()} is not z; the plane is the "
                      "joint frame's xy-plane, as Pinocchio and urdfdom take it")
    lim = el.find("limit")
    lo, hi = np.nan, np.nan
    if lim is None and kind in ("revolute", "prismatic"):
        rd.fail(where, f"missing <limit> (urdfdom requires one on a {kind} joint)")
    if lim is not None:                                # urdfdom parses it on every joint type
        rd.numbers(lim, where + "/limit", required=("effort", "velocity"))
        lo = rd.floats(lim, "lower", where + "/limit", 1, (0.0,))[0]
        hi = rd.floats(lim, "upper", where + "/limit", 1, (0.0,))[0]
        if kind not in ("revolute", "prismatic"):
            lo, hi = np.nan, np.nan
    damping, friction = _check_joint_extras(rd, el, where)
    mim = None
    m_el = el.find("mimic")
    if m_el is not None and kind != "fixed":
        mim = Mimic(rd.attr(m_el, "joint", where + "/mimic"),
                    rd.floats(m_el, "multiplier", where + "/mimic", 1, (1.0,))[0],
                    rd.floats(m_el, "offset", where + "/mimic", 1, (0.0,))[0])
    return dict(name=name, kind=kind, parent=ends[0], child=ends[1], H=rd.origin(el, where),
                axis=axis, lo=lo, hi=hi, mimic=mim, damping=damping, friction=friction)


def _check_joint_extras(rd, el, where):
    """The numbers of ``<safety_controller>``, ``<calibration>`` and ``<dynamics>``, as urdfdom checks them;
    returns ``<dynamics>``'s ``(damping, friction)`` (0 where not given)."""
    e = el.find("safety_controller")
    if e is not None:
        rd.numbers(e, where + "/safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position"),
                   ("k_velocity",))
    e = el.find("calibration")
    if e is not None:
        rd.numbers(e, where + "/calibration", ("rising", "falling"))
    e = el.find("dynamics")
    if e is not None:
        if e.get("damping") is None and e.get("friction") is None:
            rd.fail(where + "/dynamics", "neither 'damping' nor 'friction' given (urdfdom refuses it)")
        rd.numbers(e, where + "/dynamics", ("damping", "friction"))
        return tuple(rd.floats(e, key, where + "/dynamics", 1, (0.0,))[0] for key in ("damping", "friction"))
    return 0.0, 0.0


def _walk(rd, links, joints, root, floating_base, strict):
    """Depth-first walk from the root: the moving joints' rows (world home frames, merged
    inertias) and the named frames, for :func:`motordyn.model.assembly.build`.

    The joint order is urdfdom's, hence Pinocchio's: urdfdom keeps a robot's joints in a
    ``std::map`` keyed by name, so each link's child joints (fixed ones included) come
    sorted by name, compared byte by byte (UTF-8: code-point order, ``"B" < "_u" < "b" <
    "j10" < "j2"``); the walk visits a child's whole subtree before the next sibling, and a
    fixed joint's subtree in its own place among its siblings.  The document order plays no
    part.
    """
    children = {}
    for k, j in enumerate(joints):
        children.setdefault(j["parent"], []).append(k)
    for ks in children.values():      # urdfdom's order: a link's child joints sorted by name
        ks.sort(key=lambda k: joints[k]["name"].encode("utf-8"))
    body_N, rows, inertias, visited, body_link = [], [], [], [], []
    stack = [(root, np.eye(4), None, -1)]
    if floating_base:
        stack = [(root, np.eye(4), dict(name="root_joint", kind="floating", axis=None, lo=np.nan,
                                        hi=np.nan, mimic=None, damping=0.0, friction=0.0), -1)]
    seen = set()
    while stack:                      # pre-order: a body is numbered when first visited
        link, oMl, j, body = stack.pop()
        seen.add(link)
        if j is not None and j["kind"] != "fixed":
            rows.append((j, body, oMl))
            body_N.append(np.zeros((6, 6)))
            body = len(rows) - 1
            body_link.append(link)
        visited.append((link, body, oMl))           # every link a named frame, on its body
        m, c, Ic = links[link]
        inertias.append((link, m, Ic, body))
        R = oMl[:3, :3]
        if not np.all(np.isfinite(oMl)):
            rd.fail(f"link '{link}'", "its placement overflows (origins too far from the root)")
        if body >= 0:                 # links fixed to the world do not move: dropped
            with np.errstate(over="ignore", invalid="ignore"):
                body_N[body] = body_N[body] + ga.inertia(m, R @ c + oMl[:3, 3], R @ Ic @ R.T)
            if not np.all(np.isfinite(body_N[body])):
                rd.fail(f"link '{link}'/inertial", "its inertia about the root overflows "
                        "(mass, moments or centre of mass too large)")
        for k in reversed(children.get(link, [])):
            stack.append((joints[k]["child"], oMl @ joints[k]["H"], joints[k], body))
    unreached = [n for n in links if n not in seen]
    if unreached:
        rd.fail(f"link '{unreached[0]}'", "not reachable from the root (a cycle)")
    _check_inertias(rd, inertias, strict)
    out = []
    for (j, parent, H), N in zip(rows, body_N):
        joint = _joint_object(j)
        out.append(Row(name=j["name"], kind=j["kind"], joint=joint, parent=parent, home=H, inertia=N,
                       mimic=j["mimic"], damping=np.full(joint.nv, j["damping"]),
                       frictionloss=np.full(joint.nv, j["friction"])))
    home = np.array([r[2] for r in rows]).reshape(-1, 4, 4)
    return out, from_links(visited, body_link, home)


def _joint_object(j):
    cls = JOINT_TYPES[j["kind"]]
    if cls is Floating or j["kind"] == "planar":
        return cls()
    return cls(j["axis"], j["lo"], j["hi"]) if j["kind"] != "continuous" else cls(j["axis"])


def _check_inertias(rd, inertias, strict):
    """Positive semi-definiteness and the triangle inequality, relative to the robot's scale.

    The scale ``s`` is the largest principal moment of any link.  An eigenvalue below
    ``-INERTIA_TOLERANCE · s`` is refused (``strict``) or loaded with a warning; a smaller
    negative eigenvalue (a link too light to matter, e.g. 1e-6 kg antennas) loads with a
    warning naming the link.
    """
    evs = [(link, m, np.linalg.eigvalsh(Ic), body) for link, m, Ic, body in inertias]
    scale = max([ev[-1] for _, _, ev, _ in evs] + [0.0])
    tol = INERTIA_TOLERANCE * scale
    tiny, bad, triangle = [], [], []
    for link, m, ev, body in evs:
        if ev[0] < -tol:
            bad.append((link, ev))
        elif ev[0] < 0:
            tiny.append(link)
        if ev[0] + ev[1] < ev[2] - max(tol, 1e-9 * ev[2]):
            triangle.append(link)
    if bad and strict:
        link, ev = bad[0]
        rd.fail(f"link '{link}'/inertial/inertia",
                f"inertia is not positive semi-definite (eigenvalues {ev}; tolerance {tol:.2g} kg·m², "
                f"{INERTIA_TOLERANCE:g} of the robot's largest principal moment); strict=False loads it")
    if bad:
        warn_model(f"{rd.path}: inertias not positive semi-definite, loaded as given (strict=False): "
                      + ", ".join(f"link '{b[0]}'" for b in bad))
    if tiny:
        warn_model(f"{rd.path}: inertias with a negative eigenvalue within {tol:.2g} kg·m² "
                      f"({INERTIA_TOLERANCE:g} of the robot's largest principal moment), loaded as given: "
                      + ", ".join(f"link '{t}'" for t in tiny))
    if triangle:
        warn_model(f"{rd.path}: principal moments break the triangle inequality (not a physical "
                      "rigid body), loaded as given: " + ", ".join(f"link '{t}'" for t in triangle))

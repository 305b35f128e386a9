"""Robots written in code, for chains that URDF cannot express (ball joints among them).

One :class:`RobotDescription` makes both backends: the GA backend's
:class:`~motordyn.model.robot_model.RobotModel` by motordyn's own composition of frames and
inertias, and the Pinocchio model through Pinocchio's own API (``Model.addJoint``,
``appendBodyToJoint``), so that the two are still two independent constructions.

>>> import numpy as np, motordyn
>>> from motordyn.model.builder import RobotDescription
>>> d = RobotDescription("ball_pendulum")
>>> d.add_body("ball", "spherical", mass=1.0, com=[0, 0, -1.0])
>>> dyn = motordyn.load(d)
>>> dyn.nq, dyn.nv
(4, 3)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motordyn import algebra as ga
from motordyn.model.assembly import Row, TreeDescription, build
from motordyn.model.joints import JOINT_TYPES
from motordyn.model.urdf import rpy_matrix

__all__ = ["RobotDescription", "Body", "double_spherical_pendulum"]


@dataclass(frozen=True)
class Body:
    """One body of a :class:`RobotDescription` and the joint that carries it.

    Attributes
    ----------
    name : str
        The joint's (and body's) name.
    kind : str
        ``"revolute"``, ``"continuous"``, ``"prismatic"``, ``"spherical"``, ``"planar"``
        or ``"floating"``.
    parent : int
        Index of the parent body, ``-1`` for the world.
    placement : ndarray, shape (4, 4)
        The joint frame in the parent body's frame.
    axis : ndarray, shape (3,)
        Joint axis in the joint frame (one-line joints).
    mass : float
    com : ndarray, shape (3,)
        Centre of mass in the body (joint) frame.
    inertia : ndarray, shape (3, 3)
        Rotational inertia about the centre of mass, body-frame axes.
    """

    name: str
    kind: str
    parent: int
    placement: np.ndarray
    axis: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray


class RobotDescription:
    """A kinematic tree described in code; ``motordyn.load(description, backend)`` builds it.

    Parameters
    ----------
    name : str
    floating_base : bool
        Whether the first body is a floating joint on the world (informational; add it
        with ``add_body(..., "floating")``).
    """

    def __init__(self, name, floating_base=False):
        self.name = str(name)
        self.floating_base = bool(floating_base)
        self.bodies = []

    def add_body(self, name, kind, parent=None, *, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0),
                 axis=(0.0, 0.0, 1.0), mass=0.0, com=(0.0, 0.0, 0.0), inertia=None):
        """Add a body on a joint; returns its index.

        Parameters
        ----------
        name : str
            The joint's name (unique).
        kind : str
            A joint type of :data:`motordyn.model.joints.JOINT_TYPES`.
        parent : str or int, optional
            The parent body (name or index); default the world.
        xyz, rpy : array_like, shape (3,)
            The joint frame in the parent's frame, as a URDF ``<origin>``.
        axis : array_like, shape (3,)
            Axis of a revolute, continuous or prismatic joint, in the joint frame.
        mass : float
            kg, non-negative.
        com : array_like, shape (3,)
            Centre of mass in the joint frame (m).
        inertia : array_like, shape (3, 3), optional
            About the centre of mass (kg·m²), symmetric positive semi-definite; default zero
            (a point mass).

        Returns
        -------
        int
        """
        if kind not in JOINT_TYPES:
            raise ValueError(f"kind: expected one of {sorted(JOINT_TYPES)}, got {kind!r}")
        if any(b.name == name for b in self.bodies):
            raise ValueError(f"name: a body named {name!r} exists already")
        if parent is None:
            p = -1
        elif isinstance(parent, str):
            names = [b.name for b in self.bodies]
            if parent not in names:
                raise ValueError(f"parent: no body named {parent!r} (have {names})")
            p = names.index(parent)
        else:
            p = int(parent)
            if not -1 <= p < len(self.bodies):
                raise ValueError(f"parent: no body {p}")
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"mass: expected a non-negative number, got {mass}")
        I = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float).reshape(3, 3)
        if not np.allclose(I, I.T) or np.linalg.eigvalsh(I)[0] < -1e-12 * max(1.0, np.abs(I).max()):
            raise ValueError(f"inertia: expected a symmetric positive semi-definite 3x3 matrix, got {I.tolist()}")
        a = np.asarray(axis, dtype=float)
        if not np.linalg.norm(a) > 0:
            raise ValueError(f"axis: expected a non-zero vector, got {a.tolist()}")
        H = np.eye(4)
        H[:3, :3], H[:3, 3] = rpy_matrix(np.asarray(rpy, dtype=float)), np.asarray(xyz, dtype=float)
        self.bodies.append(Body(str(name), kind, p, H, a / np.linalg.norm(a), float(mass),
                                np.asarray(com, dtype=float).reshape(3), I))
        return len(self.bodies) - 1

    # ------------------------------------------------------------------ the GA backend's model
    def robot_model(self, gravity=(0.0, 0.0, -9.81)):
        """motordyn's :class:`~motordyn.model.robot_model.RobotModel` of the description.

        Parameters
        ----------
        gravity : array_like, shape (3,)

        Returns
        -------
        RobotModel
        """
        order = self._depth_first()
        new = {old: k for k, old in enumerate(order)}
        rows = []
        for old in order:
            b = self.bodies[old]
            parent = -1 if b.parent < 0 else new[b.parent]
            oMi = (np.eye(4) if parent < 0 else rows[parent].home) @ b.placement
            cls = JOINT_TYPES[b.kind]
            R = oMi[:3, :3]
            rows.append(Row(name=b.name, kind=b.kind, joint=cls(b.axis) if cls.nq == 1 and cls.nv == 1 else cls(),
                            parent=parent, home=oMi,
                            inertia=ga.inertia(b.mass, R @ b.com + oMi[:3, 3], R @ b.inertia @ R.T)))

        def fail(where, why):
            raise ValueError(f"RobotDescription {self.name!r}: {where}: {why}")

        return build(TreeDescription(name=self.name, source=f"<builder {self.name}>", rows=rows, frames=None,
                                     gravity=gravity, fail=fail))

    def _depth_first(self):
        children = {}
        for k, b in enumerate(self.bodies):
            children.setdefault(b.parent, []).append(k)
        out, stack = [], list(reversed(children.get(-1, [])))
        while stack:
            k = stack.pop()
            out.append(k)
            stack.extend(reversed(children.get(k, [])))
        return out

    # ------------------------------------------------------------------ Pinocchio's model
    def pinocchio_model(self, gravity=(0.0, 0.0, -9.81)):
        """The same robot built through Pinocchio's own API (for the Pinocchio backend).

        Parameters
        ----------
        gravity : array_like, shape (3,)

        Returns
        -------
        pinocchio.Model
            Its joints named as the bodies, in depth-first order; each joint has a joint frame
            and a body frame of that name (the body's named frame).
        """
        import pinocchio as pin

        model = pin.Model()
        model.gravity.linear = np.asarray(gravity, dtype=float)
        jid = {}
        for old in self._depth_first():
            b = self.bodies[old]
            parent = 0 if b.parent < 0 else jid[b.parent]
            placement = pin.SE3(b.placement[:3, :3].copy(), b.placement[:3, 3].copy())
            jid[old] = model.addJoint(parent, _pin_joint(pin, b), placement, b.name)
            model.appendBodyToJoint(jid[old], pin.Inertia(b.mass, b.com, b.inertia), pin.SE3.Identity())
            model.addBodyFrame(b.name, jid[old], pin.SE3.Identity(), model.addJointFrame(jid[old]))
        return model


def _pin_joint(pin, b):
    if b.kind in ("revolute", "continuous", "prismatic"):
        axis = b.axis.copy()
        if b.kind == "revolute":
            return pin.JointModelRevoluteUnaligned(axis)
        if b.kind == "continuous":
            return pin.JointModelRevoluteUnboundedUnaligned(axis)
        return pin.JointModelPrismaticUnaligned(axis)
    return {"spherical": pin.JointModelSpherical, "planar": pin.JointModelPlanar,
            "floating": pin.JointModelFreeFlyer}[b.kind]()


def double_spherical_pendulum(l1=1.2, l2=1.2, m1=0.25, m2=0.25, radius=0.05):
    """The article's 4-DOF double spherical pendulum (Fig. 6) with two true ball joints.

    Table I parameters by default: masses ``m1``, ``m2`` at the link ends, ``q = 0`` hanging
    straight down.  Each mass is a solid sphere of ``radius`` (``I = 2/5 m r²``, as in
    ``spherical_4dof_regularized``): with point masses a ball joint could spin its link about
    the link's own axis at no cost, and ``M`` would be singular everywhere.  Unlike
    ``spherical_4dof`` (two revolute joints per ball, singular at a polar angle of 0), its
    mass matrix is then regular everywhere.  ``q`` is two quaternions ``(x, y, z, w)``;
    ``v`` the two balls' angular velocities in their joint frames.

    Parameters
    ----------
    l1, l2 : float
        Link lengths (m).
    m1, m2 : float
        Masses (kg).
    radius : float
        Radius of the solid spheres (m).

    Returns
    -------
    RobotDescription
    """
    d = RobotDescription("spherical_4dof_ball")
    I1, I2 = (0.4 * m * radius**2 * np.eye(3) for m in (m1, m2))
    d.add_body("ball1", "spherical", mass=m1, com=(0.0, 0.0, -l1), inertia=I1)
    d.add_body("ball2", "spherical", "ball1", xyz=(0.0, 0.0, -l1), mass=m2, com=(0.0, 0.0, -l2), inertia=I2)
    return d

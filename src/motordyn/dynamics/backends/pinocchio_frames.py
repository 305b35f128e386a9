"""Frames and centroidal terms of the Pinocchio backend, from Pinocchio's own algorithms.

Frames are Pinocchio's ``BODY`` frames (one per URDF link), found by name; every placement is
Pinocchio's (``data.oMf``), never motordyn's.  The frame terms call ``framesForwardKinematics``,
``computeFrameJacobian``, ``getFrameVelocity``, ``getFrameAcceleration`` /
``getFrameClassicalAcceleration`` and ``getFrameJacobianTimeVariation``; the centroidal terms
``computeTotalMass``, ``centerOfMass``, ``jacobianCenterOfMass``, ``ccrba``,
``computeCentroidalMomentum`` and ``computeCentroidalMapTimeVariation``.  Pinocchio's references
are motordyn's (``pin.ReferenceFrame``) and its rows linear first, so nothing is converted;
mimic joints are reduced by the coupling (``J G``).  Mixed into
:class:`~motordyn.dynamics.backends.pinocchio.PinocchioDynamics`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["PinocchioFrames", "PinocchioCentroidal", "body_frames"]

_REFERENCE = {"world": pin.ReferenceFrame.WORLD, "local": pin.ReferenceFrame.LOCAL,
              "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}


def body_frames(model, jids, names=None, source=""):
    """Pinocchio's ``BODY`` frames: those named ``names``, or by default each joint's own link first.

    The default order is motordyn's (:mod:`motordyn.model.frames`): for each joint of ``jids``
    in turn, the body frame that hangs directly from its joint frame (the child link of a
    URDF joint), then every other body frame in Pinocchio's order.

    Parameters
    ----------
    model : pinocchio.Model
    jids : sequence of int
        The bodies' joint ids, in body order.
    names : sequence of str, optional
        The frames (motordyn's reading), looked up by name.
    source : str

    Returns
    -------
    names : tuple of str
    fids : list of int

    Raises
    ------
    ValueError
        A name that is not a body frame of Pinocchio's model.
    """
    frames = model.frames
    body = [k for k, f in enumerate(frames) if f.type == pin.FrameType.BODY]
    if names is not None:
        missing = [n for n in names if not model.existFrame(n, pin.FrameType.BODY)]
        if missing:
            raise ValueError(f"{source}: frame_names: not body frames of Pinocchio's model: {missing[:5]}"
                             + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""))
        return tuple(names), [model.getFrameId(n, pin.FrameType.BODY) for n in names]
    first = []
    for j in jids:
        own = [k for k in body if frames[k].parentJoint == j and frames[frames[k].parentFrame].type
               == pin.FrameType.JOINT and k not in first]
        first += own[:1]
    fids = first + [k for k in body if k not in first]
    return tuple(frames[k].name for k in fids), fids


class PinocchioFrames:
    """Frame terms (capability ``"frames"``), each state by Pinocchio."""

    def _frame_placements(self, q):
        m, fids = self.model, self._fids

        def f(d, q):
            pin.framesForwardKinematics(m, d, q)
            return [d.oMf[k].homogeneous for k in fids]
        return self._map(f, (len(fids), 4, 4), q)

    def _frame_placement(self, q, k):
        m, fid = self.model, self._fids[k]

        def f(d, q):
            pin.forwardKinematics(m, d, q)
            return pin.updateFramePlacement(m, d, fid).homogeneous
        return self._map(f, (4, 4), q)

    def _frame_jacobian(self, q, k, reference):
        m, fid, rf = self.model, self._fids[k], _REFERENCE[reference]
        return self._vjac(self._map(lambda d, q: pin.computeFrameJacobian(m, d, q, fid, rf), (6, m.nv), q))

    def _frame_velocity(self, q, v, k, reference):
        m, fid, rf = self.model, self._fids[k], _REFERENCE[reference]

        def f(d, q, v):
            pin.forwardKinematics(m, d, q, v)
            return pin.getFrameVelocity(m, d, fid, rf).vector
        return self._map(f, (6,), q, v)

    def _frame_acceleration(self, q, v, a, k, reference, classical):
        m, fid, rf = self.model, self._fids[k], _REFERENCE[reference]
        get = pin.getFrameClassicalAcceleration if classical else pin.getFrameAcceleration

        def f(d, q, v, a):
            pin.forwardKinematics(m, d, q, v, a)
            return get(m, d, fid, rf).vector
        return self._map(f, (6,), q, v, a)

    def _frame_jacobian_dot(self, q, v, k, reference):
        m, fid, rf = self.model, self._fids[k], _REFERENCE[reference]

        def f(d, q, v):
            pin.computeJointJacobiansTimeVariation(m, d, q, v)
            pin.updateFramePlacement(m, d, fid)
            return pin.getFrameJacobianTimeVariation(m, d, fid, rf)
        return self._vjac(self._map(f, (6, m.nv), q, v))


class PinocchioCentroidal:
    """Centre-of-mass and centroidal terms (capabilities ``"centroidal"``, ``"centroidal_rate"``)."""

    def _total_mass(self):
        return pin.computeTotalMass(self.model)

    def _center_of_mass(self, q):
        m = self.model
        return self._map(lambda d, q: pin.centerOfMass(m, d, q).copy(), (3,), q)

    def _com_velocity(self, q, v):
        m = self.model

        def f(d, q, v):
            pin.centerOfMass(m, d, q, v)
            return d.vcom[0].copy()
        return self._map(f, (3,), q, v)

    def _com_jacobian(self, q):
        m = self.model
        return self._vjac(self._map(lambda d, q: pin.jacobianCenterOfMass(m, d, q).copy(), (3, m.nv), q))

    def _centroidal_map(self, q):
        m, z = self.model, np.zeros(self.model.nv)
        return self._vjac(self._map(lambda d, q: pin.ccrba(m, d, q, z).copy(), (6, m.nv), q))

    def _centroidal_momentum(self, q, v):
        m = self.model
        return self._map(lambda d, q, v: pin.computeCentroidalMomentum(m, d, q, v).vector, (6,), q, v)

    def _centroidal_map_rate(self, q, v):
        m = self.model

        def f(d, q, v):
            # Pinocchio 4.1.0's computeCentroidalMapTimeVariation reads data.vcom[0] without
            # computing it (the term Ag_lin × ċ of the angular rows): set it first
            pin.centerOfMass(m, d, q, v)
            return pin.computeCentroidalMapTimeVariation(m, d, q, v).copy()
        return self._vjac(self._map(f, (6, m.nv), q, v))

"""Pinocchio backend: the same interface, from ``pin.buildModelFromUrdf`` on the same file.

Pinocchio's Motion and Force are linear-first and its continuous joints use
``(cos q, sin q)``; this module converts both, and orders joints as the URDF reader does
(``joint_names``), so that scripts can swap backends freely.  One state at a time: a
batch is a loop over Pinocchio calls.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin

from .dynamics import Dynamics

__all__ = ["PinocchioDynamics"]


def _six(x):
    """Pinocchio Motion or Force → angular-first 6-vector."""
    return np.r_[x.angular, x.linear]


class PinocchioDynamics(Dynamics):
    """Dynamics computed by Pinocchio.

    Parameters
    ----------
    path : str or Path
        URDF file.
    joint_names : sequence of str, optional
        Joint order to expose (default: Pinocchio's own order).
    gravity : array_like, shape (3,), optional
        Gravitational acceleration (default Pinocchio's ``(0, 0, -9.81)``).
    """

    backend = "pinocchio"

    def __init__(self, path, joint_names=None, gravity=None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.model = pin.buildModelFromUrdf(str(path))
        if gravity is not None:
            self.model.gravity.linear = np.asarray(gravity, dtype=float)
        self.data = self.model.createData()
        names = list(self.model.names)[1:]
        if joint_names is None:
            joint_names = names
        missing = set(joint_names) ^ set(names)
        if missing:
            raise ValueError(f"{path}: joint names differ from Pinocchio's: {sorted(missing)}")
        super().__init__(joint_names, path)
        self.jid = [self.model.getJointId(nm) for nm in self.joint_names]
        self.iv = np.array([self.model.joints[j].idx_v for j in self.jid])
        self.rubz = [self.model.joints[j].nq == 2 for j in self.jid]
        self.iq = [self.model.joints[j].idx_q for j in self.jid]

    def _scaled(self, scale):
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.model = self.model.copy()
        for j, Y in enumerate(self.model.inertias):
            other.model.inertias[j] = pin.Inertia(Y.mass * scale, Y.lever, Y.inertia * scale)
        other.data = other.model.createData()
        return other

    # ------------------------------------------------------------ conversions
    def _q(self, q):
        out = np.zeros(self.model.nq)
        for k, (i, c) in enumerate(zip(self.iq, self.rubz)):
            if c:
                out[i], out[i + 1] = np.cos(q[k]), np.sin(q[k])
            else:
                out[i] = q[k]
        return out

    def _v(self, v):
        out = np.zeros(self.model.nv)
        out[self.iv] = v
        return out

    def _map(self, fn, *xs):
        """Apply ``fn(pin_q, pin_v...)`` to every state of a batch; stack the results."""
        return np.array([fn(self._q(x[0]), *(self._v(y) for y in x[1:])) for x in zip(*xs)])

    def _sym(self, M):
        return np.triu(M) + np.triu(M, 1).T

    # ------------------------------------------------------------ terms
    def _rnea(self, q, v, a):
        return self._map(lambda q, v, a: pin.rnea(self.model, self.data, q, v, a)[self.iv], q, v, a)

    def _mass(self, q):
        ix = np.ix_(self.iv, self.iv)
        return self._map(lambda q: self._sym(pin.crba(self.model, self.data, q))[ix], q)

    def _coriolis(self, q, v):
        ix = np.ix_(self.iv, self.iv)
        return self._map(lambda q, v: pin.computeCoriolisMatrix(self.model, self.data, q, v)[ix], q, v)

    def _gravity(self, q):
        return self._map(lambda q: pin.computeGeneralizedGravity(self.model, self.data, q)[self.iv], q)

    def _forward(self, q, v, tau):
        self._solve(q, self._mass(q), tau)        # same singularity check as the GA backend
        return self._map(lambda q, v, t: pin.aba(self.model, self.data, q, v, t)[self.iv], q, v, tau)

    def _kin(self, q, v):
        pin.forwardKinematics(self.model, self.data, q, v)
        return [self.data.oMi[j] for j in self.jid], [self.data.v[j] for j in self.jid]

    def _twists(self, q, v):
        def f(q, v):
            oMi, vi = self._kin(q, v)
            return [_six(M.act(x)) for M, x in zip(oMi, vi)]
        return self._map(f, q, v)

    def _body_momenta(self, q, v):
        def f(q, v):
            oMi, vi = self._kin(q, v)
            return [_six(M.act(self.model.inertias[j] * x)) for j, M, x in zip(self.jid, oMi, vi)]
        return self._map(f, q, v)

    def _placements(self, q):
        def f(q):
            pin.forwardKinematics(self.model, self.data, q)
            return [self.data.oMi[j].homogeneous for j in self.jid]
        return self._map(f, q)

    def _body_energies(self, q, v):
        g = self.model.gravity.linear

        def f(q, v):
            oMi, vi = self._kin(q, v)
            out = []
            for j, M, x in zip(self.jid, oMi, vi):
                Y = self.model.inertias[j]
                out.append((0.5 * x.dot(Y * x), -Y.mass * g.dot(M.act(Y.lever))))
            return out
        E = self._map(f, q, v)
        return E[..., 0], E[..., 1]

    def total_energies(self, q, v):
        """Pinocchio's own ``computeKineticEnergy`` and ``computePotentialEnergy``.

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)

        Returns
        -------
        ndarray, shape (2,) or (B, 2)
            ``(T, V)`` in J.
        """
        def f(q, v):
            return (pin.computeKineticEnergy(self.model, self.data, q, v),
                    pin.computePotentialEnergy(self.model, self.data, q))
        return self._call(lambda q, v: self._map(f, q, v), q=q, v=v)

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

from .dynamics import MAX_CONDITION, Dynamics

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
        joints = [self.model.joints[j] for j in self.jid]
        self.iv = np.array([jm.idx_v for jm in joints])          # our joint k ↦ Pinocchio's v index
        rubz = np.array([jm.nq == 2 for jm in joints])
        iq = np.array([jm.idx_q for jm in joints])
        self._plain, self._plain_q = np.flatnonzero(~rubz), iq[~rubz]
        self._rubz, self._rubz_q = np.flatnonzero(rubz), iq[rubz]
        self._ix = np.ix_(self.iv, self.iv)
        self._identity = bool(np.array_equal(self.iv, np.arange(self.n))) and not rubz.any()
        self._lower = np.tril_indices(self.n, -1)

    def _scaled(self, scale):
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.model = self.model.copy()
        for j, Y in enumerate(self.model.inertias):
            other.model.inertias[j] = pin.Inertia(Y.mass * scale, Y.lever, Y.inertia * scale)
        other.data = other.model.createData()
        return other

    # ------------------------------------------------------------ conversions
    def _qs(self, q):
        """Batch of our angles (B, n) → Pinocchio configurations (B, nq): (cos, sin) for RUBZ."""
        if self._identity:
            return q
        out = np.zeros((len(q), self.model.nq))
        out[:, self._plain_q] = q[:, self._plain]
        out[:, self._rubz_q] = np.cos(q[:, self._rubz])
        out[:, self._rubz_q + 1] = np.sin(q[:, self._rubz])
        return out

    def _vs(self, v):
        """Batch of our velocities (B, n) → Pinocchio's order (B, nv)."""
        if self._identity:
            return v
        out = np.empty_like(v)
        out[:, self.iv] = v
        return out

    def _back(self, x):
        """Pinocchio-ordered vector → ours."""
        return x if self._identity else x[self.iv]

    def _map(self, fn, q, *vs):
        """Apply ``fn(pin_q, pin_v...)`` to every state of a batch; stack the results."""
        return np.array([fn(*x) for x in zip(self._qs(q), *(self._vs(v) for v in vs))])

    def _M(self, q):
        """Symmetric mass matrix in Pinocchio's order (``crba`` fills the upper triangle)."""
        M = pin.crba(self.model, self.data, q)
        M[self._lower] = M.T[self._lower]
        return M

    def _decompose(self, q):
        """``crba`` and Pinocchio's Cholesky of ``M``; returns whether ``M`` is well conditioned."""
        pin.crba(self.model, self.data, q)
        pin.cholesky.decompose(self.model, self.data)
        D = self.data.D
        return D.min() > 0 and D.max() / D.min() <= MAX_CONDITION

    # ------------------------------------------------------------ terms
    def _rnea(self, q, v, a):
        return self._map(lambda q, v, a: self._back(pin.rnea(self.model, self.data, q, v, a)), q, v, a)

    def _mass(self, q):
        return self._map(lambda q: self._M(q) if self._identity else self._M(q)[self._ix], q)

    def _coriolis(self, q, v):
        C = lambda q, v: pin.computeCoriolisMatrix(self.model, self.data, q, v)  # noqa: E731
        return self._map(C if self._identity else lambda q, v: C(q, v)[self._ix], q, v)

    def _gravity(self, q):
        return self._map(lambda q: self._back(pin.computeGeneralizedGravity(self.model, self.data, q)), q)

    def _solved(self, q, fn, *vs):
        """``fn`` per state after a checked Cholesky of ``M``; refuses singular states."""
        def one(k, qk, *x):
            if not self._decompose(qk):
                self._refuse(q, np.arange(len(q)) == k)
            return fn(qk, *x)
        return np.array([one(k, *x) for k, x in enumerate(zip(self._qs(q), *(self._vs(v) for v in vs)))])

    def _mass_solve(self, q, b):
        return self._solved(q, lambda q, b: self._back(pin.cholesky.solve(self.model, self.data, b)), b)

    def _forward(self, q, v, tau):
        return self._solved(q, lambda q, v, t: self._back(pin.aba(self.model, self.data, q, v, t)), v, tau)

    def _hamiltonian_gradient(self, q, p):
        def grad(q, p):
            v = pin.cholesky.solve(self.model, self.data, p)
            C = pin.computeCoriolisMatrix(self.model, self.data, q, v)
            g = pin.computeGeneralizedGravity(self.model, self.data, q)
            return np.stack([self._back(g - C.T @ v), self._back(v)])
        out = self._solved(q, grad, p)
        return out[:, 0], out[:, 1]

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

"""Pinocchio backend: the same interface, from ``pin.buildModelFromUrdf`` on the same file.

Pinocchio's Motion and Force are linear-first and its continuous joints use
``(cos q, sin q)``; this module converts both, and orders joints as the URDF reader does
(``joint_names``), so that scripts can swap backends freely.  One state at a time: a
batch is a loop over Pinocchio calls.
"""

from __future__ import annotations

import math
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
        # Pinocchio's q gathered from [q, cos q, sin q] (our order); its v is a permutation of ours
        src = np.empty(self.model.nq, dtype=np.intp)
        for k, jm in enumerate(joints):
            src[jm.idx_q:jm.idx_q + jm.nq] = (self.n + k, 2 * self.n + k) if rubz[k] else (k,)
        self._qsrc, self._vsrc = src, np.argsort(self.iv)
        self._rubz = bool(rubz.any())
        self._ix = np.ix_(self.iv, self.iv)
        self._reorder = not np.array_equal(self.iv, np.arange(self.n))
        self._identity = not (self._reorder or self._rubz)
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
        z = np.concatenate((q, np.cos(q), np.sin(q)), axis=1) if self._rubz else q
        return z.take(self._qsrc, axis=1)

    def _vs(self, v):
        """Batch of our velocities (B, n) → Pinocchio's order (B, nv)."""
        return v.take(self._vsrc, axis=1) if self._reorder else v

    def _back(self, x):
        """Pinocchio-ordered vectors (..., n) → ours."""
        return x.take(self.iv, axis=-1) if self._reorder else x

    def _map(self, fn, q, *vs):
        """Apply ``fn(pin_q, pin_v...)`` to every state of a batch; stack the results."""
        return np.array([fn(*x) for x in zip(self._qs(q), *(self._vs(v) for v in vs))])

    def _M(self, q):
        """Symmetric mass matrix in Pinocchio's order (``crba`` fills the upper triangle)."""
        M = pin.crba(self.model, self.data, q)
        M[self._lower] = M.T[self._lower]
        return M

    # ------------------------------------------------------------ terms
    def _rnea(self, q, v, a):
        return self._back(self._map(lambda q, v, a: pin.rnea(self.model, self.data, q, v, a), q, v, a))

    def _mass(self, q):
        return self._map(lambda q: self._M(q)[self._ix] if self._reorder else self._M(q), q)

    def _coriolis(self, q, v):
        C = lambda q, v: pin.computeCoriolisMatrix(self.model, self.data, q, v)  # noqa: E731
        return self._map(lambda q, v: C(q, v)[self._ix] if self._reorder else C(q, v), q, v)

    def _gravity(self, q):
        return self._back(self._map(lambda q: pin.computeGeneralizedGravity(self.model, self.data, q), q))

    def _solved(self, q, fn, *vs):
        """``fn`` per state after ``crba`` and Pinocchio's Cholesky ``M = U D Uᵀ``.

        Refuses a state whose ``D`` is not finite and positive, or spans more than
        ``MAX_CONDITION``.
        """
        out = []
        for k, x in enumerate(zip(self._qs(q), *(self._vs(v) for v in vs))):
            pin.crba(self.model, self.data, x[0])
            pin.cholesky.decompose(self.model, self.data)
            D = self.data.D.tolist()         # Python floats: cheaper than numpy on a few entries
            lo = min(D)
            if not (math.isfinite(sum(D)) and lo > 0 and max(D) <= MAX_CONDITION * lo):
                self._refuse(q, np.arange(len(q)) == k)
            out.append(fn(*x))
        return np.array(out)

    def _mass_solve(self, q, b):
        return self._back(self._solved(q, lambda q, b: pin.cholesky.solve(self.model, self.data, b), b))

    def _forward(self, q, v, tau):
        return self._back(self._solved(q, lambda q, v, t: pin.aba(self.model, self.data, q, v, t), v, tau))

    def _hamiltonian_gradient(self, q, p):
        def grad(q, p):                      # (g - Cᵀ q̇, q̇), q̇ = M⁻¹ p
            v = pin.cholesky.solve(self.model, self.data, p)
            C = pin.computeCoriolisMatrix(self.model, self.data, q, v)
            return np.concatenate((pin.computeGeneralizedGravity(self.model, self.data, q) - v @ C, v))
        out = self._back(self._solved(q, grad, p).reshape(len(q), 2, self.n))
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
        """Per-body ``(T_j, V_j)`` from Pinocchio's energy regressors.

        ``T = Y_T(q, v) π`` and ``V = Y_V(q) π``, where ``π`` stacks each body's ten dynamic
        parameters; each body's ten columns give its share.
        """
        def regressors(q, v):
            return np.concatenate((pin.computeKineticEnergyRegressor(self.model, self.data, q, v),
                                   pin.computePotentialEnergyRegressor(self.model, self.data, q)))
        pi = np.array([self.model.inertias[j].toDynamicParameters() for j in self.jid])   # (n, 10)
        Y = self._map(regressors, q, v).reshape(len(q), 2, -1, 10)[:, :, np.array(self.jid) - 1]
        E = (Y * pi).sum(-1)
        return E[:, 0], E[:, 1]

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

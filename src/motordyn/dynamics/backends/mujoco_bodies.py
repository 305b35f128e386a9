"""The MuJoCo backend's body terms: twists, placements, centres of mass, momenta and energies.

Each motordyn body is a MuJoCo joint (:mod:`motordyn.dynamics.backends.mujoco`); its frame is the
joint's anchor with the body's axes (``xpos + xmat · jnt_pos``, ``xmat``).  A MuJoCo body with
several joints is motordyn's chain of bodies, one per joint: the last carries the MuJoCo body (and
the bodies welded to it), the others are massless frames, each placed where MuJoCo's kinematics
has the body after its joint and before the later ones, and moving with the joints up to it.
"""

from __future__ import annotations

import numpy as np

try:
    import mujoco
except ImportError:                                # pragma: no cover - the optional extra
    mujoco = None

__all__ = ["DOFS", "MujocoBodies"]

#: dofs of a MuJoCo joint, by ``mjtJoint`` (free, ball, slide, hinge)
DOFS = (6, 3, 1, 1)


class MujocoBodies:
    """Body terms (capabilities ``"body_terms"``, ``"placements"``, ``"energies"``), each state by MuJoCo."""

    def jacobians(self, q):
        """World twist Jacobians of the bodies: ``s_j = J_j v``, angular first, at the world origin.

        From ``mj_jacBody`` (velocity of the body origin ``p``): ``[jacr; jacp + [p]× jacr] W``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)

        Returns
        -------
        ndarray, shape (n_bodies, 6, nv) or (B, n_bodies, 6, nv)
        """
        return self._call(self._jacobians, q=q)

    def _jacobians(self, q):
        m = self.model
        qpos, W, _, _ = self._states(q)

        def f(d):
            out = np.empty((self.n_bodies, 6, m.nv))
            jp, jr = np.empty((3, m.nv)), np.empty((3, m.nv))
            for k, b in enumerate(self._bid):
                mujoco.mj_jacBody(m, d, jp, jr, int(b))
                out[k, :3], out[k, 3:] = jr, jp + np.cross(d.xpos[b], jr.T).T
                for j in self._later[k]:              # a frame before its body's later joints
                    out[k, :, m.jnt_dofadr[j]:m.jnt_dofadr[j] + DOFS[int(m.jnt_type[j])]] = 0.0
            return out
        return np.einsum("bkrc,bcj->bkrj", self._loop(f, (self.n_bodies, 6, m.nv), qpos), W)

    def _twists(self, q, v):
        return np.einsum("bkrj,bj->bkr", self._jacobians(q), v)

    def _kin(self, q):
        """Placements ``(B, n_bodies, 4, 4)`` and the world COMs, masses and inertias of every MuJoCo body."""
        m, nb = self.model, self.model.nbody

        def f(d):
            out = np.zeros((self.n_bodies + nb, 4, 4))
            out[:self.n_bodies, :3, :3] = d.xmat[self._bid].reshape(-1, 3, 3)
            out[:self.n_bodies, :3, 3] = d.xpos[self._bid]
            out[:self.n_bodies, 3, 3] = 1.0
            for k in np.flatnonzero(~self._last):
                out[k] = self._undone(out[k], self._later[k], d.qpos)
            out[:self.n_bodies, :3, 3] += np.einsum(    # the joint's anchor (URDF: xpos)
                "bij,bj->bi", out[:self.n_bodies, :3, :3], m.jnt_pos[self._jnt])
            R = d.ximat.reshape(-1, 3, 3)
            out[self.n_bodies:, :3, :3] = np.einsum("bij,bj,bkj->bik", R, m.body_inertia, R)
            out[self.n_bodies:, :3, 3] = d.xipos
            return out
        X = self._loop(f, (self.n_bodies + nb, 4, 4), q.take(self._src, axis=1) * self._mu + self._off)
        return X[:, :self.n_bodies], X[:, self.n_bodies:, :3, 3], X[:, self.n_bodies:, :3, :3]

    def _undone(self, X, later, qpos):
        """The body frame ``X`` (4x4) with the motions of its ``later`` joints undone, last first: where
        MuJoCo's kinematics had the body before them (a hinge turns about its axis through its
        ``pos``, a slide shifts, a ball turns, each in the body frame, by ``qpos - qpos0``)."""
        m = self.model
        for j in reversed(later):
            a, t, J = m.jnt_qposadr[j], int(m.jnt_type[j]), np.eye(4)
            if t == mujoco.mjtJoint.mjJNT_SLIDE:
                J[:3, 3] = (qpos[a] - m.qpos0[a]) * m.jnt_axis[j]
            else:
                R = np.empty(9)
                if t == mujoco.mjtJoint.mjJNT_HINGE:
                    quat = np.empty(4)
                    mujoco.mju_axisAngle2Quat(quat, m.jnt_axis[j], qpos[a] - m.qpos0[a])
                else:                                    # a ball: its quaternion (w, x, y, z)
                    quat = qpos[a:a + 4] / np.linalg.norm(qpos[a:a + 4])
                mujoco.mju_quat2Mat(R, quat)
                J[:3, :3] = R.reshape(3, 3)
                J[:3, 3] = m.jnt_pos[j] - J[:3, :3] @ m.jnt_pos[j]
            R = J[:3, :3]
            J[:3, :3], J[:3, 3] = R.T, -R.T @ J[:3, 3]       # the rigid motion's inverse, in closed form
            X = X @ J
        return X

    def _placements(self, q):
        return self._kin(q)[0]

    def _group(self, x):
        """Sum MuJoCo-body quantities ``x`` (B, nbody, ...) into motordyn bodies (welded groups); a
        body with several joints goes to its last joint's motordyn body."""
        out = np.zeros((x.shape[0], self.n_bodies) + x.shape[2:])
        for k, b in enumerate(self._bid):
            if self._last[k]:
                out[:, k] = x[:, self._weld == b].sum(1)
        return out

    def _body_coms(self, q):
        X, c, _ = self._kin(q)
        mass = self.model.body_mass
        mc, mt = self._group(mass[:, None] * c), self._group(np.broadcast_to(mass, c.shape[:2]))
        origin = X[:, :, :3, 3]
        return np.where(mt[..., None] > 0, mc / np.where(mt > 0, mt, 1)[..., None], origin)

    def _per_body(self, q, v):
        """World momenta (angular about the origin, linear) and energies of every MuJoCo body."""
        _, c, I = self._kin(q)
        s = np.einsum("bkrj,bj->bkr", self._jacobians(q), v)
        s_all = self._expand(s)                         # each MuJoCo body moves with its group
        w, vO = s_all[..., :3], s_all[..., 3:]
        mass = self.model.body_mass[None, :, None]
        h = mass * (vO + np.cross(w, c))
        L = np.einsum("bkij,bkj->bki", I, w) + np.cross(c, h)
        T = 0.5 * (np.einsum("bki,bki->bk", w, L) + np.einsum("bki,bki->bk", vO, h))
        V = -mass[..., 0] * np.einsum("bki,i->bk", c, self.model.opt.gravity)
        return np.concatenate([L, h], -1), T, V

    def _expand(self, s):
        """Twists of motordyn bodies (B, n_bodies, 6) → of every MuJoCo body (B, nbody, 6); 0 if welded to the world."""
        out = np.zeros((s.shape[0], self.model.nbody, 6))
        for k, b in enumerate(self._bid):
            if self._last[k]:
                out[:, self._weld == b] = s[:, k:k + 1]
        return out

    def _body_momenta(self, q, v):
        return self._group(self._per_body(q, v)[0])

    def _body_energies(self, q, v):
        """Per-body ``(T, V)``; ``T`` has the body's joint's rotors, ``½ Σ a_d qvel_d²`` over its dofs."""
        _, T, V = self._per_body(q, v)
        T = self._group(T)
        m = self.model
        if np.any(m.dof_armature):
            qvel = self._states(q, v)[2]
            for k, j in enumerate(self._jnt):
                d = slice(m.jnt_dofadr[j], m.jnt_dofadr[j] + DOFS[int(m.jnt_type[j])])
                T[:, k] += 0.5 * (m.dof_armature[d] * qvel[:, d] ** 2).sum(-1)
        return T, self._group(V)

    def total_energies(self, q, v):
        """MuJoCo's own ``mj_energyVel`` and ``mj_energyPos``, ``(T, V)``.

        ``V`` leaves out the constant potential of the bodies welded to the world (motordyn's
        and Pinocchio's sums run over the moving bodies).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)

        Returns
        -------
        ndarray, shape (2,) or (B, 2)
        """
        return self._call(self._total_energies, q=q, v=v)

    def _total_energies(self, q, v):
        m = self.model
        qpos, _, qvel, _ = self._states(q, v)
        static = self._weld == 0

        def f(d, qv):
            d.qvel[:] = qv
            mujoco.mj_makeM(m, d)
            mujoco.mj_energyPos(m, d)
            mujoco.mj_energyVel(m, d)
            V0 = float(m.body_mass[static] @ d.xipos[static] @ m.opt.gravity)
            return d.energy[1], d.energy[0] + V0
        return self._loop(f, (2,), qpos, qvel)

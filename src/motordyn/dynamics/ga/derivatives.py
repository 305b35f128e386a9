"""Analytical derivatives of the motor-algebra recursion (``docs/theory.md``, "Derivatives").

Moving column ``k`` along ``integrate(q, ε e_k)`` turns body ``k``'s subtree rigidly about its
world line ``L_k``, so every world line of the subtree moves by the bracket
``∂L_c/∂q_k = [L_k, L_c]`` for ``body(k) ⪯ body(c)``.  The twists, rates and forces of the
subtree then move covariantly, up to a few terms fixed by the parent of ``body(k)``: with
``e_k = [s_p, L_k]`` (``s_p``, ``ṡ_p`` the twist and rate of that parent),

- ``∂s_i/∂q_k = [L_k, s_i] + e_k``,
- ``∂ṡ_i/∂q_k = [L_k, ṡ_i] + [ṡ_p, L_k] + [e_k, s_i - s_p]``,
- ``∂f_i/∂q_k = {L_k, f_i} + r_ki``, ``r_ki = N_i ([ṡ_p, L_k] + [e_k, s_i - s_p]) + {e_k, P_i} + {s_i, N_i e_k}``,

and the covariant part drops out of every pairing ``L_c · F_j`` of the subtree, so
``∂τ_c/∂q_k = L_c · R_k(body(c))`` with ``R_k`` the subtree sums of ``r_k`` (the backward
pass), plus ``F_body(k) · [L_c, L_k]`` where ``body(c)`` is a strict ancestor of ``body(k)``.
Every quantity is in the columns of :class:`~motordyn.dynamics.ga.reference.GADynamics` and is reduced
by the coupling ``G`` at the end (``Gᵀ X G``).  Mixed into ``GADynamics``.
"""

from __future__ import annotations

import numpy as np

from motordyn import algebra as ga

__all__ = ["GADerivatives"]


def _mv(N, x):
    """``N_i x_ki`` for every direction ``k`` and body ``i``: (B, n, 6, 6) × (B, K, n, 6)."""
    return np.einsum("bnij,bknj->bkni", N, x)


class GADerivatives:
    """Derivative terms of the GA backend (capability ``"derivatives"``)."""

    # ------------------------------------------------------------ the recursion's state
    def _ne_state(self, q, v, a, base):
        """Kinematics, twists, rates, momenta, forces and their composites at ``(q, v, a)``."""
        _, L, N, _ = self._kinematics(q)
        vc, ac = self._cols(v), self._cols(a)
        s, s_up = self._velocities(L, vc)
        sd, sd_up = self._accelerations(L, s, vc, ac, base)
        P = np.einsum("bnij,bnj->bni", N, s)
        f = np.einsum("bnij,bnj->bni", N, sd) + ga.cobracket(s, P)
        return dict(L=L, N=N, s=s, s_up=s_up, sd=sd, sd_up=sd_up, P=P, F=self._subtree_sum(f))

    def _subtree_sums(self, r):
        """``Σ_{i ⪰ j} r_ki`` for every direction: (B, K, n, 6), masked to each direction's subtree."""
        B, K = r.shape[:2]
        r = np.where(self.model.ancestors[self._col][None, :, :, None], r, 0.0)
        return self._subtree_sum(r.reshape((B * K,) + r.shape[2:])).reshape(r.shape)

    def _at_columns(self, D, L):
        """``T[c, k] = L_c · D_k(body(c))``, (B, n_cols, n_cols)."""
        return np.einsum("bkcx,bcx->bck", D[:, :, self._col], L)

    def _dtau_col(self, st):
        """``∂τ/∂q``, ``∂τ/∂v`` in columns (B, n_cols, n_cols), from one state of the recursion."""
        L, N, s, P = st["L"], st["N"], st["s"], st["P"]
        sp, ap = st["s_up"][:, self._col], st["sd_up"][:, self._col]          # parent of body(k)
        Lk = L[:, :, None]                                                   # (B, K, 1, 6)
        rel = s[:, None] - sp[:, :, None]                                    # s_i - s_p
        # position: the non-covariant part of ∂f_i/∂q_k
        e = ga.bracket(sp, L)[:, :, None]                                    # e_k = [s_p, L_k]
        ed = ga.bracket(ap, L)[:, :, None] + ga.bracket(e, rel)
        eb = np.broadcast_to(e, rel.shape)
        r = _mv(N, ed) + ga.cobracket(eb, P[:, None]) + ga.cobracket(s[:, None], _mv(N, eb))
        dq = self._at_columns(self._subtree_sums(r), L)
        Fk = st["F"][:, self._col]                                            # F_body(k)
        cross = ga.pair(Fk[:, None], ga.bracket(L[:, :, None], L[:, None]))  # F_k · [L_c, L_k]
        dq = dq + np.where(self._strict_anc[None], cross, 0.0)
        # velocity: ∂s_i/∂v_k = L_k, ∂ṡ_i/∂v_k = [s_body(k), L_k] + [L_k, s_i - s_p]
        Lb = np.broadcast_to(Lk, rel.shape)
        sdv = ga.bracket(s[:, self._col], L)[:, :, None] + ga.bracket(Lk, rel)
        r = _mv(N, sdv) + ga.cobracket(Lb, P[:, None]) + ga.cobracket(s[:, None], _mv(N, Lb))
        dv = self._at_columns(self._subtree_sums(r), L)
        return dq, dv

    # ------------------------------------------------------------ the contract's terms
    def _rnea_derivatives(self, q, v, a):
        dq, dv = self._dtau_col(self._ne_state(q, v, a, -self._Gr))
        return self._reduce(dq), self._reduce(dv)

    def _gravity_derivative(self, q):
        z = np.zeros((len(q), self.nv))
        return self._reduce(self._dtau_col(self._ne_state(q, z, z, -self._Gr))[0])

    def _jacobians(self, q, frame):
        D, L, _, _ = self._kinematics(q)
        return self._frame_jacobians(L, D, frame)

    def _jacobians_dot(self, q, v, frame):
        D, L, _, _ = self._kinematics(q)
        s, _ = self._velocities(L, self._cols(v))
        Ld = self._frame_jacobians(ga.bracket(s[:, self._col], L), D, "world")   # L̇_c = [s_j, L_c]
        if frame == "world":
            return Ld
        t = ga.translation(ga.gp(D, self.model.frames))                     # body origins
        J = self._frame_jacobians(L, D, "world")
        w_t = np.einsum("bixc,bc->bix", J, v)
        tdot = w_t[..., 3:] + np.cross(w_t[..., :3], t)                     # velocity of each origin
        out = _shift(Ld, t)
        out[:, :, 3:] += np.swapaxes(np.cross(np.swapaxes(J[:, :, :3], -1, -2), tdot[:, :, None]), -1, -2)
        return out

    def _frame_jacobians(self, Lc, D, frame):
        """Columns ``L_c`` of every body ``i`` with ``body(c) ⪯ i``, (B, n_bodies, 6, nv), reduced by G."""
        J = np.einsum("ci,bcx->bixc", self.model.ancestors[self._col].astype(float), Lc)
        if self._Gc is not None:
            J = J @ self._Gc
        if frame == "world":
            return J
        return _shift(J, ga.translation(ga.gp(D, self.model.frames)))

    # ------------------------------------------------------------ Hamiltonian terms
    def _pair_derivatives(self, Nc, Pc, L, w, e):
        """``∂/∂q_k`` of ``Pc_body(c) · [w_c, L_c]`` at fixed ``v``, where ``w_c`` is moved with the subtree.

        For ``body(c) ⪰ body(k)``: ``(Nc e_k) · [w_c, L_c] + Pc · [e_k, L_c]``; for ``body(c) ≺ body(k)``:
        ``({L_k, Pc_k} + Nc_k e_k) · [w_c, L_c]``.  (B, n_cols, n_cols), rows ``c``, columns ``k``.
        """
        Z = ga.bracket(w, L)                                                 # [w_c, L_c]
        Ncc, Pcc = Nc[:, self._col], Pc[:, self._col]
        inner = (np.einsum("bcij,bcj,bki->bck", Ncc, Z, e)
                 + ga.pair(Pcc[:, :, None], ga.bracket(e[:, None], L[:, :, None])))
        outer = (-ga.pair(Pcc[:, None], ga.bracket(L[:, None], Z[:, :, None]))
                 + np.einsum("bkij,bcj,bki->bck", Ncc, Z, e))
        return np.where(self._anc.T[None], inner, 0.0) + np.where(self._strict_anc[None], outer, 0.0)

    def _hamiltonian_blocks(self, q, p):
        """``M⁻¹``, ``K = ∂(M u)/∂q|_{u=v}``, ``∂g/∂q`` and the kinetic blocks at ``v = M⁻¹ p``."""
        z = np.zeros((len(q), self.nv))
        _, L, N, _ = self._kinematics(q)
        Nc = self._subtree_sum(N)
        M = self._composite_mass(L, Nc)
        v = self._solve(q, M, p)
        Minv = self._inverse(q, M)
        K = self._reduce(self._dtau_col(self._ne_state(q, z, v, np.zeros(6)))[0])
        dg = self._gravity_derivative(q)
        s, s_up = self._velocities(L, self._cols(v))
        Pc = self._subtree_sum(np.einsum("bnij,bnj->bni", N, s))
        e = ga.bracket(s_up[:, self._col], L)
        kin = self._pair_derivatives(Nc, Pc, L, s_up[:, self._col], e)       # ∂T/∂q at fixed v, by ∂q
        rho = self._pair_derivatives(Nc, Pc, L, s[:, self._col], e)          # ∂(Cᵀv)/∂q at fixed v
        Z = ga.bracket(s[:, self._col], L)                                    # ∂(Cᵀv)/∂v at fixed q
        Ncc, Pcc = Nc[:, self._col], Pc[:, self._col]
        rho_v = (np.where(self._anc.T[None], np.einsum("bcij,bcj,bki->bck", Ncc, Z, L)
                          + ga.pair(Pcc[:, :, None], ga.bracket(L[:, None], L[:, :, None])), 0.0)
                 + np.where(self._strict_anc[None], np.einsum("bkij,bcj,bki->bck", Ncc, Z, L), 0.0))
        return Minv, K, dg, self._reduce(kin), self._reduce(rho), self._reduce(rho_v)

    def _hamiltonian_hessian(self, q, p):
        Minv, K, dg, kin, _, _ = self._hamiltonian_blocks(q, p)
        Kt = np.swapaxes(K, 1, 2)
        qq = dg - kin + Kt @ Minv @ K
        pq = -Minv @ K
        return np.block([[qq, np.swapaxes(pq, 1, 2)], [pq, Minv]])

    def _hamilton_jacobian(self, q, p, tau):
        Minv, K, dg, _, rho, rho_v = self._hamiltonian_blocks(q, p)
        dv_dq = -Minv @ K
        return np.block([[dv_dq, Minv], [rho - dg + rho_v @ dv_dq, rho_v @ Minv]])


def _shift(J, t):
    """World columns ``[ω; v_o]`` → the velocity of the point ``t``: ``[ω; v_o + ω × t]``, per body."""
    out = J.copy()
    w = np.swapaxes(J[:, :, :3], -1, -2)                                    # (B, nb, nv, 3)
    out[:, :, 3:] += np.swapaxes(np.cross(w, t[:, :, None]), -1, -2)
    return out

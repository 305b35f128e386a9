"""Recursive Newton-Euler in the motor algebra, world frame (article Section 5.1).

Symbols (all world frame, angular-first 6-vectors, batch axis ``b`` first):

- ``oDi``  motor of body ``i``'s displacement from home, ``oDi = oDλ(i) exp(-½ q_i L_i(0))``
- ``L``    joint screw lines ``L_i(q) = oDi L_i(0) oD̃i`` (Eq. 17)
- ``N``    body inertia maps ``N_j(q)`` (Eq. 11), 6x6
- ``s``    body twists (Eq. 47), ``ṡ`` their rates (Eq. 48), ``P = N s`` momenta (Eq. 49)
- ``G``    gravity screw ``[0; g]`` (Eq. 53); it enters as the base acceleration ``-G``
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import algebra as ga
from .screws import skew
from .dynamics import Dynamics

__all__ = ["GADynamics"]


def _crm(s):
    """Matrix of ``x ↦ [s, x]`` (Eq. 20), shape (..., 6, 6)."""
    w, v = skew(s[..., :3]), skew(s[..., 3:])
    z = np.zeros_like(w)
    return np.block([[w, z], [v, w]])


def _bar(h):
    """Matrix of ``x ↦ {x, h}`` (Eq. 21) for a fixed wrench ``h``, shape (..., 6, 6)."""
    a, f = skew(h[..., :3]), skew(h[..., 3:])
    return -np.block([[a, f], [f, np.zeros_like(f)]])


class GADynamics(Dynamics):
    """Motor-algebra dynamics of a :class:`~motordyn.urdf.RobotModel`, batch-vectorized.

    The only Python loops run over the joints (forward and backward passes of the
    recursion); every state of a batch is processed at once.

    Parameters
    ----------
    model : RobotModel
    """

    backend = "ga"

    def __init__(self, model):
        super().__init__(model.joint_names, model.source)
        self.model = model
        self.parent = model.parent
        self.G = np.r_[np.zeros(3), model.gravity]                        # Eq. 53
        self.anc = model.ancestors                                          # anc[i, j]: i ⪯ j
        self.strict = self.anc & ~np.eye(self.n, dtype=bool)

    def _scaled(self, scale):
        return type(self)(replace(self.model, mass=self.model.mass * scale,
                                  inertia_com=self.model.inertia_com * scale))

    # ------------------------------------------------------------ kinematics
    def _kinematics(self, q):
        """Body motors ``oDi`` (B, n, 8), lines ``L`` (B, n, 6), inertias ``N`` (B, n, 6, 6)."""
        mdl = self.model
        E = ga.exp(-0.5 * q[..., None] * mdl.screws)                        # Eq. 9
        D = np.empty_like(E)
        for i, p in enumerate(self.parent):
            D[:, i] = E[:, i] if p < 0 else ga.gp(D[:, p], E[:, i])          # Eq. 7
        L = ga.sandwich(D, mdl.screws)                                       # Eq. 17
        R, t = ga.rotation_matrix(D), ga.translation(D)
        com = np.einsum("bnij,nj->bni", R, mdl.com) + t
        Ic = R @ mdl.inertia_com @ np.swapaxes(R, -1, -2)
        return D, L, ga.inertia(mdl.mass, com, Ic), com

    def _velocities(self, L, v):
        """Twists ``s_j = s_λ(j) + q̇_j L_j`` (Eq. 47)."""
        s = L * v[..., None]
        for i, p in enumerate(self.parent):
            if p >= 0:
                s[:, i] += s[:, p]
        return s

    def _subtree_sum(self, x):
        """Composite ``Σ_{k ⪰ j} x_k`` over each subtree, on axis 1 (the backward pass)."""
        x = x.copy()
        for i in range(self.n - 1, -1, -1):
            p = self.parent[i]
            if p >= 0:
                x[:, p] += x[:, i]
        return x

    # ------------------------------------------------------------ Newton-Euler (Eqs. 44-55)
    def _rnea(self, q, v, a):
        _, L, N, _ = self._kinematics(q)
        s = self._velocities(L, v)
        sd = np.empty_like(s)
        for i, p in enumerate(self.parent):                                 # Eq. 48
            base = -self.G if p < 0 else sd[:, p]
            sd[:, i] = base + L[:, i] * a[:, i, None] + v[:, i, None] * ga.bracket(s[:, i], L[:, i])
        P = np.einsum("bnij,bnj->bni", N, s)                                 # Eq. 49
        f = np.einsum("bnij,bnj->bni", N, sd) + ga.cobracket(s, P)           # Eq. 44: N(ṡ - G) + {s, Ns}
        return ga.pair(self._subtree_sum(f), L)                              # Eqs. 46, 51, 55

    def _gravity(self, q):
        _, L, N, _ = self._kinematics(q)
        return -ga.pair(self._subtree_sum(N) @ self.G, L)                   # Eqs. 52-54: -N_j(G)·L_i

    def _composite_mass(self, L, Nc):
        """``M_ij = L_i · N^c_j L_j`` for ``i ⪯ j``, mirrored (composite inertias ``N^c``)."""
        F = np.einsum("bnij,bnj->bni", Nc, L)                                # N^c_j L_j
        X = np.einsum("bik,bjk->bij", L, F)                                  # L_i · N^c_j L_j
        return np.where(self.anc, X, 0) + np.where(self.strict.T, np.swapaxes(X, 1, 2), 0)

    def _mass(self, q):
        _, L, N, _ = self._kinematics(q)
        return self._composite_mass(L, self._subtree_sum(N))

    def _coriolis(self, q, v):
        """Christoffel-consistent ``C = Σ_k J_kᵀ (N_k J̇_k + B_k J_k)``, by composites.

        ``B_k = ½ ({s_k, N_k ·} - N_k [s_k, ·] + {·, N_k s_k})``;
        ``C_ij = L_i · (N^c_k L̇_j + B^c_k L_j)`` with ``k`` the outer of ``i, j``
        (``docs/dynamics.md``).
        """
        _, L, N, _ = self._kinematics(q)
        s = self._velocities(L, v)
        crm = _crm(s)
        Bk = 0.5 * (-np.swapaxes(crm, -1, -2) @ N - N @ crm
                    + _bar(np.einsum("bnij,bnj->bni", N, s)))
        Nc, Bc = self._subtree_sum(N), self._subtree_sum(Bk)
        Ld = ga.bracket(s, L)                                                # L̇_j = [s_j, L_j]
        Y = np.einsum("bnij,bnj->bni", Nc, Ld) + np.einsum("bnij,bnj->bni", Bc, L)
        upper = np.einsum("bik,bjk->bij", L, Y)                              # i ⪯ j: L_i · Y_j
        Z = np.einsum("bnji,bnj->bni", Nc, L)                                # N^cᵀ_i L_i
        W = np.einsum("bnji,bnj->bni", Bc, L)                                # B^cᵀ_i L_i
        lower = np.einsum("bik,bjk->bij", Z, Ld) + np.einsum("bik,bjk->bij", W, L)
        return np.where(self.anc, upper, 0) + np.where(self.strict.T, lower, 0)

    # ------------------------------------------------------------ momenta, energies
    def _twists(self, q, v):
        return self._velocities(self._kinematics(q)[1], v)

    def _body_momenta(self, q, v):
        _, L, N, _ = self._kinematics(q)
        return np.einsum("bnij,bnj->bni", N, self._velocities(L, v))

    def _momenta(self, q, v):
        _, L, N, _ = self._kinematics(q)
        P = np.einsum("bnij,bnj->bni", N, self._velocities(L, v))
        return ga.pair(self._subtree_sum(P), L)                              # Eq. 57: p_i = L_i · Σ P_j

    def _body_energies(self, q, v):
        """Per-body ``(T_j, V_j)``: ``T_j = ½ P_j · s_j`` (Eq. 12), ``V_j = -m_j g · c_j``."""
        _, L, N, com = self._kinematics(q)
        s = self._velocities(L, v)
        T = 0.5 * ga.pair(np.einsum("bnij,bnj->bni", N, s), s)
        return T, -self.model.mass * (com @ self.model.gravity)

    def _placements(self, q):
        D = self._kinematics(q)[0]
        return ga.to_matrix(ga.gp(D, self.model.frames))

    def _hamiltonian_gradient(self, q, p):
        """``∂H/∂q_i = P^c_i · [L_i, s_i] - N^c_i(G) · L_i`` (Eq. 88), ``∂H/∂p = M⁻¹ p`` (Eq. 41)."""
        _, L, N, _ = self._kinematics(q)
        Nc = self._subtree_sum(N)
        v = self._solve(q, self._composite_mass(L, Nc), p)
        s = self._velocities(L, v)
        Pc = self._subtree_sum(np.einsum("bnij,bnj->bni", N, s))
        return ga.pair(Pc, ga.bracket(L, s)) - ga.pair(Nc @ self.G, L), v

"""Centre of mass and centroidal momentum in the motor algebra: the bodies' momentum lines summed.

Symbols as in :mod:`motordyn.dynamics.ga.reference` (world frame, angular-first, batch first):

- ``P_j = N_j s_j``    body ``j``'s momentum (Eq. 49), ``[j_O; p]``: angular about the world
  origin, linear ``m_j ċ_j``; the robot's is ``P = Σ_j P_j``, and ``c = Σ_j m_j c_j / m``
- ``℘_c = N^c_body(c) L_c``   column ``c`` of the momentum map, ``P = Σ_c v_c ℘_c``: since
  ``s_j = Σ_{body(c) ⪯ j} v_c L_c``, each line meets the composite inertia of its subtree
  (§7), ``N^c_i = Σ_{j ⪰ i} N_j``
- ``T_c = translator(-c)``  carries a momentum to the centre of mass as a wrench,
  ``sandwich_wrench(T_c, [j_O; p]) = [j_O - c × p; p]`` (Eq. 17, corrected): ``hg = T_c(P)``,
  ``Ag``'s columns ``T_c(℘_c)``
- ``Ṅ_j x = {s_j, N_j x} - N_j [s_j, x]``  the world inertia carried by its body (§4), so
  ``d/dt ℘_c = Ṅ^c L_c + N^c [s_body(c), L_c]``; ``Ȧg``'s columns are the rates of
  ``[j_c - c × p_c; p_c]``, that is ``T_c(d/dt ℘_c) - [ċ × p_c; 0]`` (the centre of mass moves
  at ``ċ = p / m``): ``Ȧg = d/dt Ag(q(t))``, Pinocchio's ``dccrba``

Every result is turned to Pinocchio's row order (linear first).  Mixed into
:class:`~motordyn.dynamics.ga.reference.GADynamics`; the compiled backend inherits it.
"""

from __future__ import annotations

import numpy as np

from motordyn import algebra as ga

__all__ = ["GACentroidal"]


def _to_com(c, x):
    """Momenta ``x`` (B, ..., 6) about the world origin → about the centres of mass ``c`` (B, 3), linear first."""
    T = ga.translator(-c).reshape(c.shape[:1] + (1,) * (x.ndim - 2) + (8,))
    return np.roll(ga.sandwich_wrench(T, x), 3, axis=-1)


class GACentroidal:
    """Centre-of-mass and centroidal terms of the GA backend (capabilities ``"centroidal"``, ``"centroidal_rate"``)."""

    def _total_mass(self):
        return float(self.model.mass.sum())

    def _com_of(self, com):
        """``c = Σ_j m_j c_j / m`` from the bodies' centres of mass (B, n_bodies, 3)."""
        return np.einsum("j,bjx->bx", self.model.mass, com) / self._total_mass()

    def _center_of_mass(self, q):
        return self._com_of(self._kinematics(q)[3])

    def _robot_momentum(self, q, v):
        """``P = Σ_j N_j s_j`` (Eq. 49, about the world origin) and the centre of mass."""
        _, L, N, com = self._kinematics(q)
        s, _ = self._velocities(L, self._cols(v))
        return np.einsum("bnij,bnj->bi", N, s), self._com_of(com)

    def _com_velocity(self, q, v):
        return self._robot_momentum(q, v)[0][:, 3:] / self._total_mass()    # p = m ċ

    def _centroidal_momentum(self, q, v):
        P, c = self._robot_momentum(q, v)
        return _to_com(c, P)

    def _momentum_columns(self, q):
        """``℘_c = N^c_body(c) L_c`` (B, n_cols, 6), the lines, inertias, and the centre of mass."""
        _, L, N, com = self._kinematics(q)
        Nc = self._subtree_sum(N)[:, self._col]
        return np.einsum("bcij,bcj->bci", Nc, L), L, N, self._com_of(com)

    def _about_com(self, cols, c):
        """Columns (B, n_cols, 6) about the origin → ``Ag``-like (B, 6, nv): about ``c``, reduced, linear first."""
        A = np.swapaxes(_to_com(c, cols), 1, 2)
        return A if self._Gc is None else A @ self._Gc

    def _centroidal_map(self, q):
        cols, _, _, c = self._momentum_columns(q)
        return self._about_com(cols, c)

    def _com_jacobian(self, q):
        return self._centroidal_map(q)[:, :3] / self._total_mass()         # m J_c: Ag's linear rows

    def _centroidal_map_rate(self, q, v):
        """Columns ``T_c(Ṅ^c L_c + N^c [s_body(c), L_c]) - [ċ × p_c; 0]``: the rate of ``Ag``'s columns."""
        _, L, N, com = self._kinematics(q)
        s, _ = self._velocities(L, self._cols(v))
        E = np.eye(6)
        NE = np.swapaxes(N, -1, -2)                                          # rows: N_j e_k
        Nd = ga.cobracket(s[:, :, None], NE) - np.einsum("bnij,bnkj->bnki", N, ga.bracket(s[:, :, None], E))
        Ndc = self._subtree_sum(np.swapaxes(Nd, -1, -2))[:, self._col]        # Ṅ^c as matrices
        Nc = self._subtree_sum(N)[:, self._col]
        Ld = ga.bracket(s[:, self._col], L)                                   # L̇_c = [s_body(c), L_c]
        rate = np.einsum("bcij,bcj->bci", Ndc, L) + np.einsum("bcij,bcj->bci", Nc, Ld)
        cols = np.einsum("bcij,bcj->bci", Nc, L)                             # ℘_c = [j_c; p_c]
        cdot = np.einsum("bnij,bnj->bi", N, s)[:, 3:] / self._total_mass()   # ċ = p / m
        rate[..., :3] -= np.cross(cdot[:, None], cols[..., 3:])              # the moving point c
        return self._about_com(rate, self._com_of(com))

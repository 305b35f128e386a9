"""Named frames in the motor algebra: the body's motor and screw lines carried to the frame.

Symbols as in :mod:`motordyn.dynamics.ga.reference` (world frame, angular-first 6-vectors, batch first):

- ``H_f``  the frame's world motor at home, ``X_b(0) P_f`` (``P_f`` its placement on body ``b``,
  :mod:`motordyn.model.frames`); at ``q`` the frame is carried by its body's displacement,
  ``X_f = oD_b H_f`` (Eq. 7), a frame fixed to the world stays at ``H_f``
- ``L_c``  the screw lines of the columns ``c`` that move body ``b`` (``body(c) ⪯ b``): the
  frame's world Jacobian, ``s_b = Σ_c v_c L_c`` (Eq. 47), and ``L̇_c = [s_body(c), L_c]``
- ``Y``    the reference's motor: ``1`` ("world"), ``T̃ = translator(-p)`` at the frame's origin
  ``p`` ("local_world_aligned"), ``X̃_f`` ("local"); a line seen from the reference is
  ``Y L Ỹ`` (Eq. 17), and ``Y`` moves with the twist ``σ``: ``0``, ``[0; ṗ]``, ``s_b``
- rates seen from the reference: ``d/dt (Y x Ỹ) = Y (ẋ - [σ, x]) Ỹ``, so the Jacobian's
  columns move as ``Y [s_body(c) - σ, L_c] Ỹ``; ``J a + J̇ v = Y (ṡ_b - [σ, s_b]) Ỹ`` (Eq. 48)

Every result is turned to Pinocchio's row order (linear first) at the end (``_linear_first``).
Mixed into :class:`~motordyn.dynamics.ga.reference.GADynamics`; the compiled backend inherits it.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from motordyn import algebra as ga

__all__ = ["GAFrames"]


def _linear_first(x, axis=-1):
    """Angular-first 6-vectors ``[ω; v]`` → Pinocchio's ``[v; ω]`` along ``axis``."""
    return np.roll(x, 3, axis=axis)


class GAFrames:
    """Frame terms of the GA backend (capability ``"frames"``)."""

    @cached_property
    def _frame_home(self):
        """``H_f``, the frames' world motors at home, (n_frames, 8)."""
        return self.model.frame_table.home(self.model.frames)

    def _frame_motors(self, D, ks):
        """``X_f = oD_b H_f`` for the frames ``ks`` (``H_f`` on the world), (B, len(ks), 8)."""
        H, b = self._frame_home[ks], self.model.frame_table.body[ks]
        X = np.broadcast_to(H, (len(D),) + H.shape).copy()
        on = b >= 0
        if on.any():
            X[:, on] = ga.gp(D[:, b[on]], H[on])
        return X

    def _frame_placements(self, q):
        D = self._kinematics(q)[0]
        return ga.to_matrix(self._frame_motors(D, np.arange(len(self._frame_home))))

    def _frame_placement(self, q, k):
        return ga.to_matrix(self._frame_motors(self._kinematics(q)[0], np.array([k]))[:, 0])

    # ------------------------------------------------------------ the frame's lines and reference
    def _frame_lines(self, q, k):
        """``X_f`` (B, 8), the frame's body ``b`` and its supporting columns' lines ``L_c`` (B, n_cols, 6).

        The columns that do not move ``b`` (or every one, on the world) are zero lines.
        """
        D, L, _, _ = self._kinematics(q)
        X = self._frame_motors(D, np.array([k]))[:, 0]
        b = int(self.model.frame_table.body[k])
        moves = self.model.ancestors[self._col, b] if b >= 0 else np.zeros(len(self._col), dtype=bool)
        return X, b, L * moves[None, :, None], L

    @staticmethod
    def _reference_motor(X, reference):
        """The reference's motor ``Y`` (``None`` for the world)."""
        if reference == "world":
            return None
        if reference == "local":
            return ga.reverse(X)
        return ga.translator(-ga.translation(X))

    @staticmethod
    def _seen(Y, x):
        """``Y x Ỹ`` for 6-vectors ``x`` (B, ..., 6); ``x`` itself for the world."""
        if Y is None:
            return x
        return ga.sandwich(Y.reshape(Y.shape[:1] + (1,) * (x.ndim - 2) + (8,)), x)

    def _frame_columns(self, cols):
        """Columns (B, n_cols, 6) → the Jacobian (B, 6, nv), reduced by the coupling, linear rows first."""
        J = np.swapaxes(cols, 1, 2)
        if self._Gc is not None:
            J = J @ self._Gc
        return _linear_first(J, axis=1)

    @staticmethod
    def _sigma(X, s, reference):
        """The twist ``σ`` of the reference's motor: ``0``, ``[0; ṗ]``, or the body's ``s_b``."""
        if reference == "world":
            return np.zeros_like(s)
        if reference == "local":
            return s
        p = ga.translation(X)
        return np.concatenate([np.zeros_like(p), s[:, 3:] + np.cross(s[:, :3], p)], axis=-1)

    def _frame_twist(self, q, v, k):
        """``X_f``, the body's twist ``s_b`` (zero on the world), the lines and column velocities."""
        X, b, Lb, L = self._frame_lines(q, k)
        vc = self._cols(v)
        s_all, _ = self._velocities(L, vc)
        s = s_all[:, b] if b >= 0 else np.zeros((len(q), 6))
        return X, b, s, s_all, L, Lb, vc

    # ------------------------------------------------------------ the contract's terms
    def _frame_jacobian(self, q, k, reference):
        X, _, Lb, _ = self._frame_lines(q, k)
        return self._frame_columns(self._seen(self._reference_motor(X, reference), Lb))

    def _frame_velocity(self, q, v, k, reference):
        X, _, s, _, _, _, _ = self._frame_twist(q, v, k)
        return _linear_first(self._seen(self._reference_motor(X, reference), s))

    def _frame_acceleration(self, q, v, a, k, reference, classical):
        X, b, s, s_all, L, _, vc = self._frame_twist(q, v, k)
        sd_all, _ = self._accelerations(L, s_all, vc, self._cols(a), np.zeros(6))   # Eq. 48, no gravity
        sd = sd_all[:, b] if b >= 0 else np.zeros_like(s)
        Y = self._reference_motor(X, reference)
        acc = self._seen(Y, sd)                       # spatial: Y ṡ_b Ỹ
        if classical:                                 # + ω × v of the reference's velocity
            vel = self._seen(Y, s)
            acc = acc + np.concatenate([np.zeros_like(s[:, :3]), np.cross(vel[:, :3], vel[:, 3:])], -1)
        return _linear_first(acc)

    def _contact_terms(self, q, v, contacts, ks):
        """The contract's ``(M, h, J, γ)`` of the contacts, on one kinematics pass (the body motors and lines)."""
        self._shared.kin = (q, self._kinematics(q))
        try:
            return super()._contact_terms(q, v, contacts, ks)
        finally:
            self._shared.kin = None

    def _frame_jacobian_dot(self, q, v, k, reference):
        X, _, s, s_all, _, Lb, _ = self._frame_twist(q, v, k)
        rel = s_all[:, self._col] - self._sigma(X, s, reference)[:, None]         # s_body(c) - σ
        return self._frame_columns(self._seen(self._reference_motor(X, reference), ga.bracket(rel, Lb)))

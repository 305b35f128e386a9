"""Public derivative methods of :class:`~motordyn.Dynamics` (capability ``"derivatives"``).

Derivatives with respect to ``q`` are taken along ``integrate(q, δ)``: in the tangent space, an
``nv``-column matrix for any joint type (Pinocchio's convention).  Mixed into
:class:`~motordyn.dynamics.contract._interface.PublicInterface`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DerivativeInterface", "FRAMES"]

#: reference frames of the Jacobians
FRAMES = ("world", "local_world_aligned")


def _frame(frame):
    if frame not in FRAMES:
        raise ValueError(f"frame: expected one of {FRAMES}, got {frame!r}")
    return frame


class DerivativeInterface:
    """Analytical derivatives, Jacobians and the linearization."""

    def _dcall(self, impl, **arrays):
        return self._call(impl, self.nv + 1, **arrays)

    def inverse_dynamics_derivatives(self, q, v, a):
        """``∂τ/∂q`` and ``∂τ/∂v`` of the inverse dynamics (``∂τ/∂a`` is ``M``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v, a : array_like, shape (nv,) or (B, nv)

        Returns
        -------
        dtau_dq, dtau_dv : ndarray, shape (nv, nv) or (B, nv, nv)
            Rows are torques, columns the tangent directions of ``q`` (along ``integrate``) or ``v``.
        """
        return self._dcall(self._rnea_derivatives, q=q, v=v, a=a)

    def forward_dynamics_derivatives(self, q, v, tau):
        """``∂q̈/∂q``, ``∂q̈/∂v`` and ``∂q̈/∂τ = M⁻¹`` of the forward dynamics.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v, tau : array_like, shape (nv,) or (B, nv)

        Returns
        -------
        da_dq, da_dv, da_dtau : ndarray, shape (nv, nv) or (B, nv, nv)

        Raises
        ------
        SingularMassMatrixError
            If ``M(q)`` is singular or ill-conditioned at one of the configurations.
        """
        return self._dcall(self._forward_derivatives, q=q, v=v, tau=tau)

    def gravity_derivative(self, q):
        """``∂g/∂q`` along ``integrate(q, δ)``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)

        Returns
        -------
        ndarray, shape (nv, nv) or (B, nv, nv)
        """
        return self._dcall(self._gravity_derivative, q=q)

    def jacobians(self, q, frame="world"):
        """Each body's geometric Jacobian, angular-first: ``s_i = J_i(q) v``.

        In ``"world"`` the columns are the screw lines ``L_c(q)`` of the joints from the root to
        the body (zero elsewhere); ``"local_world_aligned"`` moves the linear part to the body
        frame's origin (world axes).  Mimic joints are reduced by the coupling, ``J G``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        frame : {"world", "local_world_aligned"}

        Returns
        -------
        ndarray, shape (n_bodies, 6, nv) or (B, n_bodies, 6, nv)
        """
        frame = _frame(frame)
        return self._dcall(lambda q: self._jacobians(q, frame), q=q)

    def jacobians_time_derivative(self, q, v, frame="world"):
        """``J̇_i = d/dt J_i(q)`` along the velocity ``v`` (world columns ``L̇_c = [s_j, L_c]``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
        frame : {"world", "local_world_aligned"}

        Returns
        -------
        ndarray, shape (n_bodies, 6, nv) or (B, n_bodies, 6, nv)
        """
        frame = _frame(frame)
        return self._dcall(lambda q, v: self._jacobians_dot(q, v, frame), q=q, v=v)

    def hamiltonian_hessian(self, q, p):
        """``∂²H/∂(q, p)²``: the Jacobian of ``(∂H/∂q, ∂H/∂p)`` with respect to ``(q, p)``.

        On Lie-group joints ``∂H/∂q`` is the left-trivialized gradient (that of
        :meth:`hamiltonian_gradient`) and the ``q``-``q`` block its derivative along
        ``integrate``, which need not be symmetric there; on vector-space joints the matrix is
        symmetric.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        p : array_like, shape (nv,) or (B, nv)

        Returns
        -------
        ndarray, shape (2 nv, 2 nv) or (B, 2 nv, 2 nv)
            Blocks ``[[H_qq, H_qp], [H_pq, H_pp]]``, ``H_pp = M⁻¹``.
        """
        return self._dcall(self._hamiltonian_hessian, q=q, p=p)

    def hamilton_jacobian(self, q, p, tau):
        """Jacobian of Hamilton's vector field ``(q̇, ṗ) = (M⁻¹p, momentum_rate(q, p, τ))`` w.r.t. ``(q, p)``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        p, tau : array_like, shape (nv,) or (B, nv)

        Returns
        -------
        ndarray, shape (2 nv, 2 nv) or (B, 2 nv, 2 nv)
        """
        return self._dcall(self._hamilton_jacobian, q=q, p=p, tau=tau)

    def linearization_matrices(self, q, w, tau, coords="joint"):
        """``A`` and ``B`` of the exact linearization at a batch of states (see :meth:`linearize`).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        w, tau : array_like, shape (nv,) or (B, nv)
            Velocity (``"joint"``) or momentum (``"canonical"``), and torque.
        coords : {"joint", "canonical"}

        Returns
        -------
        A : ndarray, shape (2 nv, 2 nv) or (B, 2 nv, 2 nv)
        B : ndarray, shape (2 nv, nv) or (B, 2 nv, nv)
        """
        if coords not in ("joint", "canonical"):
            raise ValueError(f"coords: expected 'joint' or 'canonical', got {coords!r}")
        return self._dcall(lambda q, w, tau: self._linear_blocks(q, w, tau, coords), q=q, w=w, tau=tau)

    def _linear_blocks(self, q, w, tau, coords):
        B, n = len(q), self.nv
        z, eye = np.zeros((B, n, n)), np.broadcast_to(np.eye(n), (B, n, n))
        if coords == "joint":
            da_dq, da_dv, Minv = self._forward_derivatives(q, w, tau)
            A = np.block([[z, eye], [da_dq, da_dv]])
            Bm, v = np.concatenate([z, Minv], axis=1), w
        else:
            A = self._hamilton_jacobian(q, w, tau)
            Bm, v = np.concatenate([z, eye], axis=1), self._mass_solve(q, w)
        A[:, :n, :n] += _chart(self, v)
        return A, Bm

    def linearize(self, q0, v0, tau0, coords="joint"):
        """Exact linearization at one state, as a python-control ``StateSpace``.

        The state is ``x = (δq, δv)`` (``coords="joint"``) or ``(δq, δp)`` (``"canonical"``),
        with ``q = integrate(q0, δq)``; the input is ``δτ``, the output the state.  Any state:
        away from an equilibrium this is the Jacobian of the vector field (the affine drift is
        dropped).  On Lie-group joints the chart adds ``∂δq̇/∂δq = -½ ad(v0)`` per joint.

        Parameters
        ----------
        q0 : array_like, shape (nq,)
        v0, tau0 : array_like, shape (nv,)
            Velocity (``"joint"``) or momentum (``"canonical"``), and torque.
        coords : {"joint", "canonical"}

        Returns
        -------
        control.StateSpace
            ``A`` (2 nv, 2 nv), ``B`` (2 nv, nv), ``C = I``, ``D = 0``.
        """
        import control

        if np.ndim(q0) != 1:
            raise ValueError(f"q0: expected one configuration, shape ({self.nq},), got shape {np.shape(q0)}")
        A, Bm = self.linearization_matrices(q0, v0, tau0, coords)
        n = self.nv
        return control.ss(A, Bm, np.eye(2 * n), np.zeros((2 * n, n)))


def _chart(dyn, v):
    """``∂δq̇/∂δq = -½ ad(ξ(v))`` per Lie-group joint in the chart ``q = q0 ⊕ δq``, (B, nv, nv)."""
    from motordyn.algebra.screws import bracket

    out = np.zeros((len(v), dyn.nv, dyn.nv))
    for j, _, iv in dyn.cspace.joints:
        if j.euclidean or j.nv == 1:
            continue
        S = j.subspace()                                   # (nv_j, 6), orthonormal lines
        xi = v[:, iv:iv + j.nv] @ S
        out[:, iv:iv + j.nv, iv:iv + j.nv] = -0.5 * np.einsum("kx,bjx->bkj", S, bracket(xi[:, None], S[None]))
    return out

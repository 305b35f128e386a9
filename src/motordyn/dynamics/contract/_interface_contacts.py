"""Public contact-dynamics methods of :class:`~motordyn.Dynamics` (capability ``"contacts"``).

``contact_dynamics`` and ``impulse_dynamics`` hold named frames rigidly
(:class:`~motordyn.dynamics.contract.contacts.Contact`).  The default implementation is built
once, here, from the backend's own terms: ``M`` (``_mass``), the nonlinear effects
``h = τ(q, v, 0)`` (``_rnea``), the frames' local-world-aligned Jacobians (``_frame_jacobian``)
and their accelerations at ``q̈ = 0`` (``_frame_acceleration``, classical for a 3d contact,
spatial for a 6d one), solved through the Delassus matrix ``J M⁻¹ Jᵀ``
(:func:`~motordyn.dynamics.contract.contacts.kkt_solve`).  A backend may override
``_contact_dynamics`` and ``_impulse_dynamics`` (the Pinocchio backend calls
``pin.constraintDynamics`` and ``pin.impulseDynamics``).  Mixed into
:class:`~motordyn.dynamics.contract._interface.PublicInterface`.
"""

from __future__ import annotations

import numbers

import numpy as np

from motordyn.dynamics.contract.contacts import contact_list, kkt_solve

__all__ = ["ContactInterface"]


class ContactInterface:
    """Rigid contacts on named frames: the constrained accelerations and forces, and impulses."""

    # ---------------------------------------------------------------- what a backend may override
    # (validated batches: q (B, nq), v and tau (B, nv), b (B, m) or None; ``contacts`` a tuple of
    # Contact, ``ks`` their frame indices)
    def _contact_jacobian(self, q, contacts, ks):
        """The stacked constraint Jacobian ``J``, (B, m, nv): each frame's local-world-aligned rows."""
        return np.concatenate([self._frame_jacobian(q, k, "local_world_aligned")[:, :c.size]
                               for c, k in zip(contacts, ks)], axis=1)

    def _contact_drift(self, q, v, contacts, ks):
        """``γ = J̇ v``, (B, m): the frames' accelerations at ``q̈ = 0`` (classical for 3d, spatial for 6d)."""
        z = np.zeros_like(v)
        return np.concatenate([self._frame_acceleration(q, v, z, k, "local_world_aligned", c.kind == "3d")[:, :c.size]
                               for c, k in zip(contacts, ks)], axis=1)

    def _contact_terms(self, q, v, contacts, ks):
        """``(M, h, J, γ)`` at one kinematics pass where the backend shares one (``v = None``: ``M`` and ``J``)."""
        if v is None:
            return self._mass(q), None, self._contact_jacobian(q, contacts, ks), None
        return (self._mass(q), self._rnea(q, v, np.zeros_like(v)), self._contact_jacobian(q, contacts, ks),
                self._contact_drift(q, v, contacts, ks))

    def _contact_dynamics(self, q, v, tau, contacts, ks, b):
        """``(q̈, λ)``, (B, nv) and (B, m), with ``J q̈ + γ = b`` (``b = None``: zero)."""
        B = len(q)
        if not contacts:
            return self._forward(q, v, tau), np.zeros((B, 0))
        M, h, J, gamma = self._contact_terms(q, v, contacts, ks)
        target = -gamma if b is None else b - gamma
        return kkt_solve(M, tau - h, J, target, q, self.source, contacts)

    def _impulse_dynamics(self, q, v, contacts, ks, restitution):
        """``(v⁺, Λ)``, (B, nv) and (B, m), with ``M (v⁺ - v) = Jᵀ Λ`` and ``J v⁺ = -e J v``."""
        if not contacts:
            self._solve(q, self._mass(q), v)                 # the mass matrix's rule still holds
            return v.copy(), np.zeros((len(q), 0))
        M, _, J, _ = self._contact_terms(q, None, contacts, ks)
        return kkt_solve(M, np.einsum("bij,bj->bi", M, v), J, -restitution * np.einsum("bmn,bn->bm", J, v),
                         q, self.source, contacts)

    # ---------------------------------------------------------------- the public methods
    def _contacts(self, contacts):
        """``contacts`` checked against this robot: (tuple of Contact, their frame indices)."""
        if "contacts" not in self.capabilities:
            self._need("contacts", "contact dynamics")
        cs = contact_list(contacts)
        ks = []
        for i, c in enumerate(cs):
            try:
                ks.append(self.frame_index(c.frame))
            except (ValueError, TypeError) as e:
                raise type(e)(f"contacts[{i}]: {e}") from None
        return cs, ks

    def contact_dynamics(self, q, v, tau, contacts, constraint_acceleration=None):
        """Accelerations and contact forces with frames held rigidly: Pinocchio's ``constraintDynamics``.

        Solves ``M q̈ + h = τ + Jᵀ λ`` with ``J q̈ + J̇ v = b`` (``b = 0`` by default): each
        3d contact holds its frame's origin (zero classical acceleration), each 6d contact the
        whole frame (zero spatial acceleration), in the frame's local-world-aligned axes, as
        ``pin.RigidConstraintModel(..., LOCAL_WORLD_ALIGNED)``.  The constraint is on the
        acceleration only: a simulation stabilizes the position drift itself, e.g. with a
        Baumgarte term ``b = -K_d J v - K_p e`` (``docs/conventions.md`` §7d).  Solved through the
        Delassus matrix ``J M⁻¹ Jᵀ`` by Cholesky (:mod:`motordyn.dynamics.contract.contacts`).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
            One configuration, or a batch.
        v, tau : array_like, shape (nv,) or (B, nv)
            Joint velocities and generalized forces (a floating base's entries of ``tau``
            are the forces applied to the base, usually zero).
        contacts : Contact or sequence of Contact
            The held frames (:class:`motordyn.Contact`), their rows stacked in this order;
            empty: the unconstrained :meth:`forward_dynamics`.
        constraint_acceleration : array_like, shape (m,) or (B, m), optional
            The desired ``b = J q̈ + J̇ v``, ``m`` the number of constraint rows (3 per 3d
            contact, 6 per 6d); default zero.

        Returns
        -------
        ddq : ndarray, shape (nv,) or (B, nv)
            The constrained accelerations.
        forces : ndarray, shape (m,) or (B, m)
            ``λ``, the contacts' forces on the robot, stacked in the order of ``contacts``: a
            3-vector force at the frame's origin for a 3d contact, a wrench ``[f; n]`` about it
            for a 6d one, world axes (Pinocchio's ``data.lambda_c``).

        Raises
        ------
        RedundantContactsError
            The contacts' rows are linearly dependent (``J`` rank-deficient), so the forces are
            undetermined; the message names the contacts (a ``ValueError``).
        SingularMassMatrixError
            ``M`` is singular or ill-conditioned.
        NotProvidedError
            The backend does not declare the capability ``"contacts"``.
        """
        cs, ks = self._contacts(contacts)
        if constraint_acceleration is None:
            return self._call(lambda q, v, tau: self._contact_dynamics(q, v, tau, cs, ks, None), q=q, v=v, tau=tau)
        m = sum(c.size for c in cs)
        return self._call(lambda q, v, tau, b: self._contact_dynamics(q, v, tau, cs, ks, b),
                          sizes={"constraint_acceleration": m}, q=q, v=v, tau=tau,
                          constraint_acceleration=constraint_acceleration)

    def impulse_dynamics(self, q, v, contacts, restitution=0.0):
        """The velocity after an impact on the contacts, and the impulses: Pinocchio's ``impulseDynamics``.

        Solves ``M (v⁺ - v) = Jᵀ Λ`` with ``J v⁺ = -e J v``: the contacts' velocities (the
        frame's origin for 3d, the whole frame for 6d, local-world-aligned) are stopped, or
        reversed in proportion ``e``, by impulses ``Λ``.  ``restitution = 0`` is a perfectly
        plastic impact, after which the contacts do not move.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            The velocity before the impact.
        contacts : Contact or sequence of Contact
            The frames hit, as in :meth:`contact_dynamics`.
        restitution : float
            The coefficient of restitution ``e``, ``0 ≤ e ≤ 1``.

        Returns
        -------
        v_after : ndarray, shape (nv,) or (B, nv)
            The velocity after the impact, ``v⁺``.
        impulses : ndarray, shape (m,) or (B, m)
            ``Λ`` (N·s, and N·m·s for a 6d contact's angular part), stacked as the forces of
            :meth:`contact_dynamics` (Pinocchio's ``data.impulse_c``).

        Raises
        ------
        RedundantContactsError
            The contacts' rows are linearly dependent.
        SingularMassMatrixError
        NotProvidedError
        ValueError
            ``restitution`` outside ``[0, 1]``.
        """
        cs, ks = self._contacts(contacts)
        if not (isinstance(restitution, numbers.Real) and 0.0 <= restitution <= 1.0):
            raise ValueError(f"restitution: expected a number in [0, 1], got {restitution!r}")
        e = float(restitution)
        return self._call(lambda q, v: self._impulse_dynamics(q, v, cs, ks, e), q=q, v=v)

"""Contact dynamics of the Pinocchio backend, from Pinocchio's own constrained algorithms.

Each contact is a ``pin.RigidConstraintModel(CONTACT_3D / CONTACT_6D, model, joint, placement,
LOCAL_WORLD_ALIGNED)`` on the frame's parent joint at the frame's placement; the accelerations
and forces are ``pin.constraintDynamics`` (``data.lambda_c``), the velocity after an impact
and the impulses ``pin.impulseDynamics`` (``data.impulse_c``), both with a proximal setting
of ``mu = 0`` (one exact solve, no regularization).  Pinocchio's solve does not refuse
redundant contacts (it returns NaN or an arbitrary split), so the Delassus matrix
``J M⁻¹ Jᵀ`` is formed from Pinocchio's constraint Jacobian (``getConstraintsJacobian``) and
``computeMinverse`` and checked by motordyn's rule
(:func:`~motordyn.dynamics.contract.contacts.refuse_redundant`).  A desired constraint
acceleration ``b`` adds ``K⁻¹ [0; b]``, ``K⁻¹`` Pinocchio's
``computeKKTContactDynamicMatrixInverse``.  On a robot with coupled mimic joints Pinocchio's
model has them independent, so the reduced system is solved by the contract's default, from
Pinocchio's ``M``, ``h`` and frame terms.  Mixed into
:class:`~motordyn.dynamics.backends.pinocchio.PinocchioDynamics`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from motordyn.dynamics.contract.contacts import refuse_redundant
from motordyn.dynamics.contract.solve import refuse, singular_states

__all__ = ["PinocchioContacts"]

_TYPE = {"3d": pin.ContactType.CONTACT_3D, "6d": pin.ContactType.CONTACT_6D}
#: exact solves: absolute and relative accuracy, no proximal term (mu = 0), one iteration
_EXACT = (1e-14, 0.0, 1)


class PinocchioContacts:
    """Contact terms (capability ``"contacts"``), each state by Pinocchio."""

    def _constraint_models(self, contacts, ks):
        """Pinocchio's constraint models of ``contacts`` and their data."""
        m = self.model
        cms = pin.StdVec_RigidConstraintModel()
        for c, k in zip(contacts, ks):
            fr = m.frames[self._fids[k]]
            cms.append(pin.RigidConstraintModel(_TYPE[c.kind], m, fr.parentJoint, fr.placement,
                                                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        cds = pin.StdVec_RigidConstraintData([cm.createData() for cm in cms])
        return cms, cds

    def _pinocchio_constrained(self, q, contacts, ks, solve, b=None):
        """Run ``solve(data, q_pin, i, cms, cds)`` per state: ``(x, λ)`` stacked, refusals by the rules."""
        m, d, B = self.model, self.data, len(q)
        refuse(q, singular_states(self._mass(q)), self.source)     # one refusal rule for every backend
        cms, cds = self._constraint_models(contacts, ks)
        pin.initConstraintDynamics(m, d, cms, cds)
        n = sum(c.size for c in contacts)
        x, lam, S = np.empty((B, m.nv)), np.empty((B, n)), np.empty((B, n, n))
        prox = pin.ProximalSettings(*_EXACT)
        for i, qp in enumerate(self._qs(q)):
            x[i], lam[i] = solve(d, qp, i, cms, cds, prox)
            # as the solve left it (reshaped: eigenpy returns a single column as a 1-d array)
            J = np.reshape(pin.getConstraintsJacobian(m, d, cms, cds), (n, m.nv))
            Minv = np.reshape(pin.computeMinverse(m, d, qp), (m.nv, m.nv))
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            S[i] = J @ Minv @ J.T
            if b is not None:
                Kinv = np.reshape(pin.computeKKTContactDynamicMatrixInverse(m, d, qp, J), (m.nv + n, m.nv + n))
                x[i] += Kinv[:m.nv, m.nv:] @ b[i]
                lam[i] -= Kinv[m.nv:, m.nv:] @ b[i]
        refuse_redundant(0.5 * (S + np.swapaxes(S, 1, 2)), q, self.source, contacts)
        return x, lam

    def _contact_dynamics(self, q, v, tau, contacts, ks, b):
        if not self._vid or not contacts:              # coupled, or no contact: the contract's default
            return super()._contact_dynamics(q, v, tau, contacts, ks, b)
        m = self.model

        def solve(d, qp, i, cms, cds, prox):
            a = pin.constraintDynamics(m, d, qp, v[i], tau[i], cms, cds, prox).copy()
            return a, d.lambda_c.copy()
        return self._pinocchio_constrained(q, contacts, ks, solve, b)

    def _impulse_dynamics(self, q, v, contacts, ks, restitution):
        if not self._vid or not contacts:
            return super()._impulse_dynamics(q, v, contacts, ks, restitution)
        m = self.model

        def solve(d, qp, i, cms, cds, prox):
            vp = pin.impulseDynamics(m, d, qp, v[i], cms, cds, restitution, prox).copy()
            return vp, d.impulse_c.copy()
        return self._pinocchio_constrained(q, contacts, ks, solve)

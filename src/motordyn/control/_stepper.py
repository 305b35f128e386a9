"""One fixed step of :func:`motordyn.control.simulate.simulate`: the integrators and their state.

A :class:`Stepper` holds what a step needs besides the state (the plant, ``dt``, the
disturbance, the last Hamiltonian gradient); each integrator is one method taking
``(t, q, x, u)`` (``x = p`` in canonical coordinates, ``q̇`` in joint coordinates) and
returning ``(q', x', unconverged)``, the last a per-run flag (the implicit steps only,
solved in :mod:`motordyn.control._implicit`).
:func:`advance` takes one step of the whole batch, stopping the runs whose mass matrix
turns singular (:class:`motordyn.control.records.Runs` keeps each run's status).
"""

from __future__ import annotations

import numpy as np

from motordyn.control import _implicit
from motordyn.control.records import finite_rows
from motordyn.dynamics.contract.base import SingularMassMatrixError, all_finite


class Stepper:
    """The step of one integrator in one set of coordinates.

    Parameters
    ----------
    plant : Dynamics
    integrator : {"euler", "symplectic", "midpoint", "rk4"}
    coords : {"canonical", "joint"}
    dt : float
        Step (s).
    disturbance : callable or None
        ``d(t, q, v) -> (B, n)``.
    q_start : ndarray, shape (B, n)
        Valid positions, where rows whose state is not finite are evaluated instead.
    max_iter, tol : int, float
        Cap and relative tolerance of the implicit steps' Newton iteration (``self.newton``,
        whose ``iterations`` is the count of the last step).
    """

    def __init__(self, plant, integrator, coords, dt, disturbance, q_start, max_iter, tol, passive=False):
        self.plant, self.coords, self.dt, self.q_start = plant, coords, dt, q_start
        self.dist = (lambda t, q, v: 0.0) if disturbance is None else disturbance
        if passive:                                # the joints' damping and friction, with the disturbance
            d, passive_torque = self.dist, plant.batch.passive_torque
            self.dist = lambda t, q, v: d(t, q, v) + passive_torque(q, v)
        self.rates = self._hamilton if coords == "canonical" else self._joint
        self.step = getattr(self, f"_{integrator}")
        self.terms = plant.batch                 # the contract's batch entry points
        self.euclidean = plant.cspace.euclidean
        self.newton = _implicit.Newton(max_iter, tol, "derivatives" in plant.capabilities)
        self._memo = []

    def move(self, q, dq, h):
        """``q ⊕ h q̇`` on the configuration manifold (``q + h q̇`` on vector-space joints)."""
        return q + h * dq if self.euclidean else self.terms.integrate(q, dq, h)

    # ------------------------------------------------------------------ state and rates
    def initial(self, q, v):
        """The integrated variable ``x`` at ``(q, q̇)``: ``p = M q̇`` or ``q̇`` itself."""
        return self.terms.momenta(q, v) if self.coords == "canonical" else v

    def velocity(self, q, x):
        """``q̇`` at ``(q, x)``, NaN on the rows where ``q`` or ``x`` is not finite."""
        if self.coords == "joint":
            return finite_rows(lambda q, x: x, q, x)
        return finite_rows(lambda q, p: self._gradient(q, p)[1], q, x)

    def _gradient(self, q, p):
        """The plant's ``(∂H/∂q, ∂H/∂p)`` at ``(q, p)``, keeping the last evaluation.

        A new state's velocity ``∂H/∂p`` and the next step's first stage are then one call.
        """
        memo = self._memo
        if not (memo and memo[0] is q and memo[1] is p):
            memo[:] = q, p, self.terms.hamiltonian_gradient(q, p)
        return memo[2]

    def _hamilton(self, t, q, p, u):
        """``(v, ṗ)`` by Hamilton's equations (Eqs. 34, 36, 63); on Lie-group joints
        ``ṗ = τ + Cᵀv - g`` (the contract's ``momentum_rate``), ``q`` moving by ``q ⊕ dt v``."""
        dHdq, qd = self._gradient(q, p)
        if self.euclidean:
            return qd, u + self.dist(t, q, qd) - dHdq
        return qd, self.terms.momentum_rate(q, p, u + self.dist(t, q, qd))

    def _joint(self, t, q, x, u):
        """``(q̇, q̈)`` with ``q̈ = M⁻¹ (τ + d - C q̇ - g)`` (Eqs. 119-120)."""
        return x, self.terms.forward_dynamics(q, x, u + self.dist(t, q, x))

    def _guarded(self, fn, t, q, x, u):
        """``fn(t, q, x, u)`` with NaN rates on the rows whose ``q`` or ``x`` is not finite.

        Those rows are evaluated at the (valid) initial positions at rest instead, so a run
        blowing up inside a stage reaches the divergence check instead of raising (a backend
        may refuse a NaN mass matrix) or disturbing the other runs.
        """
        if all_finite(q, x):
            return fn(t, q, x, u)
        keep = (np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(x), axis=1))[:, None]
        dq, dx = fn(t, np.where(keep, q, self.q_start), np.where(keep, x, 0.0), u)
        return np.where(keep, dq, np.nan), np.where(keep, dx, np.nan)

    # ------------------------------------------------------------------ integrators
    def _euler(self, t, q, x, u):
        """Explicit Euler (the state is accepted, hence finite: no guard)."""
        dq, dx = self.rates(t, q, x, u)
        return self.move(q, dq, self.dt), x + self.dt * dx, None

    def _rk4(self, t, q, x, u):
        """Classical Runge-Kutta 4; the inner stages are guarded."""
        dt, f = self.dt, self.rates
        k1 = f(t, q, x, u)
        k2 = self._guarded(f, t + dt / 2, self.move(q, k1[0], dt / 2), x + dt / 2 * k1[1], u)
        k3 = self._guarded(f, t + dt / 2, self.move(q, k2[0], dt / 2), x + dt / 2 * k2[1], u)
        k4 = self._guarded(f, t + dt, self.move(q, k3[0], dt), x + dt * k3[1], u)
        if self.euclidean:
            qn = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        else:                                # the stages' velocities, averaged in q's tangent space
            qn = self.move(q, (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]) / 6, dt)
        return qn, x + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]), None

    def _symplectic(self, t, q, x, u):
        """Symplectic Euler on ``(q, p)`` (:func:`motordyn.control._implicit.symplectic_euler`)."""
        return self._implicit(_implicit.symplectic_euler, t, q, x, u)

    def _midpoint(self, t, q, x, u):
        """The implicit midpoint rule on ``(q, p)`` (:func:`motordyn.control._implicit.midpoint`)."""
        return self._implicit(_implicit.midpoint, t, q, x, u)

    def _implicit(self, step, t, q, x, u):
        """``step`` on ``(q, p)``; in joint coordinates through ``p = M(q) q̇``."""
        if self.coords == "canonical":
            return step(self, t, q, x, u)
        qn, pn, slow = step(self, t, q, self.terms.momenta(q, x), u)
        return qn, self.speeds(qn, pn), slow

    def speeds(self, q, p):
        """``q̇ = M(q)⁻¹ p``, NaN on the rows where ``q`` or ``p`` is not finite."""
        return finite_rows(self.terms.velocities, q, p)


# ------------------------------------------------------------------ the batch
def advance(stepper, t, q, x, u, runs):
    """One step of every run; runs whose plant ``M`` turns singular are stopped.

    Runs stopped by a singular M are stepped at a running run's state (the result is
    discarded), so their frozen configuration is not solved again.  When the batch step raises
    :class:`~motordyn.dynamics.SingularMassMatrixError`, each running run is stepped alone
    to find the ones that raise; they are stopped and the step is taken again.
    """
    try:
        return take(stepper, t, *runs.stand_in(q, x), u)
    except SingularMassMatrixError as err:
        bad = {}
        for b in np.flatnonzero(runs.alive):
            try:
                take(stepper, t, q[b:b + 1], x[b:b + 1], u[b:b + 1])
            except SingularMassMatrixError as e:
                bad[b] = str(e)
        if not bad:
            raise
        for b, why in bad.items():
            runs.stop(np.arange(runs.B) == b, t + stepper.dt, "singular",
                      f"singular M in the step from t = {t:.4g} s to {t + stepper.dt:.4g} s: {why}")
        if not runs.alive.any():
            nan = np.full(q.shape, np.nan)
            return nan, nan, nan, None
        try:
            return take(stepper, t, *runs.stand_in(q, x), u)
        except SingularMassMatrixError as again:
            raise again from err


def take(stepper, t, q, x, u):
    """``(q', x', q̇', unconverged)`` of one step, floating-point errors silenced."""
    with np.errstate(all="ignore"):
        qn, xn, slow = stepper.step(t, q, x, u)
        return qn, xn, stepper.velocity(qn, xn), slow

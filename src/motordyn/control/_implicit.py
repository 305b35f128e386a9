"""The implicit steps of the simulator, solved by Newton's method with the exact Jacobian.

Both steps act on ``(q, p)`` with the controller torque ``u`` held over the step (the
disturbance ``d(t, q, q̇)`` is evaluated at each iterate, as in the explicit stages):

* symplectic Euler, first order: ``p' = p + dt ṗ(q, p')``, ``q' = q ⊕ dt q̇(q, p')``; the
  unknown is ``p'``, the residual ``R(p') = p' - p - dt ṗ(q, p')`` and its Jacobian
  ``I - dt ∂ṗ/∂p(q, p')``;
* the implicit midpoint rule, second order: unknowns the tangent increment ``ξ`` and ``p'``,
  ``q_m = q ⊕ ξ/2``, ``p_m = (p + p')/2``, ``ξ = dt q̇(q_m, p_m)``,
  ``p' = p + dt ṗ(q_m, p_m)``, ``q' = q ⊕ ξ``; the Jacobian of the residual is
  ``I - dt/2 A(q_m, p_m)`` with ``A`` the Jacobian of Hamilton's vector field
  (:meth:`~motordyn.Dynamics.hamilton_jacobian`, ``q``-derivatives along ``q_m ⊕ δ``).  On
  vector-space joints ``∂q_m/∂ξ = I/2`` exactly; on Lie-group joints (ball, floating,
  planar) ``q ⊕ ξ/2`` has the differential ``½ Jr(ξ/2)``, ``Jr`` the right Jacobian of the
  exponential, ``Jr(x) = I - ½ ad(x) + O(|x|²)`` per joint, used to first order (the chart
  term of :meth:`~motordyn.Dynamics.linearize`): an ``O(dt³ |q̇|² |A|)`` error of the
  Jacobian, which makes Newton's convergence linear at that rate near the root instead of
  quadratic, and leaves the solution unchanged.
  Both steps are symplectic on vector-space joints; on Lie-group joints they are first and
  second order, without the symplectic claim.

:class:`Newton` iterates ``z ← z - J⁻¹ R(z)`` on the whole batch.  The exact Jacobian (one
backend call, 50 to 150 residuals' worth on the numpy GA backend) is evaluated at the
current iterate at the first step, and again whenever the residual shrinks by less than
:data:`CONTRACTION` in an iteration; in between, the kept ``J⁻¹`` is corrected by Broyden's
rank-one update from each iteration's step and residual change, so the iteration stays
superlinear at a fraction of the cost (a simplified Newton method, as stiff solvers reuse
their Jacobians).  A plant without the capability ``"derivatives"`` (MuJoCo) has no
Jacobian: ``J = I`` is used and not updated, which makes the iteration the fixed point
``p' ← p + dt ṗ(q, p')`` (linear convergence at the rate ``O(dt |∂ṗ/∂p|)``), so every
backend can take the steps.
"""

from __future__ import annotations

import numpy as np

from motordyn.dynamics.contract._interface_derivatives import _chart

__all__ = ["Newton", "CONTRACTION", "symplectic_euler", "midpoint"]

#: the Jacobian is re-evaluated when an iteration's residual exceeds this fraction of the previous one
CONTRACTION = 0.1


class Newton:
    """Batched Newton iteration with a kept Jacobian (see the module docstring).

    Parameters
    ----------
    max_iter, tol : int, float
        Cap on the iterations of one step, and the relative tolerance: a step has converged
        when every finite row's correction is at most ``tol (1 + max |z|)``.
    exact : bool
        Whether the plant has the exact Jacobian (capability ``"derivatives"``); without it
        ``J = I`` (the fixed-point iteration).
    reuse : bool
        Keep the Jacobian across iterations and steps, with Broyden's updates (default);
        ``False``: Newton's method proper, the Jacobian evaluated at every iterate.

    Attributes
    ----------
    iterations : int
        Corrections applied in the last step (the most any row needed).
    jacobians : int
        Jacobian evaluations so far.
    """

    def __init__(self, max_iter, tol, exact, reuse=True):
        self.max_iter, self.tol, self.exact, self.reuse = max_iter, tol, exact, reuse
        self.iterations, self.jacobians = 0, 0
        self._kept = None                     # J⁻¹ of the batch, (B, m, m)

    def solve(self, residual, jacobian, z):
        """``(z, slow)``: the root of ``residual`` from ``z``; ``slow`` flags the rows not
        converged after ``max_iter`` iterations (None when all did).

        ``residual(z) -> (B, m)``; ``jacobian(z) -> (B, m, m)``, called only when ``exact``.
        """
        inv = self._kept if self._kept is not None and len(self._kept) == len(z) else None
        slow, last, k, prev = None, None, 0, None
        for k in range(1, self.max_iter + 1):
            r = residual(z)
            ok = np.isfinite(r)              # runs blowing up are left to the divergence check
            if not ok.any():
                break
            bound = self.tol * (1.0 + np.abs(z[ok]).max())
            size = np.abs(r[ok]).max()
            if self.exact and (inv is None or not self.reuse
                               or (last is not None and bound < size > CONTRACTION * last)):
                inv, self.jacobians = _inverse(jacobian(z)), self.jacobians + 1   # at the current iterate
            elif prev is not None and inv is not None:
                inv = _broyden(inv, prev[0], r - prev[1])
            last = size
            dz = r if inv is None else np.einsum("bij,bj->bi", inv, r)
            z, prev = z - dz, (-dz, r)
            change = np.abs(dz)
            ok = np.isfinite(change)
            if not ok.any() or change[ok].max() <= bound:
                break
        else:
            with np.errstate(invalid="ignore"):
                slow = change.max(axis=1) > bound      # NaN rows compare False
        self._kept, self.iterations = inv, k
        return z, slow


def _broyden(H, s, y):
    """Broyden's ("good") update of ``H ≈ J⁻¹`` by the step ``s`` and the residual change ``y``."""
    Hy = np.einsum("bij,bj->bi", H, y)
    sH = np.einsum("bi,bij->bj", s, H)
    den = np.einsum("bi,bi->b", s, Hy)
    use = np.isfinite(den) & (np.abs(den) > 1e-300) & np.all(np.isfinite(Hy), axis=1)
    with np.errstate(all="ignore"):
        upd = (s - Hy)[:, :, None] * sH[:, None, :] / np.where(use, den, 1.0)[:, None, None]
    return H + np.where(use[:, None, None], upd, 0.0)


def _inverse(J):
    """``J⁻¹`` per row; a row whose ``J`` is singular (or not finite) gets ``I`` (a fixed-point step)."""
    eye = np.eye(J.shape[-1])
    good = np.all(np.isfinite(J), axis=(1, 2))
    J = np.where(good[:, None, None], J, eye)
    try:
        return np.linalg.inv(J)
    except np.linalg.LinAlgError:
        out = np.empty_like(J)
        for b in range(len(J)):
            try:
                out[b] = np.linalg.inv(J[b])
            except np.linalg.LinAlgError:
                out[b] = eye
        return out


def _field_jacobian(stepper, q, p, u):
    """``A = ∂(q̇, ṗ)/∂(q, p)`` (B, 2n, 2n) on the finite rows, zero on the others."""
    n = stepper.plant.nv
    A = np.zeros((len(p), 2 * n, 2 * n))
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(p), axis=1)
    if ok.any():
        A[ok] = stepper.plant.hamilton_jacobian(q[ok], p[ok], u[ok])
    return A


def symplectic_euler(stepper, t, q, p, u):
    """``(q', p', slow)`` of one symplectic Euler step from ``(q, p)``.

    Parameters
    ----------
    stepper : motordyn.control._stepper.Stepper
        Its plant, ``dt``, guarded rates and :class:`Newton` solver.
    t : float
    q : ndarray, shape (B, nq)
    p : ndarray, shape (B, nv)
    u : ndarray, shape (B, nv)
        The controller torque, held over the step.

    Returns
    -------
    q1 : ndarray, shape (B, nq)
    p1 : ndarray, shape (B, nv)
    slow : ndarray of bool, shape (B,), or None
        The rows not converged within the solver's ``max_iter``.
    """
    dt, n, rates = stepper.dt, stepper.plant.nv, stepper._guarded
    eye = np.eye(n)

    def residual(z):
        return z - p - dt * rates(stepper._hamilton, t, q, z, u)[1]

    def jacobian(z):
        return eye - dt * _field_jacobian(stepper, q, z, u)[:, n:, n:]

    p1, slow = stepper.newton.solve(residual, jacobian, p + dt * rates(stepper._hamilton, t, q, p, u)[1])
    return stepper.move(q, stepper.speeds(q, p1), dt), p1, slow


def midpoint(stepper, t, q, p, u):
    """``(q', p', slow)`` of one implicit midpoint step from ``(q, p)``.

    Parameters
    ----------
    stepper : motordyn.control._stepper.Stepper
        Its plant, ``dt``, guarded rates and :class:`Newton` solver.
    t : float
    q : ndarray, shape (B, nq)
    p : ndarray, shape (B, nv)
    u : ndarray, shape (B, nv)
        The controller torque, held over the step.

    Returns
    -------
    q1 : ndarray, shape (B, nq)
    p1 : ndarray, shape (B, nv)
    slow : ndarray of bool, shape (B,), or None
        The rows not converged within the solver's ``max_iter``.
    """
    dt, n, rates = stepper.dt, stepper.plant.nv, stepper._guarded
    eye = np.eye(2 * n)

    def middle(z):
        return stepper.move(q, z[:, :n], 0.5), 0.5 * (p + z[:, n:])

    def residual(z):
        dq, dp = rates(stepper._hamilton, t + dt / 2, *middle(z), u)
        return z - np.concatenate([dt * dq, p + dt * dp], axis=1)

    def jacobian(z):
        A = _field_jacobian(stepper, *middle(z), u)
        if not stepper.euclidean:            # ∂q_m/∂ξ = ½ Jr(ξ/2), Jr = I - ½ ad(ξ/2) + O(|ξ|²)
            A[:, :, :n] += A[:, :, :n] @ _chart(stepper.plant, 0.5 * z[:, :n])
        return eye - dt / 2 * A

    dq, dp = rates(stepper._hamilton, t, q, p, u)
    z, slow = stepper.newton.solve(residual, jacobian, np.concatenate([dt * dq, p + dt * dp], axis=1))
    return stepper.move(q, z[:, :n], 1.0), z[:, n:], slow

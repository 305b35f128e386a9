"""The generalized-momentum observer: a residual that estimates the external joint torque.

De Luca's momentum observer, which the article names as future work.  For a plant
``M q̈ + C q̇ + g = τ + τ_ext``, the momentum ``p = M(q) q̇`` obeys
``ṗ = τ + Cᵀ q̇ − g + τ_ext``, since ``Ṁ = C + Cᵀ`` for the Christoffel ``C``
(:meth:`~motordyn.Dynamics.coriolis_matrix`).  The residual

    r(t) = K (p(t) − p(0) − ∫₀ᵗ (τ + Cᵀ q̇ − g + r) ds)

then obeys ``ṙ = K (τ_ext − r)``: a first-order filter of the external torque, with no
acceleration measured and no mass matrix inverted.  A constant ``τ_ext`` from ``t = 0`` gives
``r(t) = (1 − e^{−K t}) τ_ext``.  The same holds on a floating base, in the backend's
velocity coordinates, since ``Ṁ = C + Cᵀ`` holds there too.

The integral is discretized at the observer's period ``dt`` (see :class:`MomentumObserver`).

>>> import numpy as np, motordyn
>>> from motordyn.control.observer import MomentumObserver
>>> dyn = motordyn.load("planar_2dof", fast=False)
>>> obs = MomentumObserver(dyn, gain=50.0, dt=1e-3)
>>> obs.step(np.zeros(2), np.zeros(2), np.zeros(2))       # the first call sets p(0)
array([0., 0.])
"""

from __future__ import annotations

import numpy as np

from motordyn.dynamics.contract.base import NotProvidedError

__all__ = ["MomentumObserver", "SCHEMES"]

#: the quadratures of the integral: explicit Euler (left rectangle) and the trapezoid rule
SCHEMES = ("euler", "trapezoid")


def _drift(C, v, g):
    """``Cᵀ v − g`` for a batch: ``C`` (B, nv, nv), ``v`` and ``g`` (B, nv)."""
    return np.einsum("bji,bj->bi", C, v) - g


def _gain(gain, nv):
    """``K`` as an (nv, nv) symmetric positive-definite matrix, naming ``gain`` on failure."""
    K = np.asarray(gain, dtype=float)
    if K.ndim == 0 or K.ndim == 1:
        if K.ndim == 1 and K.shape != (nv,):
            raise ValueError(f"gain: expected a scalar, shape ({nv},) or ({nv}, {nv}), got shape {K.shape}")
        if not np.all(np.isfinite(K)) or not np.all(K > 0):
            raise ValueError(f"gain: every entry must be finite and > 0 (1/s), got {K.tolist()}")
        return np.diag(np.broadcast_to(K, (nv,)).astype(float))
    if K.shape != (nv, nv):
        raise ValueError(f"gain: expected a scalar, shape ({nv},) or ({nv}, {nv}), got shape {K.shape}")
    if not np.all(np.isfinite(K)) or not np.allclose(K, K.T, rtol=1e-12, atol=0.0):
        raise ValueError("gain: a matrix gain must be finite and symmetric")
    low = np.linalg.eigvalsh(K).min()
    if not low > 0:
        raise ValueError(f"gain: a matrix gain must be positive definite (smallest eigenvalue {low:.3g})")
    return K.copy()


class MomentumObserver:
    """The momentum observer ``r = K (p − p(0) − ∫ (τ + Cᵀ q̇ − g + r) dt)`` of a robot.

    Call :meth:`step` once per sample, at times ``0, dt, 2 dt, …``, with the measured state
    and the torque applied from that sample on.  The first call (or the first after
    :meth:`reset`) sets ``p(0)`` and returns ``r = 0``.  One state ``(nv,)`` or a batch
    ``(B, nv)`` of independent runs, as every :class:`~motordyn.Dynamics` method; the batch
    size is fixed by the first call.

    Discretization.  The torque is held over each step (zero-order hold, as
    :func:`motordyn.control.simulate.simulate` applies it), so its integral is exact:
    ``dt τ_{k−1}`` over ``[t_{k−1}, t_k]``.  The rest, ``Cᵀ q̇ − g + r``, is integrated by

    * ``"euler"``: the left rectangle, ``dt (Cᵀ q̇ − g + r)_{k−1}`` (first order; stable
      for ``K dt < 2``, required).  On a plant integrated by explicit Euler in ``(q, p)``
      (``simulate``'s default) it is the plant's own step, so with no external torque
      ``r`` is zero to rounding.
    * ``"trapezoid"``: ``dt/2 ((…)_{k−1} + (…)_k)``, implicit in ``r_k`` and solved
      exactly (``(1 + K dt/2) r_k = …``); second order, stable for every ``K > 0``.

    For a constant external torque the discrete response is ``(1 − (1 − K dt)^k) τ_ext``
    (Euler) or ``(1 − ((1 − K dt/2)/(1 + K dt/2))^k) τ_ext`` (trapezoid), against
    ``(1 − e^{−K t}) τ_ext`` in continuous time.

    Parameters
    ----------
    dyn : Dynamics
        The robot's model; its backend must provide the capability ``"coriolis"``.
    gain : float, array_like of shape (nv,), or array_like of shape (nv, nv)
        ``K`` (1/s): a scalar or a diagonal, every entry > 0, or a symmetric
        positive-definite matrix.  The residual's time constant is ``1/K``.
    dt : float
        Sampling period (s), > 0.
    scheme : {"euler", "trapezoid"}
        Quadrature of the integral (above).

    Attributes
    ----------
    K : ndarray, shape (nv, nv)
    residual : ndarray or None
        The last residual returned, shape (B, nv) (``None`` before the first call).
    p0 : ndarray or None
        The momentum at the first call, shape (B, nv).
    steps : int
        Calls since the last reset.

    Raises
    ------
    NotProvidedError
        The backend does not provide the Coriolis matrix (capability ``"coriolis"``).
    ValueError
        A bad ``gain``, ``dt`` or ``scheme``.
    """

    def __init__(self, dyn, gain, dt, scheme="euler"):
        if not dyn.provides("coriolis"):
            raise NotProvidedError(
                f"MomentumObserver: backend {dyn.backend!r} ({dyn.source}) does not provide the Coriolis "
                f"matrix (capability 'coriolis'), which the residual's Cᵀ q̇ needs; use a backend that "
                f"does (ga, pinocchio)")
        if scheme not in SCHEMES:
            raise ValueError(f"scheme: expected one of {SCHEMES}, got {scheme!r}")
        dt_ok = isinstance(dt, (int, float, np.integer, np.floating)) and np.isfinite(dt) and dt > 0
        if not dt_ok:
            raise ValueError(f"dt: expected a finite sampling period > 0 (s), got {dt!r}")
        self.dyn, self.dt, self.scheme = dyn, float(dt), scheme
        self.K = _gain(gain, dyn.nv)
        top = np.linalg.eigvalsh(self.K).max()
        if scheme == "euler" and not top * self.dt < 2.0:
            raise ValueError(f"gain, dt: the Euler scheme needs K dt < 2 to be stable, got a largest gain "
                             f"{top:.3g} 1/s with dt = {self.dt:g} s (K dt = {top * self.dt:.3g}); lower "
                             f"the gain or dt, or use scheme='trapezoid'")
        # trapezoid: r_k = S K (b − dt/2 (…)) with S = (1 + K dt/2)⁻¹
        self._S = np.linalg.inv(np.eye(dyn.nv) + 0.5 * self.dt * self.K)
        self.reset()

    def reset(self):
        """Forget the run: the next :meth:`step` sets ``p(0)`` again."""
        self.residual = self.p0 = None
        self.steps = 0
        self._integral = self._last = self._lead = None

    def terms(self, q, v):
        """The momentum ``p = M q̇`` and the drift ``Cᵀ q̇ − g`` of a batch of states.

        Parameters
        ----------
        q : array_like, shape (B, nq)
        v : array_like, shape (B, nv)

        Returns
        -------
        p, drift : ndarray, shape (B, nv)
        """
        dyn = self.dyn
        return dyn.momenta(q, v), _drift(dyn.coriolis_matrix(q, v), v, dyn.gravity(q))

    def step(self, q, v, tau):
        """Advance by one sample and return the residual ``r``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
            Measured positions at this sample.
        v : array_like, shape (nv,) or (B, nv)
            Measured velocities.
        tau : array_like, shape (nv,) or (B, nv)
            Generalized torque applied from this sample to the next (N·m or N; zero on the
            unactuated coordinates of a floating base).

        Returns
        -------
        ndarray, shape (nv,) or (B, nv)
            The residual, an estimate of the external torque (N·m or N); ``(B, nv)`` if any
            argument was a batch.
        """
        (q, v, tau), lead = self.dyn.batch.validate(q=q, v=v, tau=tau)
        p, drift = self.terms(q, v)
        r = self._advance(p, drift, tau, lead)
        return r if lead is not None else r[0]

    def _advance(self, p, drift, tau, lead):
        if self.steps == 0:
            self._lead, self.p0 = lead, p.copy()
            self._integral = np.zeros_like(p)
            r = np.zeros_like(p)
        else:
            if lead != self._lead:
                raise ValueError(f"q, v, tau: batch size {lead} does not match the run's "
                                 f"{self._lead} (reset() to start another run)")
            p_prev_drift, tau_prev, r_prev = self._last
            known = self._integral + self.dt * tau_prev
            if self.scheme == "euler":
                self._integral = known + self.dt * (p_prev_drift + r_prev)
                r = (p - self.p0 - self._integral) @ self.K.T
            else:
                half = 0.5 * self.dt
                b = p - self.p0 - known - half * (p_prev_drift + r_prev + drift)
                r = b @ (self._S @ self.K).T
                self._integral = known + half * (p_prev_drift + r_prev + drift + r)
        self._last = (drift, tau.copy(), r)
        self.residual, self.steps = r, self.steps + 1
        return r

    def run(self, q, v, tau):
        """The residuals of a recorded run: :meth:`step` at every sample, from a reset.

        The model's terms are evaluated for all the samples in one batch call.

        Parameters
        ----------
        q : array_like, shape (T, nq) or (T, B, nq)
            Positions at the times ``0, dt, …, (T − 1) dt`` (e.g. a
            :class:`~motordyn.control.simulate.Trajectory`'s ``q``).
        v : array_like, shape (T, nv) or (T, B, nv)
        tau : array_like, shape (T, nv) or (T, B, nv)
            Applied torques (a trajectory's ``tau``, on the joints the torque acts on).

        Returns
        -------
        ndarray, shape (T, nv) or (T, B, nv)
            The residual at each sample (the observer is left at the end of the run).
        """
        q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
        if q.ndim not in (2, 3) or v.shape[:-1] != q.shape[:-1] or tau.shape != v.shape:
            raise ValueError(f"q, v, tau: expected shapes (T, [B,] nq), (T, [B,] nv) and (T, [B,] nv) with "
                             f"the same T and B, got {q.shape}, {v.shape}, {tau.shape}")
        lead = q.shape[1] if q.ndim == 3 else None
        T = q.shape[0]
        (qs, vs, taus), _ = self.dyn.batch.validate(q=q.reshape(-1, q.shape[-1]), v=v.reshape(-1, v.shape[-1]),
                                                    tau=tau.reshape(-1, tau.shape[-1]))
        p, drift = self.terms(qs, vs)
        B = 1 if lead is None else lead
        p, drift, taus = (x.reshape(T, B, -1) for x in (p, drift, taus))
        self.reset()
        out = np.stack([self._advance(p[k], drift[k], taus[k], lead) for k in range(T)])
        return out if lead is not None else out[:, 0]

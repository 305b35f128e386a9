"""Fixed-step phase-space simulation of a plant under a sampled controller.

Canonical coordinates ``(q, p)`` integrate Hamilton's equations ``q̇ = ∂H/∂p``,
``ṗ = τ + d - ∂H/∂q`` (Eqs. 34, 36, 63); joint coordinates ``(q, q̇)`` integrate
``q̈ = M⁻¹ (τ + d - C q̇ - g)`` (Eqs. 119-120).  The controller is sampled once per control
period and held (zero-order hold); the plant and the controller's model are separate
:class:`~motordyn.Dynamics` objects.  A batch of ``B`` runs goes through at once.
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dynamics import all_finite

__all__ = ["Trajectory", "simulate", "SimulationDiverged", "INTEGRATORS", "COORDINATES"]

INTEGRATORS = ("euler", "symplectic", "rk4")
COORDINATES = ("canonical", "joint")
#: fixed-point iterations of the implicit symplectic Euler step: cap and relative tolerance
SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL = 50, 1e-13


class SimulationDiverged(RuntimeWarning):
    """A run produced a non-finite state or a velocity past the bound."""


@dataclass
class Trajectory:
    """A simulated run; arrays have a batch axis ``B`` (1 for a single run).

    Attributes
    ----------
    t : ndarray, shape (T,)
        Time (s).
    q, v, p, tau, q_ref : ndarray, shape (T, B, n)
        Joint positions (rad or m), velocities, generalized momenta, applied torques
        (N·m or N) and the reference ``q_d(t)``.
    H : ndarray, shape (T, B)
        Total Hamiltonian (J), with the plant's parameters.
    H_local : ndarray, shape (T, B, n)
        Per-body local Hamiltonians (J), summing to ``H``.
    signals : dict of str → ndarray, shape (T, B, k)
        The controller's internals (sliding surfaces, integral states, ...).
    diverged : ndarray of bool, shape (B,)
    diverged_at : ndarray, shape (B,)
        Time of divergence (s), ``nan`` where the run did not diverge.
    message : str
        Why the run stopped early, or ``""``.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    p: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    H: np.ndarray
    H_local: np.ndarray
    signals: dict = field(default_factory=dict)
    diverged: np.ndarray = None
    diverged_at: np.ndarray = None
    message: str = ""

    @property
    def error(self):
        """Joint error ``q - q_d`` (T, B, n)."""
        return self.q - self.q_ref

    def arrays(self):
        """All arrays by name (signals prefixed ``signal_``)."""
        out = {k: getattr(self, k) for k in ("t", "q", "v", "p", "tau", "q_ref", "H", "H_local",
                                             "diverged", "diverged_at")}
        out.update({f"signal_{k}": x for k, x in self.signals.items()})
        return out

    def save(self, path):
        """Write the run as ``.npz`` (all arrays) or ``.csv`` (one row per time and batch member).

        Parameters
        ----------
        path : str or Path
            Its suffix chooses the format.
        """
        path = Path(path)
        if path.suffix == ".npz":
            np.savez_compressed(path, message=self.message, **self.arrays())
        elif path.suffix == ".csv":
            T, B, n = self.q.shape
            cols = {"t": np.repeat(self.t, B), "run": np.tile(np.arange(B), T)}
            for name in ("q", "v", "p", "tau", "q_ref", "H_local"):
                for j in range(n):
                    cols[f"{name}{j + 1}"] = getattr(self, name)[:, :, j].ravel()
            cols["H"] = self.H.ravel()
            for name, x in self.signals.items():
                for j in range(x.shape[-1]):
                    cols[f"{name}{j + 1}"] = x[:, :, j].ravel()
            np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
                       header=",".join(cols), comments="")
        else:
            raise ValueError(f"path: expected a .npz or .csv file name, got {str(path)!r}")


def _finite_rows(fn, q, x):
    """``fn(q, x) -> (k, n)`` on the rows where both are finite, NaN on the others.

    In the loop, the rows are the batch; at the end of a run, every recorded state (a run
    that diverged is not recorded after, so its later rows are NaN).
    """
    if all_finite(q, x):
        return fn(q, x)
    ok = np.all(np.isfinite(q) & np.isfinite(x), axis=1)
    out = np.full(x.shape, np.nan)
    if ok.any():
        out[ok] = fn(q[ok], x[ok])
    return out


def _progress(steps, progress):
    if progress is None:
        progress = sys.stderr.isatty() and steps >= 2000
    if not progress:
        return range(steps)
    from tqdm import tqdm
    return tqdm(range(steps), desc="simulate", unit="step", leave=False)


def simulate(plant, controller, q0, v0=None, *, t_final, dt=1e-3, control_dt=None,
             integrator="euler", coords="canonical", disturbance=None, noise_std=0.0,
             saturation=None, seed=0, max_velocity=1e3, progress=None):
    """Simulate ``plant`` under ``controller`` from ``(q0, v0)``.

    Parameters
    ----------
    plant : Dynamics
        The simulated robot (may differ from the controller's model).
    controller : Controller
        Sampled every ``control_dt`` and held in between.
    q0, v0 : array_like, shape (n,) or (B, n)
        Initial positions and velocities (default rest).
    t_final, dt : float
        Duration and integration step (s); the article uses explicit Euler at 1 ms.
    control_dt : float, optional
        Control period (s), a multiple of ``dt`` (default ``dt``).
    integrator : {"euler", "symplectic", "rk4"}
        Explicit Euler; symplectic Euler on ``(q, p)`` (``p' = p + dt ṗ(q, p')``, then
        ``q' = q + dt q̇(q, p')``, implicit in ``p'`` and solved by fixed-point iteration, so
        it stays symplectic for the non-separable ``H = ½ pᵀ M(q)⁻¹ p + V(q)``; with
        ``coords="joint"`` the same step is taken through ``p = M(q) q̇``); classical
        Runge-Kutta 4.
    coords : {"canonical", "joint"}
        Integrate ``(q, p)`` (Eqs. 34, 36) or ``(q, q̇)`` (Eqs. 119-120).
    disturbance : callable, optional
        Matched disturbance torque ``d(t, q, v) -> (B, n)`` added to the plant's input.
    noise_std : float or array_like, shape (2,)
        Standard deviation of Gaussian measurement noise on ``q`` and ``q̇`` seen by the
        controller (rad, rad/s).
    saturation : float or array_like, shape (n,), optional
        Actuator limit: ``τ`` is clipped to ``±saturation``.
    seed : int
        Seed of the measurement noise.
    max_velocity : float
        A run whose ``|q̇|`` exceeds this (rad/s or m/s), or whose state is not finite,
        is stopped and marked diverged.
    progress : bool, optional
        Show a tqdm bar (default: on a terminal, for runs of 2000 steps or more).

    Returns
    -------
    Trajectory
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator: expected one of {INTEGRATORS}, got {integrator!r}")
    if coords not in COORDINATES:
        raise ValueError(f"coords: expected one of {COORDINATES}, got {coords!r}")
    if not (np.isfinite(t_final) and t_final > 0 and np.isfinite(dt) and 0 < dt <= t_final):
        raise ValueError(f"t_final, dt: expected 0 < dt <= t_final, got {t_final}, {dt}")
    (q, v), _ = plant._inputs(q0=q0, v0=np.zeros_like(np.asarray(q0, dtype=float)) if v0 is None else v0)
    q, v = np.array(q), np.array(v)
    B, n = q.shape
    every = 1 if control_dt is None else int(round(control_dt / dt))
    if every < 1 or abs(every * dt - (control_dt or dt)) > 1e-9 * dt:
        raise ValueError(f"control_dt: expected a positive multiple of dt = {dt}, got {control_dt}")
    steps = int(round(t_final / dt))
    rng = np.random.default_rng(seed)
    noise = np.broadcast_to(np.asarray(noise_std, dtype=float), (2,))
    dist = (lambda t, q, v: 0.0) if disturbance is None else disturbance

    noisy = bool(noise.any())

    def measure(q, v):
        if not noisy:
            return q, v
        return q + noise[0] * rng.standard_normal(q.shape), v + noise[1] * rng.standard_normal(v.shape)

    memo = []

    def gradient(q, p):
        """The plant's ``(∂H/∂q, ∂H/∂p)`` at ``(q, p)``, keeping the last evaluation.

        A new state's velocity ``∂H/∂p`` and the next step's first stage are then one call.
        """
        if not (memo and memo[0] is q and memo[1] is p):
            memo[:] = q, p, plant._hamiltonian_gradient(q, p)
        return memo[2]

    def hamilton(t, q, p, u):                # (q̇, ṗ) by Hamilton's equations
        dHdq, qd = gradient(q, p)
        return qd, u + dist(t, q, qd) - dHdq

    p_velocity = plant._mass_solve

    if coords == "canonical":
        f = hamilton                         # x = p
        x = plant._momenta(q, v)
        velocity = lambda q, p: gradient(q, p)[1]  # noqa: E731
    else:
        def f(t, q, x, u):                   # x = q̇
            return x, plant._forward(q, x, u + dist(t, q, x))
        x = v
        velocity = lambda q, x: x  # noqa: E731

    q_start = q.copy()

    def guarded(fn):
        """``fn(t, q, x, u)`` with NaN rates on the rows whose ``q`` or ``x`` is not finite.

        Those rows are evaluated at the (valid) initial positions at rest instead, so a run
        blowing up inside an RK4 stage reaches the divergence check instead of raising
        (a backend may refuse a NaN mass matrix) or disturbing the other runs.
        """
        def g(t, q, x, u):
            if all_finite(q, x):
                return fn(t, q, x, u)
            keep = np.all(np.isfinite(q) & np.isfinite(x), axis=1)[:, None]
            dq, dx = fn(t, np.where(keep, q, q_start), np.where(keep, x, 0.0), u)
            return np.where(keep, dq, np.nan), np.where(keep, dx, np.nan)
        return g

    rates = f                                # at an accepted state: finite (diverged rows are frozen)
    f, hamilton = guarded(f), guarded(hamilton)

    def symplectic_euler(t, q, p, u):
        """``p' = p + dt ṗ(q, p')``, ``q' = q + dt q̇(q, p')``: implicit in ``p'``.

        Solved by fixed-point iteration from the explicit guess; the map contracts by
        ``O(dt |q̇|)``, so a few iterations reach rounding level at the usual steps.
        """
        p1 = p + dt * hamilton(t, q, p, u)[1]
        for _ in range(SYMPLECTIC_MAX_ITER):
            p2 = p + dt * hamilton(t, q, p1, u)[1]
            change = np.abs(p2 - p1)
            p1 = p2
            ok = np.isfinite(change)         # runs blowing up are left to the divergence check
            if not ok.any() or change[ok].max() <= SYMPLECTIC_TOL * (1.0 + np.abs(p2[ok]).max()):
                break
        return q + dt * _finite_rows(p_velocity, q, p1), p1

    def step(t, q, x, u):
        if integrator == "euler":
            dq, dx = rates(t, q, x, u)
            return q + dt * dq, x + dt * dx
        if integrator == "symplectic":
            if coords == "canonical":
                return symplectic_euler(t, q, x, u)
            qn, pn = symplectic_euler(t, q, plant._momenta(q, x), u)
            return qn, _finite_rows(p_velocity, qn, pn)
        k1 = rates(t, q, x, u)
        k2 = f(t + dt / 2, q + dt / 2 * k1[0], x + dt / 2 * k1[1], u)
        k3 = f(t + dt / 2, q + dt / 2 * k2[0], x + dt / 2 * k2[1], u)
        k4 = f(t + dt, q + dt * k3[0], x + dt * k3[1], u)
        return (q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                x + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))

    sat = None if saturation is None else np.broadcast_to(np.asarray(saturation, dtype=float), (n,))
    Q, V, X, U, R = (np.full((steps + 1, B, n), np.nan) for _ in range(5))   # X: the integrated x
    S = {}
    alive = np.ones(B, dtype=bool)
    every_row = live = slice(None)           # the rows recorded: every row until one diverges
    diverged_at = np.full(B, np.nan)
    controller.reset(0.0, *measure(q, v), every * dt)
    end = steps
    for i in _progress(steps + 1, progress):
        t = i * dt
        if i % every == 0:
            u = np.asarray(controller(t, *measure(q, v)), dtype=float)
            u = u if sat is None else np.clip(u, -sat, sat)
            sig = {k: np.asarray(s, dtype=float).reshape(B, -1) for k, s in controller.signals.items()}
        Q[i, live], V[i, live], X[i, live], U[i, live] = q[live], v[live], x[live], u[live]
        R[i] = controller.reference(t)[0]
        for k, s in sig.items():
            if k not in S:
                S[k] = np.full((steps + 1, B, s.shape[1]), np.nan)
            S[k][i, live] = s[live]
        if i == steps:
            break
        with np.errstate(all="ignore"):
            qn, xn = step(t, q, x, u)
            vn = _finite_rows(velocity, qn, xn)   # NaN on the rows where qn or xn is not finite
        if not np.abs(vn).max() <= max_velocity:                         # NaN compares False
            bad = alive & ~(np.abs(vn).max(axis=1) <= max_velocity)
            diverged_at[bad] = t + dt
            alive &= ~bad
            live = alive.copy()
            if not alive.any():
                end = i
                break
        if live is not every_row:            # stopped runs stay frozen at their last finite state
            keep = alive[:, None]
            qn, xn, vn = np.where(keep, qn, q), np.where(keep, xn, x), np.where(keep, vn, v)
        q, x, v = qn, xn, vn
    sl = slice(0, end + 1)
    traj = _finish(plant, dt * np.arange(end + 1), Q[sl], V[sl], X[sl] if coords == "canonical" else None,
                   U[sl], R[sl], {k: s[sl] for k, s in S.items()}, diverged_at, max_velocity)
    if traj.message:
        warnings.warn(traj.message, SimulationDiverged, stacklevel=2)
    return traj


def _finish(plant, t, Q, V, P, U, R, S, diverged_at, max_velocity):
    """Energies (and momenta, unless integrated: ``P``) of the whole run in one batch call."""
    T, B, n = Q.shape
    qs, vs = Q.reshape(-1, n), V.reshape(-1, n)
    P = _finite_rows(plant._momenta, qs, vs).reshape(T, B, n) if P is None else P
    HL = _finite_rows(lambda q, v: sum(plant._body_energies(q, v)), qs, vs).reshape(T, B, n)
    H = HL.sum(-1)
    diverged = np.isfinite(diverged_at)
    msg = ""
    if diverged.any():
        idx = np.flatnonzero(diverged)
        msg = (f"simulation diverged (non-finite state or |q̇| > {max_velocity:g}) in "
               f"{len(idx)} of {B} run(s): " + ", ".join(
                   f"run {k} at t = {diverged_at[k]:.4g} s" for k in idx[:5])
               + (" ..." if len(idx) > 5 else "") + "; returned up to that point")
    return Trajectory(t=t, q=Q, v=V, p=P, tau=U, q_ref=R, H=H, H_local=HL, signals=S,
                      diverged=diverged, diverged_at=diverged_at, message=msg)

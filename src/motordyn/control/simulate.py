"""Fixed-step phase-space simulation of a plant under a sampled controller: the one simulator.

Canonical coordinates ``(q, p)`` integrate Hamilton's equations ``q̇ = ∂H/∂p``,
``ṗ = τ + d - ∂H/∂q`` (Eqs. 34, 36, 63); joint coordinates ``(q, q̇)`` integrate
``q̈ = M⁻¹ (τ + d - C q̇ - g)`` (Eqs. 119-120).  The controller is sampled once per control
period and held (zero-order hold); the plant and the controller's model are separate
:class:`~motordyn.Dynamics` objects.  A batch of ``B`` runs goes through at once; each
run ends with a ``status`` (``"ok"``, ``"diverged"``, ``"singular"``, ``"unconverged"``): a
run that diverges or whose mass matrix turns singular is frozen and the others go on.

:func:`simulate` checks the arguments, chooses the step implementation, and turns what it
recorded into a :class:`~motordyn.control.records.Trajectory`
(:mod:`motordyn.control.records`).  There are two step implementations, over the same
:class:`~motordyn.control.records.Record` and :class:`~motordyn.control.records.Runs`:

* the Python loop (:func:`python_steps`): one step of the whole batch at a time, with the
  integrator of :mod:`motordyn.control._stepper` and the controller's ``__call__``; it is the
  reference, and runs every option;
* with ``compiled=True``, the compiled closed loop (:mod:`motordyn.control.rollout`): explicit
  Euler in canonical coordinates with the controller's compiled law, for the cases
  :func:`motordyn.control.rollout.unsupported` accepts; it gives the Python loop's trajectory to
  rounding, and hands over to it where it cannot (see there).

The trace can be recorded every ``record_every`` steps, and one larger than
:data:`~motordyn.control.records.MAX_RECORD_BYTES` is refused up front.
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import dataclass

import numpy as np

from motordyn.control._simargs import check_noise, check_saturation, check_scalars, multiple, record_every_steps, torques
from motordyn.control._diagnose import step_hints
from motordyn.control._stepper import Stepper, advance
from motordyn.control.records import (MAX_RECORD_BYTES, Record, Runs, SimulationDiverged, SymplecticNotConverged,
                                      Trajectory, finish, record_bytes)

__all__ = ["Trajectory", "simulate", "python_steps", "Plan", "SimulationDiverged", "SymplecticNotConverged",
           "INTEGRATORS", "COORDINATES", "SYMPLECTIC_MAX_ITER", "SYMPLECTIC_TOL",
           "MAX_RECORD_BYTES", "record_bytes"]

INTEGRATORS = ("euler", "symplectic", "midpoint", "rk4")
COORDINATES = ("canonical", "joint")
#: Newton iterations of an implicit step (symplectic Euler, midpoint): cap and relative tolerance
SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL = 50, 1e-13


@dataclass(frozen=True)
class Plan:
    """A simulation's checked settings, as :func:`simulate` hands them to a step implementation.

    Attributes
    ----------
    dt : float
        Integration step (s).
    steps : int
        Number of steps (``t_final / dt``); the states recorded are ``0 .. steps``.
    control_every, record_every : int
        Control and record periods, in steps.
    integrator, coords : str
        As :func:`simulate`.
    disturbance : callable or None
    noise : ndarray, shape (2,)
        Measurement noise standard deviations on ``q`` and ``q̇``.
    saturation : ndarray, shape (n,), or None
    seed : int
    max_velocity : float
    passive : bool
    progress : bool or None
    """

    dt: float
    steps: int
    control_every: int
    record_every: int
    integrator: str
    coords: str
    disturbance: object
    noise: np.ndarray
    saturation: object
    seed: int
    max_velocity: float
    passive: bool
    progress: object


def _progress(steps, progress):
    if progress is None:
        progress = sys.stderr.isatty() and steps >= 2000
    if not progress:
        return range(steps)
    from tqdm import tqdm
    return tqdm(range(steps), desc="simulate", unit="step", leave=False)


# ------------------------------------------------------------------------------ simulation
def simulate(plant, controller, q0, v0=None, *, t_final, dt=1e-3, control_dt=None,
             integrator="euler", coords="canonical", disturbance=None, noise_std=0.0,
             saturation=None, seed=0, max_velocity=1e3, record_every=None, record_dt=None,
             progress=None, diagnose=True, passive=False, compiled=False, energies=True):
    """Simulate ``plant`` under ``controller`` from ``(q0, v0)``.

    Parameters
    ----------
    plant : Dynamics
        The simulated robot (may differ from the controller's model).
    controller : Controller
        Sampled every ``control_dt`` and held in between; it must return real torques of
        shape ``(B, n)``.
    q0, v0 : array_like, shape (n,) or (B, n)
        Initial positions and velocities (default rest).
    t_final, dt : float
        Duration and integration step (s); the article uses explicit Euler at 1 ms.
    control_dt : float, optional
        Control period (s), a multiple of ``dt`` (default ``dt``).
    integrator : {"euler", "symplectic", "midpoint", "rk4"}
        Explicit Euler (first order); symplectic Euler on ``(q, p)`` (``p' = p + dt ṗ(q, p')``,
        then ``q' = q ⊕ dt q̇(q, p')``, first order); the implicit midpoint rule on ``(q, p)``
        (``ξ = dt q̇(q_m, p_m)``, ``p' = p + dt ṗ(q_m, p_m)`` at ``q_m = q ⊕ ξ/2``,
        ``p_m = (p + p')/2``, then ``q' = q ⊕ ξ``, second order); classical Runge-Kutta 4.
        The two implicit steps are solved by Newton's method with the exact Jacobian
        :meth:`~motordyn.Dynamics.hamilton_jacobian` (a fixed-point iteration on a plant
        without the capability ``"derivatives"``), see :mod:`motordyn.control._implicit`;
        they stay symplectic for the non-separable ``H = ½ pᵀ M(q)⁻¹ p + V(q)`` on
        vector-space joints.  With ``coords="joint"`` they are taken through
        ``p = M(q) q̇``.  A step still moving after :data:`SYMPLECTIC_MAX_ITER` iterations
        warns :class:`SymplecticNotConverged` and flags its run ``"unconverged"``.  The
        torque ``u`` is held over the step; a disturbance is evaluated at each iterate.
    coords : {"canonical", "joint"}
        Integrate ``(q, p)`` (Eqs. 34, 36) or ``(q, q̇)`` (Eqs. 119-120).
    disturbance : callable, optional
        Matched disturbance torque ``d(t, q, v) -> (B, n)`` added to the plant's input.
    passive : bool
        Add the plant's joint damping and Coulomb friction, ``plant.passive_torque(q, v) = -D v -
        F sign(v)`` (the file's ``<dynamics>``, MJCF ``damping`` and ``frictionloss``), to its
        input, evaluated like the disturbance.  Default ``False``: the rigid-body dynamics alone.
    noise_std : float or array_like, shape (2,)
        Standard deviation (>= 0) of Gaussian measurement noise on ``q`` and ``q̇`` seen by
        the controller (rad, rad/s).
    saturation : float or array_like, shape (n,), optional
        Actuator limit (> 0): ``τ`` is clipped to ``±saturation``.
    seed : int
        Seed (>= 0) of the measurement noise.
    max_velocity : float
        A run whose ``|q̇|`` exceeds this bound (> 0, rad/s or m/s; ``inf``: none), or
        whose state is not finite, is stopped and marked ``"diverged"``.
    record_every, record_dt : int or float, optional
        Record every ``record_every``-th step, or every ``record_dt`` seconds (a multiple
        of ``dt``), and the last one; default every step.  The trajectory may take at most
        :data:`MAX_RECORD_BYTES` (:func:`record_bytes`); a longer one is refused with a
        ValueError before anything runs.
    progress : bool, optional
        Show a tqdm bar (default: on a terminal, for runs of 2000 steps or more).
    diagnose : bool, optional
        Where runs diverge, run the first five of them again at ``dt / 10`` to tell whether the
        step is the cause, and say so in the warning and the runs' ``reason``
        (:mod:`motordyn.control._diagnose`; at most twice the time they diverged at).
    compiled : bool, optional
        Take the steps in the compiled closed loop (:mod:`motordyn.control.rollout`) where
        :func:`motordyn.control.rollout.unsupported` finds nothing against it: explicit Euler in
        canonical coordinates, controlled and recorded every step, a plant and a model on the
        compiled GA backend over revolute or prismatic joints, a controller with a compiled law
        (:attr:`~motordyn.control.controllers.Controller.compiled_law`) and a constant target,
        no disturbance or a time-only one, ``passive=False``.  The trajectory is the Python
        loop's to rounding, without the controller's ``signals``.  Elsewhere, and where a run's
        plant mass matrix is refused, the Python loop runs.  Default ``False``: the Python loop.
    energies : bool, optional
        Compute ``H`` and ``H_local`` at every recorded state (default); ``False`` leaves them
        NaN (read-only arrays) and saves that pass.

    Returns
    -------
    Trajectory
        A run whose plant mass matrix turns singular is frozen at its last state and marked
        ``"singular"``; a run that diverges is marked ``"diverged"``; the other runs go on.
        Either warns :class:`SimulationDiverged` once.
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator: expected one of {INTEGRATORS}, got {integrator!r}")
    if coords not in COORDINATES:
        raise ValueError(f"coords: expected one of {COORDINATES}, got {coords!r}")
    if not (np.isfinite(t_final) and t_final > 0 and np.isfinite(dt) and 0 < dt <= t_final):
        raise ValueError(f"t_final, dt: expected 0 < dt <= t_final, got {t_final}, {dt}")
    (q, v), _ = plant.batch.validate(q0=q0, v0=np.zeros(plant.nv) if v0 is None else v0)
    q, v = np.array(q), np.array(v)
    check_scalars(max_velocity, seed)
    plan = Plan(dt=dt, steps=int(round(t_final / dt)), control_every=multiple(control_dt, dt, "control_dt"),
                record_every=record_every_steps(record_every, record_dt, dt), integrator=integrator,
                coords=coords, disturbance=disturbance, noise=check_noise(noise_std),
                saturation=check_saturation(saturation, plant.nv), seed=seed, max_velocity=max_velocity,
                passive=bool(passive), progress=progress)
    done = None
    if compiled:
        from motordyn.control import rollout            # numba's, loaded only when asked for
        if not rollout.unsupported(plant, controller, plan):
            done = rollout.compiled_steps(plant, controller, q, v, plan)
    rec, runs = python_steps(plant, controller, q, v, plan) if done is None else done
    if diagnose and (runs.status == "diverged").any():
        step_hints(simulate, plant, controller, q, v, runs, dt, t_final, dict(
            control_dt=control_dt, integrator=integrator, coords=coords, disturbance=disturbance,
            noise_std=noise_std, saturation=saturation, seed=seed, max_velocity=max_velocity, passive=passive))
    traj = finish(plant, rec, coords == "canonical", runs, max_velocity, bool(energies))
    if traj.diverged.any():
        warnings.warn(runs.stop_message(max_velocity), SimulationDiverged, stacklevel=2)
    if runs.slow_steps.any():
        warnings.warn(runs.slow_message(), SymplecticNotConverged, stacklevel=2)
    return traj


def python_steps(plant, controller, q, v, plan):
    """The Python step implementation: every step of the whole batch, by :mod:`motordyn.control._stepper`.

    Parameters
    ----------
    plant, controller : Dynamics, Controller
    q, v : ndarray, shape (B, nq), (B, nv)
        The validated initial state (not modified).
    plan : Plan

    Returns
    -------
    Record, Runs
    """
    B, n, nq = q.shape[0], plant.nv, plant.nq
    dt, steps, every, sat = plan.dt, plan.steps, plan.control_every, plan.saturation
    actuated = plant.actuated
    rec = Record(steps, plan.record_every, B, nq, n, dt)
    rng = np.random.default_rng(plan.seed)
    noise, noisy = plan.noise, bool(plan.noise.any())

    def measure(q, v):
        if not noisy:
            return q, v
        dq = noise[0] * rng.standard_normal((len(q), n))
        qm = q + dq if plant.cspace.euclidean else plant.batch.integrate(q, dq, 1.0)
        return qm, v + noise[1] * rng.standard_normal(v.shape)

    stepper = Stepper(plant, plan.integrator, plan.coords, dt, plan.disturbance, q.copy(),
                      SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL, passive=plan.passive)
    x = stepper.initial(q, v)
    runs = Runs(B, SYMPLECTIC_MAX_ITER, SYMPLECTIC_TOL)
    live = slice(None)                       # the rows recorded: every row until one stops
    controller.reset(0.0, *measure(q, v), every * dt)
    for i in _progress(steps + 1, plan.progress):
        t = i * dt
        if i % every == 0:
            u = torques(controller(t, *measure(q, v)), B, n, actuated)
            u = u if sat is None else np.clip(u, -sat, sat)
            sig = {k: np.asarray(s, dtype=float).reshape(B, -1) for k, s in controller.signals.items()}
        recorded, live_now = rec.wants(i), live
        if recorded:
            rec.add(i, q, v, x, u, controller.reference(t)[0], sig, live)
        if i == steps:
            break
        qn, xn, vn, slow = advance(stepper, t, q, x, u, runs)
        if slow is not None:
            runs.unconverged(slow, t)
        if not np.abs(vn).max() <= plan.max_velocity:                    # NaN compares False
            runs.stop(runs.alive & ~(np.abs(vn).max(axis=1) <= plan.max_velocity), t + dt, "diverged")
        if not runs.alive.all():
            live = runs.alive.copy()
            if not live.any():
                if not recorded:             # the last state is always recorded
                    rec.add(i, q, v, x, u, controller.reference(t)[0], sig, live_now)
                break
            keep = live[:, None]             # stopped runs stay frozen at their last finite state
            qn, xn, vn = np.where(keep, qn, q), np.where(keep, xn, x), np.where(keep, vn, v)
        q, x, v = qn, xn, vn
    return rec, runs

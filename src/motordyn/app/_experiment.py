"""The :class:`Experiment` of a preset (robot, controller, state, reference, solver) and
the metrics of its runs; the presets themselves are in :mod:`motordyn.app.presets`."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from motordyn.control import disturbances
from motordyn.control import metrics
from motordyn.control.references import Constant
from motordyn.control._simargs import check_noise, check_saturation
from motordyn.control.simulate import simulate
from motordyn.dynamics.contract.base import all_finite

__all__ = ["Experiment", "summary"]


class _Unset:
    """Marks an argument left to the preset's setting (a stable repr for the API reference)."""

    def __repr__(self):
        return "<preset>"


_UNSET = _Unset()


@dataclass
class Experiment:
    """One experiment: plant, controller model, controller, initial state, reference, solver.

    Attributes
    ----------
    name, article, description : str
        Preset name, the article's figure and section, and a one-line summary.
    robot : str
        Robot source, for :func:`motordyn.load`.
    backend, model_backend : str
        Backends of the plant and of the controller's model.
    plant, model : Dynamics
        The simulated robot and the controller's model (nominal parameters).
    controller : type
        A :class:`motordyn.control.controllers.Controller` class, called as
        ``controller(model, reference, **gains)``.
    gains : dict
        Its keyword arguments (gains in SI units, see each controller's docstring).
    q0, v0 : ndarray, shape (n,)
        Initial joint positions (rad) and velocities (rad/s).
    reference : callable
        ``t ↦ (q_d, q̇_d, q̈_d)`` in joint angles (rad), e.g. a
        :class:`~motordyn.control.references.Constant`.
    t_final, dt : float
        Duration and integration step (s).
    integrator, coords : str
        See :func:`motordyn.control.simulate.simulate`.
    disturbance : callable or None
        Default matched disturbance ``d(t, q, v)`` (N·m); ``None`` in every preset.
    saturation : float, array_like or None
        Default actuator limit (N·m); ``None`` in every preset.
    assumptions : tuple of str
        The values chosen where the article leaves them open (also in :data:`ASSUMPTIONS`).
    """

    name: str
    article: str
    description: str
    robot: str
    backend: str
    model_backend: str
    plant: Any
    model: Any
    controller: type
    gains: dict
    q0: np.ndarray
    v0: np.ndarray
    reference: Callable
    t_final: float
    dt: float = 1e-3
    integrator: str = "euler"
    coords: str = "canonical"
    disturbance: Any = None
    saturation: Any = None
    assumptions: tuple = field(default_factory=tuple)

    @property
    def n(self):
        """Number of joints."""
        return self.plant.n

    @property
    def tracking(self):
        """Whether the reference is time-varying (no fixed target)."""
        final = getattr(self.reference, "final", None)
        return final is None or final() is None

    def make_controller(self, reference=None, model=None):
        """A fresh controller on ``model`` (default the nominal model) and ``reference``.

        Parameters
        ----------
        reference : callable, optional
            ``t ↦ (q_d, q̇_d, q̈_d)``; default the preset's.
        model : Dynamics, optional
            The controller's model; default the preset's nominal model.

        Returns
        -------
        Controller
        """
        return self.controller(self.model if model is None else model,
                               self.reference if reference is None else reference, **self.gains)

    def _reference(self, reference):
        if reference is None:
            return self.reference
        if callable(reference):
            return reference
        if self.tracking:
            raise ValueError(f"reference: {self.name} tracks a time-varying curve; a target "
                             "vector applies to the point-to-point presets only (pass a "
                             "reference callable t -> (q_d, q̇_d, q̈_d) instead)")
        try:
            r = np.asarray(reference, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"reference: expected {self.n} joint angles (rad), got "
                             f"{reference!r}") from None
        if r.shape != (self.n,):
            raise ValueError(f"reference: expected {self.n} joint angles (rad) for "
                             f"{self.robot}, got {r.size} value(s) of shape {r.shape}")
        if not np.all(np.isfinite(r)):
            raise ValueError(f"reference: expected finite joint angles, got {r.tolist()}")
        return Constant(r)

    def run(self, *, reference=None, disturbance=_UNSET, mass_scale=1.0, noise=0.0,
            saturation=_UNSET, t_final=None, dt=None, integrator=None, coords=None,
            q0=None, v0=None, seed=0, progress=None, control_dt=None, record_dt=None, compiled=False, energies=True,
            diagnose=True, passive=False):
        """Simulate the experiment, with any of its settings overridden.

        Parameters
        ----------
        reference : array_like, shape (n,), or callable, optional
            A new target (joint angles, rad) for the point-to-point presets, or any
            reference ``t ↦ (q_d, q̇_d, q̈_d)``.
        disturbance : callable, "none" or "matched", optional
            Matched disturbance torque ``d(t, q, v)`` (N·m) added to the plant's input;
            ``"matched"`` is :func:`motordyn.control.disturbances.matched`.  Default: the preset's
            (none).
        mass_scale : float, optional
            The plant's masses and inertias are multiplied by this factor; the controller's
            model stays nominal (parametric mismatch).  Default 1.
        noise : float or array_like, shape (2,), optional
            Standard deviation of the Gaussian measurement noise on ``q`` (rad) and ``q̇``
            (rad/s) seen by the controller.  Default 0.
        saturation : float or array_like, shape (n,), optional
            Actuator limit (N·m): ``τ`` is clipped to ``±saturation``.  Default: the preset's
            (none).
        t_final, dt, control_dt : float, optional
            Duration, integration step and control period (s).
        record_dt : float, optional
            Record every ``record_dt`` seconds (a multiple of ``dt``) instead of every step.
        integrator : {"euler", "symplectic", "midpoint", "rk4"}, optional
        coords : {"canonical", "joint"}, optional
        q0, v0 : array_like, shape (n,) or (B, n), optional
            Initial state (rad, rad/s); a batch ``(B, n)`` runs ``B`` simulations at once.
            ``v0`` defaults to the preset's initial velocity.
        seed : int, optional
            Seed of the measurement noise.
        progress : bool, optional
            Show a progress bar (default: on a terminal, for long runs).
        compiled : bool, optional
            Take the steps in the compiled closed loop (``simulate(..., compiled=True)``, the
            same results to rounding, no controller signals) where it applies, the Python loop
            elsewhere.  Default False: the Python loop.
        energies : bool, optional
            ``False`` leaves ``H`` and ``H_local`` NaN (read-only) and saves their pass over
            every recorded state.  Default True.
        diagnose : bool, optional
            Tell whether a diverged run's step is the cause (see
            :func:`motordyn.control.simulate.simulate`).  Default True.
        passive : bool, optional
            Apply the plant's joint damping and Coulomb friction (its file's ``<dynamics>``, or
            MJCF ``damping`` and ``frictionloss``) as passive torques.  Default False.

        Returns
        -------
        Trajectory
            Warns :class:`~motordyn.control.simulate.SimulationDiverged` (and returns the run up to
            that point) if the state blows up.
        """
        n = self.n
        ref = self._reference(reference)
        dist = self.disturbance if disturbance is _UNSET else disturbances.resolve(disturbance, n)
        sat = check_saturation(self.saturation if saturation is _UNSET else saturation, n)
        nz = check_noise(noise, "noise")
        if not (np.isfinite(mass_scale) and mass_scale > 0):
            raise ValueError(f"mass_scale: expected a positive finite factor, got {mass_scale!r}")
        plant = self.plant if mass_scale == 1 else self.plant.with_mass_scale(mass_scale)
        q0 = self.q0 if q0 is None else q0
        v0 = self.v0 if v0 is None else v0
        return simulate(plant, self.make_controller(ref), q0, v0, compiled=bool(compiled), energies=energies,
                        t_final=self.t_final if t_final is None else t_final,
                        dt=self.dt if dt is None else dt, control_dt=control_dt,
                        integrator=self.integrator if integrator is None else integrator,
                        coords=self.coords if coords is None else coords,
                        disturbance=dist, noise_std=nz, saturation=sat, seed=seed,
                        record_dt=record_dt, progress=progress, diagnose=diagnose, passive=bool(passive))

    def with_settings(self, **changes):
        """A copy with some fields replaced (e.g. ``gains``, ``t_final``)."""
        return replace(self, **changes)


def summary(traj):
    """:func:`motordyn.control.metrics.summary` of a run: error ``q - q_d(t)`` and torques ``τ``.

    For a tracking reference the error is against ``q_d(t)`` along the run.  A run that
    diverged is measured up to its last finite sample.

    Parameters
    ----------
    traj : Trajectory

    Returns
    -------
    dict
        Floats for a single run (B = 1), lists of B floats for a batch; a run with fewer
        than two finite samples gets ``nan`` everywhere.
    """
    T, B, _ = traj.q.shape
    e, tau = traj.error, traj.tau
    if all_finite(traj.q, tau, traj.q_ref):          # the common case: one sum per array
        ok, reached = None, np.ones(B, dtype=bool)
    else:
        ok = np.all(np.isfinite(traj.q) & np.isfinite(tau) & np.isfinite(traj.q_ref), axis=-1)   # (T, B)
        reached = ok.all(axis=0)
    whole = np.flatnonzero(reached) if T >= 2 else np.zeros(0, dtype=int)
    runs = [None] * B
    if len(whole):                                   # the runs that reached the end: one batch call
        got = metrics.summary(traj.t, e[:, whole], tau[:, whole])
        for i, b in enumerate(whole):
            runs[b] = {key: vals[i] for key, vals in got.items()}
    for b in np.flatnonzero(~reached):
        k = int(np.argmin(ok[:, b]))
        if k >= 2:
            runs[b] = metrics.summary(traj.t[:k], e[:k, b], tau[:k, b])
    keys = next((r.keys() for r in runs if r is not None), None) or \
        metrics.summary(np.arange(2.0), np.zeros((2, 1)), np.zeros((2, 1))).keys()
    runs = [r if r is not None else dict.fromkeys(keys, float("nan")) for r in runs]
    if B == 1:
        return runs[0]
    return {k: [r[k] for r in runs] for k in keys}

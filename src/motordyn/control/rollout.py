"""The compiled step implementation of :func:`motordyn.control.simulate.simulate`: the whole closed loop in numba.

With ``simulate(..., compiled=True)``, where :func:`unsupported` finds nothing against it,
the steps are taken here instead of in the Python loop
(:func:`motordyn.control.simulate.simulate.python_steps`), into the same
:class:`~motordyn.control.records.Record` and :class:`~motordyn.control.records.Runs`: the
plant's explicit Euler step in canonical coordinates, the controller's compiled law (named by
its :attr:`~motordyn.control.controllers.Controller.compiled_law`, transcribed in
:mod:`motordyn.control._laws_compiled`, its gains from its ``compiled_gains``), the
disturbance, the measurement noise, the saturation, the divergence check and the recording
run together, run after run, in one compiled call.  The Python loop stays the reference and
the two are tested equal (``tests/test_rollout.py``).  What cannot change the numbers is done
in Python, once:

* the disturbance is sampled at the step times (a time-only :class:`Step`, :class:`Sine`, or
  a :class:`Sum` of them);
* the measurement noise is drawn from ``np.random.default_rng(seed)`` in the Python loop's
  order (reset, then each control step: ``q``, then ``q̇``);
* the gains (LQR's ``K`` and ``τ_d``) come from the controller object.

:func:`compiled_steps` hands the run back (returns ``None``, and the Python loop runs) while the
kernel compiles in the background, if it fails to compile, and where a run's plant mass matrix
is refused by the rule (``"singular"``), which the Python loop handles.  No controller
``signals`` are recorded.
"""

from __future__ import annotations

import warnings

import numpy as np
from numba import njit

from motordyn.control import disturbances as dist
from motordyn.control._laws_compiled import BANGBANG, CODES, ISMC, LAW_JIT, frozen_energy, ismc_reset, law
from motordyn.control.records import Record, Runs
from motordyn.control.references import Constant
from motordyn.dynamics.contract.solve import MAX_CONDITION
from motordyn.dynamics.ga.compiled import background
from motordyn.dynamics.ga.compiled.driver import FastGADynamics, KernelFallbackWarning
from motordyn.dynamics.ga.compiled.kernel_cache import first_call
from motordyn.dynamics.ga.compiled.kernels import hamilton_lane, momenta1, subtree_masses
from motordyn.dynamics.ga.compiled.kernels_algebra import CACHE, renamed, source_tag
from motordyn.dynamics.ga.compiled.kernels_robot import borrowed_robot
from motordyn.dynamics.ga.compiled.singular import refused

__all__ = ["unsupported", "compiled_steps", "law_code"]

#: the compiled rollout failed to compile in this process (the Python loop runs instead)
_FAILED = []


def _compiled_robot(dyn):
    """Whether ``dyn`` is the compiled GA backend on vector-space joints whose motors the kernels compute."""
    return isinstance(dyn, FastGADynamics) and dyn.cspace.euclidean and dyn.kernel_robot() is not None


def _time_only(d):
    return isinstance(d, (dist.Step, dist.Sine)) or (
        isinstance(d, dist.Sum) and all(_time_only(t) for t in d.terms))


def law_code(controller):
    """The compiled law's code for ``controller``, or ``None`` where it has none it can be trusted with.

    The law is its class's :attr:`~motordyn.control.controllers.Controller.compiled_law`, taken
    only where that class names it itself (an instance of a subclass that does not name its
    law again runs the Python loop: it may change what the law computes).

    Parameters
    ----------
    controller : Controller

    Returns
    -------
    int or None
    """
    name = vars(type(controller)).get("compiled_law")
    return CODES.get(name) if name is not None else None


def unsupported(plant, controller, plan):
    """Why the compiled step implementation cannot run this simulation, or ``""`` if it can.

    It runs explicit Euler in canonical coordinates, controlled and recorded every step, on
    the compiled GA backend (plant and model) over revolute or prismatic joints, a controller
    with a compiled law (:func:`law_code`) and a :class:`~motordyn.control.references.Constant`
    target, no disturbance or a time-only one, and no passive torques.

    Parameters
    ----------
    plant, controller : Dynamics, Controller
    plan : motordyn.control.simulate.Plan

    Returns
    -------
    str
        The reasons, joined by ``"; "``.
    """
    why = []
    if plan.integrator != "euler" or plan.coords != "canonical":
        why.append(f"integrator {plan.integrator!r} in {plan.coords!r} coordinates (compiled: 'euler', 'canonical')")
    if plan.control_every != 1 or plan.record_every != 1:
        why.append("a control or record period other than dt")
    if not (_compiled_robot(plant) and _compiled_robot(getattr(controller, "model", None))):
        why.append("plant or model not the compiled GA backend on vector-space joints")
    elif plant.nv != controller.model.nv:
        why.append("plant and model of different sizes")
    if law_code(controller) is None:
        why.append(f"controller {type(controller).__name__} has no compiled law of its own")
    ref = getattr(controller, "reference", None)
    if not (isinstance(ref, Constant) and ref.q.shape == (plant.nv,)):
        why.append("reference not a Constant target of shape (n,)")
    if plan.disturbance is not None and not _time_only(plan.disturbance):
        why.append("disturbance not a time-only Step/Sine/Sum")
    if plan.passive:
        why.append("passive torques (damping, friction)")
    return "; ".join(why)


def pack(controller, B):
    """The law's code and gains as the compiled law takes them: ``(code, mats, vecs, K, τ_d, flag)``,
    from the controller's ``compiled_gains`` (zeros where the law takes none)."""
    n, g = controller.n, controller.compiled_gains(B)
    mats, vecs, gain, tau = np.zeros((5, n, n)), np.zeros((2, n)), np.zeros((n, 2 * n)), np.zeros((B, n))
    for k, m in enumerate(g.get("mats", ())):
        mats[k] = m
    for k, x in enumerate(g.get("vecs", ())):
        vecs[k] = x
    if "K" in g:
        gain[:] = g["K"]
    if "tau" in g:
        tau[:] = g["tau"]
    return law_code(controller), mats, vecs, gain, tau, bool(g.get("flag", False))


def _rollout(code, Q0, V0, qd, mats, vecs, gain, tau_ref, flag, dist_t, noise, sat, dt, steps,
             max_velocity, max_condition, rbp, rbm, Em, Q, V, X, U, stop):
    """Every run of the batch, one after the other; returns the first run whose plant M the
    rule refuses (the caller then runs the Python loop), or -1.  Writes rows ``0..stop[b]``
    of ``Q, V, X, U`` (``stop[b] = -1``: ran to the end)."""
    B, n = Q0.shape
    rbp, rbm = borrowed_robot(rbp), borrowed_robot(rbm)  # no reference counts at each step's calls
    mc, diag = subtree_masses(rbp), np.empty((1, 2))
    for b in range(B):
        q, v, p = Q0[b].copy(), V0[b].copy(), np.empty(n)
        momenta1(q, Em, v, rbp, p)
        dHdq, rate, qdot = np.empty(n), np.empty(n), np.empty(n)
        z, w, u, qn, pn = np.zeros(n), np.zeros(n), np.empty(n), np.empty(n), np.empty(n)
        E0 = frozen_energy(n, Em, rbm) if code == BANGBANG else 0.0
        qm, vm = q, v
        if noise.shape[0]:
            qm, vm = q + noise[0, 0, b], v + noise[0, 1, b]
        if code == ISMC:
            ismc_reset(qm, vm, qd, mats[4], z, w)
        finite = True
        for i in range(steps + 1):
            if finite:                                     # the plant at step i: ∂H/∂q, q̇ (one call site)
                lo, hi = hamilton_lane(q, Em, p, rbp, mc, diag, dHdq, rate, qdot)
                if refused(lo, hi, max_condition):         # the singular-M rule
                    return b
            else:
                qdot[:] = np.nan
            if i > 0:
                slow = True
                for j in range(n):
                    slow &= np.abs(qdot[j]) <= max_velocity              # NaN compares False
                if not slow:
                    stop[b] = i - 1
                    break
                v = qdot                                   # step i's q̇ (step 0 records v0)
            if noise.shape[0]:
                qm, vm = q + noise[i + 1, 0, b], v + noise[i + 1, 1, b]
            else:
                qm, vm = q, v
            law(code, qm, vm, qd, mats, vecs, gain, tau_ref[b], flag, dt, z, w, E0, Em, rbm, u)
            if sat.shape[0]:
                for j in range(n):
                    if u[j] < -sat[j]:
                        u[j] = -sat[j]
                    elif u[j] > sat[j]:
                        u[j] = sat[j]
            for j in range(n):
                Q[i, b, j], V[i, b, j], X[i, b, j], U[i, b, j] = q[j], v[j], p[j], u[j]
            if i == steps:
                break
            finite = True                                  # explicit Euler on (q, p), into the other buffers
            for j in range(n):
                qn[j] = q[j] + dt * qdot[j]
                pn[j] = p[j] + dt * ((u[j] + dist_t[i, j]) - dHdq[j])
                finite &= np.isfinite(qn[j]) and np.isfinite(pn[j])
            q, qn, p, pn = qn, q, pn, p
    return -1


_KERNEL = njit(cache=CACHE, **LAW_JIT)(renamed(_rollout, "_" + source_tag(__name__)))


def _arg(x):
    """A fresh C-contiguous, writable float64 copy (one compiled signature)."""
    return np.array(x, dtype=np.float64, order="C")


def compiled_steps(plant, controller, q, v, plan):
    """The compiled step implementation: every step of every run in one compiled call.

    Parameters
    ----------
    plant, controller : Dynamics, Controller
        Accepted by :func:`unsupported`.
    q, v : ndarray, shape (B, n)
        The validated initial state (not modified).
    plan : motordyn.control.simulate.Plan

    Returns
    -------
    (Record, Runs) or None
        ``None`` hands the simulation back to the Python loop: the kernel is compiling in
        the background or failed to compile (warned once), or a run's plant mass matrix is
        refused.
    """
    if _FAILED:
        return None
    q, v = _arg(q), _arg(v)
    B, n = q.shape
    dt, steps, sat, noise = plan.dt, plan.steps, plan.saturation, plan.noise
    rec = Record(steps, 1, B, n, n, dt, blank=False)          # written by the kernel, row by row
    disturbance = plan.disturbance
    dist_t = disturbance.sampled(np.arange(steps) * dt, n) if disturbance is not None else np.zeros((steps, n))
    draws = np.empty((0, 2, B, n))
    if noise.any():                                     # the Python loop's stream: reset, then each step
        draws = np.random.default_rng(plan.seed).standard_normal((steps + 2, 2, B, n))
        draws[:, 0] *= noise[0]
        draws[:, 1] *= noise[1]
    code, mats, vecs, gain, tau, flag = pack(controller, B)
    qd = _arg(controller.reference.q)
    stop = np.full(B, -1, dtype=np.int64)
    args = (code, q, v, qd, mats, vecs, gain, _arg(tau), flag, _arg(dist_t), draws,
            np.zeros(0) if sat is None else _arg(sat), float(dt), steps, float(plan.max_velocity),
            MAX_CONDITION, plant.kernel_robot(), controller.model.kernel_robot(), np.empty((0, 8)),
            rec.Q, rec.V, rec.X, rec.U, stop)
    first = not _KERNEL.signatures
    if first and background.pending(_KERNEL, args, (__name__, "_KERNEL"), "rollout"):
        return None                                     # compiling in the background
    try:
        bad = first_call(_KERNEL, args, "rollout")
        if first:
            background.mark(_KERNEL, args)
    except Exception as e:                              # noqa: BLE001 - any compile failure falls back
        if _KERNEL.signatures:
            raise
        _FAILED.append(repr(e))
        warnings.warn(f"motordyn's compiled rollout failed to compile ({e!r}); the Python loop runs "
                      "instead (same results, slower)", KernelFallbackWarning, stacklevel=3)
        return None
    if bad >= 0:
        return None
    runs = Runs(B, 0, 0.0)                              # (explicit Euler: no implicit iteration)
    T = steps + 1 if (stop < 0).any() else int(stop.max()) + 1
    for b in np.flatnonzero(stop >= 0):
        runs.stop(np.arange(B) == b, stop[b] * dt + dt, "diverged")
        for x in (rec.Q, rec.V, rec.X, rec.U):                    # not recorded after it stopped
            x[stop[b] + 1:T, b] = np.nan
    rec.index = list(range(T))
    rec.R[:T] = qd
    rec.stepper = "compiled"
    return rec, runs

"""Why a run diverged: the step, or the closed loop itself.

A run that diverges at ``dt`` is run again from its initial state at ``dt / 10``, then at
``dt / 100`` (:data:`REFINE`), to twice the time it diverged at (:data:`HORIZON`).  If a finer
run gets there, the step was the cause (an explicit step that does not resolve the fastest
motion adds energy each step), and the message names the step that worked; if every finer run
diverges as well, the closed loop itself diverges (the gains, the target, an unstable law) and
a smaller step will not help.  Only the first :data:`CHECKED`
diverged runs are run again, at most :data:`MAX_STEPS` steps each, with copies of the
controller and the disturbance (the caller's are left as the run left them).
"""

from __future__ import annotations

import copy
import warnings

import numpy as np

__all__ = ["step_hints", "CHECKED", "HORIZON", "REFINE", "MAX_STEPS"]

#: the diverged runs run again (the message names the first five)
CHECKED = 5
#: run again to this multiple of the time the run diverged at
HORIZON = 2.0
#: the finer steps tried, ``dt / REFINE[k]``
REFINE = (10, 100)
#: no check where the finer run would take more steps than this
MAX_STEPS = 200_000


def step_hints(simulate, plant, controller, q0, v0, runs, dt, t_final, options):
    """Diagnose the diverged runs of ``runs`` (:class:`~motordyn.control.records.Runs`) in place.

    Parameters
    ----------
    simulate : callable
        :func:`motordyn.control.simulate.simulate`.
    plant, controller : Dynamics, Controller
    q0, v0 : ndarray, shape (B, nq), (B, nv)
        The runs' initial states.
    runs : Runs
        Its ``hints`` get one line a checked run, and that run's ``reasons`` the same line.
    dt, t_final : float
    options : dict
        The other keywords of the run (``integrator``, ``coords``, ``disturbance``, ...).
    """
    idx = np.flatnonzero(runs.status == "diverged")[:CHECKED]
    for b in idx:
        t_check = min(t_final, HORIZON * runs.stopped_at[b])
        tried = []
        for fine in (dt / r for r in REFINE):
            if t_check / fine > MAX_STEPS:
                break
            kw = dict(options, disturbance=copy.deepcopy(options.get("disturbance")), dt=fine, t_final=t_check,
                      record_every=max(1, int(round(t_check / fine))), record_dt=None, progress=False,
                      diagnose=False)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                again = simulate(plant, copy.deepcopy(controller), q0[b], v0[b], **kw)
            if again.status[0] != "diverged":
                break
            tried.append(f"{fine:.3g} s (t = {again.diverged_at[0]:.4g} s)")
        else:
            again = None
        if again is not None and again.status[0] == "ok":
            hint = (f"run {b}: at dt = {fine:.3g} s it runs past t = {t_check:.4g} s without diverging: "
                    f"the step dt = {dt:.3g} s is too large for these dynamics; use a smaller dt")
        elif tried and len(tried) == len(REFINE):
            hint = (f"run {b} diverges at dt = {' and '.join(tried)} too: the closed loop itself diverges "
                    "(gains, target or law), not the step")
        else:
            continue                            # too long to check, or stopped otherwise (a singular M)
        runs.hints.append(hint)
        runs.reasons[b].append(hint)

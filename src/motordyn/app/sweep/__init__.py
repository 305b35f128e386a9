"""Seeded robustness sweep (robot x controller x scenario) and a verdict on Sects. 7-8.

A *cell* is (robot, controller, scenario): ``seeds`` initial states ``q0 + U(-a, a)`` per
joint from ``np.random.default_rng(seed)`` (the same states for every controller and
scenario of a robot, so comparisons are paired), at rest, in ONE batched
:func:`~motordyn.control.simulate.simulate` call: GA plant and model, explicit Euler, ``dt = 1 ms``.
Cells are independent, picklable tasks for any :class:`concurrent.futures.Executor` (a
process pool, a Dask cluster: ``docs/sweep.md``); rows stream back as cells finish, to a
tqdm bar and an optional JSON-lines log from which a killed sweep resumes.

* ``planar_2dof``: target and start of ``pd_2dof`` (``q_d = (20°, 10°)``, ``q0 = 0``), ``a = 10°``.
* ``spherical_4dof_regularized``: those of ``ismc_4dof`` (``x_d``, ``q0 = (0, 10°, 0, 10°)``),
  ``a = 5°``, so that ``θ ≥ 5°``, off the set ``θ = 0`` where the azimuth inertia is ~1e-4 kg·m².

Scenarios: ``nominal``; ``matched`` (:func:`motordyn.control.disturbances.matched`: 0.3 N·m step at
1 s + 0.2 N·m at 1 Hz, every joint); ``mass_0.8``, ``mass_1.2`` (plant masses and inertias
scaled, model nominal); ``noise`` (measurement noise, std 0.005 rad on ``q``, 0.05 rad/s on
``q̇``); ``saturation`` (``|τ_j| <= max(1.5 |g_j(q_d)|, 0.5 N·m)``: (5.23, 2.21) N·m on the
2-DOF, (0.5, 6.67, 0.5, 2.89) N·m on the 4-DOF).

Metrics per run are :func:`motordyn.app.presets.summary`'s (settling time: 2 % band of
``‖e(0)‖``; chattering: total variation of ``τ`` per second; effort: ``∫‖τ‖² dt``); a
diverged run counts as ``inf`` in all of them.  A run *fails* if it diverged, is outside the
band at the end (settling time ``inf``) or ends with ``‖e‖ >`` :data:`FAIL_ERROR`.  Cells
report the median and the 90th percentile over the seeds, and the chattering of each joint
(``chattering_j1`` ..).  The verdict's rules are :data:`RULES` (robustness: the worst
success rate over nominal and the perturbations, so nominal failures, divergence and
settling all count; chattering: per joint and summed).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import math
import os
import time
import warnings

import numpy as np

from motordyn.dynamics.ga.compiled.background import foreground
from motordyn.app.sweep._config import (CONTROLLERS, FAIL_ERROR, GAINS, MAX_JOINTS, METRICS, NOISE_STD, QUICK_SEEDS, QUICK_T_FINAL,
                      REJECT_FRACTION, ROBOTS, SAT_FACTOR, SAT_FLOOR, SCENARIOS)
from motordyn.app.sweep._report import (RULES, format_diverged, format_table, format_verdict, plot, read_csv, timing_note, verdict,
                      write_csv, write_outputs)
from motordyn.app.sweep._stream import execute, read_log


__all__ = ["ROBOTS", "CONTROLLERS", "SCENARIOS", "GAINS", "METRICS", "FAIL_ERROR", "QUICK_SEEDS",
           "QUICK_T_FINAL", "REJECT_FRACTION", "MAX_JOINTS", "RULES", "cells", "simulate_cell", "run_cell", "run", "format_table",
           "write_csv", "read_csv", "verdict", "format_verdict", "format_diverged", "plot",
           "write_outputs", "timing_note", "read_log"]


def cells(robots=None, controllers=None, scenarios=None, *, seeds=50, t_final=5.0, dt=1e-3, seed=0):
    """The cells of a sweep, as plain keyword dicts for :func:`run_cell`.

    Parameters
    ----------
    robots, controllers, scenarios : sequence of str, optional
        Subsets of :data:`ROBOTS`, :data:`CONTROLLERS`, :data:`SCENARIOS` (default all).
    seeds, t_final, dt, seed
        As in :func:`run_cell`.

    Returns
    -------
    list of dict
    """
    out = []
    for r in robots or ROBOTS:
        for c in controllers or CONTROLLERS:
            for s in scenarios or SCENARIOS:
                if r not in ROBOTS or c not in CONTROLLERS or s not in SCENARIOS:
                    raise ValueError(f"unknown robot/controller/scenario {r!r}/{c!r}/{s!r}")
                out.append(dict(robot=r, controller=c, scenario=s, seeds=int(seeds),
                                t_final=float(t_final), dt=float(dt), seed=int(seed)))
    return out


def _pct(x, p):
    """Linearly interpolated percentile, ``inf`` when a bracketing value is."""
    x = np.asarray(x, dtype=float)
    x = np.sort(x[~np.isnan(x)])
    if not x.size:
        return math.nan
    pos = p / 100 * (x.size - 1)
    lo, hi = x[math.floor(pos)], x[math.ceil(pos)]
    return math.inf if hi == math.inf else float(lo + (hi - lo) * (pos - math.floor(pos)))


def _joint_chattering(traj, div):
    """Chattering of each joint's torque per run (``inf`` for a diverged run), as metrics.

    Columns ``chattering_j1`` .. ``chattering_j{MAX_JOINTS}``; joints the robot lacks are NaN.
    A run is measured up to its first non-finite torque (``inf`` if that leaves fewer than
    two samples).
    """
    from motordyn.control.metrics import chattering
    from motordyn.dynamics.contract.base import all_finite

    T, B, n = traj.tau.shape
    out = np.full((MAX_JOINTS, B), np.nan)
    out[:n] = np.inf
    if all_finite(traj.tau):
        length = np.full(B, T)
    else:
        ok = np.all(np.isfinite(traj.tau), axis=-1)                     # (T, B)
        length = np.where(ok.all(axis=0), T, np.argmin(ok, axis=0))
    measured = ~np.asarray(div, dtype=bool) & (length >= 2)
    whole = np.flatnonzero(measured & (length == T))
    if len(whole):                     # one batch call (per joint and run: the same in any layout)
        tau = traj.tau if len(whole) == B else traj.tau[:, whole]
        out[:n, whole] = chattering(traj.t, tau, per_joint=True).T
    for b in np.flatnonzero(measured & (length < T)):
        out[:n, b] = chattering(traj.t[:length[b]], traj.tau[:length[b], b], per_joint=True)
    return {f"chattering_j{j + 1}": out[j] for j in range(MAX_JOINTS)}


@functools.lru_cache(maxsize=None)
def _experiment(robot):
    """The preset experiment of ``robot`` (GA plant and model), built once per process.

    Its cells differ only in controller and gains (:meth:`Experiment.with_settings` copies);
    the plant, the model and their compiled data are shared, read-only.
    """
    from motordyn.app import presets as experiments

    return experiments.get(ROBOTS[robot][0], backend="ga")


def simulate_cell(robot, controller, scenario, seeds=50, t_final=5.0, dt=1e-3, seed=0, compiled=None):
    """The trajectory of one cell: ``seeds`` perturbed initial states in one batched call.

    Parameters
    ----------
    robot, controller, scenario, seeds, t_final, dt, seed
        As :func:`run_cell`.
    compiled : bool, optional
        Take the steps in the compiled closed loop (``simulate(..., compiled=True)``, same results to
        rounding); ``False``: the Python loop of :func:`motordyn.control.simulate.simulate`,
        the reference.  Default: compiled when numba is installed.

    Returns
    -------
    Trajectory
    """
    from motordyn.control import controllers as ctl

    if compiled is None:
        import importlib.util
        compiled = importlib.util.find_spec("numba") is not None
    amp = ROBOTS[robot][1]
    exp = _experiment(robot).with_settings(
        controller=getattr(ctl, controller),
        gains={k: np.asarray(v, dtype=float) if isinstance(v, list) else v
               for k, v in GAINS[robot][controller].items()})
    q0 = exp.q0 + np.random.default_rng(seed).uniform(-amp, amp, (seeds, exp.n))
    sat = np.maximum(SAT_FACTOR * np.abs(exp.model.gravity(exp.reference(0.0)[0])), SAT_FLOOR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                          # divergence is counted in run_cell
        return exp.run(q0=q0, v0=np.zeros_like(q0), t_final=t_final, dt=dt, seed=seed,
                       progress=False, diagnose=False, disturbance="matched" if scenario == "matched" else "none",
                       mass_scale=float(scenario[5:]) if scenario.startswith("mass_") else 1.0,
                       noise=NOISE_STD if scenario == "noise" else 0.0,
                       saturation=sat if scenario == "saturation" else None, compiled=compiled,
                       energies=False)                           # the metrics take no energies


def run_cell(robot, controller, scenario, seeds=50, t_final=5.0, dt=1e-3, seed=0, compiled=None):
    """Simulate one cell: ``seeds`` perturbed initial states in one batched call (:func:`simulate_cell`).

    Parameters
    ----------
    robot, controller, scenario : str
        Keys of :data:`ROBOTS`, :data:`CONTROLLERS`, :data:`SCENARIOS`.
    seeds : int
        Initial states (batch size).
    t_final, dt : float
        Duration and Euler step (s).
    seed : int
        Seed of the initial states and of the measurement noise.
    compiled : bool, optional
        See :func:`simulate_cell`.

    Returns
    -------
    dict
        The cell's arguments, ``diverged``/``unsettled``/``failed`` counts,
        ``<metric>_median`` and ``<metric>_p90`` for each of :data:`METRICS`, ``wall_s``.
    """
    from motordyn.app import presets as experiments

    start = time.perf_counter()
    traj = simulate_cell(robot, controller, scenario, seeds, t_final, dt, seed, compiled)
    summ = experiments.summary(traj)
    div = np.asarray(traj.diverged, dtype=bool)
    vals = {m: np.where(div, np.inf, np.asarray(summ[m], dtype=float).reshape(-1)) for m in METRICS}
    vals.update(_joint_chattering(traj, div))
    unsettled = ~div & ~np.isfinite(vals["settling_time"])
    failed = div | unsettled | ~(vals["final_error"] <= FAIL_ERROR)
    row = dict(robot=robot, controller=controller, scenario=scenario, seeds=seeds, t_final=t_final,
               dt=dt, diverged=int(div.sum()), unsettled=int(unsettled.sum()), failed=int(failed.sum()))
    for m, v in vals.items():
        row[f"{m}_median"], row[f"{m}_p90"] = _pct(v, 50), _pct(v, 90)
    row["wall_s"] = round(time.perf_counter() - start, 3)
    return row


@foreground()                     # timings and long runs wait for the compiled kernels
def run(robots=None, controllers=None, scenarios=None, *, seeds=50, t_final=None, dt=1e-3,
        seed=0, quick=False, executor=None, progress=None, out=None, compiled=None):
    """Run a sweep, one task per cell, rows streamed back as the cells finish.

    Parameters
    ----------
    robots, controllers, scenarios, seeds, dt, seed
        See :func:`cells` and :func:`run_cell`.
    t_final : float, optional
        Duration (s); default 5 s, or :data:`QUICK_T_FINAL` in quick mode.
    quick : bool
        At most :data:`QUICK_SEEDS` seeds and 1 s (``motordyn reproduce --quick``, CI).
    executor : concurrent.futures.Executor, "serial" or None
        Any executor whose ``submit`` returns a :class:`concurrent.futures.Future`, e.g. a
        Dask cluster's ``Client(address).get_executor()`` (``docs/sweep.md``); ``None``: a
        spawn-context ``ProcessPoolExecutor(os.cpu_count())`` made and shut down here (a fork
        after numba's OpenMP layer started is unsafe; call from under
        ``if __name__ == "__main__"``); ``"serial"``: an in-process loop.
    progress : bool, optional
        tqdm bar over cells, advanced as each finishes (default: when stderr is a terminal).
    out : str or Path, optional
        JSON-lines log: each cell is appended as it finishes; cells already logged are not
        run again, so a killed sweep resumes from them when re-run with the same ``out``
        (:func:`read_log`).  Logged cells of other settings are kept but not returned.
    compiled : bool, optional
        As :func:`simulate_cell` (default: the compiled closed loop when numba is installed).

    Returns
    -------
    list of dict
        One row per cell (see :func:`run_cell`), in the order of :func:`cells`.
    """
    if quick:
        seeds = min(seeds, QUICK_SEEDS)
    t_final = (QUICK_T_FINAL if quick else 5.0) if t_final is None else t_final
    todo = cells(robots, controllers, scenarios, seeds=seeds, t_final=t_final, dt=dt, seed=seed)
    own = None
    if executor is None:
        import multiprocessing
        executor = own = cf.ProcessPoolExecutor(os.cpu_count(), multiprocessing.get_context("spawn"))
    try:
        fn = run_cell if compiled is None else functools.partial(run_cell, compiled=bool(compiled))
        return execute(fn, todo, executor, progress=progress, out=out)
    finally:
        if own is not None:
            own.shutdown(cancel_futures=True)

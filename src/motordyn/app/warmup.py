"""Compile every numba kernel of the GA backend and of the compiled closed loop into numba's on-disk cache: ``motordyn warmup``.

A fresh install has no compiled kernels: each one compiles at its first use (tens of seconds
apiece on a 2-core machine; all of them took 661-723 s by ``motordyn warmup`` on an idle one).  :func:`warm` compiles them all
ahead of use, spread over worker processes (numba compiles on one core per process), and
leaves them in numba's cache (next to the package's sources, or in ``NUMBA_CACHE_DIR``); every
later process loads them from there in well under a second each.  The compiled code does not
depend on the robot (every robot's constant arrays have the same types), so one small robot
warms them all.

It is optional: a kernel missing from the cache is compiled in the background at its first use
(:mod:`motordyn.dynamics.ga.compiled.background`), the numpy reference answering meanwhile;
``motordyn warmup`` fills the cache ahead of use, for a server.  It is part of the application
layer: it warms the compiled closed loop (:mod:`motordyn.control.rollout`) on the ``pd_2dof``
preset (:mod:`motordyn.app.presets`).
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

__all__ = ["TASKS", "warm", "warm_task"]

#: the warm-up tasks, each one group of kernels (serial and parallel drivers), slowest first so
#: that the worker processes finish together
TASKS = ("hamiltonian_blocks", "forward_derivatives", "rnea_derivatives", "rollout", "coriolis",
         "jacobians_dot", "jacobians", "gravity_derivative", "hamilton", "forward", "mass_solve", "aba",
         "rnea", "mass_matrix", "momenta", "energies")
#: the tasks whose term has a lean one-state call (:mod:`motordyn.dynamics.ga.compiled.driver_one`), and that call
#: on one state ``(nq,)``, ``(nv,)``
LEAN = {"rnea": lambda dyn, q, v: dyn.inverse_dynamics(q, v, v), "mass_matrix": lambda dyn, q, v: dyn.mass_matrix(q),
        "forward": lambda dyn, q, v: dyn.forward_dynamics(q, v, v)}
#: the one-state block driver (``*_one``) behind each lean call, which serves one state where the
#: lean call does not apply (an ``out`` given, a joint type whose motor numpy computes)
_BEHIND_LEAN = {
    "rnea": lambda dyn, q, v: dyn._run("rnea", q, (v, v), (np.empty((1, dyn.nv)),)),
    "mass_matrix": lambda dyn, q, v: dyn._run("mass_matrix", q, (), (np.empty((1, dyn.nv, dyn.nv)), False)),
    "forward": lambda dyn, q, v: dyn._run("forward", q, (v, v), (np.empty((1, dyn.nv)), np.empty((1, 2))))}
#: the robot every task runs on (2 revolute joints: quick to load; the kernels are the same)
ROBOT = "planar_2dof"


def _calls(dyn, task, B):
    """The calls of ``task`` on ``B`` states of ``dyn`` (a :class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics`)."""
    rng = np.random.default_rng(0)
    q = dyn.random_configuration(rng, B)
    v = rng.standard_normal((B, dyn.nv))
    calls = {
        "rnea": lambda: (dyn.inverse_dynamics(q, v, v), dyn.gravity(q)),
        "mass_matrix": lambda: dyn.mass_matrix(q),
        "coriolis": lambda: dyn.coriolis_matrix(q, v),
        "forward": lambda: dyn.forward_dynamics(q, v, v),
        "mass_solve": lambda: dyn.velocities(q, v),
        "hamilton": lambda: dyn.hamiltonian_gradient(q, v),
        "momenta": lambda: dyn.momenta(q, v),
        "energies": lambda: dyn.kinetic_energy(q, v),
        "aba": lambda: dyn._run("aba", q, (v, v), (np.empty((B, dyn.nv)), np.empty((B, 2)))),
        "rnea_derivatives": lambda: dyn.inverse_dynamics_derivatives(q, v, v),
        "gravity_derivative": lambda: dyn.gravity_derivative(q),
        "forward_derivatives": lambda: dyn.forward_dynamics_derivatives(q, v, v),
        "hamiltonian_blocks": lambda: dyn.hamiltonian_hessian(q, v),
        "jacobians": lambda: (dyn.jacobians(q), dyn.jacobians(q, "local_world_aligned")),
        "jacobians_dot": lambda: dyn.jacobians_time_derivative(q, v),
    }
    return calls[task]


def _rollout():
    """The compiled closed loop (:mod:`motordyn.control.rollout`) on two states of the ``pd_2dof``
    preset: the momentum PD law on :data:`ROBOT`, as a controller sweep's cell runs it."""
    import warnings

    from motordyn.app import presets as experiments
    from motordyn.control import controllers

    exp = experiments.get("pd_2dof", backend="ga")
    exp = exp.with_settings(controller=controllers.MomentumPD,
                            gains={k: np.asarray(v, dtype=float) if isinstance(v, list) else v
                                   for k, v in experiments.ARTICLE_GAINS["pd_2dof"].items()})
    q0 = exp.q0 + np.random.default_rng(0).uniform(-np.radians(10.0), np.radians(10.0), (2, exp.n))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp.run(q0=q0, v0=np.zeros_like(q0), t_final=0.002, dt=1e-3, seed=0, progress=False,
                disturbance="none", mass_scale=1.0, noise=0.0, saturation=None, compiled=True, energies=False)


def warm_task(task):
    """Compile (or load from the cache) the kernels of one task of :data:`TASKS` in this process.

    Parameters
    ----------
    task : str

    Returns
    -------
    float
        Seconds it took.
    """
    if task not in TASKS:
        raise ValueError(f"task: unknown warm-up task {task!r}; expected one of {', '.join(TASKS)}")
    from motordyn.dynamics.ga.compiled.background import foreground

    with foreground():                                 # compiled here, not by a background compiler
        return _warm_task(task)


def _warm_task(task):
    t0 = time.perf_counter()
    if task == "rollout":
        _rollout()
        return time.perf_counter() - t0
    from motordyn.dynamics.ga.compiled.driver import PARALLEL_BATCH, FastGADynamics
    from motordyn.dynamics.contract.loading import load
    dyn = load(ROBOT)
    if not isinstance(dyn, FastGADynamics):
        raise RuntimeError("numba is not installed: there are no kernels to compile (pip install 'motordyn[fast]')")
    for B in (1, 2, PARALLEL_BATCH):                   # the one-state, small-batch and large-batch drivers
        _calls(dyn, task, B)()
    if task in LEAN:                                   # and the lean one-state call (driver_one.py)
        q1 = dyn.random_configuration(np.random.default_rng(0))
        LEAN[task](dyn, q1, np.ones(dyn.nv))
        _BEHIND_LEAN[task](dyn, q1[None], np.ones((1, dyn.nv)))
    return time.perf_counter() - t0


def warm(processes=None, tasks=TASKS, progress=None):
    """Compile every kernel into numba's cache, ``processes`` at a time.

    Parameters
    ----------
    processes : int, optional
        Worker processes (default: the CPUs available to this process).
    tasks : sequence of str, optional
        Which of :data:`TASKS`.
    progress : callable, optional
        Called as ``progress(task, seconds)`` as each task finishes.

    Returns
    -------
    dict
        ``{"tasks": {task: seconds}, "total_s": wall seconds, "processes": int}``.
    """
    bad = [t for t in tasks if t not in TASKS]
    if bad:
        raise ValueError(f"tasks: unknown warm-up task(s) {', '.join(map(repr, bad))}; expected some of {', '.join(TASKS)}")
    if processes is None:
        processes = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if processes < 1:
        raise ValueError(f"processes: expected at least 1, got {processes}")
    t0, done = time.perf_counter(), {}
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(warm_task, t): t for t in tasks}
        for f in as_completed(futures):
            done[futures[f]] = f.result()
            if progress is not None:
                progress(futures[f], done[futures[f]])
    return {"tasks": done, "total_s": time.perf_counter() - t0, "processes": processes}

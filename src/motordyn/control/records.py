"""The record of a simulation: the :class:`Trajectory` it returns, and what builds it.

:func:`motordyn.control.simulate.simulate` keeps its runs' fate in :class:`Runs` (which go
on, why the others stopped), writes the sampled states into a :class:`Record`, and turns
the record into a :class:`Trajectory` with :func:`finish` (momenta, energies and errors of
every recorded state in one batch call).  Whichever step implementation advances the runs
(the Python loop or the compiled closed loop, :mod:`motordyn.control.simulate`), these are
the same objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from motordyn.dynamics.contract.base import all_finite

__all__ = ["Trajectory", "Record", "Runs", "finish", "finite_rows", "record_bytes", "SimulationDiverged",
           "SymplecticNotConverged", "MAX_RECORD_BYTES"]

#: the largest trajectory :func:`~motordyn.control.simulate.simulate` allocates (bytes, see :func:`record_bytes`)
MAX_RECORD_BYTES = 2 * 1024**3


class SimulationDiverged(RuntimeWarning):
    """A run was stopped: a non-finite state, a velocity past the bound, or a singular M."""


class SymplecticNotConverged(RuntimeWarning):
    """An implicit step (symplectic Euler or midpoint) hit its iteration cap without converging."""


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
        Whether the run was stopped early (``status`` "diverged" or "singular"); a stopped
        run is frozen at its last state and not recorded after it (NaN).
    diverged_at : ndarray, shape (B,)
        Time (s) of the first state the run did not reach, ``nan`` where it ran to the end.
    message : str
        What went wrong in any run (stops and unconverged steps), or ``""``.
    status : ndarray of str, shape (B,)
        Per run: ``"ok"``; ``"diverged"`` (a non-finite state or ``|q̇|`` past
        ``max_velocity``); ``"singular"`` (the plant's mass matrix could not be solved);
        ``"unconverged"`` (ran to the end, but an implicit step hit its iteration cap).
    reason : ndarray of str, shape (B,)
        Per run, why (e.g. ``"singular M at t = 0.002 s ..."``), ``""`` for ``"ok"``.
    stepper : {"python", "compiled"}
        Which step implementation took the steps: the Python loop, or the compiled closed
        loop (``simulate(..., compiled=True)`` where it applies).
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
    status: np.ndarray = None
    reason: np.ndarray = None
    stepper: str = "python"
    e: np.ndarray = None

    @property
    def error(self):
        """Joint error ``q ⊖ q_d`` (T, B, nv): ``q - q_d`` on vector-space joints."""
        return self.q - self.q_ref if self.e is None else self.e

    def arrays(self):
        """All arrays by name (signals prefixed ``signal_``)."""
        out = {k: getattr(self, k) for k in ("t", "q", "v", "p", "tau", "q_ref", "H", "H_local",
                                             "diverged", "diverged_at", "status", "reason")}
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


def record_bytes(samples, B, n, nq=None):
    """Memory (bytes) of a trajectory of ``samples`` times, ``B`` runs and ``n`` velocity coordinates.

    Counts the recorded ``q, q̇, x, τ, q_d``, the momenta and local energies of the end of
    the run and their temporaries (about ``2 nq + 6 n + 1`` doubles per sample and run,
    ``8 n + 1`` when ``nq = n``; the controller's signals come on top).

    Parameters
    ----------
    samples, B, n : int
    nq : int, optional
        Size of a configuration (default ``n``).

    Returns
    -------
    int
    """
    nq = n if nq is None else nq
    return 8 * samples * B * (2 * nq + 6 * n + 1)


class Record:
    """The recorded samples of a simulation: every ``every``-th step, and the last one.

    The buffers ``Q, V, X, U, R`` (positions, velocities, integrated variable, torques,
    reference; ``(samples, B, ·)``) start NaN (a stopped run is not recorded after it stops);
    ``blank=False`` leaves them uninitialized, for a step implementation that writes every
    sample it keeps.  ``index`` lists the steps recorded, ``S`` the controller's signals.

    Parameters
    ----------
    steps, every : int
        Steps of the run, and the record period in steps.
    B, nq, n : int
        Runs, configuration size, velocity size.
    dt : float
        Step (s).
    blank : bool, optional

    Raises
    ------
    ValueError
        If the record would take more than :data:`MAX_RECORD_BYTES`; the message gives the
        record period that fits.
    """

    def __init__(self, steps, every, B, nq, n, dt, blank=True):
        self.steps, self.every, self.dt, self.index = steps, every, dt, []
        self.stepper = "python"                  # or "compiled": who wrote the samples
        samples = steps // every + 1 + (steps % every != 0)
        need = record_bytes(samples, B, n, nq)
        if need > MAX_RECORD_BYTES:
            step = -(-need // MAX_RECORD_BYTES) * every
            while record_bytes(steps // step + 2, B, n, nq) > MAX_RECORD_BYTES:
                step += every
            raise ValueError(
                f"record_every, record_dt: recording {samples} samples ({steps} steps) of {B} run(s) x {n} "
                f"joint(s) would take {need / 2**30:.3g} GiB, more than the limit of "
                f"{MAX_RECORD_BYTES / 2**30:.3g} GiB (motordyn.control.records.MAX_RECORD_BYTES): "
                f"record every {step} steps (record_dt = {step * dt:g} s) or more, or shorten the run")
        make = partial(np.full, fill_value=np.nan) if blank else np.empty
        self.Q, self.R = (make((samples, B, nq)) for _ in range(2))
        self.V, self.X, self.U = (make((samples, B, n)) for _ in range(3))
        self.S = {}

    def wants(self, i):
        """Whether step ``i`` is recorded.

        Parameters
        ----------
        i : int

        Returns
        -------
        bool
        """
        return i % self.every == 0 or i == self.steps

    def add(self, i, q, v, x, u, ref, sig, live):
        """Record step ``i``'s state, torque, reference and signals for the ``live`` rows.

        Parameters
        ----------
        i : int
            The step.
        q, v, x, u : ndarray, shape (B, ·)
            Positions, velocities, integrated variable (``p`` or ``q̇``), torques.
        ref : ndarray, shape (nq,)
            The reference ``q_d(t)``.
        sig : dict of str → ndarray, shape (B, k)
            The controller's signals.
        live : slice or ndarray of bool, shape (B,)
            The runs recorded (a stopped run is not).
        """
        k = len(self.index)
        self.index.append(i)
        self.Q[k, live], self.V[k, live], self.X[k, live], self.U[k, live] = q[live], v[live], x[live], u[live]
        self.R[k] = ref
        for name, s in sig.items():
            if name not in self.S:
                self.S[name] = np.full((len(self.Q), len(q), s.shape[1]), np.nan)
            self.S[name][k, live] = s[live]


def finish(plant, rec, canonical, runs, max_velocity, energies=True):
    """The :class:`Trajectory` of a record: energies (and momenta, unless integrated) of the
    whole run in one batch call.

    Parameters
    ----------
    plant : Dynamics
    rec : Record
    canonical : bool
        Whether ``rec.X`` holds the momenta (else they are computed from ``q, q̇``).
    runs : Runs
    max_velocity : float
        For the message.
    energies : bool, optional
        ``False``: ``H`` and ``H_local`` are read-only NaN arrays (broadcast views, no memory).

    Returns
    -------
    Trajectory
    """
    k = len(rec.index)
    Q, V, U, R = rec.Q[:k], rec.V[:k], rec.U[:k], rec.R[:k]
    T, B, n = V.shape
    qs, vs = Q.reshape(T * B, -1), V.reshape(-1, n)
    P = rec.X[:k] if canonical else finite_rows(plant.batch.momenta, qs, vs).reshape(T, B, n)
    body_energies = plant.batch.body_energies
    if energies:
        HL = finite_rows(lambda q, v: sum(body_energies(q, v)), qs, vs, plant.n_bodies).reshape(T, B, -1)
        H = HL.sum(-1)
    else:
        HL = np.broadcast_to(np.nan, (T, B, plant.n_bodies))
        H = HL[..., 0]
    err = (Q - R) if plant.cspace.euclidean else finite_rows(
        lambda q, r: plant.batch.difference(r, q), qs, R.reshape(T * B, -1), n).reshape(T, B, n)
    status, reason = runs.finish()
    diverged = np.isfinite(runs.stopped_at)
    msg = "; ".join(m for m, on in ((runs.stop_message(max_velocity), diverged.any()),
                                    (runs.slow_message(), runs.slow_steps.any())) if on)
    return Trajectory(t=rec.dt * np.asarray(rec.index, dtype=float), q=Q, v=V, p=P, tau=U, q_ref=R,
                      H=H, H_local=HL, e=err, signals={name: s[:k] for name, s in rec.S.items()},
                      diverged=diverged, diverged_at=runs.stopped_at, message=msg,
                      status=status, reason=reason, stepper=rec.stepper)



def finite_rows(fn, q, x, width=None):
    """``fn(q, x) -> (k, width)`` on the rows where both are finite, NaN on the others.

    In the loop, the rows are the batch; at the end of a run, every recorded state (a run
    that stopped is not recorded after, so its later rows are NaN).  ``width`` defaults to
    ``x``'s.

    Parameters
    ----------
    fn : callable
        ``fn(q, x) -> (k, width)``.
    q, x : ndarray, shape (B, ·)
    width : int, optional

    Returns
    -------
    ndarray, shape (B, width)
    """
    if all_finite(q, x):
        return fn(q, x)
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(x), axis=1)
    out = np.full((len(x), x.shape[1] if width is None else width), np.nan)
    if ok.any():
        out[ok] = fn(q[ok], x[ok])
    return out


class Runs:
    """Per-run bookkeeping: which runs go on, why the others stopped, unconverged steps.

    Parameters
    ----------
    B : int
        Number of runs.
    max_iter, tol : int, float
        The implicit steps' Newton iteration cap and tolerance, for the messages.
    """

    def __init__(self, B, max_iter, tol):
        self.B, self.max_iter, self.tol = B, max_iter, tol
        self.alive = np.ones(B, dtype=bool)
        self.stopped_at = np.full(B, np.nan)
        self.status = np.full(B, "ok", dtype=object)
        self.reasons = [[] for _ in range(B)]
        self.slow_steps = np.zeros(B, dtype=int)
        self.slow_first = np.full(B, np.nan)
        self.hints = []                       # why runs diverged (motordyn.control._diagnose)

    def stand_in(self, q, x):
        """``(q, x)`` with the rows stopped by a singular M replaced by the first running row.

        (Diverged runs are stepped at their frozen, finite state, as before they stopped.)

        Parameters
        ----------
        q, x : ndarray, shape (B, ·)

        Returns
        -------
        q, x : ndarray
        """
        singular = self.status == "singular"
        if not singular.any() or not self.alive.any():
            return q, x
        k, swap = int(np.argmax(self.alive)), singular[:, None]
        return np.where(swap, q[k], q), np.where(swap, x[k], x)

    def stop(self, rows, t, status, reason=None):
        """Stop the running ``rows``: their first missing state is at ``t``.

        Parameters
        ----------
        rows : ndarray of bool, shape (B,)
        t : float
            Time (s) of the first state not reached.
        status : {"diverged", "singular"}
        reason : str, optional
            Why (default ``"diverged at t = ..."``).
        """
        for b in np.flatnonzero(rows & self.alive):
            self.status[b], self.stopped_at[b] = status, t
            self.reasons[b].append(reason or f"diverged at t = {t:.4g} s")
        self.alive &= ~rows

    def unconverged(self, slow, t):
        """Count an unconverged step from ``t`` for the running ``slow`` rows.

        Parameters
        ----------
        slow : ndarray of bool, shape (B,)
        t : float
        """
        slow = slow & self.alive
        self.slow_first[slow & (self.slow_steps == 0)] = t
        self.slow_steps += slow

    def finish(self):
        """``status`` and ``reason`` arrays."""
        status = self.status.copy()
        reasons = [list(r) for r in self.reasons]
        for b in np.flatnonzero(self.slow_steps):
            status[b] = "unconverged" if status[b] == "ok" else status[b]
            reasons[b].append(f"implicit step's Newton iteration not converged after {self.max_iter} "
                              f"iterations at {self.slow_steps[b]} step(s), first from t = "
                              f"{self.slow_first[b]:.4g} s")
        return status.astype(str), np.array(["; ".join(r) for r in reasons])

    def stop_message(self, max_velocity):
        """The warning on the stopped runs.

        Parameters
        ----------
        max_velocity : float
            The bound, as the message names it.

        Returns
        -------
        str
        """
        parts = []
        for status, what in (("diverged", f"diverged (non-finite state or |q̇| > {max_velocity:g})"),
                             ("singular", "stopped by a singular mass matrix")):
            idx = np.flatnonzero(self.status == status)
            if len(idx):
                parts.append(f"simulation {what} in {len(idx)} of {self.B} run(s): " + ", ".join(
                    f"run {k} at t = {self.stopped_at[k]:.4g} s" for k in idx[:5])
                    + (" ..." if len(idx) > 5 else ""))
        singular = np.flatnonzero(self.status == "singular")
        detail = f" (run {singular[0]}: {self.reasons[singular[0]][0]})" if len(singular) else ""
        hints = "".join(f". {h[0].upper()}{h[1:]}" for h in self.hints)
        return "; ".join(parts) + "; returned up to that point" + detail + hints

    def slow_message(self):
        """The warning on the unconverged implicit steps."""
        idx = np.flatnonzero(self.slow_steps)
        return (f"implicit step (symplectic or midpoint): the Newton iteration did not converge "
                f"(relative change > {self.tol:g}) within {self.max_iter} iterations in "
                f"{len(idx)} of {self.B} run(s): " + ", ".join(
                    f"run {k} at {self.slow_steps[k]} step(s) from t = {self.slow_first[k]:.4g} s"
                    for k in idx[:5]) + (" ..." if len(idx) > 5 else "")
                + "; those steps are not converged: reduce dt")

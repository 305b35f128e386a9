"""Seeded robustness sweep (robot x controller x scenario) and a verdict on Sects. 7-8.

A *cell* is (robot, controller, scenario): ``seeds`` initial states ``q0 + U(-a, a)`` per
joint from ``np.random.default_rng(seed)`` (the same states for every controller and
scenario of a robot, so comparisons are paired), at rest, in ONE batched
:func:`~motordyn.simulate.simulate` call: GA plant and model, explicit Euler, ``dt = 1 ms``.
Cells are independent, picklable tasks for any :class:`concurrent.futures.Executor`.

* ``planar_2dof``: target and start of ``pd_2dof`` (``q_d = (20°, 10°)``, ``q0 = 0``), ``a = 10°``.
* ``spherical_4dof_regularized``: those of ``ismc_4dof`` (``x_d``, ``q0 = (0, 10°, 0, 10°)``),
  ``a = 5°``, so that ``θ ≥ 5°``, off the set ``θ = 0`` where the azimuth inertia is ~1e-4 kg·m².

Scenarios: ``nominal``; ``matched`` (:func:`motordyn.disturbances.matched`: 0.3 N·m step at
1 s + 0.2 N·m at 1 Hz, every joint); ``mass_0.8``, ``mass_1.2`` (plant masses and inertias
scaled, model nominal); ``noise`` (measurement noise, std 0.005 rad on ``q``, 0.05 rad/s on
``q̇``); ``saturation`` (``|τ_j| <= max(1.5 |g_j(q_d)|, 0.5 N·m)``: (5.23, 2.21) N·m on the
2-DOF, (0.5, 6.67, 0.5, 2.89) N·m on the 4-DOF).

Metrics per run are :func:`motordyn.experiments.summary`'s (settling time: 2 % band of
``‖e(0)‖``; chattering: total variation of ``τ`` per second; effort: ``∫‖τ‖² dt``); a
diverged run counts as ``inf`` in all of them.  A run *fails* if it diverged, is outside the
band at the end (settling time ``inf``) or ends with ``‖e‖ >`` :data:`FAIL_ERROR`.  Cells
report the median and the 90th percentile over the seeds.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import math
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

__all__ = ["ROBOTS", "CONTROLLERS", "SCENARIOS", "GAINS", "METRICS", "FAIL_ERROR", "QUICK_SEEDS",
           "QUICK_T_FINAL", "REJECT_FRACTION", "cells", "run_cell", "run", "format_table",
           "write_csv", "read_csv", "verdict", "format_verdict", "format_diverged", "plot",
           "write_outputs"]

DEG = math.pi / 180
#: robot -> (preset giving target and start, half-width of the q0 perturbation, rad)
ROBOTS = {"planar_2dof": ("pd_2dof", 10 * DEG), "spherical_4dof_regularized": ("ismc_4dof", 5 * DEG)}
CONTROLLERS = ("HamiltonianBangBang", "MomentumPD", "SlidingMode", "ComputedTorque",
               "IntegralSlidingMode", "PDGravity", "LQR")
SCENARIOS = ("nominal", "matched", "mass_0.8", "mass_1.2", "noise", "saturation")
_PERTURBED = ("matched", "mass_0.8", "mass_1.2", "noise")      # claim 1's perturbations
NOISE_STD = (0.005, 0.05)                                      # rad, rad/s
SAT_FACTOR, SAT_FLOOR = 1.5, 0.5                               # x |g(q_d)|, N·m
_ISMC = dict(kp=25.0, kd=10.0, alpha1=[3.0, 3.0, 1.5, 1.8], alpha2=0.3, lam=1.0)
_KP4 = [12.5, 43.7, 1.06, 9.01]                                # 25 diag M(x_d), 4-DOF
#: gains per robot and controller.  The article's: Bang-Bang (both presets), MomentumPD and
#: SlidingMode on the 2-DOF (Sects. 7.2.1-7.2.2), ISMC on the 4-DOF (Sect. 7.4).  Chosen:
#: SlidingMode's 2-DOF gains reused on the 4-DOF; CT = the ISMC's K_p, K_d; 2-DOF ISMC =
#: Sect. 7.4's with α1 = 3 (its polar-joint value); PDGravity 150/50 on the 2-DOF; on the
#: 4-DOF MomentumPD and PDGravity get CT's bandwidth per joint (K_p = 25 diag M(x_d),
#: K_v = 10 1/s, K_d = 10 diag M(x_d)), as the 2-DOF's K_p = 150 diverges there at 1 ms
#: (the φ2 azimuth inertia is 0.01-0.04 kg·m²); LQR: its defaults Q = diag(100 I, I), R = I.
GAINS = {"planar_2dof": dict(
    HamiltonianBangBang=dict(u_max=[5.0, 2.5], b=1.0), MomentumPD=dict(kp=150.0, kv=50.0),
    SlidingMode=dict(k=1.0, ks=50.0), ComputedTorque=dict(kp=25.0, kd=10.0),
    IntegralSlidingMode=dict(_ISMC, alpha1=3.0), PDGravity=dict(kp=150.0, kd=50.0), LQR={}),
    "spherical_4dof_regularized": dict(
    HamiltonianBangBang=dict(u_max=[0.5, 6.0, 0.5, 3.0], b=1.0), MomentumPD=dict(kp=_KP4, kv=10.0),
    SlidingMode=dict(k=1.0, ks=50.0), ComputedTorque=dict(kp=25.0, kd=10.0),
    IntegralSlidingMode=_ISMC, PDGravity=dict(kp=_KP4, kd=[5.02, 17.5, 0.424, 3.60]), LQR={})}
#: the metrics of :func:`motordyn.metrics.summary` kept per cell
METRICS = ("rms_error", "settling_time", "chattering", "control_effort", "final_error",
           "steady_state_error", "max_error", "overshoot", "iae", "max_abs_u")
#: final error norm (rad) above which a run counts as failed (1°)
FAIL_ERROR = 1 * DEG
QUICK_SEEDS, QUICK_T_FINAL = 8, 1.0
#: claim 3 holds if ISMC's steady-state error under ``matched`` is <= this x CT's
REJECT_FRACTION = 0.1
_COLS = ("rms_error", "settling_time", "chattering", "control_effort")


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
    x = np.sort(np.asarray(x, dtype=float))
    if not x.size:
        return math.nan
    pos = p / 100 * (x.size - 1)
    lo, hi = x[math.floor(pos)], x[math.ceil(pos)]
    return math.inf if hi == math.inf else float(lo + (hi - lo) * (pos - math.floor(pos)))


def run_cell(robot, controller, scenario, seeds=50, t_final=5.0, dt=1e-3, seed=0):
    """Simulate one cell: ``seeds`` perturbed initial states in one batched call.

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

    Returns
    -------
    dict
        The cell's arguments, ``diverged``/``unsettled``/``failed`` counts,
        ``<metric>_median`` and ``<metric>_p90`` for each of :data:`METRICS`, ``wall_s``.
    """
    from . import controllers as ctl
    from . import experiments

    start = time.perf_counter()
    preset, amp = ROBOTS[robot]
    exp = experiments.get(preset, backend="ga").with_settings(
        controller=getattr(ctl, controller),
        gains={k: np.asarray(v, dtype=float) if isinstance(v, list) else v
               for k, v in GAINS[robot][controller].items()})
    q0 = exp.q0 + np.random.default_rng(seed).uniform(-amp, amp, (seeds, exp.n))
    sat = np.maximum(SAT_FACTOR * np.abs(exp.model.gravity(exp.reference(0.0)[0])), SAT_FLOOR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                          # divergence is counted below
        traj = exp.run(q0=q0, v0=np.zeros_like(q0), t_final=t_final, dt=dt, seed=seed,
                       progress=False, disturbance="matched" if scenario == "matched" else "none",
                       mass_scale=float(scenario[5:]) if scenario.startswith("mass_") else 1.0,
                       noise=NOISE_STD if scenario == "noise" else 0.0,
                       saturation=sat if scenario == "saturation" else None)
    summ = experiments.summary(traj)
    div = np.asarray(traj.diverged, dtype=bool)
    vals = {m: np.where(div, np.inf, np.asarray(summ[m], dtype=float).reshape(-1)) for m in METRICS}
    unsettled = ~div & ~np.isfinite(vals["settling_time"])
    failed = div | unsettled | ~(vals["final_error"] <= FAIL_ERROR)
    row = dict(robot=robot, controller=controller, scenario=scenario, seeds=seeds, t_final=t_final,
               dt=dt, diverged=int(div.sum()), unsettled=int(unsettled.sum()), failed=int(failed.sum()))
    for m, v in vals.items():
        row[f"{m}_median"], row[f"{m}_p90"] = _pct(v, 50), _pct(v, 90)
    row["wall_s"] = round(time.perf_counter() - start, 3)
    return row


def run(robots=None, controllers=None, scenarios=None, *, seeds=50, t_final=None, dt=1e-3,
        seed=0, quick=False, executor=None, progress=None):
    """Run a sweep, one task per cell.

    Parameters
    ----------
    robots, controllers, scenarios, seeds, dt, seed
        See :func:`cells` and :func:`run_cell`.
    t_final : float, optional
        Duration (s); default 5 s, or :data:`QUICK_T_FINAL` in quick mode.
    quick : bool
        At most :data:`QUICK_SEEDS` seeds and 1 s (``motordyn reproduce --quick``, CI).
    executor : concurrent.futures.Executor, "serial" or None
        Any executor with ``submit`` (e.g. Dask's or Ray's); ``None``: a spawn-context
        ``ProcessPoolExecutor(os.cpu_count())`` made and shut down here (a fork after numba's
        OpenMP layer started is unsafe; call from under ``if __name__ == "__main__"``);
        ``"serial"``: an in-process loop.
    progress : bool, optional
        tqdm bar over cells (default: when stderr is a terminal).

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
        if executor == "serial":
            results = (run_cell(**kw) for kw in todo)
        else:
            results = (f.result() for f in [executor.submit(run_cell, **kw) for kw in todo])
        if sys.stderr.isatty() if progress is None else progress:
            from tqdm import tqdm
            results = tqdm(results, total=len(todo), desc="sweep", unit="cell")
        return list(results)
    finally:
        if own is not None:
            own.shutdown(cancel_futures=True)


def _fmt(x):
    x = float(x)
    return "∞" if x == math.inf else "—" if math.isnan(x) else f"{x:.3g}"


def format_table(rows):
    """Markdown table: median / p90 of RMS error, settling time, chattering and effort.

    Parameters
    ----------
    rows : list of dict
        From :func:`run` or :func:`read_csv`.

    Returns
    -------
    str
    """
    out = ["| robot | controller | scenario | RMS error (rad) | settling (s) | chattering (N·m/s) "
           "| effort (N²·m²·s) | diverged | failed |", "|" + "---|" * 9]
    for r in rows:
        cols = [f"{_fmt(r[m + '_median'])} / {_fmt(r[m + '_p90'])}" for m in _COLS]
        n = int(r["seeds"])
        out.append(f"| {r['robot']} | {r['controller']} | {r['scenario']} | {' | '.join(cols)} "
                   f"| {int(r['diverged'])}/{n} | {int(r['failed'])}/{n} |")
    return "\n".join(out)


def write_csv(rows, path):
    """Write the rows as CSV (header from the first row's keys; ``inf`` written as ``inf``).

    Parameters
    ----------
    rows : list of dict
    path : str or Path
    """
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def read_csv(path):
    """The rows of a :func:`write_csv` file, numbers parsed back to int or float.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of dict
    """
    def parse(v):
        for typ in (int, float):
            try:
                return typ(v)
            except ValueError:
                pass
        return v
    with open(path, newline="") as f:
        return [{k: parse(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _ratio(a, b):
    return a / b if math.isfinite(a) and math.isfinite(b) and b > 0 else (1.0 if a == b == 0 else math.inf)


def _rise(a, b):
    return a - b if math.isfinite(a) and math.isfinite(b) else math.inf


def _status(n_ok, n):
    return "n/a" if not n else "holds" if n_ok == n else "fails" if not n_ok else "partly"


def verdict(rows):
    """Judge the article's three claims from the numbers, per robot.

    1. *Sliding modes are more robust than PD and Bang-Bang*: a pair (SlidingMode or ISMC vs
       MomentumPD or Bang-Bang) is won if the sliding-mode law's worst rise (over
       ``matched``, ``mass_*``, ``noise``) of the median steady-state error over nominal is
       smaller and the perturbations add no more diverged runs.  holds: every pair; fails:
       none; else partly.  (The worst ratio of median RMS error, dominated by the common
       transient, and the nominal failures are reported alongside.)
    2. *Super-twisting diminishes chattering*: ISMC's median chattering is below SlidingMode's
       and Bang-Bang's.  holds: in every scenario, for both; fails: below neither in
       ``nominal``; else partly.  CT (the same law without ``u1``) is reported for scale.
    3. *Matched perturbations are rejected*: ISMC's median steady-state error (mean ``‖e‖``
       over the last 10 %) under ``matched`` is <= :data:`REJECT_FRACTION` x CT's, with no
       more failed runs than nominal: holds; below CT's: partly; else fails.

    Parameters
    ----------
    rows : list of dict
        Rows with ``robot, controller, scenario, failed`` and ``<metric>_median``.

    Returns
    -------
    list of dict
        ``claim`` (1-3), ``robot``, ``status`` ("holds", "partly", "fails", "n/a"), ``text``.
    """
    idx = {(r["robot"], r["controller"], r["scenario"]): r for r in rows}
    out, ismc, ct, n = [], "IntegralSlidingMode", "ComputedTorque", "nominal"
    for rb in dict.fromkeys(r["robot"] for r in rows):
        def get(c, s, m, rb=rb):
            return float(idx[rb, c, s][m]) if (rb, c, s) in idx else math.nan

        def worst(c):                # (Δ steady-state error, RMS ratio, Δ diverged) over _PERTURBED
            ps = [s for s in _PERTURBED if (rb, c, s) in idx]
            if (rb, c, n) not in idx or not ps:
                return None
            return tuple(max(f(c, s) for s in ps) for f in (
                lambda c, s: _rise(get(c, s, "steady_state_error_median"), get(c, n, "steady_state_error_median")),
                lambda c, s: _ratio(get(c, s, "rms_error_median"), get(c, n, "rms_error_median")),
                lambda c, s: get(c, s, "diverged") - get(c, n, "diverged")))
        w = {c: worst(c) for c in CONTROLLERS}
        pairs = [(a, b) for a in ("SlidingMode", ismc) for b in ("MomentumPD", "HamiltonianBangBang")
                 if w[a] and w[b]]
        wins = [(a, b) for a, b in pairs if w[a][0] < w[b][0] and w[a][2] <= w[b][2]]
        out.append(dict(claim=1, robot=rb, status=_status(len(wins), len(pairs)), text=(
            f"a sliding-mode law wins {len(wins)}/{len(pairs)} pairs"
            + (f" ({', '.join(f'{a} over {b}' for a, b in wins)})" if wins else "")
            + ". Worst over the perturbations: rise of the median steady-state error (Δss), ratio "
            "of the median RMS error, extra diverged runs; and failed runs in nominal: "
            + "; ".join(f"{c} Δss {_fmt(w[c][0])} rad, RMS x{_fmt(w[c][1])}, {w[c][2]:+g} diverged, "
                        f"{get(c, n, 'failed'):g}/{get(c, n, 'seeds'):g} failed" for c in CONTROLLERS if w[c]))))

        sc = [s for s in SCENARIOS if (rb, ismc, s) in idx]
        chat = {(c, s): get(c, s, "chattering_median") for c in CONTROLLERS for s in SCENARIOS}
        below = {c: [s for s in sc if chat[ismc, s] < chat[c, s]]
                 for c in ("SlidingMode", "HamiltonianBangBang") if (rb, c, n) in idx}
        ok = sum(len(v) == len(sc) for v in below.values()) if any(n in v for v in below.values()) else 0
        out.append(dict(claim=2, robot=rb, status=_status(ok, len(below) * (n in sc)), text=(
            f"median chattering in nominal (N·m/s): ISMC {_fmt(chat[ismc, n])}, "
            + ", ".join(f"{c} {_fmt(chat[c, n])}" for c in ("SlidingMode", "HamiltonianBangBang", ct))
            + f" (ISMC/CT x{_fmt(_ratio(chat[ismc, n], chat[ct, n]))}, ISMC/Bang-Bang "
            f"x{_fmt(_ratio(chat[ismc, n], chat['HamiltonianBangBang', n]))})"
            + "".join(f"; ISMC below {c} in {len(v)}/{len(sc)} scenarios" for c, v in below.items()))))

        e = {(c, s): get(c, s, "steady_state_error_median") for c in (ismc, ct) for s in (n, "matched")}
        extra = get(ismc, "matched", "failed") - get(ismc, n, "failed")
        a, b = e[ismc, "matched"], e[ct, "matched"]
        st = ("n/a" if math.isnan(a) or math.isnan(b) else "holds" if a <= REJECT_FRACTION * b
              and extra <= 0 else "partly" if a < b else "fails")
        out.append(dict(claim=3, robot=rb, status=st, text=(
            f"median steady-state error (rad): ISMC {_fmt(a)} matched vs {_fmt(e[ismc, n])} nominal; "
            f"CT alone {_fmt(b)} matched vs {_fmt(e[ct, n])} nominal (ISMC/CT x{_fmt(_ratio(a, b))}); "
            f"ISMC's RMS error matched/nominal x"
            f"{_fmt(_ratio(get(ismc, 'matched', 'rms_error_median'), get(ismc, n, 'rms_error_median')))}, "
            f"{extra:+g} failed runs")))
    return out


_CLAIMS = {1: "sliding modes more robust than PD and Bang-Bang",
           2: "super-twisting diminishes chattering", 3: "matched perturbations rejected"}


def format_verdict(items):
    """The verdict as markdown bullets.

    Parameters
    ----------
    items : list of dict
        From :func:`verdict`.

    Returns
    -------
    str
    """
    return "\n".join(f"- **Claim {v['claim']} ({_CLAIMS[v['claim']]}), {v['robot']}: "
                     f"{v['status'].upper()}.** {v['text']}" for v in items)


def format_diverged(rows):
    """Markdown bullets of the cells with diverged runs, or a line saying there were none.

    Parameters
    ----------
    rows : list of dict

    Returns
    -------
    str
    """
    bad = [f"- {r['robot']} / {r['controller']} / {r['scenario']}: {int(r['diverged'])}/"
           f"{int(r['seeds'])} runs diverged" for r in rows if r["diverged"]]
    return "\n".join(bad) if bad else "No run diverged."


def plot(rows, path):
    """Grouped bars (log scale) of the median RMS error and chattering, per robot.

    Parameters
    ----------
    rows : list of dict
    path : str or Path
        Image file, e.g. ``.png``.  Infinite medians (most runs diverged) are marked ∞.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = list(dict.fromkeys(r["robot"] for r in rows))
    ctrls = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    scens = [s for s in SCENARIOS if any(r["scenario"] == s for r in rows)]
    idx = {(r["robot"], r["controller"], r["scenario"]): r for r in rows}
    fig, axes = plt.subplots(2, len(robots), figsize=(7 * len(robots), 7), squeeze=False)
    width = 0.8 / len(scens)
    for j, rb in enumerate(robots):
        for i, (m, label) in enumerate((("rms_error", "RMS error (rad)"), ("chattering", "chattering (N·m/s)"))):
            ax = axes[i, j]
            for k, s in enumerate(scens):
                y = [float(idx[rb, c, s][m + "_median"]) if (rb, c, s) in idx else np.nan for c in ctrls]
                x = np.arange(len(ctrls)) + (k - (len(scens) - 1) / 2) * width
                ax.bar(x, [v if math.isfinite(v) and v > 0 else np.nan for v in y], width, label=s)
                for xi in x[np.isinf(y)]:
                    ax.annotate("∞", (xi, 0.02), xycoords=("data", "axes fraction"), ha="center", fontsize=7)
            ax.set_yscale("log")
            ax.set_ylabel(label)
            ax.set_xticks(range(len(ctrls)), [c.replace("Hamiltonian", "").replace(
                "IntegralSlidingMode", "ISMC") for c in ctrls], rotation=30, fontsize=8)
            ax.set_title(f"{rb}: median {label.split(' (')[0]}", fontsize=10)
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def timing_note(wall, rows, workers):
    """The run-time line of a report: wall time, workers, machine and the cells' own times.

    Parameters
    ----------
    wall : float
        Wall-clock time of the sweep (s).
    rows : list of dict
        From :func:`run` (each has ``wall_s``).
    workers : int or None
        Worker processes; ``None`` for an executor of unknown size.

    Returns
    -------
    str
    """
    on = "an external executor" if workers is None else f"{workers} worker(s)"
    return (f"Wall time {wall:.0f} s on {on} ({os.cpu_count()} cores, "
            f"{platform.processor() or platform.machine()}); "
            f"sum of the cells' own times {sum(r['wall_s'] for r in rows):.0f} s.")


def write_outputs(rows, out_dir, stem="benchmark_controllers", note=""):
    """Write ``<stem>.md`` (settings, table, verdict, divergences), ``.csv`` and ``.png``.

    Parameters
    ----------
    rows : list of dict
    out_dir : str or Path
        Created if missing.
    stem : str
    note : str
        Markdown added after the settings (e.g. the wall time).

    Returns
    -------
    dict of str -> Path
        ``md``, ``csv``, ``png``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / f"{stem}.{k}" for k in ("md", "csv", "png")}
    write_csv(rows, paths["csv"])
    r0 = rows[0]
    gains = "\n".join(f"- {rb}: " + "; ".join(f"{c} {g or 'defaults'}" for c, g in cs.items())
                      for rb, cs in GAINS.items())
    head = (f"# Controller benchmark\n\n{int(r0['seeds'])} seeded initial states per cell, "
            f"t_final = {r0['t_final']:g} s, dt = {r0['dt'] * 1e3:g} ms (explicit Euler, GA plant "
            f"and model). Entries: median / 90th percentile over the seeds; a diverged run "
            f"counts as ∞; failed = diverged, outside the 2 % band at the end, or final error "
            f"> {FAIL_ERROR / DEG:g}°. Robots, scenarios and verdict rules: `motordyn.sweep`."
            f"\n\nGains:\n\n{gains}\n\n{note}")
    if r0["t_final"] <= 2.0:
        head += ("\n\n**Short run** (quick mode): too short to settle, and the matched step acts "
                 "from 1 s; the verdict below is a smoke test, not a result.")
    paths["md"].write_text(f"{head}\n\n{format_table(rows)}\n\n## Verdict\n\n"
                           f"{format_verdict(verdict(rows))}\n\n## Divergences\n\n"
                           f"{format_diverged(rows)}\n", encoding="utf-8")
    plot(rows, paths["png"])
    return paths

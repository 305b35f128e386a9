"""A collision on ur5, detected and estimated by the momentum observer, GA vs Pinocchio.

ur5 tracks a smooth joint trajectory under computed torque (``motordyn.control.controllers.
ComputedTorque``, ``K_p = 100``, ``K_d = 20``).  At ``t = 0.5 s`` it hits something: an
external torque pulse ``τ_ext`` (:data:`PULSE`, 100 ms, on the shoulder-lift and elbow joints)
that the controller does not know about, its edges smoothed over 2 ms (a raised cosine).  The plant is integrated by RK4 in joint coordinates
at 1 ms (``q̈`` from forward dynamics), the torque held over each step.  The momentum
observer (``motordyn.control.MomentumObserver``, ``K = 50 /s``, trapezoid scheme) reads only
the measured ``q, q̇`` and the commanded ``τ``; its residual ``r`` estimates ``τ_ext`` with a
20 ms time constant.  A collision is declared at the first sample where some
``|r_i| > threshold`` (:data:`THRESHOLD`).  The observer should follow the first-order lag
``ṙ = K (τ_ext − r)`` of the pulse (:func:`first_order`, computed on a 50× finer grid); the
script reports how closely it does.  The same run without the pulse gives the
residual's floor (the integration error, which the threshold must clear).

Each run is done twice: the plant, the controller's model and the observer from the GA
backend, then all three from Pinocchio.

    PYTHONPATH=src python comparisons/collision_observer.py --out docs/results [--quick]

writes ``collision_observer.png`` (GA solid, Pinocchio dashed) and ``collision_observer.json``
and prints one line per backend.  ``--quick`` runs 1 s instead of 2 s (the pulse is inside
both).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import motordyn
from motordyn.control import MomentumObserver
from motordyn.control.controllers import ComputedTorque
from motordyn.control.references import Sinusoid
from motordyn.control.simulate import simulate

NAME = "collision_observer"
ROBOT = "ur5"
BACKENDS = ("ga", "pinocchio")
#: the collision: an external torque (N·m) on ur5's six joints, from T_HIT for DURATION seconds,
#: each edge a raised cosine of RAMP seconds
PULSE = np.array([0.0, -12.0, 6.0, 0.0, 0.0, 0.0])
T_HIT, DURATION, RAMP = 0.5, 0.1, 2e-3
#: observer gain (1/s) and detection threshold on any |r_i| (N·m)
GAIN, THRESHOLD = 50.0, 0.5
DT, T_FULL, T_QUICK = 1e-3, 2.0, 1.0
#: the tracked trajectory: q_d(t) = c + A sin(ω t + φ), per joint (rad, rad/s)
CENTER = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
AMPLITUDE = np.array([0.4, 0.3, 0.3, 0.3, 0.3, 0.3])
OMEGA = np.array([2.0, 2.5, 3.0, 2.0, 2.5, 3.0])


def pulse_shape(t):
    """The pulse's profile in [0, 1]: up over ``[T_HIT, T_HIT + RAMP]``, down from ``T_HIT + DURATION``."""
    t = np.asarray(t, dtype=float)
    up, down = (np.clip((t - t0) / RAMP, 0.0, 1.0) for t0 in (T_HIT, T_HIT + DURATION))
    return 0.5 * (np.cos(np.pi * down) - np.cos(np.pi * up))


def collision(t, q, v):
    """The pulse as a disturbance ``d(t, q, v)``: ``τ_ext(t)``, shape of ``v``."""
    return np.broadcast_to(pulse_shape(t) * PULSE, np.shape(v)).copy()


def first_order(t, refine=50):
    """The first-order lag ``ṙ = K (τ_ext − r)``, ``r(0) = 0``, of the pulse at the times ``t``.

    Integrated exactly for an input held at its midpoint value over steps of ``DT/refine``
    (second order in that step); ``t`` must be multiples of ``DT``.
    """
    h = DT / refine
    n = int(round(t[-1] / h))
    a = np.exp(-GAIN * h)
    u = pulse_shape((np.arange(n) + 0.5) * h)
    y = np.zeros(n + 1)
    for k in range(n):
        y[k + 1] = a * y[k] + (1 - a) * u[k]
    return y[np.rint(np.asarray(t) / h).astype(int)][:, None] * PULSE


def run(backend, t_final=T_FULL, hit=True):
    """One closed-loop run and its residual.

    Parameters
    ----------
    backend : str
        The plant's, the controller's and the observer's backend.
    t_final : float
        Duration (s).
    hit : bool
        Apply the pulse (otherwise the nominal run).

    Returns
    -------
    dict
        ``t`` (T,), ``q``, ``tau``, ``r``, ``tau_ext`` (T, 6) and ``e`` (T, 6), the tracking error.
    """
    dyn = motordyn.load(ROBOT, backend=backend)
    ref = Sinusoid(CENTER, AMPLITUDE, OMEGA, np.zeros(6))
    q0, v0, _ = ref(0.0)
    d = collision if hit else None
    tr = simulate(dyn, ComputedTorque(dyn, ref, kp=100.0, kd=20.0), q0, v0, t_final=t_final, dt=DT,
                  integrator="rk4", coords="joint", disturbance=d, progress=False)
    r = MomentumObserver(dyn, GAIN, DT, scheme="trapezoid").run(tr.q, tr.v, tr.tau)[:, 0]
    ext = collision(tr.t[:, None], None, r) if hit else np.zeros_like(r)
    return dict(t=tr.t, q=tr.q[:, 0], tau=tr.tau[:, 0], r=r, tau_ext=ext, e=tr.error[:, 0])


def measures(hit, nominal):
    """Detection and estimation of one backend's pair of runs (with and without the pulse).

    Returns
    -------
    dict
        ``floor``: max ``|r|`` of the nominal run (N·m); ``false_alarm``: whether some ``|r_i|``
        crossed the threshold before the hit; ``detected_at`` (s) and ``delay`` (s, from
        ``T_HIT``); ``lag_delay``: the same crossing for the first-order lag of the pulse
        (:func:`first_order`), what a perfect observer would give; ``response_error``: max
        ``|r − lag|`` over the run (N·m); ``estimate_error_end``: max ``|r − τ_ext|`` when the pulse
        starts to fall (N·m); ``decay_after``: max ``|r|`` from 0.2 s after the pulse;
        ``max_tracking_error`` with and without the pulse (rad).
    """
    t, r = hit["t"], hit["r"]
    lag = first_order(t)
    crossed = [np.abs(x).max(axis=1) > THRESHOLD for x in (r, lag)]
    first = [int(np.argmax(c)) if c.any() else None for c in crossed]
    end = int(np.flatnonzero(t <= T_HIT + DURATION)[-1])
    after = t >= T_HIT + DURATION + RAMP + 0.2
    return {"floor": float(np.abs(nominal["r"]).max()),
            "false_alarm": bool(crossed[0][t < T_HIT].any()),
            "detected_at": None if first[0] is None else float(t[first[0]]),
            "delay": None if first[0] is None else float(t[first[0]] - T_HIT),
            "lag_delay": None if first[1] is None else float(t[first[1]] - T_HIT),
            "response_error": float(np.abs(r - lag).max()),
            "estimate_error_end": float(np.abs(r[end] - PULSE).max()),
            "decay_after": float(np.abs(r[after]).max()) if after.any() else None,
            "max_tracking_error": float(np.abs(hit["e"]).max()),
            "max_tracking_error_nominal": float(np.abs(nominal["e"]).max())}


def plot(runs, out):
    """The figure: residual vs τ_ext, the onset, the tracking error, the nominal floor."""
    from motordyn.app import plots as plotting

    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 7.2), layout="constrained")
    axs = fig.subplots(2, 2)
    t = {b: runs[b]["hit"]["t"] for b in BACKENDS}
    joints = [f"joint {j + 1}" for j in range(6)]
    ax = axs[0, 0]
    plotting.overlay(ax, t, {b: runs[b]["hit"]["r"] for b in BACKENDS}, [f"r{j + 1}" for j in range(6)],
                     "residual r", "N·m", "(a) residual r and the external torque τ_ext (dotted)")
    for j in np.flatnonzero(PULSE):
        ax.plot(t["ga"], runs["ga"]["hit"]["tau_ext"][:, j], ":", color=f"C{j}", lw=1.2)
    ax = axs[0, 1]
    zoom = {b: (t[b] >= T_HIT - 0.01) & (t[b] < T_HIT + 0.06) for b in BACKENDS}
    plotting.overlay(ax, {b: 1e3 * (t[b][zoom[b]] - T_HIT) for b in BACKENDS},
                     {b: runs[b]["hit"]["r"][zoom[b]][:, [1, 2]] for b in BACKENDS}, ["r2", "r3"],
                     "residual r", "N·m", "(b) the onset, and the first-order lag of τ_ext (dotted)")
    ax.set_xlabel(ax.get_xlabel().replace("t (s)", "t − t_hit (ms)"))
    tz = runs["ga"]["hit"]["t"][zoom["ga"]]
    lag = first_order(tz)
    for j in (1, 2):
        ax.plot(1e3 * (tz - T_HIT), lag[:, j], color="k", lw=0.8, ls=":")
    ax.plot([], [], "k:", lw=0.8, label="lag ṙ = K (τ_ext − r)")
    for sign in (1, -1):
        ax.axhline(sign * THRESHOLD, color="r", lw=0.8, ls="-.")
    delay = runs["ga"]["measures"]["delay"]
    if delay is not None:
        ax.axvline(1e3 * delay, color="r", lw=0.8, label=f"detected: +{1e3 * delay:.0f} ms (±{THRESHOLD} N·m)")
    ax.legend(fontsize=7, framealpha=0.7)
    plotting.overlay(axs[1, 0], t, {b: np.degrees(runs[b]["hit"]["e"]) for b in BACKENDS}, joints,
                     "tracking error q_d − q", "deg", "(c) the collision's effect on tracking")
    ax = axs[1, 1]
    for b in BACKENDS:
        nom = runs[b]["nominal"]
        ax.semilogy(nom["t"][1:], np.abs(nom["r"][1:]).max(axis=1), ls=plotting.STYLES[b]["ls"],
                    color="C0", label=f"max |r_i|, {plotting.STYLES[b]['label']}")
    ax.axhline(THRESHOLD, color="r", lw=0.8, ls="-.", label="threshold")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("N·m")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("(d) no collision: the residual's floor (RK4, 1 ms)", fontsize=9)
    fig.suptitle(f"Momentum observer: a {1e3 * DURATION:.0f} ms torque pulse on {ROBOT} "
                 f"(K = {GAIN:g}/s, computed torque tracking), GA solid, Pinocchio dashed", fontsize=10)
    return plotting.save(fig, out, NAME)


def main(argv=None):
    """Run both backends, write the figure and the JSON, print one line per backend."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("comparisons/out"), help="output directory")
    ap.add_argument("--quick", action="store_true", help=f"t_final = {T_QUICK} s (smoke test)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t_final = T_QUICK if args.quick else T_FULL
    runs = {}
    for b in BACKENDS:
        hit, nominal = run(b, t_final), run(b, t_final, hit=False)
        runs[b] = dict(hit=hit, nominal=nominal, measures=measures(hit, nominal))
    ga, pin = (runs[b]["hit"] for b in BACKENDS)
    out = {"name": NAME, "robot": ROBOT, "t_final": t_final, "dt": DT, "gain": GAIN, "threshold": THRESHOLD,
           "pulse": PULSE.tolist(), "t_hit": T_HIT, "duration": DURATION,
           "backends": {b: runs[b]["measures"] for b in BACKENDS},
           "max_abs_diff_r": float(np.abs(ga["r"] - pin["r"]).max()),
           "max_abs_diff_q": float(np.abs(ga["q"] - pin["q"]).max())}
    plot(runs, args.out)
    (args.out / f"{NAME}.json").write_text(json.dumps(out, indent=2) + "\n")
    for b, m in out["backends"].items():
        print(f"{NAME} {b:9s} detected {1e3 * m['delay']:.1f} ms after the hit (threshold {THRESHOLD} N·m), "
              f"floor {m['floor']:.2e} N·m, |r − τ_ext| at the pulse's end {m['estimate_error_end']:.3f} N·m")
    print(f"{NAME} max |r_GA − r_Pinocchio| = {out['max_abs_diff_r']:.2e} N·m")
    return out


if __name__ == "__main__":
    main()

"""Shared helpers of the article-figure scripts ``comparisons/fig*.py`` (Figs. 3-9).

A script runs one :mod:`motordyn.app.presets` preset on both backends (:func:`run_cli`),
draws the article's panels (:func:`figure`, :func:`overlay`, :func:`draw_motion`; solid: GA,
dashed: Pinocchio) and writes ``<name>.png`` (:func:`save`) and ``<name>.json``
(:func:`report`).  Cartesian positions use each backend's own
:meth:`~motordyn.Dynamics.body_placements` (:func:`com_positions`), so they are exact.
Figures are :class:`matplotlib.figure.Figure` objects rendered by Agg: importing this
module leaves pyplot's backend alone.
"""

from __future__ import annotations

import argparse
import json
import re
import textwrap
from pathlib import Path

import numpy as np
from matplotlib import cm, colormaps, colors
from matplotlib.figure import Figure

from motordyn.app import presets as experiments
from motordyn.control import metrics

__all__ = ["STYLES", "QUICK_T", "QUICK_NOTE", "quick_mode", "is_quick", "run_cli", "report", "figure", "assumptions_box", "overlay",
           "absolute_angles_2dof", "com_positions", "mass_positions", "stick_figures",
           "end_mass_paths", "draw_motion", "save", "run_figure", "backend_difference", "COINCIDE"]

#: line style and legend label of each backend
STYLES = {"ga": dict(ls="-", label="GA (motordyn)"), "pinocchio": dict(ls="--", label="Pinocchio")}
#: duration of a ``--quick`` run (s)
QUICK_T = 1.0
#: :func:`overlay` says the backends coincide when their largest difference is below this
#: fraction of the panel's range (a line width is about 0.3 % of it)
COINCIDE = 1e-3
_NOTE_BOX = dict(boxstyle="round", fc="white", ec="0.8", alpha=0.85)


def run_cli(name, argv=None, description=""):
    """Parse ``--out DIR [--quick]`` (creating ``DIR``) and run preset ``name`` on both backends.

    Parameters
    ----------
    name : str
        One of :data:`motordyn.app.presets.NAMES`; run with the GA and with the Pinocchio
        backend (plant and model), seed 0, to :data:`QUICK_T` with ``--quick``.
    argv : list of str, optional
        Default ``sys.argv[1:]``.
    description : str
        For ``--help``.

    Returns
    -------
    args : argparse.Namespace
        ``out`` (Path) and ``quick`` (bool).
    exps, trajs : dict of str → Experiment, dict of str → Trajectory
        Keyed ``"ga"``, ``"pinocchio"``.
    """
    ap = argparse.ArgumentParser(description=description,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("comparisons/out"), help="output directory")
    ap.add_argument("--quick", action="store_true", help=f"t_final = {QUICK_T} s (smoke test)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    exps = {b: experiments.get(name, backend=b) for b in experiments.BACKENDS}
    if args.quick:
        exps = {b: quick_mode(e) for b, e in exps.items()}
    return args, exps, {b: e.run(seed=0, progress=False) for b, e in exps.items()}


#: the first assumption of a quick run's experiment (:func:`quick_mode`), which its figure's title repeats
QUICK_NOTE = "QUICK MODE (a smoke test, not a result)"


def quick_mode(exp, t_final=QUICK_T):
    """``exp`` cut to ``t_final``, its assumptions saying so, as the figures of a quick run show it.

    Parameters
    ----------
    exp : Experiment
    t_final : float
        Duration of the quick run (s).

    Returns
    -------
    Experiment
        With ``t_final`` and assumptions that state the duration actually run: a first line
        :data:`QUICK_NOTE`, and the preset's ``t_final = … s`` replaced.
    """
    full = exp.t_final
    lines = [re.sub(r"t_final = [0-9.]+ s", f"t_final = {t_final:g} s (quick mode; the preset runs {full:g} s)", a)
             for a in exp.assumptions]
    head = f"{QUICK_NOTE}: this run stops at t_final = {t_final:g} s; the preset runs {full:g} s."
    return exp.with_settings(t_final=float(t_final), assumptions=(head, *lines))


def is_quick(exp):
    """Whether ``exp`` is a quick run's (:func:`quick_mode`).

    Parameters
    ----------
    exp : Experiment

    Returns
    -------
    bool
    """
    return bool(exp.assumptions) and exp.assumptions[0].startswith(QUICK_NOTE)


def report(out_dir, name, exps, trajs):
    """Write ``<name>.json`` and print one line per backend (final error, chattering).

    Parameters
    ----------
    out_dir, name : str or Path, str
    exps, trajs : dict
        From :func:`run_cli`.

    Returns
    -------
    dict
        The JSON: ``backends`` (:func:`motordyn.app.presets.summary` of each), the largest
        ``|GA - Pinocchio|`` of ``q`` (``max_abs_diff_q``, rad) and of ``τ``
        (``max_abs_diff_tau``, N·m) over the run, ``assumptions``, and the law's own sensitivity
        to rounding, ``max_abs_diff_q_ulp``: the largest ``|q|`` difference between the GA run
        and the GA run again from ``q0`` moved up by one ulp of ``max(|q0|, 1 rad)``.  Where that is
        far above rounding, the closed loop amplifies rounding (a switching term such as
        ``sign(s)`` or ``|s|^½ sign(s)`` at ``s = 0``), and a GA - Pinocchio gap of its order is
        that amplification, not a disagreement of the dynamics.
    """
    ga, pin = trajs["ga"], trajs["pinocchio"]
    k = min(len(ga.t), len(pin.t))
    q0 = np.asarray(exps["ga"].q0, dtype=float)
    q0 = q0 + np.spacing(np.maximum(np.abs(q0), 1.0))                  # one ulp of max(|q0|, 1 rad)
    again = exps["ga"].run(t_final=float(ga.t[-1]), q0=q0, seed=0, progress=False)
    j = min(len(ga.t), len(again.t))
    out = {"name": name, "article": exps["ga"].article, "t_final": float(ga.t[k - 1]),
           "backends": {b: experiments.summary(tr) for b, tr in trajs.items()},
           "max_abs_diff_q": float(np.nanmax(np.abs(ga.q[:k] - pin.q[:k]))),
           "max_abs_diff_tau": float(np.nanmax(np.abs(ga.tau[:k] - pin.tau[:k]))),
           "max_abs_diff_q_ulp": float(np.nanmax(np.abs(ga.q[:j] - again.q[:j]))),
           "assumptions": list(exps["ga"].assumptions)}
    for b, s in out["backends"].items():
        print(f"{name:19s} {b:9s} final_error = {s['final_error']:.3e} rad   chattering = "
              f"{s['chattering']:.3e} N·m/s   (t_final = {out['t_final']:g} s)")
    print(f"{name:19s} max |q_GA - q_Pinocchio| = {out['max_abs_diff_q']:.3e} rad; GA from q0 moved by one ulp: "
          f"{out['max_abs_diff_q_ulp']:.3e} rad")
    path = Path(out_dir) / f"{name}.json"
    path.write_text(json.dumps(metrics.to_json_safe(out), indent=2, allow_nan=False) + "\n")
    return out


def assumptions_box(ax, lines, width):
    """Write ``lines`` (the values the article leaves open) as a wrapped list into ``ax``.

    Parameters
    ----------
    ax : matplotlib Axes
        Its frame is hidden.
    lines : sequence of str
    width : int
        Characters per line.
    """
    ax.axis("off")
    text = "\n".join(textwrap.fill(s, width, initial_indent="• ", subsequent_indent="   ")
                     for s in lines)
    return ax.text(0, 1, "Assumptions (left open by the article):\n" + text, va="top",
                   transform=ax.transAxes, fontsize=7.5,
                   bbox=dict(boxstyle="round", fc="#f6f6f0", ec="0.7"))


def run_figure(exp, traj, path):
    """Joint angles with their reference, and torques, of one run (``motordyn simulate --plot``).

    The title says what is plotted: joint angles ``q`` (for the 2-DOF presets,
    ``q2 = θ2 - θ1`` is relative to link 1, so the article's absolute target shows as
    its joint value), and the preset's assumptions are printed below.

    Parameters
    ----------
    exp : Experiment
    traj : Trajectory
        Its first run is drawn.
    path : str or Path
        PNG written with the Agg canvas.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    chars = 9 * 17 - 3
    text_h = 0.25 + 0.14 * (1 + sum(len(textwrap.wrap(s, chars)) for s in exp.assumptions))
    fig = Figure(figsize=(9, 6.5 + text_h), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(3, 1, height_ratios=[3.1, 3.1, text_h])
    ax1 = fig.add_subplot(gs[0])
    ax2 = fig.add_subplot(gs[1], sharex=ax1)
    for j, name in enumerate(exp.plant.joint_names):
        line, = ax1.plot(traj.t, np.degrees(traj.q[:, 0, j]), label=name)
        ax1.plot(traj.t, np.degrees(traj.q_ref[:, 0, j]), "--", color=line.get_color(),
                 label=f"{name} reference q_d")
        ax2.plot(traj.t, traj.tau[:, 0, j], lw=0.8, label=f"τ {name}")
    what = ("joint angles q = (θ1, θ2 − θ1), link 2 relative to link 1, so the target reads q_d = ("
            + ", ".join(f"{x:.3g}°" for x in np.degrees(traj.q_ref[-1, 0])) + ")"
            if exp.robot == "planar_2dof" else "joint angles q and their reference q_d")
    fig.suptitle(textwrap.fill(f"{exp.article}: {exp.description}", 110) + f"\nplotted: {what}; "
                 f"plant {exp.backend}, model {exp.model_backend}", fontsize=9)
    ax1.set_ylabel("joint angle q (deg)")
    ax2.set(xlabel="time (s)", ylabel="joint torque (N·m)")
    for ax in (ax1, ax2):
        ax.legend(fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
    assumptions_box(fig.add_subplot(gs[2]), exp.assumptions, chars)
    fig.savefig(path, dpi=120)


def figure(exp, nrows, ncols, panel=(4.2, 2.7)):
    """A figure titled by ``exp``'s article figure, an ``nrows × ncols`` grid, assumptions below.

    Parameters
    ----------
    exp : Experiment
        Gives the title (``article``, ``description``) and the ``assumptions``.
    nrows, ncols : int
    panel : (float, float)
        Size of one panel (inches).

    Returns
    -------
    fig : matplotlib.figure.Figure
    gs : GridSpec
        Panels are ``fig.add_subplot(gs[i, j])`` for ``i < nrows``.
    """
    width, chars = panel[0] * ncols, int(panel[0] * ncols * 17) - 3
    text_h = 0.25 + 0.14 * (1 + sum(len(textwrap.wrap(s, chars)) for s in exp.assumptions))
    fig = Figure(figsize=(width, panel[1] * nrows + text_h + 0.5), layout="constrained")
    gs = fig.add_gridspec(nrows + 1, ncols, height_ratios=[panel[1]] * nrows + [text_h])
    assumptions_box(fig.add_subplot(gs[nrows, :]), exp.assumptions, chars)
    title = f"Article {exp.article}: {exp.description}  (solid: GA, dashed: Pinocchio)"
    if is_quick(exp):
        title = f"{QUICK_NOTE}, t_final = {exp.t_final:g} s. {title}"
    fig.suptitle(textwrap.fill(title, int(width * 11)), fontsize=11)
    return fig, gs


def overlay(ax, t, runs, labels, ylabel, unit, title=None, ref=None, ref_label="target"):
    """Plot each backend's columns: one colour per column, one line style per backend.

    Parameters
    ----------
    ax : matplotlib Axes
    t, runs : dict of str → ndarray, shapes (T,) and (T,) or (T, k)
        Time (s) and values per backend (keys of :data:`STYLES`).
    labels : sequence of str
        Legend label of each column.
    ylabel, unit, title : str
        Quantity and unit of the y axis (e.g. ``"θ1", "deg"``); panel title (optional).
    ref, ref_label : float or ndarray, shape (T,), and str, optional
        A target (horizontal line) or reference curve on ``t["ga"]``, dotted black.
    """
    for b, y in runs.items():
        y = np.asarray(y).reshape(len(t[b]), -1)
        for j in range(y.shape[1]):
            ax.plot(t[b], y[:, j], ls=STYLES[b]["ls"], color=f"C{j}", lw=1.1,
                    label=labels[j] if b == "ga" else None)
    for s in STYLES.values():
        ax.plot([], [], color="k", lw=1.1, **s)
    if ref is not None:
        ax.plot(t["ga"], np.broadcast_to(ref, t["ga"].shape), "k:", lw=0.9, label=ref_label)
    note = backend_difference(runs, unit)          # under the axis: it hides no curve
    ax.set_ylabel(f"{ylabel} ({unit})")
    ax.set_xlabel("t (s)" + (f"\n{note}" if note else ""), fontsize=8 if note else None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, framealpha=0.7)
    if title:
        ax.set_title(title, fontsize=9)


def backend_difference(runs, unit):
    """The panel's note on ``max |GA - Pinocchio|`` over the common samples, or ``""``.

    Parameters
    ----------
    runs : dict of str → ndarray, shape (T,) or (T, k)
        Keys ``"ga"`` and ``"pinocchio"``; anything else gives ``""``.
    unit : str

    Returns
    -------
    str
        ``"GA and Pinocchio coincide: max |Δ| = … unit"`` when the difference is below
        :data:`COINCIDE` of the values' range (the dashed line is hidden under the solid
        one), else ``"max |GA − Pinocchio| = … unit"``.
    """
    if set(runs) != {"ga", "pinocchio"}:
        return ""
    a, b = (np.asarray(runs[k], dtype=float) for k in ("ga", "pinocchio"))
    k = min(len(a), len(b))
    diff = np.abs(a[:k] - b[:k])
    if not np.isfinite(diff).any():
        return ""
    d = float(np.nanmax(diff))
    span = float(np.nanmax(a[:k]) - np.nanmin(a[:k])) or 1.0
    if d <= COINCIDE * span:
        return f"GA and Pinocchio coincide: max |Δ| = {d:.1e} {unit}"
    return f"max |GA − Pinocchio| = {d:.2g} {unit}"


def absolute_angles_2dof(q):
    """The article's absolute angles ``θ = (q1, q1 + q2)`` of ``planar_2dof``, shape (..., 2).

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad), or velocities (rad/s).
    """
    q = np.asarray(q, dtype=float)
    return np.stack([q[..., 0], q[..., 0] + q[..., 1]], axis=-1)


def _body_coms(dyn):
    """Each body's centre of mass in its own frame (m) and its mass (kg), through the contract.

    The world COMs at the neutral configuration, moved into the body frames there; each
    backend reads them from its own model.
    """
    q0 = dyn.neutral()
    home, c = dyn.body_placements(q0), dyn.body_coms(q0)
    local = np.einsum("nji,nj->ni", home[:, :3, :3], c - home[:, :3, 3])
    return local, dyn.body_masses()


def com_positions(dyn, q):
    """World positions ``oMi(q) · com_i`` of every body's centre of mass (m).

    Parameters
    ----------
    dyn : Dynamics
        Either backend; the body COMs are read from its own model.
    q : array_like, shape (n,) or (T, n)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape ([T,] n_bodies, 3)
    """
    return _world_points(dyn, q, _body_coms(dyn)[0])


def _world_points(dyn, q, local):
    """World positions of one body-frame point per body, ``oMi(q) · local_i``."""
    X = dyn.body_placements(q)
    return np.einsum("...nij,nj->...ni", X[..., :3, :3], local) + X[..., :3, 3]


def mass_positions(dyn, q, base=False):
    """World positions (m) of the bodies that carry mass: the article's m1, m2 (last: end mass).

    Parameters
    ----------
    dyn : Dynamics
    q : array_like, shape (n,) or (T, n)
        Joint angles (rad).
    base : bool
        Prepend the world origin (the arm's base), for stick figures.

    Returns
    -------
    ndarray, shape ([T,] k, 3), or ([T,] k + 1, 3) with ``base``
    """
    com, mass = _body_coms(dyn)
    m = _world_points(dyn, q, com)[..., mass > 0, :]
    return np.concatenate([np.zeros(m.shape[:-2] + (1, 3)), m], axis=-2) if base else m


def stick_figures(exps, trajs):
    """Per backend, the mass positions with the base along the run, for :func:`draw_motion`.

    Parameters
    ----------
    exps, trajs : dict
        From :func:`run_cli`; each backend uses its own kinematics.

    Returns
    -------
    dict of str → ndarray, shape (T, k + 1, 3)
    """
    return {b: mass_positions(exps[b].plant, tr.q[:, 0], base=True) for b, tr in trajs.items()}


def end_mass_paths(exps, trajs):
    """The end mass's path, and its reference: the end mass placed at ``q_d(t)``.

    Parameters
    ----------
    exps, trajs : dict
        From :func:`run_cli`; each backend uses its own kinematics.

    Returns
    -------
    pos, ref : dict of str → ndarray, shape (T, 3)
    """
    pos = {b: mass_positions(exps[b].plant, tr.q[:, 0])[:, -1] for b, tr in trajs.items()}
    ref = {b: mass_positions(exps[b].plant, tr.q_ref[:, 0])[:, -1] for b, tr in trajs.items()}
    return pos, ref


def draw_motion(ax, t, points, n=8, plane=(1, 2), paths=None):
    """The end mass's path per backend, and ``n`` stick figures coloured by time.

    Parameters
    ----------
    ax : matplotlib Axes (drawn in ``plane``) or Axes3D
    t : ndarray, shape (T,)
        Time (s).
    points : dict of str → ndarray, shape (T, k + 1, 3)
        :func:`mass_positions` with ``base=True``, per backend; the sticks are the first
        backend's, evenly spaced along the end mass's path.
    n, plane : int, (int, int)
        Number of stick figures (0: none); world axes of a 2-D ``ax`` (default y-z).
    paths : dict of str → (ndarray, shape (T, 3), dict), optional
        More curves: label → (points, plot keywords), e.g. a reference.
    """
    dims = (0, 1, 2) if ax.name == "3d" else plane
    first, cmap = next(iter(points.values())), colormaps["viridis"]
    arc = np.r_[0, np.cumsum(np.linalg.norm(np.diff(first[:, -1], axis=0), axis=-1))]
    for k in np.unique(np.searchsorted(arc, np.linspace(0, arc[-1], n)).clip(0, len(t) - 1)):
        ax.plot(*(first[k, :, d] for d in dims), "o-", color=cmap(k / (len(t) - 1)), lw=1.4, ms=4)
    for b, P in points.items():
        ax.plot(*(P[:, -1, d] for d in dims), color="C3", lw=0.9, ls=STYLES[b]["ls"],
                label=f"end mass, {STYLES[b]['label']}")
    for label, (P, kw) in (paths or {}).items():
        ax.plot(*(P[:, d] for d in dims), label=label, **kw)
    note = backend_difference({b: P[:, -1] for b, P in points.items()}, "m")
    if note:                                 # (text2D: in axes coordinates on a 3-D axes)
        getattr(ax, "text2D", ax.text)(0.02, 0.02, "end mass: " + note, transform=ax.transAxes,
                                       fontsize=6.5, bbox=_NOTE_BOX)
    for d, set_label in zip(dims, (ax.set_xlabel, ax.set_ylabel, getattr(ax, "set_zlabel", None))):
        set_label(f"{'xyz'[d]} (m)")
    if n:
        sm = cm.ScalarMappable(cmap=cmap, norm=colors.Normalize(t[0], t[-1]))
        ax.figure.colorbar(sm, ax=ax, label="t (s) of stick figure", shrink=0.6, pad=0.08)
    if ax.name != "3d":
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left" if ax.name == "3d" else "best", framealpha=0.7)


def save(fig, out_dir, name, dpi=110):
    """Write ``fig`` as ``<out_dir>/<name>.png`` and return that path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    out_dir, name, dpi : str or Path, str, int
    """
    path = Path(out_dir) / f"{name}.png"
    fig.savefig(path, dpi=dpi)
    print(f"wrote {path}")
    return path

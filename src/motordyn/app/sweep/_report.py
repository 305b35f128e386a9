"""A sweep's rows as a table, CSV, verdict on the article's claims, plot and files."""

from __future__ import annotations

import csv
import math
import os
import platform
from pathlib import Path

import numpy as np

from motordyn import ARTICLE

from motordyn.app.sweep._config import (QUICK_T_FINAL, _COLS, _PERTURBED, CONTROLLERS, DEG, FAIL_ERROR, GAINS, MAX_JOINTS, REJECT_FRACTION,
                      SCENARIOS)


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


def _status(n_ok, n):
    return "n/a" if not n else "holds" if n_ok == n else "fails" if not n_ok else "partly"


#: the rules of :func:`verdict`, printed in the report before the numbers
RULES = f"""\
- A run **fails** if it diverged, is outside the 2 % band of ``‖e(0)‖`` at the end, or ends with
  ``‖e‖ > {FAIL_ERROR / DEG:g}°``; it **succeeds** otherwise.
- **Claim 1 (robustness).** A controller's robustness ``R`` is its worst success rate over
  nominal and the perturbations {", ".join(_PERTURBED)}: a controller that fails nominally
  has ``R = 0``, and every diverged or unsettled run counts against it.  A sliding-mode law
  (SlidingMode, ISMC) beats a baseline (MomentumPD, Bang-Bang) if its ``R`` is larger, or
  equal and positive with a smaller worst median settling time over the same scenarios.
  Holds: every pair won; fails: none; else partly.
- **Claim 2 (chattering).** Chattering is the total variation of the torque per second,
  per joint and summed over the joints (median over the runs, a diverged run counts as ∞).
  ISMC diminishes chattering against a law in a scenario if its median is lower on every
  joint and summed.  The claim is judged against the article's comparators, Bang-Bang and
  the first-order SlidingMode: holds if ISMC is lower than both in every scenario; fails
  if lower than neither in nominal; else partly.  Computed torque alone (ISMC without
  ``u1``) is reported for scale.
- **Claim 3 (matched rejection).** ISMC's median steady-state error under ``matched`` is
  <= {REJECT_FRACTION:g} x CT's with no more failed runs than nominal: holds; below CT's:
  partly; else fails."""


def _robustness(get, c):
    """``(R, worst median settling time, failed counts)`` of ``c`` over nominal + _PERTURBED."""
    sc = [s for s in ("nominal",) + _PERTURBED if not math.isnan(get(c, s, "seeds"))]
    if "nominal" not in sc:
        return None
    ok = [1 - get(c, s, "failed") / get(c, s, "seeds") for s in sc]
    return min(ok), max(get(c, s, "settling_time_median") for s in sc), {
        s: int(get(c, s, "failed")) for s in sc}


def _beats(a, b):
    return a[0] > b[0] or (a[0] == b[0] > 0 and a[1] < b[1])


def _joints(get, c, s):
    """Median chattering per joint (the robot's joints only) and summed."""
    js = [get(c, s, f"chattering_j{j}_median") for j in range(1, MAX_JOINTS + 1)]
    return [x for x in js if not math.isnan(x)], get(c, s, "chattering_median")


def _lower(get, s, a, b):
    (ja, sa), (jb, sb) = _joints(get, a, s), _joints(get, b, s)
    return bool(ja) and len(ja) == len(jb) and all(x < y for x, y in zip(ja, jb)) and sa < sb


def verdict(rows):
    """Judge the article's three claims from the numbers, per robot, by :data:`RULES`.

    Parameters
    ----------
    rows : list of dict
        Rows with ``robot, controller, scenario, seeds, failed``, ``<metric>_median`` and
        ``chattering_j<k>_median``.

    Returns
    -------
    list of dict
        ``claim`` (1-3), ``robot``, ``status`` ("holds", "partly", "fails", "n/a"), ``text``.
    """
    idx = {(r["robot"], r["controller"], r["scenario"]): r for r in rows}
    out, ismc, ct, n = [], "IntegralSlidingMode", "ComputedTorque", "nominal"
    for rb in dict.fromkeys(r["robot"] for r in rows):
        def get(c, s, m, rb=rb):
            return float(idx[rb, c, s].get(m, math.nan)) if (rb, c, s) in idx else math.nan

        rob = {c: _robustness(get, c) for c in CONTROLLERS}
        pairs = [(a, b) for a in ("SlidingMode", ismc) for b in ("MomentumPD", "HamiltonianBangBang")
                 if rob[a] and rob[b]]
        wins = [(a, b) for a, b in pairs if _beats(rob[a], rob[b])]
        out.append(dict(claim=1, robot=rb, status=_status(len(wins), len(pairs)), text=(
            f"a sliding-mode law wins {len(wins)}/{len(pairs)} pairs"
            + (f" ({', '.join(f'{a} over {b}' for a, b in wins)})" if wins else "")
            + ". Robustness R (worst success rate), worst median settling time, failed runs per "
            "scenario: " + "; ".join(
                f"{c} R = {r[0]:.2f}, {_fmt(r[1])} s, failed "
                + ", ".join(f"{s} {k}" for s, k in r[2].items())
                for c, r in rob.items() if r))))

        sc = [s for s in SCENARIOS if (rb, ismc, s) in idx]
        rivals = [c for c in ("HamiltonianBangBang", "SlidingMode") if (rb, c, n) in idx]
        below = {c: [s for s in sc if (rb, c, s) in idx and _lower(get, s, ismc, c)] for c in rivals + [ct]}
        ok = sum(len(below[c]) == len(sc) for c in rivals)
        st = ("n/a" if not rivals or n not in sc else "fails" if not any(n in below[c] for c in rivals)
              else "holds" if ok == len(rivals) else "partly")

        def per_joint(c):
            js, tot = _joints(get, c, n)
            return f"{c} ({', '.join(_fmt(x) for x in js)}; sum {_fmt(tot)})"
        out.append(dict(claim=2, robot=rb, status=st, text=(
            "median chattering in nominal, per joint and summed (N·m/s): "
            + ", ".join(per_joint(c) for c in [ismc] + rivals + [ct] if (rb, c, n) in idx)
            + "".join(f"; ISMC lower on every joint and summed than {c} in {len(v)}/{len(sc)} scenarios"
                      for c, v in below.items()))))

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


def quick(rows):
    """Whether ``rows`` come from a short run, a smoke test: ``t_final`` ≤ 2 s, too short to settle
    (quick mode's is :data:`QUICK_T_FINAL`)."""
    return bool(rows) and rows[0]["t_final"] <= 2.0


def format_verdict(items, quick=False):
    """The verdict as markdown bullets.

    Parameters
    ----------
    items : list of dict
        From :func:`verdict`.
    quick : bool
        Mark every verdict as one of a quick run (a smoke test, not a result).

    Returns
    -------
    str
    """
    mark = " in quick mode (a smoke test, not a result)" if quick else ""
    return "\n".join(f"- **Claim {v['claim']} ({_CLAIMS[v['claim']]}), {v['robot']}: "
                     f"{v['status'].upper()}{mark}.** {v['text']}" for v in items)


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
        Image file, e.g. ``.png``.  Titled with the settings; infinite medians (most runs
        diverged) are marked ∞, explained in a footnote on the figure.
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
    r0 = rows[0]
    fig.suptitle(f"Controller benchmark: median over {int(r0['seeds'])} seeded initial states per "
                 f"cell, t_final = {r0['t_final']:g} s, dt = {r0['dt'] * 1e3:g} ms (GA plant and "
                 f"model, explicit Euler); log scale", fontsize=11)
    fig.text(0.5, 0.005, "∞ (no bar): the median is infinite, i.e. most of the cell's runs "
             "diverged (a diverged run counts as ∞). Bars: one colour per scenario.",
             ha="center", va="bottom", fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97))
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
    plain = lambda g: {k: np.asarray(v).tolist() if np.ndim(v) else v for k, v in g.items()}  # noqa: E731
    gains = "\n".join(f"- {rb}: " + "; ".join(f"{c} {plain(g) or 'defaults'}" for c, g in cs.items())
                      for rb, cs in GAINS.items())
    head = (f"# Controller benchmark\n\nThe controllers of the article *\"{ARTICLE}\"* on its two robots. "
            f"{int(r0['seeds'])} seeded initial states per cell, "
            f"t_final = {r0['t_final']:g} s, dt = {r0['dt'] * 1e3:g} ms (explicit Euler, GA plant "
            f"and model). Entries: median / 90th percentile over the seeds; a diverged run "
            f"counts as ∞; failed = diverged, outside the 2 % band at the end, or final error "
            f"> {FAIL_ERROR / DEG:g}°. Robots and scenarios: `motordyn.app.sweep`."
            f"\n\nGains:\n\n{gains}\n\n{note}\n\n## Rules of the verdict\n\n{RULES}")
    if quick(rows):
        head += ("\n\n**Short run** (quick mode): too short to settle, and the matched step acts "
                 "from 1 s; the verdict below is a smoke test, not a result.")
    paths["md"].write_text(f"{head}\n\n{format_table(rows)}\n\n## Verdict\n\n"
                           f"{format_verdict(verdict(rows), quick(rows))}\n\n## Divergences\n\n"
                           f"{format_diverged(rows)}\n", encoding="utf-8")
    plot(rows, paths["png"])
    return paths

"""``motordyn reproduce``: every comparison of ``comparisons/``, and an index page linking them.

Runs the six figure scripts (the article's Figs. 3, 4, 5, 7, 8, 9, on both backends), the
momentum observer's collision experiment (:data:`OBSERVER`, also on both backends) and the
controller benchmark (:mod:`motordyn.app.sweep`), then writes ``index.md`` embedding the
figures, the benchmark table and its verdict.  ``quick=True`` shortens every run (about a
minute in all; smoke-tested in CI).
"""

from __future__ import annotations

import importlib.util
import json
import os
import runpy
import sys
import time
from pathlib import Path

from motordyn.dynamics.ga.compiled.background import foreground
from motordyn import ARTICLE

__all__ = ["FIGURES", "OBSERVER", "COMPARISONS_DIR", "QUICK_FIDELITY", "run_figure", "run_observer", "run"]

#: the robots of the MuJoCo fidelity report in ``--quick`` mode (the full report covers every
#: example-robot-data URDF robot)
QUICK_FIDELITY = ("ur5", "solo12", "pr2")

_HERE = Path(__file__).resolve().parent
#: the comparison scripts: inside the wheel, or the repository's comparisons/ when editable
COMPARISONS_DIR = (_HERE.parent / "comparisons" if (_HERE.parent / "comparisons").is_dir()
                   else _HERE.parents[2] / "comparisons")
#: figure scripts, in the article's order: (script stem, preset, article figure)
FIGURES = (("fig3_bangbang_2dof", "bangbang_2dof", "Fig. 3"),
           ("fig4_pd_2dof", "pd_2dof", "Fig. 4"),
           ("fig5_smc_2dof", "smc_2dof", "Fig. 5"),
           ("fig7_bangbang_4dof", "bangbang_4dof", "Fig. 7"),
           ("fig8_ismc_4dof", "ismc_4dof", "Fig. 8"),
           ("fig9_ismc_tracking_4dof", "ismc_tracking_4dof", "Fig. 9"))
#: the momentum observer's experiment (the article's future work): script stem = output name
OBSERVER = "collision_observer"


def run_figure(script, out, quick=False):
    """Run one figure script of ``comparisons/``: its ``<preset>.png`` and ``.json`` into ``out``.

    Parameters
    ----------
    script : str
        A script stem of :data:`FIGURES`, e.g. ``"fig4_pd_2dof"``.
    out : str or Path
        Output directory.
    quick : bool
        The script's ``--quick`` (1 s runs).
    """
    if script not in {s for s, _, _ in FIGURES}:
        raise ValueError(f"script={script!r}: not one of {[s for s, _, _ in FIGURES]}")
    runpy.run_path(str(COMPARISONS_DIR / f"{script}.py"))["main"](
        ["--out", str(out)] + (["--quick"] if quick else []))


def run_observer(out, quick=False):
    """Run ``comparisons/collision_observer.py``: its ``.png`` and ``.json`` into ``out``.

    Parameters
    ----------
    out : str or Path
        Output directory.
    quick : bool
        The script's ``--quick`` (1 s runs instead of 2 s).

    Returns
    -------
    dict
        The script's JSON.
    """
    return runpy.run_path(str(COMPARISONS_DIR / f"{OBSERVER}.py"))["main"](
        ["--out", str(out)] + (["--quick"] if quick else []))


def _steps(out, quick, executor, log):
    from motordyn.app import sweep

    for script, preset, fig in FIGURES:
        yield f"{fig} ({preset})", lambda s=script: run_figure(s, out, quick)
    yield "momentum observer (collision)", lambda: run_observer(out, quick)

    def benchmark():
        t0 = time.perf_counter()
        rows = sweep.run(quick=quick, executor=executor, progress=False, out=log)
        workers = os.cpu_count() if executor is None else 1 if executor == "serial" else None
        note = (sweep.timing_note(time.perf_counter() - t0, rows, workers)
                + (" Quick mode." if quick else ""))
        sweep.write_outputs(rows, out, note=note)
    yield "controller benchmark", benchmark

    if importlib.util.find_spec("mujoco") is not None:
        def fidelity():
            spec = importlib.util.spec_from_file_location("mujoco_fidelity", COMPARISONS_DIR / "mujoco_fidelity.py")
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
            mod.main(["--out", str(out / "mujoco-fidelity.md")] + (["--states", "1", "--robots", *QUICK_FIDELITY]
                                                                    if quick else []))
        yield "MuJoCo fidelity report", fidelity


def _num(x):
    return "n/a" if x is None else f"{x:.3g}"


def _index(out, quick):
    lines = ["# Results: the article's experiments, reproduced on both backends", "",
             f"The experiments of Section 7 of the article *\"{ARTICLE}\"*. "
             "Written by `motordyn reproduce" + (" --quick" if quick else "") + "`. Each figure "
             "overlays the GA backend (solid) and Pinocchio (dashed); the assumptions the article "
             "leaves open are printed under each figure. Metrics per backend are in the `.json` "
             "beside each figure.", ""]
    mark = ""
    if quick:
        lines += ["**Quick mode: a smoke test, not a result.** Every run is cut short (the figures to "
                  "1 s, the controller benchmark to 1 s and few seeds), too short to settle: the metrics, "
                  "figures and verdicts below say whether the code runs, not what the article claims.", ""]
        mark = " (quick mode)"
    for script, preset, fig in FIGURES:
        lines += [f"## {fig}: `{preset}`{mark}", "", f"![{fig}]({preset}.png)", ""]
        meta = out / f"{preset}.json"
        if meta.exists():
            data = json.loads(meta.read_text())
            lines += ["| backend | final error (rad) | RMS error (rad) | chattering (N·m/s) | max abs u (N·m) |",
                      "|---|---|---|---|---|"]
            for backend, m in data["backends"].items():
                lines.append(f"| {backend} | " + " | ".join(
                    _num(m[k]) for k in ("final_error", "rms_error", "chattering", "max_abs_u")) + " |")
            lines += ["", f"Largest GA − Pinocchio difference of q over the run: "
                          f"{_num(data['max_abs_diff_q'])} rad, over t_final = {data['t_final']:g} s. "
                          f"The GA against itself, from q0 moved by one ulp of max(|q0|, 1 rad): {_num(data['max_abs_diff_q_ulp'])} rad"
                          + (" (this closed loop amplifies rounding, so the gap between the backends is that "
                             "amplification, not a disagreement of their dynamics)."
                             if data["max_abs_diff_q_ulp"] > 1e-9 else "."), ""]
    lines += _observer_section(out, mark)
    if (out / "mujoco-fidelity.md").exists():
        lines += ["## MuJoCo's reading of the URDFs", "",
                  "Where MuJoCo's import of a URDF differs from the file, robot by robot: "
                  "[mujoco-fidelity.md](mujoco-fidelity.md).", ""]
    bench = out / "benchmark_controllers.md"
    if bench.exists():
        body = bench.read_text().split("\n", 1)[1]
        lines += [f"## Controller benchmark{mark}", "", "![benchmark](benchmark_controllers.png)", "",
                  body.replace("\n## ", "\n### ")]
    (out / "index.md").write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")


def _observer_section(out, mark=""):
    meta = out / f"{OBSERVER}.json"
    if not meta.exists():
        return []
    data = json.loads(meta.read_text())
    lines = ["## Momentum observer: a collision on " + data["robot"] + mark, "",
             f"![momentum observer]({OBSERVER}.png)", "",
             f"A {1e3 * data['duration']:g} ms external torque pulse at t = {data['t_hit']:g} s, "
             f"observer gain K = {data['gain']:g}/s, threshold {data['threshold']:g} N·m "
             "(`comparisons/collision_observer.py`).", "",
             "| backend | detection delay (ms) | residual floor, no collision (N·m) | max \\|r − lag\\| (N·m) "
             "| \\|r − τ_ext\\| at the pulse's end (N·m) | false alarm |",
             "|---|---|---|---|---|---|"]
    for backend, m in data["backends"].items():
        delay = "n/a" if m["delay"] is None else f"{1e3 * m['delay']:.3g}"
        lines.append(f"| {backend} | {delay} | {_num(m['floor'])} | {_num(m['response_error'])} | "
                     f"{_num(m['estimate_error_end'])} | {'yes' if m['false_alarm'] else 'no'} |")
    lines += ["", f"Largest GA − Pinocchio difference of the residual over the run: "
                  f"{_num(data['max_abs_diff_r'])} N·m, over t_final = {data['t_final']:g} s.", ""]
    return lines


@foreground()                     # timings and long runs wait for the compiled kernels
def run(out_dir="motordyn-results", quick=False, executor=None, progress=None, log=None):
    """Run every comparison and write the figures, tables and ``index.md`` to ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Created if missing.
    quick : bool
        Short runs and few seeds (about a minute in all).
    executor : concurrent.futures.Executor, "serial" or None
        For the controller benchmark (see :func:`motordyn.app.sweep.run`).
    progress : bool, optional
        Show a tqdm bar (default: when stderr is a terminal); otherwise one line per step.
    log : str or Path, optional
        Resumable JSON-lines log of the controller benchmark's cells (``out`` of
        :func:`motordyn.app.sweep.run`): a re-run with the same log runs only the cells missing.

    Returns
    -------
    Path
        The ``index.md`` written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    steps = list(_steps(out, quick, executor, log))
    bar = None
    if sys.stderr.isatty() if progress is None else progress:
        from tqdm import tqdm
        bar = tqdm(total=len(steps), desc="reproduce", unit="step")
    for k, (name, fn) in enumerate(steps):
        if bar is None:
            print(f"[{k + 1}/{len(steps)}] {name}", file=sys.stderr, flush=True)
        else:
            bar.set_postfix_str(name)
        fn()
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    _index(out, quick)
    return out / "index.md"

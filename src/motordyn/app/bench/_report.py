"""Analysis and output of a benchmark result: slopes, goals, report, CSV, JSON, plot."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from motordyn.control.metrics import to_json_safe
from motordyn.app.bench._config import (API_OPS, COLUMNS, FIT_RANGE, FULL_BATCHES, GIB, GOALS, SLOPE_FLOOR,
                                       STABLE_SPREAD)


# ---------------------------------------------------------------------------- analysis
def _fit_batch(rows):
    """The batch size the slopes are fitted on: the largest measured ≥ 100, else the largest."""
    Bs = sorted({r["B"] for r in rows})
    big = [b for b in Bs if b >= 100]
    return (big or Bs or [None])[-1]


def slopes(rows, fit_range=FIT_RANGE, B=None):
    """Log-log slopes of cost per state vs ``n`` over the random chains.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run`.
    fit_range : (int, int)
        Chains with ``fit_range[0] <= n <= fit_range[1]`` enter the fit.
    B : int, optional
        Batch size to fit on (default: the chains' largest measured batch ≥ 100).

    Returns
    -------
    dict
        ``{"B": int, "n": [...], "ops": {op: {"ga": slope, "pin": slope}}}``; a slope is
        ``None`` with fewer than two chain sizes.
    """
    B = _fit_batch([r for r in rows if r["robot"].startswith("chain")]) if B is None else B
    out = {"B": B, "n": [], "ops": {}}
    for op in dict.fromkeys(r["op"] for r in rows):
        sel = sorted((r for r in rows if r["op"] == op and r["B"] == B and r["robot"].startswith("chain")
                      and fit_range[0] <= r["n"] <= fit_range[1]), key=lambda r: r["n"])
        out["n"] = [r["n"] for r in sel] or out["n"]
        res = {}
        for side, key in (("ga", "ga_us_per_state"), ("pin", "pin_us_per_call")):
            if len(sel) < 2:
                res[side] = None
                continue
            x = np.log([r["n"] for r in sel])
            y = np.log([r[key] for r in sel])
            res[side] = float(np.polyfit(x, y, 1)[0])
        out["ops"][op] = res
    return out


def _row_at(rows, robot, op, B):
    for r in rows:
        if r["robot"] == robot and r["op"] == op and r["B"] == B:
            return r
    return None


def _ratio_at(rows, robot, op, B):
    for r in rows:
        if r["robot"] == robot and r["op"] == op and r["B"] == B:
            return r["ratio"]
    return None


def evaluate_goals(result):
    """Check the issue's goals against a result of :func:`run`.

    Parameters
    ----------
    result : dict

    Returns
    -------
    list of dict
        One per entry of :data:`GOALS`: ``key``, ``description``, ``value``, ``goal``,
        ``stretch``, ``status`` (``"PASS (stretch)"``, ``"PASS"``, ``"FAIL"`` or ``"n/a"``
        when not measured; the large-batch goals need ``B = 10000``, the quick run's
        largest batch is only noted) and ``note``.
    """
    rows = result["rows"]
    ur5_B = sorted({r["B"] for r in rows if r["robot"] == "ur5"})
    out = []
    for key, desc, goal, stretch in GOALS:
        kind, *rest = key.split(":")
        value, note = None, ""
        shaky = ""
        if kind == "ratio" and ur5_B:
            robot, op, which = rest
            B = ur5_B[-1] if which == "large" else int(which)
            value = _ratio_at(rows, robot, op, B)
            note = f"B={B}"
            row = _row_at(rows, robot, op, B)
            if row is not None and unstable(row):
                shaky = (f"unstable: the per-round ratios spread by {100 * row['spread']:.0f} % over "
                         f"{row['rounds']} rounds, load {row.get('load1')}")
            if which == "large" and B < FULL_BATCHES[-1]:     # not the batch the goal is stated at
                note = (f"goal is stated at B={FULL_BATCHES[-1]}; measured at B={B} only"
                        + (f": {value:.3f}" if value is not None else ""))
                value = None
        elif kind == "slope":
            s = result.get("slopes", {})
            value = s.get("ops", {}).get(rest[0], {}).get("ga")
            if value is not None:
                pin_s = s["ops"][rest[0]]["pin"]
                note = f"B={s['B']}, n={s['n']}; Pinocchio {pin_s:.2f}"
                floor = SLOPE_FLOOR.get(rest[0])
                if floor is not None and value < floor:
                    shaky = (f"implausible: a slope below {floor:g} means the fit measured the call "
                             "overhead or a disturbed run, not the recursion")
        elif kind == "memory":
            m = (result.get("memory") or {}).get(rest[0])
            if m:
                value = m["increase_bytes"] / GIB
                note = (f"B={m['B']}, n={m['n']}; output {m['output_bytes'] / GIB:.3f} GiB"
                        + ("" if m.get("peak_reset") else "; upper bound (peak not reset)"))
        if shaky:
            status, note = "UNRELIABLE", f"{note}; {shaky}" if note else shaky
        elif value is None:
            status = "n/a"
        elif stretch is not None and value <= stretch:
            status = "PASS (stretch)"
        else:
            status = "PASS" if value <= goal else "FAIL"
        out.append(dict(key=key, description=desc, value=value, goal=goal, stretch=stretch,
                        status=status, note=note))
    return out


# ---------------------------------------------------------------------------- output
def _f(x, fmt="{:.3g}"):
    return "–" if x is None else fmt.format(x)


def format_table(rows, anchor="loop"):
    """Markdown table of the rows against one of the two Pinocchio anchors (ratio = GA / Pinocchio).

    Parameters
    ----------
    rows : list of dict
        ``run(...)["rows"]``.
    anchor : {"loop", "batch_api"}
        ``"loop"``: every row, µs per state / per call against Pinocchio's per-call Python
        loop.  ``"batch_api"``: the rows timed against Pinocchio's batch API (the largest
        batch, ``inverse_dynamics`` and ``forward_dynamics``), at 1 and 2 threads on both
        sides; "–" where not measured (forward dynamics of a mimic robot).

    Returns
    -------
    str
    """
    if anchor == "loop":
        head = ("robot", "n", "op", "B", "GA µs/state", "Pin µs/call", "ratio GA/Pin",
                "GA 1-thread µs/state", "ratio 1-thread", "Pin iface µs/state", "GA numpy µs/state",
                "rel err", "load", "spread")
        cells = [(r["robot"], str(r["n"]), r["op"], str(r["B"]), _f(r["ga_us_per_state"]),
                  _f(r["pin_us_per_call"]), _f(r["ratio"], "{:.2f}"), _f(r.get("ga1_us_per_state")),
                  _f(r.get("ratio1"), "{:.2f}"), _f(r["pin_iface_us_per_state"]),
                  _f(r["ga_numpy_us_per_state"]), _f(r["rel_err"], "{:.0e}"), _f(r.get("load1"), "{:.2f}"),
                  _spread_cell(r))
                 for r in rows]
    elif anchor == "batch_api":
        head = ("robot", "n", "op", "B", "Pin API 1 thread µs/state", "GA 1 thread µs/state",
                "ratio 1 thread", "Pin API 2 threads µs/state", "GA 2 threads µs/state", "ratio 2 threads",
                "Pin loop µs/call", "load")
        cells = [(r["robot"], str(r["n"]), r["op"], str(r["B"]), _f(r.get("pin_api1_us_per_state")),
                  _f(r.get("ga1_us_per_state")), _f(r.get("ratio_api1"), "{:.2f}"),
                  _f(r.get("pin_api2_us_per_state")), _f(r.get("ga2_us_per_state")),
                  _f(r.get("ratio_api2"), "{:.2f}"), _f(r["pin_us_per_call"]), _f(r.get("load1"), "{:.2f}"))
                 for r in _api_rows(rows)]
    else:
        raise ValueError(f"anchor: expected 'loop' or 'batch_api', got {anchor!r}")
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in cells])


def unstable(row):
    """Whether a row's ratios spread by more than :data:`STABLE_SPREAD` over its rounds."""
    return row.get("spread") is not None and row["spread"] > STABLE_SPREAD


def _spread_cell(r):
    if r.get("spread") is None:
        return "–"
    cell = f"{100 * r['spread']:.0f} % ({r.get('rounds')} rounds)"
    return f"**{cell}, unstable**" if unstable(r) else cell


def _unstable_note(result):
    """The rows whose ratios did not settle, with their spread and the load: they decide no goal."""
    bad = [r for r in result["rows"] if unstable(r)]
    if not bad:
        return ""
    cpus = result.get("machine", {}).get("cpu_count")
    return (f"**{len(bad)} of {len(result['rows'])} ratios are unstable**: their per-round values still "
            f"spread by more than {100 * STABLE_SPREAD:.0f} % after {max(r['rounds'] for r in bad)} rounds "
            f"(the machine was disturbed: load average up to {max(r.get('load1') or 0 for r in bad):.2f} "
            f"on {cpus} CPUs); they decide no goal: "
            + ", ".join(f"{r['robot']} {r['op']} B={r['B']} ({100 * r['spread']:.0f} %)" for r in bad[:8])
            + (" …" if len(bad) > 8 else "") + ".")


def _api_rows(rows):
    """The rows of the batch-API comparison: API ops at the largest batch (mimic ones included, "–")."""
    if not rows:
        return []
    B = max(r["B"] for r in rows)
    return [r for r in rows if r["op"] in API_OPS and r["B"] == B]


def _api_section(result):
    """The report's section against Pinocchio's batch API: text with threads and load, table."""
    rows = _api_rows(result["rows"])
    if not rows:
        return []
    loads = [r["load1"] for r in rows if r.get("load1") is not None]
    load = f"{min(loads):.2f} to {max(loads):.2f}" if loads else "not available"
    rest = [op for op in dict.fromkeys(r["op"] for r in result["rows"]) if op not in API_OPS]
    text = (f"At B = {rows[0]['B']}: Pinocchio's batch API, `pin.rneaInParallel` / `pin.abaInParallel` "
            f"(`num_threads` = 1 and 2, a `pin.ModelPool` of 2, column-major batches), against the GA "
            "through the `Dynamics` interface with `numba.set_num_threads(1)` and `(2)`; ratio = GA / "
            "Pinocchio's API at the same thread count, all columns of a row interleaved in the same "
            f"process, min over repeats.  1-minute load average after these rows: {load} "
            f"({result.get('machine', {}).get('cpu_count')} CPUs).  Forward dynamics of a robot with "
            "mimic joints: \"–\" (`pin.abaInParallel` on Pinocchio's independent-joint model ignores the "
            "coupling).")
    if rest:
        text += (f"  {', '.join(f'`{op}`' for op in rest)}: Pinocchio has no batch function; their "
                 "anchor stays the per-call loop (first table).")
    return ["## Against Pinocchio's batch API (1 and 2 threads)", "", text, "",
            format_table(result["rows"], anchor="batch_api"), ""]


def _ratio_pivot(rows):
    """Compact table: one line per robot and op, one ratio column per batch size.

    Batches that ran the parallel drivers get a second column, the GA on one thread.
    """
    Bs = sorted({r["B"] for r in rows})
    cols = []
    for b in Bs:
        cols.append((f"B={b}", b, "ratio"))
        if any(r["B"] == b and r.get("ratio1") is not None for r in rows):
            cols.append((f"B={b}, 1 thread", b, "ratio1"))
    keys = list(dict.fromkeys((r["robot"], r["n"], r["op"]) for r in rows))
    by = {(r["robot"], r["op"], r["B"]): r for r in rows}
    lines = ["| robot | n | op | " + " | ".join(c[0] for c in cols) + " |",
             "|---|---|---|" + "|".join("---" for _ in cols) + "|"]
    for robot, n, op in keys:
        cells = []
        for _, b, key in cols:
            r = by.get((robot, op, b), {})
            cells.append(_f(r.get(key), "{:.2f}") + (" (unstable)" if r.get(key) is not None and unstable(r) else ""))
        lines.append(f"| {robot} | {n} | {op} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _parallel_note(result):
    """Whether the GA ``prange`` drivers really ran on several threads in this run."""
    w = result.get("warmup") or {}
    if not w.get("numba"):
        return "GA backend: numpy reference recursion (numba not installed)."
    layer, pb = w.get("threading_layer"), w.get("parallel_batch")
    if layer:
        return (f"GA backend: numba kernels; batches B ≥ {pb} (`motordyn.dynamics.ga.compiled.driver.PARALLEL_BATCH`) ran "
                f"on numba's `{layer}` threading layer with {w.get('threads')} threads, smaller ones serial.")
    return (f"GA backend: numba kernels; **the B ≥ {pb} (`parallel=True`) drivers ran single-threaded** "
            "(numba's threading layer was never started in this run).")


def _load_note(result):
    """The highest load average seen during the run, against the number of CPUs."""
    loads = [r["load1"] for r in result["rows"] if r.get("load1") is not None]
    if not loads:
        return ""
    cpus = result.get("machine", {}).get("cpu_count")
    note = f"1-minute load average during the run: {min(loads):.2f} to {max(loads):.2f} ({cpus} CPUs)."
    if cpus and max(loads) > cpus:
        note += (" **The machine was oversubscribed at times**: other processes competed for the "
                 "cores, which slows the multi-threaded GA drivers most (see `load1` in the CSV).")
    return note


def format_report(result):
    """The whole result as markdown: both anchors' ratios, full table, slopes, memory, warm-up, goals, machine.

    Parameters
    ----------
    result : dict
        From :func:`run`.

    Returns
    -------
    str
    """
    rows = result["rows"]
    out = ["# motordyn benchmark: GA backend vs Pinocchio", "",
           "Ratios GA/Pinocchio (< 1: GA faster): GA per state through the `Dynamics` interface "
           "vs Pinocchio's raw call in a Python loop, same run, min over repeats.  \"1 thread\": "
           "the GA with numba limited to one thread (Pinocchio's loop is single-threaded).  The second "
           "anchor, Pinocchio's batch API at 1 and 2 threads, is in the next section.", "",
           _parallel_note(result) + " " + _load_note(result), "", *([_unstable_note(result), ""]
                                                                     if _unstable_note(result) else []),
           "## Against Pinocchio's per-call loop", "",
           _ratio_pivot(rows), "", *_api_section(result), "## All timings (per-call loop anchor)", "",
           format_table(rows), ""]
    s = result.get("slopes")
    if s and s["ops"] and s["n"]:
        out += [f"## Scaling: log-log slope of cost per state vs n (chains n = {s['n']}, B = {s['B']})",
                "", "| op | GA slope | Pinocchio slope |", "|---|---|---|"]
        out += [f"| {op} | {_f(v['ga'], '{:.2f}')}"
                + (" (implausible: overhead or a disturbed run)"
                   if v["ga"] is not None and v["ga"] < SLOPE_FLOOR.get(op, -1) else "")
                + f" | {_f(v['pin'], '{:.2f}')} |" for op, v in s["ops"].items()]
        out.append("")
    m = result.get("memory")
    if m:
        out += ["## Memory: peak RSS increase of one batched GA call (fresh interpreter)", "",
                "| op | B | n | increase GiB | output GiB | peak reset |", "|---|---|---|---|---|---|"]
        out += [f"| {op} | {d['B']} | {d['n']} | {d['increase_bytes'] / GIB:.3f} | "
                f"{d['output_bytes'] / GIB:.3f} | {d['peak_reset']} |" for op, d in m.items()]
        out.append("")
    out += ["## Warm-up (numba), seconds", ""]
    for title, w in (("first calls in this process (cache load if the numba cache is warm)",
                      result.get("warmup")), ("cold compile, fresh interpreter, empty cache",
                                              result.get("compile"))):
        if not w:
            continue
        out.append(f"{title}: total {w['total_s']:.2f} s"
                   + (f" (import {w['import_s']:.2f} s)" if "import_s" in w else "")
                   + f"; parallel threading layer started: {w.get('threading_layer')}")
        if w.get("ops"):
            out += ["", f"| driver | serial (B=1) s | parallel (B={w.get('parallel_batch')}) s | "
                    "cache hits | cache misses |",
                    "|---|---|---|---|---|"]
            out += [f"| {op} | {d['serial_s']:.3f} | {d['parallel_s']:.3f} | {d['cache_hits']} | "
                    f"{d['cache_misses']} |" for op, d in w["ops"].items()]
        out.append("")
    g = result.get("goals") or evaluate_goals(result)
    out += ["## Goals", "", "| goal | value | target (stretch) | status | note |", "|---|---|---|---|---|"]
    out += [f"| {x['description']} | {_f(x['value'], '{:.3f}')} | ≤ {x['goal']:g}"
            + (f" (≤ {x['stretch']:g})" if x["stretch"] is not None else "")
            + f" | {x['status']} | {x['note']} |" for x in g]
    mi = result.get("machine", {})
    out += ["", "## Machine", "", "; ".join(f"{k}: {v}" for k, v in mi.items()), "",
            f"elapsed {result.get('elapsed_s', 0.0):.1f} s; config {result.get('config')}"]
    return "\n".join(out)


def plot(result, path):
    """Log-log plot of cost per state vs ``n`` over the chains, GA vs Pinocchio.

    One panel per op; lines for the smallest and the largest measured batch.

    Parameters
    ----------
    result : dict
    path : str or Path
        PNG file to write.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter
    rows = [r for r in result["rows"] if r["robot"].startswith("chain")]
    ops = list(dict.fromkeys(r["op"] for r in rows))
    Bs = sorted({r["B"] for r in rows})
    Bs = [Bs[0], Bs[-1]] if len(Bs) > 1 else Bs
    cols = min(3, max(1, len(ops)))
    nrows = max(1, math.ceil(len(ops) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.4 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    for k, op in enumerate(ops):
        ax = fig.add_subplot(nrows, cols, k + 1)
        for B, style, fill in zip(Bs, ("--", "-"), ("none", None)):    # small batch: dashed, open marks
            sel = sorted((r for r in rows if r["op"] == op and r["B"] == B), key=lambda r: r["n"])
            n = [r["n"] for r in sel]
            ax.loglog(n, [r["ga_us_per_state"] for r in sel], "o" + style, color="C0", mfc=fill,
                      label=f"GA B={B} ({'dashed' if style == '--' else 'solid'})")
            ax.loglog(n, [r["pin_us_per_call"] for r in sel], "s" + style, color="C1", mfc=fill,
                      label=f"Pinocchio B={B} ({'dashed' if style == '--' else 'solid'})")
        ns = sorted({r["n"] for r in rows})
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(op)
        ax.set_xlabel("joints n")
        ax.set_ylabel("µs per state")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, handlelength=4)            # long enough to show the dashes
    fig.suptitle("cost per state vs n (random revolute chains), GA vs Pinocchio raw calls")
    fig.savefig(path, dpi=110)


def write_outputs(result, out_dir):
    """Write ``bench[_quick].{md,csv,json,png}`` to ``out_dir``; return the paths.

    Parameters
    ----------
    result : dict
    out_dir : str or Path

    Returns
    -------
    list of str
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_quick" if result.get("config", {}).get("quick") else "bench"
    md, cs, js, png = (out / f"{stem}.{ext}" for ext in ("md", "csv", "json", "png"))
    files = [str(p) for p in (md, cs, js, png)]
    result["files"] = files
    md.write_text(format_report(result) + "\n")
    with open(cs, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in result["rows"]:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in COLUMNS})
    js.write_text(to_json(result) + "\n")
    if any(r["robot"].startswith("chain") for r in result["rows"]):
        plot(result, png)
    else:
        files.remove(str(png))
    return files


def to_json(result):
    """The result as JSON text (non-finite numbers as ``null``).

    Parameters
    ----------
    result : dict
        From :func:`motordyn.app.bench.run`.

    Returns
    -------
    str
    """
    return json.dumps(to_json_safe(result), indent=1, ensure_ascii=False, allow_nan=False)

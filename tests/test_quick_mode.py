"""Quick mode says so everywhere: figures, assumption boxes, the index and every verdict."""

import json
import re

import pytest

from motordyn.app import plots, presets, reproduce
from motordyn.app.sweep import _report as sweep_report


@pytest.mark.parametrize("name", presets.NAMES)
def test_a_quick_experiment_states_the_duration_it_runs(name):
    exp = presets.get(name, backend="pinocchio")
    q = plots.quick_mode(exp)
    assert q.t_final == plots.QUICK_T and exp.t_final > plots.QUICK_T
    assert plots.is_quick(q) and not plots.is_quick(exp)
    assert q.assumptions[0].startswith(plots.QUICK_NOTE) and f"runs {exp.t_final:g} s" in q.assumptions[0]
    for line in q.assumptions:                      # no box claims the preset's duration as the one run
        for got in re.findall(r"t_final = ([0-9.]+) s", line):
            assert float(got) == plots.QUICK_T, line
    fig, _ = plots.figure(q, 1, 1)
    assert fig._suptitle.get_text().startswith(plots.QUICK_NOTE)
    fig, _ = plots.figure(exp, 1, 1)
    assert plots.QUICK_NOTE not in fig._suptitle.get_text()


def test_a_quick_verdict_is_marked_on_every_claim():
    items = [dict(claim=1, robot="planar_2dof", status="fails", text="R = 0.5."),
             dict(claim=2, robot="spherical_4dof_regularized", status="holds", text="less chattering.")]
    quick = sweep_report.format_verdict(items, quick=True).splitlines()
    assert len(quick) == 2 and all("in quick mode (a smoke test, not a result).**" in x for x in quick)
    assert quick[0].startswith("- **Claim 1 (") and "FAILS in quick mode" in quick[0]
    assert "quick mode" not in sweep_report.format_verdict(items)
    assert sweep_report.quick([dict(t_final=1.0)]) and not sweep_report.quick([dict(t_final=5.0)])


def test_the_quick_index_marks_every_section(tmp_path):
    script, preset, fig = reproduce.FIGURES[0]
    m = dict(final_error=0.1, rms_error=0.1, chattering=1.0, max_abs_u=1.0)
    (tmp_path / f"{preset}.json").write_text(json.dumps(dict(
        backends=dict(ga=m, pinocchio=m), max_abs_diff_q=0.0, max_abs_diff_q_ulp=0.0, t_final=1.0)))
    (tmp_path / "benchmark_controllers.md").write_text("# Controller benchmark\n\nbody\n")
    reproduce._index(tmp_path, quick=True)
    text = (tmp_path / "index.md").read_text()
    assert "**Quick mode: a smoke test, not a result.**" in text
    assert f"## {fig}: `{preset}` (quick mode)" in text and "## Controller benchmark (quick mode)" in text
    reproduce._index(tmp_path, quick=False)
    assert "quick mode" not in (tmp_path / "index.md").read_text().lower()

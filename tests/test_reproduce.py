"""`motordyn reproduce --quick` writes every figure, the benchmark tables and an index (CI smoke test).

The figure scripts themselves run once per session (the ``quick_figure`` fixture, checked in
``test_comparisons``); here their outputs are reused, and the rest of ``reproduce`` runs.
"""

import json
import shutil

import pytest

from motordyn import cli
from motordyn.app import sweep
from motordyn.app import reproduce
from motordyn.app.reproduce import FIGURES


@pytest.fixture
def cached_figures(monkeypatch, quick_figure):
    """``reproduce.run_figure`` replaced by a copy of the session's quick outputs; the calls."""
    calls = []

    def cached(script, out, quick=False):
        calls.append((script, out, quick))
        shutil.copytree(quick_figure(script)[0], out, dirs_exist_ok=True)
    monkeypatch.setattr(reproduce, "run_figure", cached)
    return calls


@pytest.mark.slow
def test_reproduce_quick(tmp_path, capsys, cached_figures):
    assert cli.main(["reproduce", "--quick", "--serial", "--out", str(tmp_path)]) == 0
    assert cached_figures == [(script, tmp_path, True) for script, _, _ in FIGURES]
    index = (tmp_path / "index.md").read_text()
    for _, preset, fig in FIGURES:
        assert (tmp_path / f"{preset}.png").stat().st_size > 10_000
        assert f"({preset}.png)" in index and fig in index
        assert f"## {fig}: `{preset}`" in index and "| ga |" in index and "| pinocchio |" in index
    for ext in ("md", "csv", "png"):
        assert (tmp_path / f"benchmark_controllers.{ext}").exists()
    assert "Verdict" in index and "wrote" in capsys.readouterr().out
    assert f"({reproduce.OBSERVER}.png)" in index and "## Momentum observer" in index    # run for real, quick
    assert (tmp_path / f"{reproduce.OBSERVER}.json").exists()
    fidelity = (tmp_path / "mujoco-fidelity.md").read_text()       # mujoco is in the [test] extra
    assert "(mujoco-fidelity.md)" in index and all(r in fidelity for r in reproduce.QUICK_FIDELITY)


@pytest.mark.slow
def test_reproduce_resumes_the_benchmark_from_its_log(tmp_path, monkeypatch, cached_figures):
    """Every quick cell already logged: ``run(log=...)`` simulates none and tabulates the log."""
    todo = sweep.cells(seeds=sweep.QUICK_SEEDS, t_final=sweep.QUICK_T_FINAL)
    rows = []
    for k, cell in enumerate(todo):
        row = {key: v for key, v in cell.items() if key != "seed"}
        row.update(diverged=0, unsettled=0, failed=k % 3, wall_s=0.01)
        for m in sweep.METRICS:
            row[f"{m}_median"], row[f"{m}_p90"] = 0.1 + k, 0.2 + k
        rows.append(row)
    log = tmp_path / "bench.jsonl"
    log.write_text("".join(json.dumps({"cell": c, "row": r}) + "\n" for c, r in zip(todo, rows)))

    def no_run(**kw):
        raise AssertionError(f"cell {kw} was logged and must not run")
    monkeypatch.setattr(sweep, "run_cell", no_run)
    reproduce.run(tmp_path / "out", quick=True, executor="serial", progress=False, log=log)
    assert sweep.read_csv(tmp_path / "out" / "benchmark_controllers.csv") == rows
    assert "| 83.1 / 83.2 |" in (tmp_path / "out" / "index.md").read_text()     # the last cell

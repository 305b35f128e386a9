"""The robustness sweep (``motordyn.app.sweep``): execution, outputs, and the verdict's logic."""

import json
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

from motordyn.app import sweep

TINY = dict(robots=["planar_2dof"], controllers=["ComputedTorque", "IntegralSlidingMode"],
            scenarios=["nominal", "matched"], seeds=3, t_final=0.3)
ID = ("robot", "controller", "scenario")


@pytest.fixture(scope="module")
def rows():
    with ThreadPoolExecutor(2) as ex:
        return sweep.run(**TINY, executor=ex, progress=False)


def _strip(rs):
    """Rows without their run time, NaN (a joint the robot lacks) made comparable."""
    return [{k: "nan" if isinstance(v, float) and v != v else v for k, v in r.items() if k != "wall_s"}
            for r in rs]


# ---------------------------------------------------------------------------------- execution
def test_rows_structure(rows):
    assert [tuple(r[k] for k in ID) for r in rows] == [
        ("planar_2dof", c, s) for c in TINY["controllers"] for s in TINY["scenarios"]]
    for r in rows:
        assert r["seeds"] == 3 and r["t_final"] == 0.3 and r["dt"] == 1e-3
        assert 0 <= r["diverged"] <= r["failed"] <= 3 and 0 <= r["unsettled"] <= 3
        for m in sweep.METRICS:
            med, p90 = r[f"{m}_median"], r[f"{m}_p90"]
            assert not math.isnan(med) and med <= p90
        assert r["rms_error_median"] > 0 and r["chattering_median"] > 0


def test_serial_matches_threads(rows):
    assert _strip(sweep.run(**TINY, executor="serial", progress=False)) == _strip(rows)


@pytest.mark.slow
def test_dask_cluster_matches_process_pool(rows):
    """A real distributed engine: a dask LocalCluster of 2 worker processes, via get_executor()."""
    import distributed                                    # in the [test] extra: never skipped
    with ProcessPoolExecutor(2, multiprocessing.get_context("spawn")) as pool:
        pooled = sweep.run(**TINY, executor=pool, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        dasked = sweep.run(**TINY, executor=client.get_executor(), progress=False)
        assert len(client.scheduler_info()["workers"]) == 2
    assert _strip(dasked) == _strip(pooled) == _strip(rows)            # rows: threads
    assert len(pooled) == 4 and all(r["rms_error_median"] > 0 for r in pooled)


class _Counting(ThreadPoolExecutor):
    def __init__(self):
        super().__init__(2)
        self.submitted = []

    def submit(self, fn, /, **kw):
        self.submitted.append((kw["controller"], kw["scenario"]))
        return super().submit(fn, **kw)


def test_killed_sweep_resumes_from_its_log(rows, tmp_path, capsys):
    log = tmp_path / "sub" / "sweep.jsonl"
    with _Counting() as ex:
        clean = sweep.run(**TINY, executor=ex, progress=False, out=log)
    assert _strip(clean) == _strip(rows) and len(ex.submitted) == 4
    lines = log.read_text().splitlines(keepends=True)
    assert len(lines) == 4 and {tuple(json.loads(x)["row"][k] for k in ID) for x in lines} == {
        tuple(r[k] for k in ID) for r in rows}
    log.write_text("".join(lines[:2]) + lines[2][:40])       # killed while writing the 3rd cell
    kept = [tuple(json.loads(x)["row"][k] for k in ID[1:]) for x in lines[:2]]
    with _Counting() as ex:
        resumed = sweep.run(**TINY, executor=ex, progress=True, out=log)
    assert sorted(ex.submitted) == sorted(set((c, s) for c in TINY["controllers"]
                                              for s in TINY["scenarios"]) - set(kept))
    assert _strip(resumed) == _strip(clean)
    assert [r["wall_s"] for r in resumed if (r["controller"], r["scenario"]) in kept] == [
        r["wall_s"] for r in clean if (r["controller"], r["scenario"]) in kept]   # read, not re-run
    err = capsys.readouterr().err
    assert "sweep" in err and "2/4" in err and "4/4" in err
    assert len(sweep.read_log(log)) == 4 and log.read_text().count("\n") == 4
    with _Counting() as ex:
        again = sweep.run(**TINY, executor=ex, progress=False, out=log)
        assert _strip(again) == _strip(resumed) and [r["wall_s"] for r in again] == [r["wall_s"] for r in resumed]
    assert ex.submitted == []


def test_bad_log_line_raises(tmp_path):
    assert sweep.read_log(tmp_path / "missing.jsonl") == {}
    log = tmp_path / "x.jsonl"
    log.write_text('{"cell": {}, "row": {}}\nnot json\n')
    with pytest.raises(ValueError, match="out=.*line 2 is not a sweep log record"):
        sweep.run(**TINY, executor="serial", progress=False, out=log)


def test_quick_caps_seeds_and_duration():
    (r,) = sweep.run(["planar_2dof"], ["LQR"], ["nominal"], seeds=50, quick=True,
                     executor="serial", progress=False)
    assert r["seeds"] == sweep.QUICK_SEEDS <= 10 and r["t_final"] == sweep.QUICK_T_FINAL == 1.0


def test_cells_and_bad_names():
    assert len(sweep.cells()) == len(sweep.ROBOTS) * len(sweep.CONTROLLERS) * len(sweep.SCENARIOS)
    assert set(sweep.GAINS) == set(sweep.ROBOTS)
    assert all(set(g) == set(sweep.CONTROLLERS) for g in sweep.GAINS.values())
    with pytest.raises(ValueError, match="unknown"):
        sweep.cells(controllers=["NoSuchLaw"])


def test_percentile_counts_diverged_runs_as_inf():
    assert sweep._pct([1.0, 2.0, 3.0], 50) == 2.0
    assert sweep._pct([1.0, 2.0, math.inf], 50) == 2.0
    assert sweep._pct([1.0, 2.0, math.inf], 90) == math.inf
    assert sweep._pct([math.inf, math.inf], 50) == math.inf


# ------------------------------------------------------------------------------------ outputs
def test_table_csv_and_files(rows, tmp_path):
    lines = sweep.format_table(rows).splitlines()
    assert len(lines) == 2 + len(rows)
    assert all(line.count("|") == 10 for line in lines)
    assert "RMS error" in lines[0] and "chattering" in lines[0]
    sweep.write_csv(rows, tmp_path / "r.csv")
    back = sweep.read_csv(tmp_path / "r.csv")
    assert [[k for k in r] for r in back] == [[k for k in r] for r in rows]
    assert all(a == b or (math.isnan(a) and math.isnan(b)) for r, q in zip(back, rows)
               for a, b in zip(r.values(), q.values()))
    assert math.isnan(rows[0]["chattering_j3_median"]) and rows[0]["chattering_j1_median"] > 0
    paths = sweep.write_outputs(rows, tmp_path / "out", note="wall 1 s")
    assert all(p.is_file() and p.stat().st_size > 0 for p in paths.values())
    md = paths["md"].read_text(encoding="utf-8")
    assert "## Verdict" in md and "wall 1 s" in md and "| planar_2dof |" in md
    assert "Claim 3" in md and md.index("## Rules") < md.index("| robot |")


def test_infinite_values_survive_csv(tmp_path):
    r = _fake()[0]
    r["settling_time_p90"] = math.inf
    sweep.write_csv([r], tmp_path / "i.csv")
    assert sweep.read_csv(tmp_path / "i.csv")[0]["settling_time_p90"] == math.inf
    assert "∞" in sweep.format_table([r])


# ------------------------------------------------------------------------------------ verdict
def _fake(cells=None):
    """One robot, every controller and scenario; ``cells[(ctrl, scen)] = {metric: value}``."""
    cells = cells or {}
    out = []
    for c in sweep.CONTROLLERS:
        for s in sweep.SCENARIOS:
            r = dict(robot="planar_2dof", controller=c, scenario=s, seeds=10, t_final=5.0,
                     dt=1e-3, diverged=0, unsettled=0, failed=0, wall_s=0.0)
            for m in sweep.METRICS:
                r[f"{m}_median"] = r[f"{m}_p90"] = 0.1
            r["chattering_median"] = 10.0
            for j in range(1, sweep.MAX_JOINTS + 1):
                r[f"chattering_j{j}_median"] = 5.0 if j <= 2 else math.nan
            for k, v in cells.get((c, s), {}).items():
                r[k] = v
            out.append(r)
    return out


def _status(rows, claim):
    (v,) = [v for v in sweep.verdict(rows) if v["claim"] == claim]
    return v["status"], v["text"]


def _chat(ismc, smc, bb, ct=1.0, joint2=None):
    """Chattering of every scenario; ``joint2`` overrides ISMC's second joint."""
    cells = {}
    for s in sweep.SCENARIOS:
        for c, x in (("IntegralSlidingMode", ismc), ("SlidingMode", smc), ("HamiltonianBangBang", bb),
                     ("ComputedTorque", ct)):
            cells[c, s] = {"chattering_median": 2 * x, "chattering_j1_median": x, "chattering_j2_median": x}
        if joint2 is not None:
            cells["IntegralSlidingMode", s]["chattering_j2_median"] = joint2
    return _fake(cells)


def test_verdict_chattering_claim():
    st, text = _status(_chat(ismc=500.0, smc=100.0, bb=50.0), 2)
    assert st == "fails" and "IntegralSlidingMode (500, 500; sum 1e+03)" in text
    assert _status(_chat(ismc=5.0, smc=100.0, bb=50.0), 2)[0] == "holds"
    assert _status(_chat(ismc=80.0, smc=100.0, bb=50.0), 2)[0] == "partly"
    st, text = _status(_chat(ismc=5.0, smc=100.0, bb=50.0, joint2=60.0), 2)   # one joint above Bang-Bang
    assert st == "partly" and "than HamiltonianBangBang in 0/6" in text and "than SlidingMode in 6/6" in text
    assert "than ComputedTorque in 0/6" in _status(_chat(ismc=5.0, smc=100.0, bb=50.0), 2)[1]


def test_verdict_matched_rejection_claim():
    def rows(ismc, ct, extra_failed=0):
        return _fake({("IntegralSlidingMode", "matched"): {"steady_state_error_median": ismc,
                                                             "failed": extra_failed},
                        ("ComputedTorque", "matched"): {"steady_state_error_median": ct}})
    assert _status(rows(1e-4, 0.1), 3)[0] == "holds"
    assert _status(rows(1e-4, 0.1, extra_failed=3), 3)[0] == "partly"
    assert _status(rows(0.05, 0.1), 3)[0] == "partly"
    assert _status(rows(0.2, 0.1), 3)[0] == "fails"


def _robust(failed=None, settle=None):
    """Fake rows with ``failed[(ctrl, scen)]`` failed runs (of 10) and median settling times."""
    cells = {}
    for key, k in (failed or {}).items():
        cells.setdefault(key, {})["failed"] = k
    for key, t in (settle or {}).items():
        cells.setdefault(key, {})["settling_time_median"] = t
    return _fake(cells)


def test_verdict_robustness_counts_nominal_failures_divergence_and_settling():
    sm, ismc, pd, bb = "SlidingMode", "IntegralSlidingMode", "MomentumPD", "HamiltonianBangBang"
    everywhere = ("nominal", "matched", "mass_0.8", "mass_1.2", "noise")
    st, text = _status(_robust({(c, s): 10 for c in (pd, bb) for s in ("matched",)}), 1)
    assert st == "holds" and "4/4 pairs" in text and "MomentumPD R = 0.00" in text
    # a law that fails every nominal run has R = 0 and wins nothing, however small its errors
    st, text = _status(_robust({(sm, "nominal"): 10, (ismc, "nominal"): 10}), 1)
    assert st == "fails" and "SlidingMode R = 0.00" in text
    # ties at full success go to the faster settling, ties at R = 0 to nobody
    slow = {(c, s): 3.0 for c in (sm, ismc) for s in everywhere}
    assert _status(_robust(settle=slow), 1)[0] == "fails"
    assert _status(_robust({(c, "noise"): 10 for c in (sm, ismc, pd, bb)}), 1)[0] == "fails"
    mixed = _robust({(sm, "mass_0.8"): 2, (pd, "mass_0.8"): 1, (bb, "noise"): 5})
    st, text = _status(mixed, 1)
    assert st == "partly" and "3/4 pairs (SlidingMode over HamiltonianBangBang, IntegralSlidingMode" in text
    # saturation is not a perturbation of claim 1
    assert _status(_robust({(sm, "saturation"): 10, (ismc, "saturation"): 10}, settle=slow), 1)[0] == "fails"


def test_verdict_diverged_and_missing():
    rows = _fake({("IntegralSlidingMode", "matched"): {"rms_error_median": math.inf,
                                                         "steady_state_error_median": math.inf}})
    assert _status(rows, 3)[0] == "fails"
    some = [r for r in _fake() if r["controller"] in ("ComputedTorque", "LQR")]
    assert {v["status"] for v in sweep.verdict(some)} == {"n/a"}
    assert "No run diverged" in sweep.format_diverged(some)
    assert "Claim 2" in sweep.format_verdict(sweep.verdict(some))

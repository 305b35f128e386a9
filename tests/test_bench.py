"""Smoke tests of the benchmark (motordyn.app.bench): structure and sanity, never timings."""

import json
import math

import numpy as np
import pytest

from motordyn.app import bench
from motordyn import cli
from motordyn.app.bench import _batch_api
from motordyn.app.bench._measure import _Robot, _states

TINY = dict(robots=("planar_2dof", 3), batches=(1, 4), ops=("inverse_dynamics", "mass_matrix"),
            quick=True, repeat=1, min_time=0.0, memory=False, cold_compile=False)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    return bench.run(out_dir=out, **TINY), out


def test_rows(tiny):
    result, _ = tiny
    rows = result["rows"]
    assert len(rows) == 2 * 2 * 2                       # robots x ops x batches
    assert {(r["robot"], r["n"]) for r in rows} == {("planar_2dof", 2), ("chain3", 3)}
    assert {r["op"] for r in rows} == {"inverse_dynamics", "mass_matrix"}
    assert {r["B"] for r in rows} == {1, 4}
    for r in rows:
        assert set(r) == set(bench.COLUMNS)
        for key in ("ga_us_per_state", "pin_us_per_call", "ratio", "pin_iface_us_per_state"):
            assert math.isfinite(r[key]) and r[key] > 0, (key, r)
        assert r["ratio"] == pytest.approx(r["ga_us_per_state"] / r["pin_us_per_call"])
        assert r["ga_numpy_us_per_state"] is None      # only ur5 by default
        assert r["rel_err"] < 1e-9                      # the two loops compute the same thing


def test_report_and_files(tiny):
    result, out = tiny
    text = bench.format_report(result)
    for head in ("ratio GA/Pin", "## Goals", "## Machine", "## Warm-up", "## Against Pinocchio's batch API",
                 "Pin API 2 threads µs/state"):
        assert head in text
    assert {g["key"] for g in result["goals"]} == {g[0] for g in bench.GOALS}
    assert all(g["status"] == "n/a" for g in result["goals"])   # no ur5, chains, memory here
    names = sorted(p.rsplit("/", 1)[-1] for p in result["files"])
    assert names == ["bench_quick.csv", "bench_quick.json", "bench_quick.md", "bench_quick.png"]
    assert (out / "bench_quick.csv").read_text().splitlines()[0] == ",".join(bench.COLUMNS)
    assert len(json.loads((out / "bench_quick.json").read_text())["rows"]) == len(result["rows"])


def test_slopes_and_goals_on_synthetic_rows():
    rows = [dict(robot=f"chain{n}", n=n, op="mass_matrix", B=100, ga_us_per_state=n ** 2.0,
                 pin_us_per_call=n ** 1.0, ratio=n ** 1.0) for n in (8, 16, 32, 64)]
    rows += [dict(robot="ur5", n=6, op="mass_matrix", B=B, ga_us_per_state=1.0,
                  pin_us_per_call=1.0, ratio=ratio) for B, ratio in ((1, 2.0), (10000, 0.4))]
    s = bench.slopes(rows)
    assert s["B"] == 100 and s["n"] == [8, 16, 32, 64]       # the largest batch of the chains
    assert s["ops"]["mass_matrix"]["ga"] == pytest.approx(2.0)
    assert s["ops"]["mass_matrix"]["pin"] == pytest.approx(1.0)
    goals = {g["key"]: g for g in bench.evaluate_goals(dict(rows=rows, slopes=s))}
    assert goals["slope:mass_matrix"]["status"] == "PASS"
    assert goals["ratio:ur5:mass_matrix:large"]["status"] == "PASS (stretch)"
    assert goals["ratio:ur5:mass_matrix:large"]["note"] == "B=10000"
    assert goals["ratio:ur5:inverse_dynamics:1"]["status"] == "n/a"
    assert goals["memory:mass_matrix"]["status"] == "n/a"
    small = [dict(r, B=1000) if r["B"] == 10000 else r for r in rows]    # a quick run: no B=10000
    g = {g["key"]: g for g in bench.evaluate_goals(dict(rows=small, slopes=s))}
    assert g["ratio:ur5:mass_matrix:large"]["status"] == "n/a"
    assert "measured at B=1000 only: 0.400" in g["ratio:ur5:mass_matrix:large"]["note"]


def test_bad_op_is_refused():
    with pytest.raises(ValueError, match="unknown"):
        bench.run(ops=("nope",), **{k: v for k, v in TINY.items() if k != "ops"})


@pytest.mark.slow
def test_peak_memory_subprocess():
    m = bench.peak_memory("planar_2dof", "mass_matrix", B=16)
    assert m["B"] == 16 and m["n"] == 2 and m["output_bytes"] == 16 * 2 * 2 * 8
    assert m["increase_bytes"] >= 0


def test_cli_bench_json(monkeypatch, capsys):
    real = bench.run
    monkeypatch.setattr(bench, "run", lambda **kw: real(**{**TINY, "robots": ("planar_2dof",),
                                                           "out_dir": kw["out_dir"]}))
    assert cli.main(["bench", "--quick", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {r["robot"] for r in result["rows"]} == {"planar_2dof"}


# ---------------------------------------------------------------------------- the batch-API anchor
API_KEYS = ("pin_api1_us_per_state", "ga1_us_per_state", "pin_api2_us_per_state", "ga2_us_per_state")


def test_batch_api_columns_of_a_run(tiny):
    rows = tiny[0]["rows"]
    Bmax = max(r["B"] for r in rows)
    api = [r for r in rows if r["op"] == "inverse_dynamics" and r["B"] == Bmax]
    assert len(api) == 2                                # one per robot
    for r in api:
        for key in API_KEYS:
            assert math.isfinite(r[key]) and r[key] > 0, (key, r)
        assert r["ratio_api1"] == pytest.approx(r["ga1_us_per_state"] / r["pin_api1_us_per_state"])
        assert r["ratio_api2"] == pytest.approx(r["ga2_us_per_state"] / r["pin_api2_us_per_state"])
    for r in rows:
        if r not in api:                                # mass_matrix has no batch function; B=1 is small
            assert all(r[k] is None for k in ("pin_api1_us_per_state", "ratio_api1", "ga2_us_per_state",
                                              "pin_api2_us_per_state", "ratio_api2")), r


def test_batch_api_row_fields_are_ga_over_pinocchio():
    t = dict(ga=9e-6, pin=8e-6, ga1=1e-6, api1=4e-6, ga2=3e-6, api2=2e-6)     # seconds per state
    f = _batch_api.row_fields(t)
    assert f["pin_api1_us_per_state"] == pytest.approx(4.0) and f["pin_api2_us_per_state"] == pytest.approx(2.0)
    assert f["ga2_us_per_state"] == pytest.approx(3.0) and "ga1_us_per_state" not in f   # the row has it
    assert f["ratio_api1"] == pytest.approx(0.25) and f["ratio_api2"] == pytest.approx(1.5)
    none = _batch_api.row_fields(dict(ga=9e-6, pin=8e-6, ga1=1e-6))          # no batch API for this op
    assert set(none) == set(f) and all(v is None for v in none.values())
    assert set(f) <= set(bench.COLUMNS)


def test_pinocchio_batch_api_computes_the_loop(tmp_path):
    import pinocchio as pin
    robot = _Robot("ur5", "ur5")
    _, P = _states(robot, 5, seed=3)
    batch = _batch_api.PinBatch(robot.model, P["q"], P["v"], P["a"], P["tau"])
    assert batch.states["q"].flags.f_contiguous and batch.states["q"].shape == (robot.model.nq, 5)
    for op, fn, last in (("inverse_dynamics", pin.rnea, "a"), ("forward_dynamics", pin.aba, "tau")):
        for threads in (1, 2):
            batch.out[:] = 0.0
            batch.call(op, threads)()
            ref = np.stack([fn(robot.model, robot.data, q, v, x).copy()
                            for q, v, x in zip(P["q"], P["v"], P[last])], axis=1)
            np.testing.assert_allclose(batch.out, ref, rtol=1e-9, atol=1e-12)


def test_batch_api_calls_and_the_mimic_rule():
    panda = _Robot("panda", "panda")                   # a mimic finger joint
    assert panda.ga.model.mimic_names
    _, P = _states(panda, 3, seed=0)
    ga = lambda: None                                  # noqa: E731
    assert _batch_api.calls("forward_dynamics", panda, P, ga, (1, 2)) == {}
    assert _batch_api.calls("mass_matrix", panda, P, ga, (1, 2)) == {}
    assert set(_batch_api.calls("inverse_dynamics", panda, P, ga, (1, 2))) == {"ga1", "api1", "ga2", "api2"}
    assert _batch_api.has_batch_api("forward_dynamics", mimic=False)
    assert not _batch_api.has_batch_api("forward_dynamics", mimic=True)


def test_with_threads_sets_and_restores_numba_threads():
    numba = pytest.importorskip("numba")
    before = numba.get_num_threads()
    for t in _batch_api.thread_counts():
        assert _batch_api.with_threads(numba.get_num_threads, t)() == t
        assert numba.get_num_threads() == before


def test_batch_api_table_and_report_text():
    base = dict(robot="ur5", n=6, B=10000, pin_us_per_call=3.0, ga_us_per_state=0.3, ratio=0.1, load1=1.25,
                ga1_us_per_state=0.4, pin_api1_us_per_state=0.8, ratio_api1=0.5, ga2_us_per_state=0.25,
                pin_api2_us_per_state=0.5, ratio_api2=0.5, ratio1=0.13, pin_iface_us_per_state=None,
                ga_numpy_us_per_state=None, rel_err=1e-16)
    rows = [dict(base, op="inverse_dynamics", ratio_api1=0.49, ratio_api2=0.51),
            dict(base, op="forward_dynamics", pin_api1_us_per_state=None, pin_api2_us_per_state=None,
                 ga2_us_per_state=None, ratio_api1=None, ratio_api2=None),       # a mimic robot
            dict(base, op="mass_matrix"), dict(base, op="inverse_dynamics", B=100, ratio_api1=7.0)]
    table = bench.format_table(rows, anchor="batch_api").splitlines()
    head = [c.strip() for c in table[0].strip("|").split("|")]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in table[2:]]
    assert len(cells) == 2                             # the API ops at the largest batch only
    tau, fd = (dict(zip(head, c)) for c in cells)
    assert tau["ratio 1 thread"] == "0.49" and tau["ratio 2 threads"] == "0.51"
    assert tau["Pin API 1 thread µs/state"] == "0.8" and tau["GA 1 thread µs/state"] == "0.4"
    assert tau["Pin API 2 threads µs/state"] == "0.5" and tau["GA 2 threads µs/state"] == "0.25"
    assert tau["Pin loop µs/call"] == "3" and tau["load"] == "1.25"
    assert fd["ratio 1 thread"] == "–" and fd["Pin API 2 threads µs/state"] == "–"
    with pytest.raises(ValueError, match="anchor"):
        bench.format_table(rows, anchor="nope")
    text = bench.format_report(dict(rows=rows, machine=dict(cpu_count=2), goals=[]))
    assert "## Against Pinocchio's per-call loop" in text and "## Against Pinocchio's batch API" in text
    assert "`num_threads` = 1 and 2" in text and "`numba.set_num_threads(1)` and `(2)`" in text
    assert "load average after these rows: 1.25 to 1.25 (2 CPUs)" in text
    assert "`mass_matrix`: Pinocchio has no batch function" in text


def test_rounds_are_added_until_the_ratio_is_stable():
    """A disturbed first round (GA 10x slower once) makes the run add rounds until a quiet chunk."""
    import time as _time

    from motordyn.app.bench._measure import _stable, spread

    calls = {"n": 0}

    def pin():
        _time.sleep(0.005)

    def ga():
        calls["n"] += 1
        _time.sleep(0.1 if calls["n"] == 2 else 0.01)   # call 1 calibrates; call 2 is the first round

    best, spreads, rounds = _stable([ga, pin], 0.0, 3, [(0, 1)], max_spread=1.0, max_repeat=12)
    assert rounds == 6 and spreads[0] < 1.0                     # the second chunk is quiet
    assert 0.009 < best[0] < 0.05 and 0.004 < best[1] < 0.05     # the min ignores the disturbed round
    calls["n"] = 0
    best, spreads, rounds = _stable([ga, pin], 0.0, 3, [(0, 1)], max_spread=0.0, max_repeat=12)
    assert rounds == 12 and spreads[0] > 0                     # never within 0 %: the cap, spread kept
    assert spread([2.0, 1.0], [1.0, 1.0]) == pytest.approx(1.0)


def test_an_unstable_ratio_and_an_implausible_slope_decide_no_goal():
    rows = [dict(robot=f"chain{n}", n=n, op="inverse_dynamics", B=100, ga_us_per_state=n ** 0.015,
                 pin_us_per_call=n ** 1.0, ratio=n ** -0.985) for n in (8, 16, 32, 64)]
    rows += [dict(robot="ur5", n=6, op="mass_matrix", B=10000, ga_us_per_state=69.0, pin_us_per_call=1.0,
                  ratio=69.0, spread=3.5, rounds=12, load1=4.2),
             dict(robot="ur5", n=6, op="inverse_dynamics", B=10000, ga_us_per_state=0.2, pin_us_per_call=1.0,
                  ratio=0.2, spread=0.05, rounds=3, load1=0.5)]
    s = bench.slopes(rows)
    goals = {g["key"]: g for g in bench.evaluate_goals(dict(rows=rows, slopes=s))}
    assert goals["slope:inverse_dynamics"]["status"] == "UNRELIABLE"         # 0.015 is no O(n) fit
    assert "implausible" in goals["slope:inverse_dynamics"]["note"]
    assert goals["ratio:ur5:mass_matrix:large"]["status"] == "UNRELIABLE"
    assert "350 % over 12 rounds, load 4.2" in goals["ratio:ur5:mass_matrix:large"]["note"]
    assert goals["ratio:ur5:inverse_dynamics:large"]["status"] == "PASS (stretch)"   # stable: decides
    from motordyn.app.bench._report import _ratio_pivot, _unstable_note
    assert "69.00 (unstable)" in _ratio_pivot(rows) and "0.20 (unstable)" not in _ratio_pivot(rows)
    note = _unstable_note(dict(rows=rows, machine=dict(cpu_count=2)))
    assert note.startswith("**1 of 6 ratios are unstable**") and "ur5 mass_matrix B=10000 (350 %)" in note


def test_the_plot_legend_draws_each_line_as_it_is(tmp_path, monkeypatch):
    from matplotlib.figure import Figure
    from motordyn.app.bench import _report

    rows = [dict(robot=f"chain{n}", n=n, op="inverse_dynamics", B=B, ga_us_per_state=1.0 * n,
                 pin_us_per_call=2.0 * n) for n in (8, 16) for B in (1, 1000)]
    seen = []
    save = Figure.savefig

    def spy(fig, path, **kw):
        for ax in fig.axes:
            handles, labels = ax.get_legend_handles_labels()
            leg = ax.get_legend()
            seen.extend((lab, h.get_linestyle(), h.get_markerfacecolor(), leg.handlelength)
                        for h, lab in zip(handles, labels))
        return save(fig, path, **kw)
    monkeypatch.setattr(Figure, "savefig", spy)
    _report.plot(dict(rows=rows), tmp_path / "p.png")
    assert {(lab, ls) for lab, ls, _, _ in seen} == {("GA B=1 (dashed)", "--"), ("Pinocchio B=1 (dashed)", "--"),
                                                     ("GA B=1000 (solid)", "-"), ("Pinocchio B=1000 (solid)", "-")}
    assert all(fc == "none" for lab, _, fc, _ in seen if "B=1 " in lab)
    assert all(hl >= 4 for *_, hl in seen)

"""What the figures say about themselves (issue 14 §4): GA/Pinocchio coincidence and its size,
the CLI plot's joint-angle reference and assumptions, the benchmark figure's title and ∞."""

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.figure import Figure  # noqa: E402

from motordyn.app import sweep  # noqa: E402
from motordyn.app import presets as experiments
from motordyn.control import metrics
from motordyn.app import plots as plotting

T = np.linspace(0.0, 1.0, 101)
Y = np.sin(3 * T)                                   # range 1


@pytest.mark.parametrize("delta, expected", [
    (0.0, "GA and Pinocchio coincide: max |Δ| = 0.0e+00 deg"),
    (1e-12, "GA and Pinocchio coincide: max |Δ| = 1.0e-12 deg"),
    (5e-4, "GA and Pinocchio coincide: max |Δ| = 5.0e-04 deg"),   # below 0.1 % of the range
    (2e-3, "max |GA − Pinocchio| = 0.002 deg"),                  # above it
])
def test_backend_difference(delta, expected):
    pin = Y.copy()
    pin[40] += delta
    assert plotting.backend_difference({"ga": Y, "pinocchio": pin}, "deg") == expected


def test_backend_difference_needs_both_backends():
    assert plotting.backend_difference({"ga": Y}, "deg") == ""
    assert plotting.backend_difference({"ga": Y, "pinocchio": np.full_like(Y, np.nan)}, "deg") == ""


def test_overlay_prints_the_difference_under_the_panel():
    ax = Figure().add_subplot()
    plotting.overlay(ax, {"ga": T, "pinocchio": T}, {"ga": Y, "pinocchio": Y + 2e-14}, ["y"], "y", "rad")
    assert ax.get_xlabel() == "t (s)\nGA and Pinocchio coincide: max |Δ| = 2.0e-14 rad"


def test_cli_figure_states_what_it_plots(tmp_path, monkeypatch):
    exp = experiments.get("pd_2dof", backend="pinocchio")
    tr = exp.run(t_final=0.05)
    figs = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: figs.append(self))
    plotting.run_figure(exp, tr, tmp_path / "x.png")
    fig, = figs
    title = fig._suptitle.get_text()
    assert "θd = (20°, 30°)" in title                           # the article's (absolute) target
    assert "q = (θ1, θ2 − θ1)" in title and "q_d = (20°, 10°)" in title   # the plotted one
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any(t.startswith("Assumptions") and "joint target is q_d = (20°, 10°)" in t for t in texts)
    ax1 = fig.axes[0]
    refs = [ax1.lines[k].get_ydata()[-1] for k in (1, 3)]       # the q_d lines, in deg
    assert refs == [pytest.approx(20.0), pytest.approx(10.0)]


def test_benchmark_figure_has_a_title_and_explains_infinity(tmp_path, monkeypatch):
    row = dict(robot="planar_2dof", scenario="nominal", seeds=3, t_final=1.0, dt=1e-3,
               rms_error_median=0.1, chattering_median=5.0)
    rows = [dict(row, controller="MomentumPD"),
            dict(row, controller="SlidingMode", rms_error_median=float("inf"))]
    figs = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: figs.append(self))
    sweep.plot(rows, tmp_path / "b.png")
    fig, = figs
    assert fig._suptitle.get_text().startswith("Controller benchmark: median over 3 seeded")
    assert any("∞ (no bar): the median is infinite" in t.get_text() for t in fig.texts)
    assert [t.get_text() for t in fig.axes[0].texts] == ["∞"]              # the SlidingMode bar


def test_every_metric_has_a_unit():
    m = metrics.summary(T, np.zeros((101, 2)), np.zeros((101, 2)))
    assert set(metrics.UNITS) == set(m)

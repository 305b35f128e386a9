"""comparisons/collision_observer.py in quick mode: a torque pulse on ur5, detected and estimated by
the momentum observer on the GA and Pinocchio backends, which agree."""

import json

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from motordyn.app import reproduce  # noqa: E402


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("observer")
    return out, reproduce.run_observer(out, quick=True)


def test_quick_run_writes_the_figure_and_the_json(quick):
    out, data = quick
    assert (out / f"{reproduce.OBSERVER}.png").stat().st_size > 20_000
    assert json.loads((out / f"{reproduce.OBSERVER}.json").read_text()) == data
    assert set(data["backends"]) == {"ga", "pinocchio"} and data["t_final"] == 1.0


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_the_collision_is_detected_and_estimated(quick, backend):
    _, data = quick
    m, threshold = data["backends"][backend], data["threshold"]
    assert not m["false_alarm"] and m["floor"] < 1e-3 * threshold        # no collision: far below
    assert 0 < m["delay"] <= 5e-3 and m["delay"] == m["lag_delay"]         # as a perfect first-order lag
    assert m["response_error"] < 0.01 * np.abs(data["pulse"]).max()        # r follows ṙ = K (τ_ext − r)
    # at the pulse's end, r is within e^{-K (duration - ramp/2)} of τ_ext
    lag = np.exp(-data["gain"] * (data["duration"] - 1e-3)) * np.abs(data["pulse"]).max()
    assert m["estimate_error_end"] == pytest.approx(lag, rel=0.05)
    assert m["decay_after"] < 1e-3 * np.abs(data["pulse"]).max()           # and returns to 0


def test_backends_agree(quick):
    _, data = quick
    assert data["max_abs_diff_r"] <= 1e-9 and data["max_abs_diff_q"] <= 1e-9


def test_mutation_fails(tmp_path, monkeypatch):
    """Without Cᵀv in the observer, the residual's floor is no longer far below the threshold."""
    from motordyn.control import observer

    monkeypatch.setattr(observer, "_drift", lambda C, v, g: -g)
    m = reproduce.run_observer(tmp_path, quick=True)["backends"]["pinocchio"]
    assert not m["floor"] < 1e-3 * 0.5

"""comparisons/standing_contacts.py: solo12 standing on four feet under gravity, the feet held by
3d contacts stabilised by Baumgarte; the feet stay within 1e-6 m of their start over 2 s."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "comparisons"))
import standing_contacts  # noqa: E402

DRIFT = 1e-6


def test_standing_on_pinocchio_two_seconds():
    r = standing_contacts.simulate(2.0, backend="pinocchio")
    assert r["steps"] == 2000
    assert r["drift"] <= DRIFT, f"foot drift {r['drift']:.3g} m"
    assert r["start_acceleration"] <= 1e-9 and r["holding_error"] <= 1e-9     # the holding torques hold
    assert abs(r["weight_ratio"] - 1) <= 1e-9                                # the feet carry the weight
    assert r["height"][1] - r["height"][0] > 0.01                            # and the body moves
    loose = standing_contacts.simulate(0.5, omega=0.0, backend="pinocchio")
    assert loose["drift"] > 3 * DRIFT                 # without Baumgarte the feet leave the bound within 0.5 s


def test_ga_follows_pinocchio():
    ga = standing_contacts.simulate(0.1, backend="ga", fast=False)
    pn = standing_contacts.simulate(0.1, backend="pinocchio")
    assert np.abs(ga["q"] - pn["q"]).max() <= 1e-9
    assert np.abs(ga["drift_t"] - pn["drift_t"]).max() <= 1e-12
    assert ga["drift"] <= DRIFT


@pytest.mark.slow
def test_standing_on_ga_two_seconds():
    r = standing_contacts.simulate(2.0, backend="ga", fast=True)
    assert r["drift"] <= DRIFT, f"foot drift {r['drift']:.3g} m"
    assert abs(r["weight_ratio"] - 1) <= 1e-9 and r["start_acceleration"] <= 1e-9

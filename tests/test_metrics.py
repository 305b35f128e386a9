"""Controller metrics against analytic trajectories."""

import json
import math

import numpy as np
import pytest

from motordyn.control import metrics as m

E0 = np.array([0.3, -0.4])                       # ‖E0‖ = 0.5


def decay(t):
    return np.exp(-t)[:, None] * E0


def damped(t, e0, zeta, w):
    """Error of an underdamped 2nd-order step response; first peak at π/ω_d."""
    wd = w * math.sqrt(1 - zeta**2)
    return e0 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))


def peak_overshoot(zeta):
    return 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))


def test_settling_time_exponential_uniform_grid():
    t = np.linspace(0, 10, 10001)
    assert abs(m.settling_time(t, decay(t)) - math.log(50)) <= t[1] - t[0]


def test_settling_time_exponential_nonuniform_grid():
    rng = np.random.default_rng(0)
    t = np.sort(np.concatenate([[0, 10], rng.uniform(0, 10, 5000)]))
    ts = m.settling_time(t, decay(t))
    assert abs(ts - math.log(50)) <= np.diff(t).max()
    assert ts >= math.log(50)                    # first in-band sample after the crossing


def test_settling_time_custom_band_and_offset_start():
    t = np.linspace(2, 12, 20001)
    assert abs(m.settling_time(t, decay(t - 2), band=0.1) - math.log(10)) <= 5e-4


def test_never_settling_is_inf():
    t = np.linspace(0, 20, 2001)
    e = np.cos(t)[:, None] * E0
    assert m.settling_time(t, e) == math.inf
    s = m.summary(t, e, np.zeros((len(t), 2)))
    assert s["settling_time"] == float("inf")
    safe = m.to_json_safe(s)
    assert safe["settling_time"] is None
    json.dumps(safe, allow_nan=False)


def test_zero_initial_error_uses_absolute_band():
    t = np.linspace(0, 4, 401)
    assert m.settling_time(t, np.zeros((len(t), 2))) == 0.0
    bump = np.where(t < 1, 0.05, 0.01)[:, None] * np.array([1.0, 0.0])
    bump[0] = 0
    assert m.settling_time(t, bump) == pytest.approx(1.0)          # 0.01 rad < 0.02 rad band
    assert m.settling_time(t, bump, band=0.005) == math.inf


def test_overshoot_damped_oscillation():
    t = np.linspace(0, 20, 200001)
    e = np.stack([damped(t, 0.5, 0.3, 2.0), damped(t, -0.2, 0.7, 5.0)], axis=1)
    assert m.overshoot(e) == pytest.approx(peak_overshoot(0.3), rel=1e-6)
    assert m.overshoot(e[:, 1:]) == pytest.approx(peak_overshoot(0.7), rel=1e-6)
    assert m.overshoot(-e) == pytest.approx(m.overshoot(e))


def test_overshoot_monotone_is_zero_and_zero_start_is_absolute():
    t = np.linspace(0, 10, 1001)
    assert m.overshoot(decay(t)) == 0.0
    e = np.stack([np.exp(-t), 0.01 * np.sin(np.pi * t / 10)], axis=1)
    assert m.overshoot(e) == pytest.approx(1.0)                    # 0.01 rad = 1 % of 1 rad


def test_error_integrals_exponential():
    t = np.linspace(0, 5, 50001)
    e, r0 = decay(t), 0.5
    assert m.iae(t, e) == pytest.approx(r0 * (1 - math.exp(-5)), rel=1e-8)
    assert m.rms_error(t, e) == pytest.approx(r0 * math.sqrt((1 - math.exp(-10)) / 10), rel=1e-8)
    assert m.max_error(e) == pytest.approx(r0)
    ss = r0 * (math.exp(-4.5) - math.exp(-5)) / 0.5              # mean over last 10 %
    assert m.steady_state_error(t, e) == pytest.approx(ss, rel=1e-7)
    np.testing.assert_allclose(m.error_norm(e), r0 * np.exp(-t))


def test_steady_state_error_constant_and_single_sample_window():
    t = np.array([0.0, 1.0, 2.0, 10.0])
    e = np.array([[1.0], [0.2], [0.2], [0.2]])
    assert m.steady_state_error(t, e, window=0.5) == pytest.approx(0.2)
    assert m.steady_state_error(t, e, window=0.01) == pytest.approx(0.2)


def test_constant_u():
    t = np.linspace(0, 3, 31)
    u = np.tile([1.5, -2.0], (len(t), 1))
    assert m.chattering(t, u) == 0.0
    assert m.control_effort(t, u) == pytest.approx(6.25 * 3)
    assert m.max_abs_u(u) == 2.0


@pytest.mark.parametrize("k", [1, 4, 7])
def test_square_wave_chattering(k):
    T, A = 2.0, np.array([0.5, 3.0])
    t = np.linspace(0, T, 1001)
    switches = np.linspace(0, T, k + 2)[1:-1]                     # k switching instants
    sign = (-1.0) ** np.searchsorted(switches, t)
    u = sign[:, None] * A
    assert m.chattering(t, u) == pytest.approx(2 * A.sum() * k / T)
    assert m.max_abs_u(u) == 3.0


def test_batch_equals_loop():
    rng = np.random.default_rng(42)
    t = np.sort(np.concatenate([[0, 4], rng.uniform(0, 4, 398)]))
    rates, B = rng.uniform(0.5, 3, size=5), 5
    e = np.stack([decay(rates[b] * t) + 0.05 * np.sin(3 * t)[:, None] * b for b in range(B)], 1)
    u = rng.normal(size=(len(t), B, 3))
    batched = m.summary(t, e, u)
    for b in range(B):
        single = m.summary(t, e[:, b], u[:, b])
        for key, value in single.items():
            assert isinstance(value, float)
            assert batched[key][b] == pytest.approx(value, rel=1e-12), key
    for f in (m.settling_time, m.steady_state_error, m.rms_error, m.iae):
        assert f(t, e).shape == (B,)
    assert m.error_norm(e).shape == (len(t), B)


def test_summary_keys_and_json():
    t = np.linspace(0, 10, 1001)
    s = m.summary(t, decay(t), np.ones((len(t), 2)))
    assert set(s) == {"final_error", "rms_error", "max_error", "settling_time", "overshoot",
                      "steady_state_error", "iae", "control_effort", "chattering", "max_abs_u"}
    assert s["final_error"] == pytest.approx(0.5 * math.exp(-10))
    assert json.loads(json.dumps(s)) == s
    assert m.to_json_safe({"a": [1.0, float("nan"), (np.float64(-np.inf), 2)], "b": "x"}) == \
        {"a": [1.0, None, [None, 2]], "b": "x"}


T5 = np.linspace(0, 1, 5)


@pytest.mark.parametrize("call, words", [
    (lambda: m.error_norm(np.zeros(5)), ["e", "(T, n)"]),
    (lambda: m.max_abs_u(np.zeros((5, 2, 2, 2))), ["u", "(T, B, n)"]),
    (lambda: m.iae(T5[:4], np.zeros((5, 2))), ["t", "(5,)"]),
    (lambda: m.iae(T5[::-1], np.zeros((5, 2))), ["t", "increasing"]),
    (lambda: m.iae(T5[:1], np.zeros((1, 2))), ["t", "T >= 2"]),
    (lambda: m.rms_error(T5, np.full((5, 2), np.nan)), ["e", "finite"]),
    (lambda: m.chattering(T5, np.full((5, 2), np.inf)), ["u", "finite"]),
    (lambda: m.summary(T5, np.zeros((5, 3, 2)), np.zeros((5, 2, 2))), ["u", "(5, 3, m)"]),
    (lambda: m.settling_time(T5, np.zeros((5, 2)), band=0), ["band"]),
    (lambda: m.steady_state_error(T5, np.zeros((5, 2)), window=1.5), ["window"]),
])
def test_bad_input_raises(call, words):
    with pytest.raises(ValueError) as info:
        call()
    assert all(w in str(info.value) for w in words), str(info.value)

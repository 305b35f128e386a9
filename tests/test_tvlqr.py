"""LQR on the exact linearization, and the time-varying LQR along a reference."""

import warnings

import numpy as np
import pytest

from motordyn.control import controllers as C
from motordyn.app import presets as X
from motordyn.control.references import Constant
from motordyn.app._experiment import summary
from motordyn import load


def test_tvlqr_on_a_constant_reference_converges_to_the_discrete_lqr():
    """Far from the horizon the Riccati recursion reaches the discrete ARE of the ZOH system."""
    import control
    from scipy.linalg import expm

    arm = load("planar_2dof", "ga", fast=False)
    qr, dt = np.array([0.3, -0.4]), 1e-3
    tv = C.TVLQR(arm, Constant(qr), horizon=12.0)
    tv.reset(0.0, qr[None], np.zeros((1, 2)), dt)
    lq = C.LQR(arm, Constant(qr))
    Z = np.zeros((6, 6))
    Z[:4, :4], Z[:4, 4:] = dt * lq_matrices(arm, qr)[0], dt * lq_matrices(arm, qr)[1]
    E = expm(Z)
    K = control.dlqr(E[:4, :4], E[:4, 4:], tv.Q * dt, tv.R * dt)[0]
    assert np.abs(tv.gains[0] - K).max() <= 1e-6 * np.abs(K).max()
    assert np.abs(tv.gains[-1] - K).max() > 1e-2 * np.abs(K).max()     # near the horizon: not yet


def lq_matrices(arm, qr):
    s = arm.linearize(qr, np.zeros(2), arm.gravity(qr))
    return s.A, s.B


def test_lqr_uses_the_exact_gravity_derivative():
    arm = load("planar_2dof", "ga", fast=False)
    qr = np.array([0.3, -0.4])
    A = lq_matrices(arm, qr)[0]
    M = arm.mass_matrix(qr)
    assert np.allclose(A[2:, :2], -np.linalg.solve(M, arm.gravity_derivative(qr)), rtol=1e-13, atol=1e-13)


def test_tvlqr_tracks_the_ismc_reference():
    """On ismc_tracking_4dof (2 s) TVLQR tracks within a tenth of a degree, as ISMC does."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = X.get("ismc_tracking_4dof").with_settings(t_final=2.0)
        ismc = summary(base.run())
        tv = summary(base.with_settings(controller=C.TVLQR, gains=dict(horizon=2.0)).run())
    assert np.degrees(tv["max_error"]) < 0.1 and np.degrees(ismc["max_error"]) < 0.1
    assert tv["chattering"] < ismc["chattering"]


def test_tvlqr_refuses_a_bad_horizon():
    arm = load("planar_2dof", "ga", fast=False)
    with pytest.raises(ValueError, match="horizon"):
        C.TVLQR(arm, Constant([0.0, 0.0]), horizon=0.0)

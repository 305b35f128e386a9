"""dyn.linearize: the exact Jacobian of the vector field in the chart q = q0 ⊕ δq."""

import numpy as np
import pytest

from motordyn import load


def d4(f, x, h=1e-3):
    """Fourth-order central difference of f at x, column by column."""
    cols = []
    for k in range(len(x)):
        e = np.zeros(len(x))
        e[k] = h
        cols.append((f(x - 2 * e) - 8 * f(x - e) + 8 * f(x + e) - f(x + 2 * e)) / (12 * h))
    return np.stack(cols, -1)


def field(dyn, q0, w0, tau0, coords):
    """The vector field in the chart: x = (δq, δw) ↦ (d/dt δq, ẇ), w = v or p."""
    n = dyn.nv

    def f(x):
        q, w = dyn.integrate(q0, x[:n]), w0 + x[n:]
        v = w if coords == "joint" else dyn.velocities(q, w)
        dq = d4(lambda h: dyn.difference(q0, dyn.integrate(q, v, h[0])), np.zeros(1))[:, 0]
        dw = dyn.forward_dynamics(q, w, tau0) if coords == "joint" else dyn.momentum_rate(q, w, tau0)
        return np.r_[dq, dw]
    return f


@pytest.mark.parametrize("source", ["planar_2dof", "spherical_4dof_ball", "solo12"])
@pytest.mark.parametrize("coords", ["joint", "canonical"])
def test_linearize_matches_the_chart(source, coords):
    dyn = load(source, "ga", fast=False)
    rng = np.random.default_rng(5)
    q0 = dyn.random_configuration(rng)
    v0, tau0 = rng.standard_normal((2, dyn.nv))
    w0 = v0 if coords == "joint" else dyn.momenta(q0, v0)
    sys = dyn.linearize(q0, w0, tau0, coords=coords)
    n = dyn.nv
    num = d4(field(dyn, q0, w0, tau0, coords), np.zeros(2 * n))
    scale = max(1.0, np.abs(num).max())
    assert np.abs(sys.A - num).max() / scale <= 1e-7          # nested differences: ~1e-9 reached
    Minv = np.linalg.inv(dyn.mass_matrix(q0))
    Bexp = np.vstack([np.zeros((n, n)), Minv if coords == "joint" else np.eye(n)])
    assert np.allclose(sys.B, Bexp, rtol=1e-12, atol=1e-12)
    assert sys.nstates == 2 * n and sys.ninputs == n


def test_linearize_refuses_bad_arguments():
    dyn = load("planar_2dof", "ga", fast=False)
    with pytest.raises(ValueError, match="coords"):
        dyn.linearize(dyn.neutral(), np.zeros(2), np.zeros(2), coords="polar")
    with pytest.raises(ValueError, match="q0"):
        dyn.linearize(np.zeros((2, 2)), np.zeros(2), np.zeros(2))

"""The branch-free ``sincos`` of the block kernels agrees with libm, and far arguments take libm.

:func:`motordyn.dynamics.ga.compiled.kernels_algebra.sincos` replaces ``np.cos``/``np.sin`` in the
batch-SIMD kinematics (:func:`motordyn.dynamics.ga.compiled.kernels_simd.line_motors`) so that the
joint motors of a block pack into vector instructions.  Its error against libm is bounded
here in ulps of libm's value, and a block whose lanes mix ordinary angles with angles beyond
:data:`~motordyn.dynamics.ga.compiled.kernels_algebra.SINCOS_LIMIT` must still equal the numpy reference.
"""

import numpy as np
import pytest

numba = pytest.importorskip("numba")

import motordyn  # noqa: E402
from motordyn.dynamics.ga.reference import GADynamics  # noqa: E402
from motordyn.dynamics.ga.compiled.kernels_algebra import SINCOS_LIMIT, sincos  # noqa: E402
from motordyn.dynamics.ga.compiled.kernels_simd import BLOCK_JIT, WIDTH  # noqa: E402


@numba.njit(**BLOCK_JIT)
def _sincos_all(x, c, s):
    for i in range(x.shape[0]):
        c[i], s[i] = sincos(x[i])


def _special_points():
    k = np.arange(-40, 41)
    return np.concatenate([k * np.pi / 4, k * np.pi / 2, k * np.pi, np.nextafter(k * np.pi / 2, np.inf),
                           [0.0, -0.0, 1e-300, -5e-324, 1e-8, np.nextafter(np.pi / 4, 0.0)]])


@pytest.mark.parametrize("half_width", [4.0, 1e3, 1e5, SINCOS_LIMIT])
def test_sincos_within_two_ulp_of_libm(half_width):
    x = np.concatenate([np.random.default_rng(7).uniform(-half_width, half_width, 200_000), _special_points()])
    c, s = np.empty_like(x), np.empty_like(x)
    _sincos_all(x, c, s)
    for got, want in ((c, np.cos(x)), (s, np.sin(x))):
        ulp = np.spacing(np.abs(want))
        assert np.all(np.abs(got - want) <= 2 * ulp), np.max(np.abs(got - want) / ulp)
    assert np.all(np.abs(c) <= 1) and np.all(np.abs(s) <= 1)


def test_sincos_keeps_nan():
    c, s = np.empty(3), np.empty(3)
    _sincos_all(np.array([np.nan, np.inf, -np.inf]), c, s)
    assert np.isnan(c).all() and np.isnan(s).all()


@pytest.mark.parametrize("name", ["ur5", "solo12"])
def test_block_lanes_beyond_the_limit_take_libm(name):
    """Lanes of one block with joint angles of 1e8 rad, beside ordinary ones, equal the reference.

    At ``½θ = 5e7`` the reduction's ``n π/2`` is no longer exact: without the libm fallback
    the joint motor is off by about 1e-8, far outside 1e-12.
    """
    fast = motordyn.load(name)
    ref = GADynamics(fast.model)
    B = 2 * WIDTH + 3
    q = fast.random_configuration(3, B)
    v = np.random.default_rng(4).uniform(-1, 1, (B, fast.nv))
    body, iq, _, _ = fast.model.line_joints
    col = [k for b, k in zip(body, iq) if fast.model.joint_types[b] in ("revolute", "continuous")][-1]
    far = np.random.default_rng(5).random(B) < 0.4
    far[[0, WIDTH + 1]] = True, False
    q[far, col] = 1e8 * np.where(np.random.default_rng(6).random(far.sum()) < 0.5, -1, 1)
    assert np.any(np.abs(0.5 * q[:, col]) > SINCOS_LIMIT)
    for got, want in ((fast.mass_matrix(q), ref.mass_matrix(q)), (fast.inverse_dynamics(q, v, v), ref.inverse_dynamics(q, v, v))):
        scale = np.abs(want).max(axis=tuple(range(1, want.ndim)), keepdims=True)
        assert np.all(np.abs(got - want) <= 1e-12 * scale)

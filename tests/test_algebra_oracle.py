"""Cross-check :mod:`motordyn.algebra` against kingdon's G(3,0,1).

kingdon is a test-only dependency used as an independent oracle; this module
is skipped when it is not installed. kingdon calls the null vector ``e0``, so
our ``e4`` maps to kingdon's ``e0``.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

kingdon = pytest.importorskip("kingdon")

from motordyn.algebra import gp, reverse  # noqa: E402

#: Our component order ``[1, e23, e31, e12, e41, e42, e43, I]`` as
#: (kingdon canonical blade, sign): e31 = -e13, e4k = e0k, I = e1e2e3e0 = -e0123.
LAYOUT = (
    ("e", 1.0),
    ("e23", 1.0),
    ("e13", -1.0),
    ("e12", 1.0),
    ("e01", 1.0),
    ("e02", 1.0),
    ("e03", 1.0),
    ("e0123", -1.0),
)
NAMES = ("1", "e23", "e31", "e12", "e41", "e42", "e43", "I")
KEYS = tuple(key for key, _ in LAYOUT)
SIGNS = np.array([sign for _, sign in LAYOUT])
ALG = kingdon.Algebra(3, 0, 1)

motors = arrays(
    np.float64, 8, elements=st.floats(-10, 10, allow_nan=False, allow_subnormal=False)
)


def to_kingdon(alg, x):
    """Convert one motor of shape (8,) in our layout to a kingdon multivector."""
    return alg.multivector(values=SIGNS * np.asarray(x, dtype=float), keys=KEYS)


def from_kingdon(mv):
    """Convert a kingdon even multivector to an array of shape (8,) in our layout."""
    even = {mv.algebra.canon2bin[key] for key in KEYS}
    assert set(mv.keys()) <= even, f"not an even multivector: {mv}"
    return SIGNS * np.array([getattr(mv, key) for key in KEYS], dtype=float)


def assert_close(actual, expected, scale):
    """Assert agreement to 1e-12 relative to ``scale``, the size of the summed terms."""
    atol = 1e-12 * scale + np.finfo(float).tiny
    np.testing.assert_allclose(actual, expected, rtol=1e-12, atol=atol)


def test_layout_matches_kingdon_vectors():
    """Each element of our layout equals the product of kingdon vectors it names."""
    e0, e1, e2, e3 = (ALG.blades[k] for k in ("e0", "e1", "e2", "e3"))
    basis = (
        e1 * e1, e2 * e3, e3 * e1, e1 * e2,
        e0 * e1, e0 * e2, e0 * e3, e1 * e2 * e3 * e0,
    )
    for unit, blade in zip(np.eye(8), basis):
        np.testing.assert_array_equal(from_kingdon(blade), unit)
    np.testing.assert_array_equal(from_kingdon(e0 * e0), np.zeros(8))


@pytest.mark.parametrize("j", range(8), ids=NAMES)
@pytest.mark.parametrize("i", range(8), ids=NAMES)
def test_product_table(i, j):
    """``gp`` of two basis elements matches kingdon exactly."""
    a, b = np.eye(8)[i], np.eye(8)[j]
    expected = from_kingdon(to_kingdon(ALG, a) * to_kingdon(ALG, b))
    np.testing.assert_array_equal(gp(a, b), expected)


@given(a=motors, b=motors)
def test_gp_matches_kingdon(a, b):
    """``gp`` of dense even multivectors matches kingdon's geometric product."""
    expected = from_kingdon(to_kingdon(ALG, a) * to_kingdon(ALG, b))
    assert_close(gp(a, b), expected, scale=np.abs(a).max() * np.abs(b).max())


@given(a=motors)
def test_reverse_matches_kingdon(a):
    """``reverse`` matches kingdon's reversion exactly."""
    expected = from_kingdon(to_kingdon(ALG, a).reverse())
    np.testing.assert_array_equal(reverse(a), expected)


def test_gp_broadcasts():
    """``gp`` on (5, 3, 8) x (3, 8) equals the loop over single motors."""
    rng = np.random.default_rng(0)
    a = rng.uniform(-10, 10, size=(5, 3, 8))
    b = rng.uniform(-10, 10, size=(3, 8))
    expected = np.array([[gp(a[i, j], b[j]) for j in range(3)] for i in range(5)])
    result = gp(a, b)
    assert result.shape == (5, 3, 8)
    assert_close(result, expected, scale=np.abs(a).max() * np.abs(b).max())

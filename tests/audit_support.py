"""Shared helpers of the audit tests (``test_audit_*.py``): tolerances and the 2-DOF's lines."""

import numpy as np

from motordyn import algebra as ga

#: Table I: point masses of 0.25 kg at the ends of 1.2 m links
MASS, LENGTH = 0.25, 1.2


def rng(seed):
    return np.random.default_rng(seed)


def close(a, b, rtol, what):
    """Assert ``max |a - b| <= rtol · max(1, max |b|)``; return the difference."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    err, scale = np.abs(a - b).max(), max(1.0, np.abs(b).max())
    assert err <= rtol * scale, f"{what}: max |difference| {err:.3g} (scale {scale:.3g})"
    return err


def planar_lines(dyn, q):
    """World joint lines ``L_i = [a_i; o_i × a_i]`` (joint axis x) and point-mass maps ``N_i``.

    Built from ``body_placements`` and Table I's masses; the lines are checked against
    ``body_twists`` and the maps against ``body_momenta`` in ``test_audit_dynamics.py``.
    """
    X = dyn.body_placements(q)
    L = np.array([np.r_[x[:3, 0], np.cross(x[:3, 3], x[:3, 0])] for x in X])
    N = np.array([ga.inertia(MASS, x[:3, :3] @ [0, 0, -LENGTH] + x[:3, 3], np.zeros((3, 3))) for x in X])
    return L, N

"""Compiled one-state calls of ``τ``, ``M`` and ``q̈`` that check their own input.

The lean path of a one-state call (:mod:`motordyn.dynamics.ga.compiled.driver_one`) hands its arrays to
these drivers unconverted, ``(nq,)`` and ``(nv,)``.  Each driver first does, in compiled code,
what :class:`motordyn.dynamics.contract.inputs.Validator` does for one state in Python:

- the sum of every input entry, which is finite exactly when the Python check's is
  (``math.isfinite(sum(row.tolist()))``: the same left-to-right sum, from ``0.0``);
- the quaternion blocks of ``q``: each norm ``√(0 + x² + y² + z² + w²)`` within ``tol`` of 1,
  then the block divided by it, into a copy of ``q`` (the validator's arithmetic, so the
  same bits).

The robot comes packed as for every driver (:func:`motordyn.dynamics.ga.compiled.kernels_robot.pack`),
its integer array followed by the starts of the quaternion blocks and their count
(:func:`packed_one`): each array argument costs its unboxing, which on one state counts.
Then it calls the one-state driver of :mod:`motordyn.dynamics.ga.compiled.kernels_simd` (or
:mod:`~motordyn.dynamics.ga.compiled.kernels_simd_solve`), the one-lane block that the general path runs
on one state (compiled once for both), the same arithmetic as a batch's row, and returns the sum.  Where the sum is not finite, a quaternion is not unit or (``q̈``) the
Cholesky rule of :mod:`motordyn.dynamics.contract.solve` refuses ``M``, it returns NaN without
computing: the caller then takes the general path, whose validation names the argument
and raises.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from motordyn.dynamics.ga.compiled.kernels_algebra import compiled
from motordyn.dynamics.ga.compiled import kernels_simd, kernels_simd_solve
from motordyn.dynamics.ga.compiled.kernels_simd import BLOCK_JIT
from motordyn.dynamics.ga.compiled.singular import refused

#: the one-state drivers of the blocks, called (not inlined): their recursion is compiled once, for
#: the general path's one-state calls and for these
rnea_one, mass_matrix_one = kernels_simd.SERIAL["rnea_one"], kernels_simd.SERIAL["mass_matrix_one"]
forward_one = kernels_simd_solve.SERIAL["forward_one"]


@njit(inline="always", **BLOCK_JIT)
def entry_sum(x, total):
    """``total + x[0] + x[1] + …``, left to right."""
    for k in range(x.shape[0]):
        total += x[k]
    return total


@njit(inline="always", **BLOCK_JIT)
def unit_state(q, quat, tol, Q):
    """``Q[0] = q`` with its quaternion blocks (starting at ``quat``) normalized; whether all were unit."""
    for k in range(q.shape[0]):
        Q[0, k] = q[k]
    for s in quat:
        n = np.sqrt(0.0 + q[s] * q[s] + q[s + 1] * q[s + 1] + q[s + 2] * q[s + 2] + q[s + 3] * q[s + 3])
        if not abs(n - 1.0) <= tol:
            return False
        for k in range(s, s + 4):
            Q[0, k] = q[k] / n
    return True


def packed_one(pk, quat):
    """The packed robot ``pk`` with the quaternion starts ``quat`` and their count after its integers."""
    ints, floats = pk
    return np.concatenate([ints, np.asarray(quat, dtype=np.int64), [len(quat)]]), floats


@njit(inline="always", **BLOCK_JIT)
def checked_state(q, pk, tol, total):
    """``q`` as a (1, nq) state for the blocks (quaternions normalized) and whether it passed:
    ``total`` finite, every quaternion unit (the starts at the end of ``pk[0]``, :func:`packed_one`)."""
    ri = pk[0]
    nquat = ri[ri.shape[0] - 1]
    Q = np.empty((1, q.shape[0]))
    ok = np.isfinite(total) and unit_state(q, ri[ri.shape[0] - 1 - nquat:ri.shape[0] - 1], tol, Q)
    return Q, ok


def _drivers():
    """``τ``, ``M`` and ``q̈`` of one state whose joint motors the kernels make (no ``Em``): check,
    then the one-lane block (serial only)."""
    def rnea_state_one(q, v, a, pk, tol, out):
        total = entry_sum(a, entry_sum(v, entry_sum(q, 0.0)))
        Q, ok = checked_state(q, pk, tol, total)
        if not ok:
            return np.nan
        n = v.shape[0]
        rnea_one(Q, np.empty((1, 0, 8)), v.reshape((1, n)), a.reshape((1, n)), pk, out.reshape((1, n)))
        return total

    def mass_state_one(q, pk, tol, out):
        total = entry_sum(q, 0.0)
        Q, ok = checked_state(q, pk, tol, total)
        if not ok:
            return np.nan
        stream = out.size < 0                   # False, as a boolean: the literal False compiles a signature of its own
        mass_matrix_one(Q, np.empty((1, 0, 8)), pk, out.reshape((1,) + out.shape), stream)
        return total

    def forward_state_one(q, v, tau, pk, tol, max_condition, out):
        total = entry_sum(tau, entry_sum(v, entry_sum(q, 0.0)))
        Q, ok = checked_state(q, pk, tol, total)
        if not ok:
            return np.nan
        n, diag = v.shape[0], np.empty((1, 2))
        forward_one(Q, np.empty((1, 0, 8)), v.reshape((1, n)), tau.reshape((1, n)), pk, out.reshape((1, n)), diag)
        if refused(diag[0, 0], diag[0, 1], max_condition):        # the singular-M rule
            return np.nan
        return total

    return compiled(dict(rnea_state_one=rnea_state_one, mass_state_one=mass_state_one,
                         forward_state_one=forward_state_one), __name__, BLOCK_JIT)[0]


#: the one-state drivers (serial, compiled at first use or loaded from numba's cache)
SERIAL = _drivers()

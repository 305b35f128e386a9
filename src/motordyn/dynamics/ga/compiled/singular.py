"""The singular-mass-matrix rule, compiled: :func:`motordyn.dynamics.contract.solve.refused` itself, jitted.

The rule is written once, in :mod:`motordyn.dynamics.contract.solve`; compiled code that
checks one state's Cholesky pivots calls this jitted copy of the same function
(:func:`~motordyn.dynamics.ga.compiled.kernels_algebra.numba_sources` follows ``solve.py``, so
an edit of the rule renames the compiled code that inlines it).
"""

from __future__ import annotations

from numba import njit

from motordyn.dynamics.contract import solve

#: ``refused(lo, hi, max_condition)``: True where the rule refuses the state
refused = njit(inline="always", nogil=True)(solve.refused)

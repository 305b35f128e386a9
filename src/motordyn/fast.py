"""The GA backend on compiled kernels (:mod:`motordyn.kernels`), same interface and results.

:class:`FastGADynamics` replaces the numpy recursion's hot terms by numba kernels of the
same recursion; the readable :class:`~motordyn.ga_dynamics.GADynamics` stays the source
of truth and the two are tested equal to 1e-12 relative.  Batches of at least
``PARALLEL_BATCH`` states run on all cores.
"""

from __future__ import annotations

import numpy as np

from . import kernels as K
from .dynamics import MAX_CONDITION
from .ga_dynamics import GADynamics

__all__ = ["FastGADynamics"]

#: batches at least this large use the prange-parallel drivers (on 2 cores, from 64 states
#: they take about half the serial time; smaller batches gain little: benchmarks/README.md)
PARALLEL_BATCH = 64


class FastGADynamics(GADynamics):
    """:class:`GADynamics` with its recursions compiled by numba (``pip install motordyn[fast]``).

    Parameters
    ----------
    model : RobotModel
    """

    def __init__(self, model):
        super().__init__(model)
        m = model
        self._args = (np.ascontiguousarray(m.parent, dtype=np.int64), np.ascontiguousarray(m.screws),
                      np.ascontiguousarray(m.mass), np.ascontiguousarray(m.com),
                      np.ascontiguousarray(m.inertia_com))

    def _k(self, name, B):
        return (K.PARALLEL if B >= PARALLEL_BATCH else K.SERIAL)[name]

    def _check(self, q, diag):
        """Raise, as the reference does, where the Cholesky diagonal shows a bad M."""
        lo = np.where(diag[:, 0] > 0, diag[:, 0], 1.0)
        self._refuse(q, (diag[:, 0] <= 0) | ((diag[:, 1] / lo) ** 2 > MAX_CONDITION))

    def _rnea(self, q, v, a):
        out = np.empty_like(q)
        self._k("rnea", len(q))(q, v, a, *self._args, self.G, out)
        return out

    def _gravity(self, q):
        z = np.zeros_like(q)
        return self._rnea(q, z, z)

    def _mass(self, q):
        out = np.empty((len(q), self.n, self.n))
        self._k("mass_matrix", len(q))(q, *self._args, out)
        return out

    def _coriolis(self, q, v):
        out = np.empty((len(q), self.n, self.n))
        self._k("coriolis", len(q))(q, v, *self._args, out)
        return out

    def _forward(self, q, v, tau):
        out, diag = np.empty_like(q), np.empty((len(q), 2))
        self._k("forward", len(q))(q, v, tau, *self._args, self.G, out, diag)
        self._check(q, diag)
        return out

    def _mass_solve(self, q, b):
        out, diag = np.empty_like(q), np.empty((len(q), 2))
        self._k("mass_solve", len(q))(q, np.ascontiguousarray(b), *self._args, out, diag)
        self._check(q, diag)
        return out

    def _hamiltonian_gradient(self, q, p):
        dq, qd, diag = np.empty_like(q), np.empty_like(q), np.empty((len(q), 2))
        self._k("dH", len(q))(q, p, *self._args, self.G, dq, qd, diag)
        self._check(q, diag)
        return dq, qd

    def _momenta(self, q, v):
        out = np.empty_like(q)
        self._k("momenta", len(q))(q, v, *self._args, out)
        return out

    def _body_energies(self, q, v):
        T, V = np.empty_like(q), np.empty_like(q)
        self._k("energies", len(q))(q, v, *self._args, self.model.gravity, T, V)
        return T, V

"""The consistency suite: every GA term against Pinocchio at seeded random states.

Each row compares one term of the GA backend -- the compiled
:class:`~motordyn.fast.FastGADynamics` when numba is installed, else the numpy reference
:class:`~motordyn.ga_dynamics.GADynamics` (``fast=False`` forces it) -- with its Pinocchio
reference (``docs/dynamics.md`` lists which Pinocchio function or identity).
The error of a term is ``max |ga - ref| / max(1, max |ref|)`` over all states and
components; it passes when that is at most ``tol`` (default 1e-9).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np

from .robots import load

__all__ = ["Row", "Report", "compare", "random_states", "reports_json"]

TOLERANCE = 1e-9


@dataclass(frozen=True)
class Row:
    """One term of the comparison.

    Attributes
    ----------
    term, reference : str
        The GA term and what it is compared with.
    max_abs, max_rel : float
        Largest absolute error, and relative error scaled by ``max(1, max |reference|)``.
    tol : float
        Relative tolerance.
    """

    term: str
    reference: str
    max_abs: float
    max_rel: float
    tol: float

    @property
    def passed(self):
        """Whether ``max_rel <= tol``."""
        return bool(self.max_rel <= self.tol)


@dataclass(frozen=True)
class Report:
    """Result of :func:`compare` for one robot.

    Attributes
    ----------
    source : str
    n, states, seed : int
        Joints, random states and their seed.
    rows : tuple of Row
    """

    source: str
    n: int
    states: int
    seed: int
    rows: tuple

    @property
    def passed(self):
        """Whether every row passed."""
        return all(r.passed for r in self.rows)

    def worst(self):
        """Largest relative error over the rows."""
        return max(r.max_rel for r in self.rows)

    def to_dict(self):
        """Plain-data form (for ``--json``)."""
        return dict(source=self.source, n=self.n, states=self.states, seed=self.seed,
                    passed=self.passed,
                    rows=[dict(asdict(r), passed=r.passed) for r in self.rows])

    def format(self):
        """Aligned text table."""
        head = ("term", "reference (Pinocchio)", "max abs err", "max rel err", "tol", "pass")
        body = [(r.term, r.reference, f"{r.max_abs:.2e}", f"{r.max_rel:.2e}", f"{r.tol:.0e}",
                 "ok" if r.passed else "FAIL") for r in self.rows]
        w = [max(len(x[i]) for x in [head] + body) for i in range(len(head))]
        line = lambda x: "  ".join(c.ljust(k) for c, k in zip(x, w)).rstrip()  # noqa: E731
        verdict = "all terms pass" if self.passed else "SOME TERMS FAIL"
        title = f"{self.source}: n = {self.n}, {self.states} states, seed {self.seed}: {verdict}"
        return "\n".join([title, line(head), line(["-" * k for k in w])] + [line(b) for b in body])

    def __str__(self):
        return self.format()


def random_states(n, states, seed):
    """Seeded random states: ``q`` uniform in [-π, π], ``v, a, tau`` standard normal.

    Parameters
    ----------
    n, states, seed : int
        Joints, number of states, seed of ``np.random.default_rng``.

    Returns
    -------
    q, v, a, tau : ndarray, shape (states, n)
    """
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (states, n))
    return q, rng.standard_normal((states, n)), rng.standard_normal((states, n)), \
        rng.standard_normal((states, n))


def _row(term, reference, x, ref, tol):
    x, ref = np.asarray(x), np.asarray(ref)
    err = np.abs(x - ref).max()
    return Row(term, reference, float(err), float(err / max(1.0, np.abs(ref).max())), tol)


def compare(source, states=20, seed=0, tol=TOLERANCE, fast=None):
    """Evaluate both backends at seeded random states, term by term.

    Parameters
    ----------
    source : str or Path
        A URDF path, bundled robot or example-robot-data name (see :func:`motordyn.load`).
    states : int
        Number of random states.
    seed : int
        Seed of ``np.random.default_rng``.
    tol : float
        Relative tolerance, scaled by ``max(1, |reference|)``.
    fast : bool, optional
        GA backend: compiled kernels or the numpy reference (see :func:`motordyn.load`).

    Returns
    -------
    Report
    """
    if states < 1:
        raise ValueError(f"states: expected a positive number of states, got {states}")
    ga, pin = load(source, "ga", fast=fast), load(source, "pinocchio")
    q, v, a, tau = random_states(ga.n, states, seed)
    p = pin.momenta(q, v)
    C = pin.coriolis_matrix(q, v)
    g = pin.gravity(q)
    M = pin.mass_matrix(q)
    T, V = pin.total_energies(q, v).T
    H = 0.5 * np.einsum("bi,bi->b", p, v) + V
    dHdq, dHdp = ga.hamiltonian_gradient(q, p)
    pdot_ref = np.einsum("bij,bj->bi", M, pin.forward_dynamics(q, v, tau)) \
        + np.einsum("bij,bj->bi", C + np.swapaxes(C, 1, 2), v)           # d(Mv)/dt, Ṁ = C + Cᵀ
    rows = [
        ("frame placements", "forwardKinematics: oMi", ga.frame_placements(q), pin.frame_placements(q)),
        ("world twists s_j", "oMi.act(v_i)", ga.body_twists(q, v), pin.body_twists(q, v)),
        ("tau", "rnea(q, v, a)", ga.inverse_dynamics(q, v, a), pin.inverse_dynamics(q, v, a)),
        ("M", "crba (symmetrized)", ga.mass_matrix(q), M),
        ("C", "computeCoriolisMatrix", ga.coriolis_matrix(q, v), C),
        ("C v", "rnea(q, v, 0) - g", np.einsum("bij,bj->bi", ga.coriolis_matrix(q, v), v),
         pin.bias(q, v) - g),
        ("g", "computeGeneralizedGravity", ga.gravity(q), g),
        ("forward dynamics", "aba", ga.forward_dynamics(q, v, tau), pin.forward_dynamics(q, v, tau)),
        ("p", "M v", ga.momenta(q, v), p),
        ("body momenta P_j", "oMi.act(I_i v_i)", ga.body_momenta(q, v), pin.body_momenta(q, v)),
        ("T", "computeKineticEnergy", ga.kinetic_energy(q, v), T),
        ("V", "computePotentialEnergy", ga.potential_energy(q), V),
        ("H", "½ pᵀv + V", ga.hamiltonian(q, p), H),
        ("H_j (local)", "energy regressors, per body", ga.local_hamiltonians(q, v), pin.local_hamiltonians(q, v)),
        ("ΣH_j - H", "0", ga.local_hamiltonians(q, v).sum(-1) - ga.hamiltonian(q, p), np.zeros(states)),
        ("dH/dp", "v", dHdp, v),
        ("dH/dq", "g - Cᵀ v", dHdq, g - np.einsum("bji,bj->bi", C, v)),
        ("p dot", "M aba + (C + Cᵀ) v", ga.momentum_rate(q, p, tau), pdot_ref),
    ]
    return Report(str(source), ga.n, states, seed,
                  tuple(_row(t, r, x, y, tol) for t, r, x, y in rows))


def reports_json(reports):
    """JSON text of several reports.

    Parameters
    ----------
    reports : iterable of Report

    Returns
    -------
    str
    """
    return json.dumps([r.to_dict() for r in reports], indent=2)

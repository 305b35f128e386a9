"""The consistency suite across N backends: one column per pair of backends.

:func:`compare_backends` loads the same robot with every named backend, evaluates each
term of the contract at the same seeded states (drawn from the first backend) and reports,
for every pair ``(A, B)``, ``max |A - B| / max(1, max |A|, max |B|)``.  A term passes for a
pair when that is at most ``tol`` (times the largest ``cond(M)`` for the terms that solve with
``M``, marked ``× cond(M)``).  A term that either backend of a pair does not provide is
``not provided`` for that pair; the solve terms are ``skipped`` where ``M`` is singular.
:func:`motordyn.analysis.consistency.compare` is the two-backend GA-against-Pinocchio suite,
unchanged; this module is what ``motordyn check --backends`` runs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from motordyn.analysis.consistency import SOLVES, TOLERANCE, conditioning, random_states, table
from motordyn.analysis.whole_body import Skip, common_frames, contact_frame, contact_terms, frame_terms
from motordyn.dynamics.contract.base import NotProvidedError
from motordyn.dynamics.contract.loading import load

__all__ = ["PairRow", "MultiReport", "compare_backends", "multi_reports_json", "TERMS"]


def _energies(dyn, q, v):
    """``(T, V)`` by the backend's own total-energy routine where it has one, else its sums."""
    if hasattr(dyn, "total_energies"):
        return dyn.total_energies(q, v)
    return np.stack([dyn.kinetic_energy(q, v), dyn.potential_energy(q)], -1)


#: (term, capability, solves with M?, evaluation on one backend at (q, v, a, tau))
TERMS = (
    ("body placements", "placements", False, lambda d, q, v, a, t: d.body_placements(q)),
    ("world twists s_j", "body_terms", False, lambda d, q, v, a, t: d.body_twists(q, v)),
    ("tau", None, False, lambda d, q, v, a, t: d.inverse_dynamics(q, v, a)),
    ("M", None, False, lambda d, q, v, a, t: d.mass_matrix(q)),
    ("C", "coriolis", False, lambda d, q, v, a, t: d.coriolis_matrix(q, v)),
    ("C v", "coriolis", False, lambda d, q, v, a, t: np.einsum("bij,bj->bi", d.coriolis_matrix(q, v), v)),
    ("g", None, False, lambda d, q, v, a, t: d.gravity(q)),
    ("bias", None, False, lambda d, q, v, a, t: d.bias(q, v)),
    ("forward dynamics", None, True, lambda d, q, v, a, t: d.forward_dynamics(q, v, t)),
    ("p", None, False, lambda d, q, v, a, t: d.momenta(q, v)),
    ("body momenta P_j", "body_terms", False, lambda d, q, v, a, t: d.body_momenta(q, v)),
    ("T", "energies", False, lambda d, q, v, a, t: _energies(d, q, v)[:, 0]),
    ("V", "energies", False, lambda d, q, v, a, t: _energies(d, q, v)[:, 1]),
    ("H", "energies", True, lambda d, q, v, a, t: d.hamiltonian(q, d.momenta(q, v))),
    ("H_j (local)", "energies", False, lambda d, q, v, a, t: d.local_hamiltonians(q, v)),
    ("dH/dp", None, True, lambda d, q, v, a, t: d.hamiltonian_gradient(q, d.momenta(q, v))[1]),
    ("dH/dq", None, True, lambda d, q, v, a, t: d.hamiltonian_gradient(q, d.momenta(q, v))[0]),
    ("p dot", None, True, lambda d, q, v, a, t: d.momentum_rate(q, d.momenta(q, v), t)),
)


@dataclass(frozen=True)
class PairRow:
    """One term, compared for every pair of backends.

    Attributes
    ----------
    term : str
    tol : float
        Relative tolerance (already scaled by cond(M) for a solve term).
    scaled : bool
    errors : tuple of float
        Per pair, ``max |A - B| / max(1, max |A|, max |B|)`` (``nan`` where not compared).
    status : tuple of str
        Per pair: ``"ok"``, ``"FAIL"``, ``"not provided"`` or ``"skipped"``.
    """

    term: str
    tol: float
    scaled: bool
    errors: tuple
    status: tuple

    @property
    def passed(self):
        """Whether no pair fails."""
        return "FAIL" not in self.status


@dataclass(frozen=True)
class MultiReport:
    """Result of :func:`compare_backends` for one robot.

    Attributes
    ----------
    source : str
    backends : tuple of str
    pairs : tuple of (str, str)
    n, nq, states, seed : int
    rows : tuple of PairRow
    floating_base : bool
    mimic : tuple of str
    cond : tuple of float
    note : str
    """

    source: str
    backends: tuple
    pairs: tuple
    n: int
    nq: int
    states: int
    seed: int
    rows: tuple
    floating_base: bool = False
    mimic: tuple = ()
    cond: tuple = (float("nan"), float("nan"))
    note: str = ""

    @property
    def passed(self):
        """Whether no term fails for any pair."""
        return all(r.passed for r in self.rows)

    def worst(self, pair):
        """Largest compared error of one pair (0 if none).

        Parameters
        ----------
        pair : (str, str)

        Returns
        -------
        float
        """
        k = self.pairs.index(tuple(pair))
        return max([r.errors[k] for r in self.rows if np.isfinite(r.errors[k])] + [0.0])

    def to_dict(self):
        """Plain-data form (``--json``): the same table as :meth:`format`."""
        names = ["–".join(p) for p in self.pairs]
        return dict(source=self.source, backends=list(self.backends), pairs=names, n=self.n, nq=self.nq,
                    states=self.states, seed=self.seed, floating_base=self.floating_base,
                    mimic=list(self.mimic), cond=list(self.cond), note=self.note, passed=self.passed,
                    rows=[dict(term=r.term, tol=r.tol, scaled=r.scaled, passed=r.passed,
                               pairs={nm: dict(max_rel=e, status=s) for nm, e, s in zip(names, r.errors, r.status)})
                          for r in self.rows])

    def format(self):
        """Aligned text table, one column per pair of backends."""
        if not self.rows:
            return f"{self.source}: no moving joint: every term is empty (nothing to compare)"
        head = ("term", "tol") + tuple(f"{a}–{b}" for a, b in self.pairs)
        body = []
        for r in self.rows:
            tol = f"{r.tol / self.cond[1]:.0e} × {self.cond[1]:.1e}" if r.scaled else f"{r.tol:.0e}"
            cells = tuple(s if s in ("not provided", "skipped") else f"{e:.2e}" + (" FAIL" if s == "FAIL" else "")
                          for e, s in zip(r.errors, r.status))
            body.append((r.term, tol) + cells)
        verdict = "all terms agree" if self.passed else "SOME TERMS DIFFER"
        kind = ", floating base" if self.floating_base else ""
        kind += f", {len(self.mimic)} mimic joints coupled" if self.mimic else ""
        title = (f"{self.source}: nq = {self.nq}, nv = {self.n}{kind}, {self.states} states, seed {self.seed}, "
                 f"cond(M) {self.cond[0]:.1e}…{self.cond[1]:.1e}, backends {', '.join(self.backends)}: {verdict}")
        foot = ["error: max |A - B| / max(1, max |A|, max |B|); solve terms: tolerance × the largest cond(M)"]
        return "\n".join([title] + table(head, body) + foot + ([self.note] if self.note else []))

    def __str__(self):
        return self.format()


def _evaluate(dyn, cap, fn, args):
    """A term on one backend, ``None`` if it does not provide it, :class:`Skip` if it cannot at these states."""
    if cap is not None and not dyn.provides(cap):
        return None
    try:
        return np.asarray(fn(dyn, *args))
    except NotProvidedError:
        return None
    except Skip:
        return Skip


def compare_backends(source, backends=("ga", "pinocchio"), states=20, seed=0, tol=TOLERANCE, fast=None,
                     floating_base=None, mimic="couple"):
    """Evaluate every term on N backends at the same seeded states; compare every pair.

    Parameters
    ----------
    source : str, Path or RobotDescription
        See :func:`motordyn.load`.
    backends : sequence of (str or Dynamics)
        At least two: registered names (:func:`motordyn.dynamics.contract.registry.names`), or backends
        already loaded (e.g. with non-default options).  The states are drawn from the first.
    states, seed : int
    tol : float
    fast : bool, optional
        GA backend: compiled kernels or the numpy reference.
    floating_base : bool, optional
    mimic : {"couple", "independent"}

    Returns
    -------
    MultiReport
    """
    if not (isinstance(states, (int, np.integer)) and states >= 1):
        raise ValueError(f"states: expected a positive number of states, got {states}")
    backends = tuple(backends)
    if len(backends) < 2:
        raise ValueError(f"backends: expected at least two backends to compare, got {backends}")
    dyns = [b if not isinstance(b, str) else
            load(source, b, floating_base=floating_base, mimic=mimic, **({"fast": fast} if b == "ga" else {}))
            for b in backends]
    names = tuple(b if isinstance(b, str) else b.backend for b in backends)
    if len(set(names)) != len(names):
        raise ValueError(f"backends: expected distinct backends, got {names}")
    pairs = tuple(combinations(range(len(dyns)), 2))
    ref = dyns[0]
    meta = dict(nq=ref.nq, floating_base=ref.floating_base, mimic=ref.mimic)
    pair_names = tuple((names[i], names[j]) for i, j in pairs)
    if ref.nv == 0:
        return MultiReport(str(source), names, pair_names, 0, states=states, seed=seed, rows=(), **meta)
    q, v, a, tau = random_states(ref, states, seed)
    bad, cond, note = conditioning(ref, ref.mass_matrix(q))
    meta.update(cond=cond, note=note)
    rows = []
    frames = common_frames(dyns)
    whole_body = tuple((term, cap, solve, fn) for term, _, cap, solve, fn in frame_terms(frames)
                       + contact_terms(frames, contact_frame(dyns, frames)))
    for term, cap, solve, fn in TERMS + whole_body:
        t = tol * cond[1] if solve else tol
        if solve and bad.any():
            rows.append(PairRow(term, t, solve, (float("nan"),) * len(pairs), ("skipped",) * len(pairs)))
            continue
        vals = [_evaluate(d, cap, fn, (q, v, a, tau)) for d in dyns]
        errs, status = [], []
        for i, j in pairs:
            x, y = vals[i], vals[j]
            if x is None or y is None:
                errs.append(float("nan"))
                status.append("not provided")
                continue
            if x is Skip or y is Skip:                   # (the contact's rows are dependent)
                errs.append(float("nan"))
                status.append("skipped")
                continue
            scale = max([1.0] + [float(np.abs(z).max()) for z in (x, y) if z.size])
            e = float(np.abs(x - y).max()) / scale if x.size else 0.0
            errs.append(e)
            status.append("ok" if e <= t else "FAIL")
        rows.append(PairRow(term, t, solve, tuple(errs), tuple(status)))
    return MultiReport(str(source), names, pair_names, ref.nv, states=states, seed=seed, rows=tuple(rows), **meta)


def multi_reports_json(reports):
    """JSON text of several :class:`MultiReport`.

    Parameters
    ----------
    reports : iterable of MultiReport

    Returns
    -------
    str
    """
    return json.dumps([r.to_dict() for r in reports], indent=2, allow_nan=True)

"""The consistency suite: every GA term against Pinocchio at seeded random states.

Each row compares one term of the GA backend -- the compiled
:class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics` when numba is installed (every joint type), else the numpy
reference :class:`~motordyn.dynamics.ga.reference.GADynamics` (``fast=False`` forces it) -- with its
Pinocchio reference (``docs/dynamics.md`` lists which Pinocchio function or identity).
The error of a term is ``max |ga - ref| / max(1, max |ref|)`` over all states and
components; it passes when that is at most its tolerance: ``tol`` (default 1e-9), times
the largest ``cond(M)`` over the states for the terms that solve with ``M`` (marked
``× cond(M)`` in the table).  A term the backend does not provide is reported ``not
provided``; the solve terms are ``skipped`` when ``M`` is singular at a state (massless
bodies), naming the bodies, and every other term is still reported.

Mimic robots are compared with Pinocchio's independent-joint model reduced by the
coupling (``M = GᵀMG`` ...); where Pinocchio's own ``mimic=True`` model builds, its error
against that reduction is a further column, ``native mimic``.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from motordyn.dynamics.contract.loading import load
from motordyn.dynamics.contract.solve import singular_states
from motordyn.analysis.whole_body import CONTACT_TERMS, Skip, common_frames, contact_frame, contact_terms, frame_terms

__all__ = ["Row", "Report", "compare", "random_states", "reports_json", "TOLERANCE", "conditioning", "table"]

TOLERANCE = 1e-9
#: terms that solve with M: their tolerance is scaled by cond(M)
SOLVES = ("forward dynamics", "H", "ΣH_j - H", "dH/dp", "dH/dq", "p dot", "dq̈/dq", "dq̈/dv", "d²H/d(q, p)²",
          *CONTACT_TERMS)


@dataclass(frozen=True)
class Row:
    """One term of the comparison.

    Attributes
    ----------
    term, reference : str
        The GA term and what it is compared with.
    max_abs, max_rel : float
        Largest absolute error, and relative error scaled by ``max(1, max |reference|)``
        (``nan`` for a term not compared).
    tol : float
        Relative tolerance (already scaled by cond(M) for a solve term).
    status : str
        ``"ok"``, ``"FAIL"``, ``"not provided"`` or ``"skipped"`` (singular M; the
        report's ``note`` says where).
    scaled : bool
        Whether ``tol`` was scaled by cond(M) (the largest over the states).
    native : float or None
        Error of Pinocchio's own ``mimic=True`` model against the reference, where it runs.
    """

    term: str
    reference: str
    max_abs: float
    max_rel: float
    tol: float
    status: str = ""
    scaled: bool = False
    native: float = None

    @property
    def passed(self):
        """Whether the row does not fail (``ok``, ``not provided`` or ``skipped``)."""
        return self.status != "FAIL"


@dataclass(frozen=True)
class Report:
    """Result of :func:`compare` for one robot.

    Attributes
    ----------
    source : str
    n, states, seed : int
        Velocity coordinates, random states and their seed.
    rows : tuple of Row
    nq : int
    floating_base : bool
    mimic : tuple of str
    cond : tuple of float
        Smallest and largest cond(M) over the states.
    note : str
        Why terms were skipped, if any.
    """

    source: str
    n: int
    states: int
    seed: int
    rows: tuple
    nq: int = 0
    floating_base: bool = False
    mimic: tuple = ()
    cond: tuple = (float("nan"), float("nan"))
    note: str = ""

    @property
    def passed(self):
        """Whether no row failed."""
        return all(r.passed for r in self.rows)

    def worst(self):
        """Largest relative error over the compared rows (0 if none)."""
        return max([r.max_rel for r in self.rows if np.isfinite(r.max_rel)] + [0.0])

    def to_dict(self):
        """Plain-data form (for ``--json``)."""
        return dict(source=self.source, n=self.n, nq=self.nq, states=self.states, seed=self.seed,
                    floating_base=self.floating_base, mimic=list(self.mimic), cond=list(self.cond),
                    note=self.note,
                    passed=self.passed, rows=[dict(asdict(r), passed=r.passed) for r in self.rows])

    def format(self):
        """Aligned text table."""
        native = any(r.native is not None for r in self.rows)
        head = ("term", "reference (Pinocchio)", "max abs err", "max rel err", "tol", "status") \
            + (("native mimic",) if native else ())
        body = []
        for r in self.rows:
            num = np.isfinite(r.max_rel)
            cells = (r.term, r.reference, f"{r.max_abs:.2e}" if num else "-", f"{r.max_rel:.2e}" if num else "-",
                     f"{r.tol / self.cond[1]:.0e} × {self.cond[1]:.1e}" if r.scaled and num else f"{r.tol:.0e}",
                     r.status)
            if native:
                cells += ("-" if r.native is None else f"{r.native:.2e}",)
            body.append(cells)
        verdict = "all terms pass" if self.passed else "SOME TERMS FAIL"
        kind = ", floating base" if self.floating_base else ""
        kind += f", {len(self.mimic)} mimic joints coupled" if self.mimic else ""
        title = (f"{self.source}: nq = {self.nq}, nv = {self.n}{kind}, {self.states} states, seed {self.seed}, "
                 f"cond(M) {self.cond[0]:.1e}…{self.cond[1]:.1e}: {verdict}")
        if not self.rows:
            return f"{self.source}: no moving joint: every term is empty (nothing to compare)"
        foot = ["solve terms: tolerance × the largest cond(M) over the states"]
        if self.note:
            foot.append(self.note)
        return "\n".join([title] + table(head, body) + foot)

    def __str__(self):
        return self.format()


def random_states(dyn, states, seed):
    """Seeded random states: ``q`` from :meth:`~motordyn.Dynamics.random_configuration`, ``v, a, tau`` normal.

    Parameters
    ----------
    dyn : Dynamics
    states, seed : int

    Returns
    -------
    q : ndarray, shape (states, nq)
    v, a, tau : ndarray, shape (states, nv)
    """
    rng = np.random.default_rng(seed)
    q = dyn.random_configuration(rng, states)
    v, a, tau = (rng.standard_normal((states, dyn.nv)) for _ in range(3))
    return q, v, a, tau


def table(head, body):
    """Lines of an aligned text table: the header, a rule, one line per row.

    Parameters
    ----------
    head : sequence of str
    body : sequence of sequence of str

    Returns
    -------
    list of str
    """
    w = [max(len(x[i]) for x in [head] + list(body)) for i in range(len(head))]
    line = lambda x: "  ".join(c.ljust(k) for c, k in zip(x, w)).rstrip()  # noqa: E731
    return [line(head), line(["-" * k for k in w])] + [line(b) for b in body]


def conditioning(dyn, M):
    """Singular states of ``M``, the range of ``cond(M)`` over the others, and a note.

    Parameters
    ----------
    dyn : Dynamics
        Names the massless bodies in the note (where it provides body masses).
    M : ndarray, shape (B, n, n)

    Returns
    -------
    bad : ndarray of bool, shape (B,)
    cond : (float, float)
        Smallest and largest ``cond(M)`` over the non-singular states.
    note : str
        Why the solve terms are skipped, or ``""``.
    """
    bad = singular_states(M)
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(M[~bad]) if (~bad).any() else np.array([np.inf])
    rng = (float(cond.min()), float(np.max(cond[np.isfinite(cond)], initial=cond.min())))
    note = ""
    if bad.any():
        massless = [nm for nm, m in zip(dyn.body_names, dyn.body_masses()) if m == 0] \
            if dyn.provides("placements") else []
        note = (f"skipped: M singular at {int(bad.sum())} of {len(M)} states"
                + (f" (massless bodies: {', '.join(massless)})" if massless else ""))
    return bad, rng, note


def _row(term, reference, x, ref, tol, scaled=False):
    x, ref = np.asarray(x), np.asarray(ref)
    err = float(np.abs(x - ref).max()) if x.size else 0.0
    rel = err / max(1.0, float(np.abs(ref).max()) if ref.size else 1.0)
    return Row(term, reference, err, rel, tol, "ok" if rel <= tol else "FAIL", scaled)


def _terms(ga, pin, q, v, a, tau):
    """``(term, reference, capability, solve?, ga(), ref())`` for every row (evaluated lazily)."""
    ein = np.einsum
    C = lambda: pin.coriolis_matrix(q, v)  # noqa: E731
    p = lambda: pin.momenta(q, v)  # noqa: E731
    group = not ga.cspace.euclidean
    return [
        ("body placements", "forwardKinematics: oMi", "placements", False,
         lambda: ga.body_placements(q), lambda: pin.body_placements(q)),
        ("world twists s_j", "oMi.act(v_i)", "body_terms", False,
         lambda: ga.body_twists(q, v), lambda: pin.body_twists(q, v)),
        ("tau", "rnea(q, v, a)", None, False, lambda: ga.inverse_dynamics(q, v, a),
         lambda: pin.inverse_dynamics(q, v, a)),
        ("M", "crba (symmetrized)", None, False, lambda: ga.mass_matrix(q), lambda: pin.mass_matrix(q)),
        ("C", "computeCoriolisMatrix", "coriolis", False, lambda: ga.coriolis_matrix(q, v), C),
        ("C v", "rnea(q, v, 0) - g", "coriolis", False, lambda: ein("bij,bj->bi", ga.coriolis_matrix(q, v), v),
         lambda: pin.bias(q, v) - pin.gravity(q)),
        ("g", "computeGeneralizedGravity", None, False, lambda: ga.gravity(q), lambda: pin.gravity(q)),
        ("forward dynamics", "aba", None, True, lambda: ga.forward_dynamics(q, v, tau),
         lambda: pin.forward_dynamics(q, v, tau)),
        ("p", "M v", None, False, lambda: ga.momenta(q, v), p),
        ("body momenta P_j", "oMi.act(I_i v_i)", "body_terms", False,
         lambda: ga.body_momenta(q, v), lambda: pin.body_momenta(q, v)),
        ("T", "computeKineticEnergy", "energies", False, lambda: ga.kinetic_energy(q, v),
         lambda: pin.total_energies(q, v)[:, 0]),
        ("V", "computePotentialEnergy", "energies", False, lambda: ga.potential_energy(q),
         lambda: pin.total_energies(q, v)[:, 1]),
        ("H", "½ pᵀv + V", "energies", True, lambda: ga.hamiltonian(q, p()),
         lambda: 0.5 * ein("bi,bi->b", p(), v) + pin.total_energies(q, v)[:, 1]),
        ("H_j (local)", "energy regressors, per body", "energies", False,
         lambda: ga.local_hamiltonians(q, v), lambda: pin.local_hamiltonians(q, v)),
        ("ΣH_j - H", "0", "energies", True,
         lambda: ga.local_hamiltonians(q, v).sum(-1) - ga.hamiltonian(q, p()), lambda: np.zeros(len(q))),
        ("dH/dp", "v", None, True, lambda: ga.hamiltonian_gradient(q, p())[1], lambda: v),
        ("dH/dq", "g - ½vᵀ(∂τ/∂q(q,0,v) - ∂g/∂q)" if group else "g - Cᵀ v", None, True,
         lambda: ga.hamiltonian_gradient(q, p())[0],
         (lambda: pin.hamiltonian_gradient(q, p())[0]) if group
         else (lambda: pin.gravity(q) - ein("bji,bj->bi", C(), v))),
        ("p dot", "M aba + (C + Cᵀ) v", "coriolis", True, lambda: ga.momentum_rate(q, p(), tau),
         lambda: ein("bij,bj->bi", pin.mass_matrix(q), pin.forward_dynamics(q, v, tau))
         + ein("bij,bj->bi", C() + np.swapaxes(C(), 1, 2), v)),
        # derivatives (capability "derivatives"), along integrate(q, δ)
        ("dτ/dq", "computeRNEADerivatives", "derivatives", False,
         lambda: ga.inverse_dynamics_derivatives(q, v, a)[0], lambda: pin.inverse_dynamics_derivatives(q, v, a)[0]),
        ("dτ/dv", "computeRNEADerivatives", "derivatives", False,
         lambda: ga.inverse_dynamics_derivatives(q, v, a)[1], lambda: pin.inverse_dynamics_derivatives(q, v, a)[1]),
        ("dq̈/dq", "computeABADerivatives", "derivatives", True,
         lambda: ga.forward_dynamics_derivatives(q, v, tau)[0], lambda: pin.forward_dynamics_derivatives(q, v, tau)[0]),
        ("dq̈/dv", "computeABADerivatives", "derivatives", True,
         lambda: ga.forward_dynamics_derivatives(q, v, tau)[1], lambda: pin.forward_dynamics_derivatives(q, v, tau)[1]),
        ("J (world)", "getJointJacobian", "derivatives", False, lambda: ga.jacobians(q), lambda: pin.jacobians(q)),
        ("J dot (world)", "getJointJacobianTimeVariation", "derivatives", False,
         lambda: ga.jacobians_time_derivative(q, v), lambda: pin.jacobians_time_derivative(q, v)),
        ("d²H/d(q, p)²", "RNEA derivatives; H_qq: 5-point stencil", "derivatives", True,
         lambda: ga.hamiltonian_hessian(q, p()), lambda: pin.hamiltonian_hessian(q, p())),
    ]


def _bind(fn, dyn, q, v, a, tau):
    return lambda: fn(dyn, q, v, a, tau)


def compare(source, states=20, seed=0, tol=TOLERANCE, fast=None, floating_base=None, mimic="couple"):
    """Evaluate both backends at seeded random states, term by term.

    Parameters
    ----------
    source : str, Path or RobotDescription
        A URDF path, bundled robot or example-robot-data name (see :func:`motordyn.load`).
    states : int
        Number of random states.
    seed : int
        Seed of ``np.random.default_rng``.
    tol : float
        Relative tolerance, scaled by ``max(1, |reference|)`` (and by cond(M) for solves).
    fast : bool, optional
        GA backend: compiled kernels or the numpy reference (see :func:`motordyn.load`).
    floating_base : bool, optional
        See :func:`motordyn.load`.
    mimic : {"couple", "independent"}

    Returns
    -------
    Report
    """
    if not (isinstance(states, (int, np.integer)) and states >= 1):
        raise ValueError(f"states: expected a positive number of states, got {states}")
    ga = load(source, "ga", fast=fast, floating_base=floating_base, mimic=mimic)
    pin = load(source, "pinocchio", floating_base=floating_base, mimic=mimic)
    meta = dict(nq=ga.nq, floating_base=ga.floating_base, mimic=ga.mimic)
    if ga.nv == 0:
        return Report(str(source), 0, states, seed, (), **meta)
    q, v, a, tau = random_states(ga, states, seed)
    bad, meta["cond"], meta["note"] = conditioning(ga, pin.mass_matrix(q))
    rows, skips = [], []
    frames = common_frames((ga, pin))
    whole_body = [(term, ref, cap, solve, _bind(fn, ga, q, v, a, tau), _bind(fn, pin, q, v, a, tau))
                  for term, ref, cap, solve, fn in frame_terms(frames)
                  + contact_terms(frames, contact_frame((ga, pin), frames))]
    for term, ref, cap, solve, f_ga, f_ref in _terms(ga, pin, q, v, a, tau) + whole_body:
        if cap is not None and not (ga.provides(cap) and pin.provides(cap)):
            rows.append(Row(term, ref, float("nan"), float("nan"), tol, "not provided"))
        elif solve and bad.any():
            rows.append(Row(term, ref, float("nan"), float("nan"), tol, "skipped", True))
        else:
            t = tol * meta["cond"][1] if solve else tol
            try:
                rows.append(_row(term, ref, f_ga(), f_ref(), t, solve))
            except Skip as e:                     # (the contact's rows are dependent)
                rows.append(Row(term, ref, float("nan"), float("nan"), t, "skipped", solve))
                skips += [] if str(e) in skips else [str(e)]
    if skips:
        meta["note"] = "; ".join(x for x in (meta.get("note", ""), *(f"contact rows skipped: {x}" for x in skips)) if x)
    if ga.mimic:
        rows, native = _native_mimic(source, pin, rows, q, v, a)
        meta["note"] = "; ".join(x for x in (meta.get("note", ""), native) if x)
    return Report(str(source), ga.nv, states, seed, tuple(rows), **meta)


def _native_mimic(source, pin, rows, q, v, a):
    """Add Pinocchio's own ``mimic=True`` model as a column, where it builds and runs."""
    import pinocchio

    from motordyn.model.robots import resolve_with_flag

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            path = resolve_with_flag(source)[0]
            root = (pinocchio.JointModelFreeFlyer(),) if pin.floating_base else ()
            model = pinocchio.buildModelFromUrdf(str(path), *root, mimic=True)
    except Exception as e:                         # noqa: BLE001 - Pinocchio's own refusal
        return rows, f"Pinocchio's own mimic=True model does not build: {e}"
    if model.nv != pin.nv:
        return rows, f"Pinocchio's own mimic=True model has nv = {model.nv}, not {pin.nv}"
    qmaps, vmap = [], np.empty(pin.nv, dtype=int)      # our joint k ↦ the native model's slices
    for name, (joint, iq, iv) in zip(pin.joint_names, pin.cspace.joints):
        jm = model.joints[model.getJointId(name)]
        qmaps.append((iq, joint.nq, jm.idx_q, jm.nq))
        vmap[iv:iv + joint.nv] = np.arange(jm.idx_v, jm.idx_v + jm.nv)

    def native_q(x):
        out = np.empty(model.nq)
        for iq, nq, jq, jn in qmaps:
            if jn == nq:
                out[jq:jq + jn] = x[iq:iq + nq]
            elif jn == 2:                              # continuous: (cos θ, sin θ)
                out[jq:jq + 2] = np.cos(x[iq]), np.sin(x[iq])
            else:                                      # planar: (x, y, cos θ, sin θ)
                out[jq:jq + 4] = x[iq], x[iq + 1], np.cos(x[iq + 2]), np.sin(x[iq + 2])
        return out

    def native_v(x):
        out = np.empty(model.nv)
        out[vmap] = x
        return out

    def run(fn, q, *vs):
        return np.array([fn(native_q(x), *(native_v(y) for y in ys)) for x, *ys in zip(q, *vs)])
    d = model.createData()
    vv = np.ix_(vmap, vmap)
    terms = {
        "tau": lambda: run(lambda q, v, a: pinocchio.rnea(model, d, q, v, a), q, v, a)[:, vmap],
        "M": lambda: run(lambda q: pinocchio.crba(model, d, q), q)[(slice(None),) + vv],
        "g": lambda: run(lambda q: pinocchio.computeGeneralizedGravity(model, d, q), q)[:, vmap],
        "C": lambda: run(lambda q, v: pinocchio.computeCoriolisMatrix(model, d, q, v), q, v)[(slice(None),) + vv],
    }
    refs = {"tau": lambda: pin.inverse_dynamics(q, v, a), "M": lambda: pin.mass_matrix(q),
            "g": lambda: pin.gravity(q), "C": lambda: pin.coriolis_matrix(q, v)}
    out = []
    for r in rows:
        if r.term in terms:
            try:
                x, y = terms[r.term](), refs[r.term]()
                if r.term == "M":                      # crba fills the upper triangle (native order)
                    x = run(lambda q: pinocchio.crba(model, d, q), q)
                    x = (np.triu(x) + np.swapaxes(np.triu(x, 1), 1, 2))[(slice(None),) + vv]
                r = Row(**{**asdict(r), "native": float(np.abs(x - y).max() / max(1.0, np.abs(y).max()))})
            except Exception:                      # noqa: BLE001 - the native model refuses this term
                pass
        out.append(r)
    return out, ("native mimic: Pinocchio's own mimic=True model against the reduction of its "
                 "independent-joint model (docs/dynamics.md)")


def reports_json(reports):
    """JSON text of several reports.

    Parameters
    ----------
    reports : iterable of Report

    Returns
    -------
    str
    """
    return json.dumps([r.to_dict() for r in reports], indent=2, allow_nan=True)


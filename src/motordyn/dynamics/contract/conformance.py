"""The backend contract's own tests, runnable on any :class:`~motordyn.Dynamics`.

:func:`check_backend` checks what every backend must satisfy whatever its internals:
shapes of one state and of a batch, a batch equal to a loop of single states, the
identities ``C v = τ(q, v, 0) - g``, ``Ṁ = C + Cᵀ`` (central differences along
``integrate``), ``forward ∘ inverse = id``, ``M`` symmetric positive definite, a frame's
``J v`` and ``J a + J̇ v`` against its velocity and acceleration, ``hg = Ag v``, a 3d
contact's ``M q̈ + h = τ + Jᵀ λ`` with the held point's classical acceleration zero (and
``J v⁺ = 0`` after a plastic impulse), and ``NotProvidedError`` for every undeclared
capability.  A third-party backend passes it
before it registers (``docs/backends.md``).
"""

from __future__ import annotations

import numpy as np

from motordyn.dynamics.contract.base import NotProvidedError
from motordyn.dynamics.contract.contacts import Contact, RedundantContactsError

__all__ = ["check_backend"]


def _rel(x, ref):
    return float(np.abs(x - ref).max() / max(1.0, np.abs(ref).max())) if np.size(ref) else 0.0


def check_backend(dyn, states=4, seed=0, tol=1e-9):
    """Run the contract's checks on ``dyn``; return the failures (empty if it conforms).

    Parameters
    ----------
    dyn : Dynamics
    states : int
        Random states (from ``dyn.random_configuration``).
    seed : int
    tol : float
        Relative tolerance of the identities (central differences use ``1e-6``).

    Returns
    -------
    list of str
        One line per failed check.
    """
    rng = np.random.default_rng(seed)
    q = dyn.random_configuration(rng, states)
    v, a = rng.standard_normal((2, states, dyn.nv))
    bad = []

    def check(name, ok):
        if not ok:
            bad.append(name)

    tau = dyn.inverse_dynamics(q, v, a)
    M, g = dyn.mass_matrix(q), dyn.gravity(q)
    check("inverse_dynamics shape", tau.shape == (states, dyn.nv))
    check("mass_matrix shape", M.shape == (states, dyn.nv, dyn.nv))
    check("one state gives one state", dyn.inverse_dynamics(q[0], v[0], a[0]).shape == (dyn.nv,))
    check("batch equals loop", _rel(tau, np.array([dyn.inverse_dynamics(*x) for x in zip(q, v, a)])) <= tol)
    check("M symmetric", _rel(M, np.swapaxes(M, 1, 2)) <= tol)
    check("M positive definite", bool(np.all(np.linalg.eigvalsh(M)[:, 0] > 0)))
    check("τ = M a + τ(q, v, 0)", _rel(tau, np.einsum("bij,bj->bi", M, a) + dyn.bias(q, v)) <= tol)
    check("g = τ(q, 0, 0)", _rel(g, dyn.inverse_dynamics(q, 0 * v, 0 * a)) <= tol)
    check("forward ∘ inverse = id", _rel(dyn.forward_dynamics(q, v, tau), a) <= tol * np.linalg.cond(M).max())
    check("p = M v", _rel(dyn.momenta(q, v), np.einsum("bij,bj->bi", M, v)) <= tol)
    check("empty batch", dyn.inverse_dynamics(q[:0], v[:0], a[:0]).shape == (0, dyn.nv))
    if dyn.provides("coriolis"):
        C = dyn.coriolis_matrix(q, v)
        check("C v = τ(q, v, 0) - g", _rel(np.einsum("bij,bj->bi", C, v), dyn.bias(q, v) - g) <= tol)
        h = 1e-6
        Md = (dyn.mass_matrix(dyn.integrate(q, v, h)) - dyn.mass_matrix(dyn.integrate(q, v, -h))) / (2 * h)
        check("Ṁ = C + Cᵀ (central differences)", _rel(C + np.swapaxes(C, 1, 2), Md) <= 1e-6)
    probes = {"coriolis": lambda: dyn.coriolis_matrix(q, v), "body_terms": lambda: dyn.body_twists(q, v),
              "placements": lambda: dyn.body_placements(q), "energies": lambda: dyn.kinetic_energy(q, v),
              "frames": lambda: dyn.frame_placements(q), "centroidal": lambda: dyn.total_mass,
              "centroidal_rate": lambda: dyn.centroidal_map_time_derivative(q, v),
              "contacts": lambda: dyn.contact_dynamics(q, v, a, [])}
    for cap, call in probes.items():
        if not dyn.provides(cap):
            try:
                call()
                bad.append(f"undeclared capability {cap!r} did not raise NotProvidedError")
            except NotProvidedError:
                pass
    if dyn.provides("frames"):
        bad += _frame_checks(dyn, q, v, a, tol)
    if dyn.provides("contacts"):
        bad += _contact_checks(dyn, q, v, a, tol)
    if dyn.provides("centroidal") and dyn.total_mass > 0:
        Ag = dyn.centroidal_momentum_matrix(q)
        check("hg = Ag v", _rel(dyn.centroidal_momentum(q, v), np.einsum("bij,bj->bi", Ag, v)) <= tol)
        check("J_com = Ag_lin / m", _rel(dyn.com_jacobian(q), Ag[:, :3] / dyn.total_mass) <= tol)
    if dyn.provides("energies"):
        p = dyn.momenta(q, v)
        H = dyn.hamiltonian(q, p)
        check("H = T + V", _rel(H, dyn.kinetic_energy(q, v) + dyn.potential_energy(q)) <= tol)
        check("Σ H_j = H", _rel(dyn.local_hamiltonians(q, v).sum(-1), H) <= tol)
    return bad


def _frame_checks(dyn, q, v, a, tol):
    """The last frame's terms: shapes, ``J v`` = the velocity, ``J a + J̇ v`` = the acceleration."""
    bad, k = [], len(dyn.frame_names) - 1
    if dyn.frame_placements(q).shape != (len(q), k + 1, 4, 4):
        bad.append("frame_placements shape")
    for ref in ("world", "local", "local_world_aligned"):
        J = dyn.frame_jacobian(q, k, ref)
        if J.shape != (len(q), 6, dyn.nv):
            bad.append(f"frame_jacobian shape ({ref})")
            continue
        vel = np.einsum("bij,bj->bi", J, v)
        if _rel(dyn.frame_velocity(q, v, k, ref), vel) > tol:
            bad.append(f"J v = frame velocity ({ref})")
        acc = np.einsum("bij,bj->bi", J, a) + np.einsum("bij,bj->bi", dyn.frame_jacobian_time_derivative(q, v, k, ref), v)
        got = dyn.frame_acceleration(q, v, a, k, ref, classical=ref == "local_world_aligned")
        if _rel(got, acc) > tol:
            bad.append(f"J a + J̇ v = frame acceleration ({ref})")
    return bad


def _contact_checks(dyn, q, v, tau, tol, tries=8):
    """The last frame whose 3d contact has independent rows (not a frame fixed to the world, nor a
    point of a planar robot), held: both equations of the contact solution, and an impulse."""
    for k in range(len(dyn.frame_names) - 1, max(-1, len(dyn.frame_names) - 1 - tries), -1):
        contact = [Contact(k, "3d")]
        try:
            a, lam = dyn.contact_dynamics(q, v, tau, contact)
            break
        except RedundantContactsError:
            continue
    else:
        return []
    bad = []
    J = dyn.frame_jacobian(q, k)[:, :3]
    lhs = np.einsum("bij,bj->bi", dyn.mass_matrix(q), a) + dyn.bias(q, v)
    if _rel(lhs, tau + np.einsum("bmi,bm->bi", J, lam)) > tol:
        bad.append("contact: M q̈ + h = τ + Jᵀλ")
    if _rel(dyn.frame_acceleration(q, v, a, k, classical=True)[:, :3], np.zeros((len(q), 3))) > tol:
        bad.append("contact: the held point does not accelerate")
    vp, _ = dyn.impulse_dynamics(q, v, contact)
    if _rel(dyn.frame_velocity(q, vp, k)[:, :3], np.zeros((len(q), 3))) > tol:
        bad.append("impulse: the held point stops")
    return bad

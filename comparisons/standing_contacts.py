"""Solo12 standing on its four feet under gravity: contact dynamics, the contacts stabilised by Baumgarte.

The four feet are held by 3d contacts (``motordyn.Contact(foot, "3d")``) at the points where the
robot starts, standing in example-robot-data's ``straight_standing`` pose with its feet on the
ground ``z = 0``.  The legs are driven by a joint PD about a target that bobs the body up and
down (``--sway`` rad at ``--hz``), on top of the static torques that hold the start pose (the
least-norm split of gravity between the feet).  Each step solves ``dyn.contact_dynamics`` with the
constraint acceleration ``b = -2ω J v - ω² (p - p₀)`` (Baumgarte: the feet's position error ``e``
obeys ``ë + 2ω ė + ω² e = 0``), then a semi-implicit Euler step ``v += dt q̈``,
``q = integrate(q, dt v)``.  Without the stabilisation (``--omega 0``) the feet drift as the
integration error accumulates.

Usage: ``PYTHONPATH=src python comparisons/standing_contacts.py [--time 2] [--dt 1e-3]
[--omega 200] [--backend ga] [--quick]`` (``--quick``: 0.25 s).  Prints the worst foot drift
over the run, with and without the stabilisation; ``tests/test_standing_contacts.py`` asserts
the drift stays below 1e-6 m over 2 s.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import motordyn
from motordyn import Contact

FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
#: example-robot-data's solo12 "straight_standing" joint angles (HAA, HFE, KFE per leg, FL FR HL HR)
STANDING = np.array([0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, -0.8, 1.6, 0.0, -0.8, 1.6])
#: joint PD gains (N·m/rad, N·m·s/rad), of the order of solo12's own
KP, KD = 5.0, 0.2


def standing(dyn):
    """The start: base level, joints in the standing pose, the lowest foot on ``z = 0``, at rest."""
    q = np.r_[0.0, 0.0, 0.235, 0.0, 0.0, 0.0, 1.0, STANDING]
    q[2] -= min(dyn.frame_placement(q, f)[2, 3] for f in FEET)
    return q, np.zeros(dyn.nv)


def holding_torques(dyn, q, contacts):
    """The joint torques that hold ``q`` at rest: the base's rows of ``g = Sᵀ τ + Jᵀ λ`` split least-norm."""
    g = dyn.gravity(q)
    J = np.concatenate([dyn.frame_jacobian(q, c.frame)[:c.size] for c in contacts])
    lam = np.linalg.lstsq(J[:, :6].T, g[:6], rcond=None)[0]
    tau = g - J.T @ lam
    tau[:6] = 0.0
    return tau, lam


def simulate(T=2.0, dt=1e-3, omega=200.0, sway=0.05, hz=1.0, backend="ga", fast=False):
    """Run the standing robot for ``T`` seconds; a dict of what happened.

    Parameters
    ----------
    T, dt : float
        Duration and step (s).
    omega : float
        The Baumgarte rate ω (rad/s); 0 holds the feet at the acceleration level only.
    sway : float
        Amplitude (rad) of the hip-and-knee target that bobs the body.
    hz : float
        Its frequency.
    backend : str
    fast : bool
        The compiled GA backend (``backend="ga"`` only).

    Returns
    -------
    dict
        ``drift`` (m, the worst distance of a foot from its start over the run), ``drift_t``
        (per step), ``height`` (m, the base's lowest and highest), ``start_acceleration`` (the
        largest ``|q̈|`` at the start), ``weight_ratio`` (Σ λ_z / m g at the start),
        ``holding_error`` (``|λ - λ*|`` at the start, ``λ*`` the holding split), ``q`` (the
        last configuration).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dyn = motordyn.load("solo12", backend, **({"fast": fast} if backend == "ga" else {}))
    contacts = [Contact(f, "3d") for f in FEET]
    q, v = standing(dyn)
    tau0, lam0 = holding_torques(dyn, q, contacts)
    ids = [dyn.frame_index(f) for f in FEET]
    anchors = dyn.frame_placements(q)[ids, :3, 3]
    bob = np.tile([0.0, 1.0, -2.0], 4) * np.repeat([1.0, 1.0, -1.0, -1.0], 3)     # hip and knee, fore/hind
    n = int(round(T / dt))
    drift, height = np.empty(n + 1), [q[2], q[2]]
    out = {}
    for k in range(n + 1):
        feet = dyn.frame_placements(q)[ids, :3, 3]
        drift[k] = np.linalg.norm(feet - anchors, axis=1).max()
        if k == n:
            break
        t = k * dt
        target = STANDING + sway * np.sin(2 * np.pi * hz * t) * bob
        vtarget = sway * 2 * np.pi * hz * np.cos(2 * np.pi * hz * t) * bob
        tau = tau0.copy()
        tau[6:] += KP * (target - q[7:]) + KD * (vtarget - v[6:])
        vel = np.concatenate([dyn.frame_velocity(q, v, f)[:3] for f in FEET])
        b = -2 * omega * vel - omega ** 2 * (feet - anchors).ravel()
        a, lam = dyn.contact_dynamics(q, v, tau, contacts, constraint_acceleration=b)
        if k == 0:                                     # the holding torques alone: at rest
            a0, l0 = dyn.contact_dynamics(q, v, tau0, contacts)
            out.update(start_acceleration=float(np.abs(a0).max()), holding_error=float(np.abs(l0 - lam0).max()),
                       weight_ratio=float(l0[2::3].sum() / (dyn.total_mass * 9.81)))
        v = v + dt * a
        q = dyn.integrate(q, v, dt)
        height = [min(height[0], q[2]), max(height[1], q[2])]
    out.update(drift=float(drift.max()), drift_t=drift, height=tuple(float(h) for h in height), steps=n, q=q)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--omega", type=float, default=200.0)
    ap.add_argument("--backend", default="ga")
    ap.add_argument("--quick", action="store_true", help="0.25 s")
    args = ap.parse_args(argv)
    T = 0.25 if args.quick else args.time
    for omega in (args.omega, 0.0):
        r = simulate(T, args.dt, omega, backend=args.backend)
        print(f"solo12 standing, {args.backend}, T = {T:g} s, dt = {args.dt:g} s, Baumgarte ω = {omega:g} rad/s: "
              f"worst foot drift {r['drift']:.3e} m; base height {r['height'][0]:.4f}..{r['height'][1]:.4f} m; "
              f"at the start Σλ_z / mg = {r['weight_ratio']:.12f}, |q̈| = {r['start_acceleration']:.1e}")


if __name__ == "__main__":
    main()

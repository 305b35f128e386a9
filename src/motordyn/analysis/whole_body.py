"""The whole-body rows of the consistency suite: named frames, the centre of mass and the centroidal momentum.

Each row evaluates one term on one backend, in the three references (``world``, ``local``,
``local_world_aligned``) stacked.  The placements row covers every frame that the compared
backends all name; the Jacobian, velocity, acceleration and Jacobian-rate rows cover
:data:`SAMPLED` of them, evenly spaced in the list and always with its last (a frame call
recomputes the kinematics: 9 ms for 4 states on romeo's 82 frames on the GA's numpy frames,
so all of them would take 70 s a robot).  :func:`frame_terms` returns them in the form of
:data:`motordyn.analysis.crosscheck.TERMS`; :func:`motordyn.analysis.consistency.compare` adds
them to its GA-against-Pinocchio rows and :func:`~motordyn.analysis.crosscheck.compare_backends`
to its pairs.  The frames compared are those of the first backend that every other backend
that provides frames names too (MuJoCo names its bodies only: a URDF link fixed to its parent
is merged into that body).
"""

from __future__ import annotations

import numpy as np

from motordyn.dynamics.contract.contacts import Contact, RedundantContactsError
from motordyn.dynamics.contract.frames import REFERENCES
from motordyn.model.robot_model import RobotModel

__all__ = ["frame_terms", "contact_terms", "contact_frame", "common_frames", "sampled", "SAMPLED", "CONTACT_TERMS", "Skip"]

#: how many frames the Jacobian, velocity, acceleration and Jacobian-rate rows sample
SAMPLED = 6


def common_frames(dyns):
    """The frame names of ``dyns[0]`` that every backend of ``dyns`` providing frames names too.

    Parameters
    ----------
    dyns : sequence of Dynamics

    Returns
    -------
    tuple of str
        Empty where no backend provides frames.
    """
    named = [set(d.frame_names) for d in dyns if d.provides("frames")]
    if not named or not dyns[0].provides("frames"):
        return ()
    return tuple(f for f in dyns[0].frame_names if all(f in n for n in named))


def contact_frame(dyns, frames):
    """The frame the contact rows put their contact on: the last of ``frames`` on the deepest body.

    A tool or a foot: of the frames every backend names, those fixed to the body with the most
    ancestors, the last of them in the list.  Depth is read from the first of ``dyns`` loaded by
    motordyn's own reader (its ``model`` a :class:`~motordyn.model.robot_model.RobotModel`);
    without one, the last of ``frames``.

    Parameters
    ----------
    dyns : sequence of Dynamics
    frames : sequence of str
        Frame names every compared backend has (:func:`common_frames`).

    Returns
    -------
    str or None
        ``None`` if ``frames`` is empty.
    """
    if not frames:
        return None
    model = next((d.model for d in dyns if isinstance(d.model, RobotModel)), None)
    if model is None:
        return frames[-1]
    table = model.frame_table
    depth = np.where(table.body >= 0, model.ancestors.sum(axis=0)[table.body], 0)   # bodies from the root
    index = {nm: k for k, nm in enumerate(table.names)}
    known = [f for f in frames if f in index]
    if not known:
        return frames[-1]
    return max(reversed(known), key=lambda f: depth[index[f]])   # the last of the deepest


def sampled(frames, k=SAMPLED):
    """``k`` of ``frames``, evenly spaced, the last included (all of them if there are at most ``k``).

    Parameters
    ----------
    frames : sequence of str
    k : int, optional

    Returns
    -------
    tuple of str
    """
    frames = tuple(frames)
    if len(frames) <= k:
        return frames
    return tuple(frames[i] for i in np.unique(np.linspace(len(frames) - 1, 0, k).round().astype(int)))


def _per_frame(frames, fn):
    """``fn(frame, reference)`` for every frame and reference, stacked: axes (batch, frame, reference, ...)."""
    return np.stack([np.stack([fn(f, r) for r in REFERENCES], 1) for f in frames], 1)


def frame_terms(frames):
    """The whole-body rows on the frames ``frames``.

    Parameters
    ----------
    frames : sequence of str
        Frame names every compared backend has (:func:`common_frames`); no frame rows if empty.

    Returns
    -------
    tuple
        ``(term, Pinocchio's routine, capability, solves with M?, fn(dyn, q, v, a, tau))`` per row.
    """
    frames = tuple(frames)
    some = sampled(frames)
    of = f" ({len(some)} of {len(frames)} frames)" if len(some) < len(frames) else ""
    rows = []
    if frames:
        rows += [
            ("frame placements", "updateFramePlacements: oMf", "frames", False,
             lambda d, q, v, a, t: d.frame_placements(q)[:, [d.frame_index(f) for f in frames]]),
            ("frame J (3 references)", "computeFrameJacobian" + of, "frames", False,
             lambda d, q, v, a, t: _per_frame(some, lambda f, r: d.frame_jacobian(q, f, r))),
            ("frame velocity", "getFrameVelocity" + of, "frames", False,
             lambda d, q, v, a, t: _per_frame(some, lambda f, r: d.frame_velocity(q, v, f, r))),
            ("frame acceleration", "getFrameAcceleration" + of, "frames", False,
             lambda d, q, v, a, t: _per_frame(some, lambda f, r: d.frame_acceleration(q, v, a, f, r))),
            ("frame acceleration (classical)", "getFrameClassicalAcceleration" + of, "frames", False,
             lambda d, q, v, a, t: _per_frame(some, lambda f, r: d.frame_acceleration(q, v, a, f, r, True))),
            ("frame J dot", "getFrameJacobianTimeVariation" + of, "frames", False,
             lambda d, q, v, a, t: _per_frame(some, lambda f, r: d.frame_jacobian_time_derivative(q, v, f, r))),
        ]
    rows += [
        ("total mass", "computeTotalMass", "centroidal", False,
         lambda d, q, v, a, t: np.full(len(q), d.total_mass)),
        ("CoM", "centerOfMass(q)", "centroidal", False, lambda d, q, v, a, t: d.center_of_mass(q)),
        ("CoM velocity", "centerOfMass(q, v): vcom", "centroidal", False,
         lambda d, q, v, a, t: d.com_velocity(q, v)),
        ("CoM Jacobian", "jacobianCenterOfMass", "centroidal", False, lambda d, q, v, a, t: d.com_jacobian(q)),
        ("Ag", "ccrba", "centroidal", False, lambda d, q, v, a, t: d.centroidal_momentum_matrix(q)),
        ("hg", "computeCentroidalMomentum", "centroidal", False,
         lambda d, q, v, a, t: d.centroidal_momentum(q, v)),
        ("Ag dot", "computeCentroidalMapTimeVariation", "centroidal_rate", False,
         lambda d, q, v, a, t: d.centroidal_map_time_derivative(q, v)),
    ]
    return tuple(rows)


class Skip(Exception):
    """A row that cannot be evaluated at these states (reported ``skipped``, with this reason)."""


#: the contact rows, all solves with ``M`` (their tolerance is scaled by ``cond(M)``)
CONTACT_TERMS = ("contact q̈ (3d)", "contact forces λ (3d)", "impulse v⁺ (3d, e = 0.5)", "impulses Λ (3d, e = 0.5)")


def contact_terms(frames, at=None):
    """The contact rows: one 3d contact at frame ``at`` (by default the last of ``frames``;
    :func:`contact_frame` picks a tool or a foot), by ``contact_dynamics`` and
    ``impulse_dynamics`` (restitution 0.5).

    Parameters
    ----------
    frames : sequence of str
        Frame names every compared backend has (:func:`common_frames`); no rows if empty.
    at : str, optional
        The contact's frame, one of ``frames``.

    Returns
    -------
    tuple
        Rows as :func:`frame_terms`'s.  Where the contact's rows are dependent at some state
        (a frame fixed to the world, or a robot with fewer than 3 degrees of freedom), the
        row's evaluation raises :class:`Skip`.
    """
    if not frames:
        return ()
    at = frames[-1] if at is None else at
    contact = [Contact(at, "3d")]

    def guarded(f):
        def run(d, q, v, a, t):
            try:
                return f(d, q, v, a, t)
            except RedundantContactsError as e:
                n = "" if e.bad is None else f" at {int(np.sum(e.bad))} of {len(e.bad)} states"
                raise Skip(f"a 3d contact at {at!r} constrains dependent directions{n} "
                           f"(J M⁻¹ Jᵀ singular; {d.nv} dof)") from e
        return run

    where = f" at {at!r}"
    forward = guarded(lambda d, q, v, a, t: d.contact_dynamics(q, v, t, contact))
    impulse = guarded(lambda d, q, v, a, t: d.impulse_dynamics(q, v, contact, 0.5))
    return tuple(zip(CONTACT_TERMS, ("constraintDynamics" + where, "constraintDynamics: lambda_c" + where,
                                     "impulseDynamics" + where, "impulseDynamics: impulse_c" + where),
                     ("contacts",) * 4, (True,) * 4,
                     (lambda *x: forward(*x)[0], lambda *x: forward(*x)[1],
                      lambda *x: impulse(*x)[0], lambda *x: impulse(*x)[1])))

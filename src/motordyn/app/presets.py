"""The article's Section 7 experiments (Figs. 3-9) as ready-to-run presets.

>>> from motordyn.app import presets as experiments
>>> exp = experiments.get("pd_2dof", backend="pinocchio")
>>> traj = exp.run(t_final=0.5)
>>> experiments.summary(traj)["final_error"] < 0.4          # rad, still converging at 0.5 s
True

========================  ======================  ============================================
name                      article                 setting
========================  ======================  ============================================
``bangbang_2dof``         Fig. 3, Sect. 7.1       θref = (20°, 30°)
``pd_2dof``               Fig. 4, Sect. 7.2.1     K_p = 150, K_v = 50, x(0) = 0, θd = (20°, 30°)
``smc_2dof``              Fig. 5, Sect. 7.2.2     K = 1, K_S = 50, x1(0) = (45°, 10°), θd = 0
``bangbang_4dof``         Fig. 7, Sect. 7.3       target: the x_d of Sect. 7.4
``ismc_4dof``             Fig. 8, Sect. 7.4       α1, α2, C, K_p, K_d of Sect. 7.4, fixed x_d
``ismc_tracking_4dof``    Fig. 9, Sect. 7.4       the same gains, a smooth closed 3-D curve
========================  ======================  ============================================

Conventions:

* The 2-DOF presets use ``planar_2dof``, whose joint angles are ``q = (θ1, θ2 - θ1)``:
  the article's angles of Sects. 7.1-7.2 are *absolute* (from the downward vertical,
  ``docs/robots.md``), so every article angle is converted with :func:`joint_angles_2dof`
  and the arm reaches the article's pose.
* The 4-DOF presets use ``spherical_4dof_regularized`` (the point-mass model's ``M`` is
  singular at ``θ = 0``); the article's ``x1 = [φ1, θ1, φ2, θ2]`` (Eq. 120) are used
  directly as the joint angles ``q``.  That is exact for link 1, and for link 2 when
  ``θ1 = 0``; otherwise ``φ2, θ2`` are measured in link 1's frame (``docs/robots.md``).
* Every value the article leaves open is stated in the preset's docstring and collected
  in :data:`ASSUMPTIONS`.
* Targets given to :meth:`Experiment.run` (``reference=``) and initial states are joint
  angles ``q`` in radians.
"""

from __future__ import annotations

import math

import numpy as np

from motordyn.dynamics.contract import registry
from motordyn.control import controllers as ctl
from motordyn.app._experiment import Experiment, summary
from motordyn.control.references import Constant, Sinusoid
from motordyn.dynamics.contract.loading import load

__all__ = ["Experiment", "get", "list_names", "NAMES", "ASSUMPTIONS", "ARTICLE_GAINS", "summary",
           "joint_angles_2dof", "tracking_reference_4dof", "BACKENDS", "bangbang_2dof",
           "pd_2dof", "smc_2dof", "bangbang_4dof", "ismc_4dof", "ismc_tracking_4dof"]

#: the backends the article's figures overlay (any registered backend runs an experiment)
BACKENDS = ("ga", "pinocchio")
DEG = math.pi / 180

#: the article's fixed point of Sect. 7.4, ``x_d = [π/12, 5π/36, π/6, π/9]`` (rad)
XD_4DOF = np.array([math.pi / 12, 5 * math.pi / 36, math.pi / 6, math.pi / 9])
#: start of the 4-DOF point-to-point presets, at rest (rad)
Q0_4DOF = np.array([0.0, 10 * DEG, 0.0, 10 * DEG])
#: Sect. 7.4's controller parameters (the article's ``C`` is ``lam``)
ISMC_GAINS = dict(kp=25.0, kd=10.0, alpha1=np.array([3.0, 3.0, 1.5, 1.8]), alpha2=0.3, lam=1.0)
#: the article's gains, per preset: the one table the presets and the sweep read
ARTICLE_GAINS = {
    "bangbang_2dof": dict(u_max=np.array([5.0, 2.5]), b=1.0),                  # Sect. 7.1
    "pd_2dof": dict(kp=150.0, kv=50.0),                                        # Sect. 7.2.1
    "smc_2dof": dict(k=1.0, ks=50.0),                                          # Sect. 7.2.2
    "bangbang_4dof": dict(u_max=np.array([0.5, 6.0, 0.5, 3.0]), b=1.0),        # Sect. 7.3
    "ismc_4dof": ISMC_GAINS, "ismc_tracking_4dof": ISMC_GAINS,                 # Sect. 7.4
}
#: angular frequency of the tracked curve (rad/s): one lap in 5 s
TRACK_OMEGA = 2 * math.pi / 5


def joint_angles_2dof(theta):
    """The planar arm's joint angles ``q = (θ1, θ2 - θ1)`` from the article's absolute ones.

    Parameters
    ----------
    theta : array_like, shape (2,)
        ``(θ1, θ2)``, each link's angle from the downward vertical (rad).

    Returns
    -------
    ndarray, shape (2,)
        ``(q1, q2)`` (rad), ``q2`` relative to link 1.
    """
    t1, t2 = np.asarray(theta, dtype=float)
    return np.array([t1, t2 - t1])


# ------------------------------------------------------------------------------------ presets
ASSUMPTIONS = {
    "bangbang_2dof": [
        "The article's θref = (20°, 30°) are absolute link angles; the joint target is "
        "q_ref = (20°, 10°).",
        "Initial state x(0) = 0 at rest (the hanging pose); Sect. 7.1 does not give one.",
        "b_j = 1: Eqs. 82-85 differ only in ±b_j e_j, so any b_j > 0 gives the same law "
        "u_j = -u_max sign(q_j - q_ref,j).",
        "u_max = (5, 2.5) N·m, 1.43× and 1.70× the gravity torques at the target "
        "(3.48, 1.47 N·m), so each joint can reach and hold the target; the article's "
        "u_j = ±1 carries no unit.",
        "The relay acts on the joint errors q - q_ref with joint-motor torques; the article "
        "writes Eq. 75 in absolute angles, with b_j u_j as generalized forces of those "
        "coordinates.",
        "Euler, dt = 1 ms (as Sect. 7.2), canonical (q, p) coordinates; t_final = 5 s.",
    ],
    "pd_2dof": [
        "The article's θd = (20°, 30°) are absolute link angles; the joint target is "
        "q_d = (20°, 10°).",
        "K_v multiplies the momentum error p̃ = p_d - p (Eq. 90), so its unit is 1/s.",
        "Canonical (q, p) coordinates (Hamilton's equations); t_final = 5 s (the error is "
        "below 0.02° by then).",
    ],
    "smc_2dof": [
        "The article's x1(0) = (45°, 10°) are absolute link angles; the joint start is "
        "q(0) = (45°, -35°), at rest.",
        "Target: the home position θd = 0 (Eq. 91 'reaches the home position'); the "
        "article's 'nonlinear curve' of Fig. 5 is not specified.",
        "The law uses θ̃̇ where Eq. 91 prints θ̃ (so that Ṡ = -K sign(S) - K_S S).",
        "t_final = 10 s: on S = 0 the error obeys M q̇ = -q, whose slowest time constant "
        "is λ_max(M(0)) ≈ 2.1 s.",
        "Euler, dt = 1 ms, canonical (q, p) coordinates.",
    ],
    "bangbang_4dof": [
        "Robot: spherical_4dof_regularized (solid-sphere bobs of radius 5 cm); the "
        "point-mass model has a singular M at θ = 0.",
        "The article's x1 = [φ1, θ1, φ2, θ2] are used directly as joint angles (exact when "
        "θ1 = 0; otherwise φ2, θ2 are relative to link 1).",
        "Target (not given in Sect. 7.3): the fixed point of Sect. 7.4, "
        "x_d = [π/12, 5π/36, π/6, π/9], so that Figs. 7 and 8 compare.",
        "Initial state q(0) = (0, 10°, 0, 10°) at rest, off the θ = 0 set where the "
        "azimuth inertia is only ~1e-4 kg·m².",
        "b_j = 1 (any b_j > 0 gives the same relay u_j = -u_max,j sign(q_j - q_d,j)).",
        "u_max = (0.5, 6, 0.5, 3) N·m for (φ1, θ1, φ2, θ2): 1.35× and 1.56× the gravity "
        "torques at the target on the polar joints (4.45, 1.92 N·m); 0.5 N·m on the "
        "azimuths (gravity torques 0 and 0.21 N·m).",
        "Euler, dt = 1 ms, canonical (q, p) coordinates; t_final = 5 s.",
    ],
    "ismc_4dof": [
        "Robot: spherical_4dof_regularized; the article's x1 = [φ1, θ1, φ2, θ2] are used "
        "directly as joint angles.",
        "The article's C is the surface gain lam = I; a_d = ẍd + K_p e1 + K_d e2 (Eq. 126 "
        "as printed, with -K_p e1 - K_d e2, is unstable), and Eq. 132's sign of C e2 is "
        "corrected.",
        "Initial state q(0) = (0, 10°, 0, 10°) at rest (not given in Sect. 7.4): from "
        "θ = 0 the azimuth inertia (~1e-4 kg·m²) makes the super-twisting loop, sampled at "
        "1 ms, jump to |s| ≈ 100 and |u| ≈ 30 N·m.",
        "Euler, dt = 1 ms (Sect. 7.4 gives neither), canonical (q, p) coordinates; "
        "t_final = 5 s.",
        "No disturbance by default; run(disturbance='matched') adds "
        "disturbances.matched(4).",
    ],
    "ismc_tracking_4dof": [
        "Robot and gains as ismc_4dof.",
        "The tracked curve (not given in the article): q_d(t) = x_d + A ⊙ sin(ω t + φ) "
        "with x_d of Sect. 7.4, A = (45°, 10°, 30°, 10°), ω = (1, 2, 1, 2)·2π/5 rad/s and "
        "φ = (0, π/2, π/2, 0): a closed 3-D curve of the end point, one lap in 5 s, with "
        "θ1 ∈ [15°, 35°] and θ2 ∈ [10°, 30°] away from θ = 0.",
        "The robot starts on the reference: q(0) = q_d(0), q̇(0) = q̇_d(0).",
        "Euler, dt = 1 ms, canonical (q, p) coordinates; t_final = 10 s (two laps).",
    ],
}


_PRESET_DOC = """

    Parameters
    ----------
    backend : str
        A registered backend (:func:`motordyn.dynamics.contract.registry.names`).
        Backend of the plant.
    model_backend : str, optional
        Backend of the controller's model (default: ``backend``).

    Returns
    -------
    Experiment
    """


def _preset(fn):
    """Append the presets' shared Parameters and Returns sections to ``fn``'s docstring."""
    fn.__doc__ = fn.__doc__.rstrip() + _PRESET_DOC
    return fn


def _check_backends(backend, model_backend):
    model_backend = backend if model_backend is None else model_backend
    known = registry.names()
    for name, b in (("backend", backend), ("model_backend", model_backend)):
        if b not in known:
            raise ValueError(f"{name}: expected one of {known}, got {b!r}")
    return backend, model_backend


def _build(name, robot, backend, model_backend, **kw):
    backend, model_backend = _check_backends(backend, model_backend)
    plant = load(robot, backend=backend)
    model = load(robot, backend=model_backend)
    spec = _SPECS[name]
    return Experiment(name=name, article=spec[0], description=spec[1], robot=robot,
                      backend=backend, model_backend=model_backend, plant=plant, model=model,
                      assumptions=tuple(ASSUMPTIONS[name]), **kw)


@_preset
def bangbang_2dof(backend="ga", model_backend=None):
    """Hamiltonian Bang-Bang on the planar 2-DOF arm (Fig. 3, Sect. 7.1, Eqs. 80-85).

    The article's ``θref = (20°, 30°)`` are absolute link angles: the joint target is
    ``q_ref = (20°, 10°)``.  Start at rest at ``q = 0`` (Sect. 7.1 gives none).
    ``b_j = 1`` (the law is ``u_j = -u_max,j sign(q_j - q_ref,j)`` for any ``b_j > 0``),
    ``u_max = (5, 2.5) N·m`` (1.43× and 1.70× the gravity torques at the target,
    3.48 and 1.47 N·m).  The relay acts on the joint errors with joint-motor torques (the
    article writes Eq. 75 in absolute angles).  Euler, ``dt = 1 ms``, 5 s.

    The law has no damping: the arm swings about the target and does not settle.
    """
    return _build("bangbang_2dof", "planar_2dof", backend, model_backend,
                  controller=ctl.HamiltonianBangBang,
                  gains=dict(ARTICLE_GAINS["bangbang_2dof"]),
                  q0=np.zeros(2), v0=np.zeros(2),
                  reference=Constant(joint_angles_2dof(np.array([20.0, 30.0]) * DEG)),
                  t_final=5.0)


@_preset
def pd_2dof(backend="ga", model_backend=None):
    """Decentralized momentum PD on the planar 2-DOF arm (Fig. 4, Sect. 7.2.1, Eq. 90).

    ``K_p = 150 N·m/rad``, ``K_v = 50 1/s`` (on the momentum error), ``x(0) = 0`` at rest,
    the article's ``θd = (20°, 30°)`` (absolute) as the joint target ``q_d = (20°, 10°)``.
    Euler, ``dt = 1 ms``, 5 s.
    """
    return _build("pd_2dof", "planar_2dof", backend, model_backend,
                  controller=ctl.MomentumPD, gains=dict(ARTICLE_GAINS["pd_2dof"]),
                  q0=np.zeros(2), v0=np.zeros(2),
                  reference=Constant(joint_angles_2dof(np.array([20.0, 30.0]) * DEG)),
                  t_final=5.0)


@_preset
def smc_2dof(backend="ga", model_backend=None):
    """Decentralized sliding modes on the planar 2-DOF arm (Fig. 5, Sect. 7.2.2, Eq. 91).

    ``K = 1 N·m``, ``K_S = 50 1/s``; the article's ``x1(0) = (45°, 10°)`` (absolute) is the
    joint start ``q(0) = (45°, -35°)``, ``x2(0) = 0``; target: the home position
    ``θd = 0``.  Euler, ``dt = 1 ms``, 10 s (on ``S = 0`` the error obeys ``M q̇ = -q``,
    whose slowest time constant is about 2.1 s).
    """
    return _build("smc_2dof", "planar_2dof", backend, model_backend,
                  controller=ctl.SlidingMode, gains=dict(ARTICLE_GAINS["smc_2dof"]),
                  q0=joint_angles_2dof(np.array([45.0, 10.0]) * DEG), v0=np.zeros(2),
                  reference=Constant(np.zeros(2)), t_final=10.0)


@_preset
def bangbang_4dof(backend="ga", model_backend=None):
    """Hamiltonian Bang-Bang on the double spherical pendulum (Fig. 7, Sect. 7.3).

    Robot ``spherical_4dof_regularized``; joint angles ``q = x1 = [φ1, θ1, φ2, θ2]``.
    Target (Sect. 7.3 gives none): Sect. 7.4's ``x_d = [π/12, 5π/36, π/6, π/9]``.  Start at
    rest at ``q = (0, 10°, 0, 10°)``.  ``b_j = 1``, ``u_max = (0.5, 6, 0.5, 3) N·m``
    (polar joints above their gravity torques at the target, 4.45 and 1.92 N·m; azimuths,
    with gravity torques 0 and 0.21 N·m, at 0.5 N·m).  Euler, ``dt = 1 ms``, 5 s.

    The law has no damping: the pendulum swings (and the azimuths spin) about the target.
    """
    return _build("bangbang_4dof", "spherical_4dof_regularized", backend, model_backend,
                  controller=ctl.HamiltonianBangBang,
                  gains=dict(ARTICLE_GAINS["bangbang_4dof"]),
                  q0=Q0_4DOF.copy(), v0=np.zeros(4), reference=Constant(XD_4DOF.copy()),
                  t_final=5.0)


@_preset
def ismc_4dof(backend="ga", model_backend=None):
    """Computed torque + integral sliding modes with super-twisting (Fig. 8, Sect. 7.4).

    Robot ``spherical_4dof_regularized``; ``q = x1 = [φ1, θ1, φ2, θ2]``.  Gains of Sect. 7.4:
    ``α1 = diag(3, 3, 1.5, 1.8)``, ``α2 = 0.3 I``, ``C`` (``lam``) ``= I``,
    ``K_p = 25 I``, ``K_d = 10 I``; fixed target ``x_d = [π/12, 5π/36, π/6, π/9]``.  Start
    at rest at ``q = (0, 10°, 0, 10°)`` (not given; from ``θ = 0`` the tiny azimuth
    inertia makes the 1 ms super-twisting loop jump to large surface values).  Euler,
    ``dt = 1 ms``, 5 s; no disturbance unless ``run(disturbance="matched")``.
    """
    return _build("ismc_4dof", "spherical_4dof_regularized", backend, model_backend,
                  controller=ctl.IntegralSlidingMode, gains=dict(ISMC_GAINS),
                  q0=Q0_4DOF.copy(), v0=np.zeros(4), reference=Constant(XD_4DOF.copy()),
                  t_final=5.0)


def tracking_reference_4dof():
    """The smooth closed curve of :func:`ismc_tracking_4dof` (joint angles, rad).

    ``q_d(t) = x_d + A ⊙ sin(ω t + φ)`` with ``A = (45°, 10°, 30°, 10°)``,
    ``ω = (1, 2, 1, 2) · 2π/5 rad/s`` and ``φ = (0, π/2, π/2, 0)``: one lap in 5 s,
    ``θ1 ∈ [15°, 35°]``, ``θ2 ∈ [10°, 30°]``.
    """
    return Sinusoid(center=XD_4DOF.copy(), amplitude=np.array([45.0, 10.0, 30.0, 10.0]) * DEG,
                    omega=TRACK_OMEGA * np.array([1.0, 2.0, 1.0, 2.0]),
                    phase=np.array([0.0, math.pi / 2, math.pi / 2, 0.0]))


@_preset
def ismc_tracking_4dof(backend="ga", model_backend=None):
    """The integral sliding mode of Sect. 7.4 tracking a smooth 3-D curve (Fig. 9).

    Gains and robot as :func:`ismc_4dof`.  The article does not give the curve; this one is
    :func:`tracking_reference_4dof`, a closed curve of the end point traced once every 5 s.
    The robot starts on the reference (``q(0) = q_d(0)``, ``q̇(0) = q̇_d(0)``).  Euler,
    ``dt = 1 ms``, 10 s (two laps).  The error is measured against ``q_d(t)``.
    """
    ref = tracking_reference_4dof()
    qd0, vd0, _ = ref(0.0)
    return _build("ismc_tracking_4dof", "spherical_4dof_regularized", backend, model_backend,
                  controller=ctl.IntegralSlidingMode, gains=dict(ISMC_GAINS),
                  q0=np.array(qd0), v0=np.array(vd0), reference=ref, t_final=10.0)


_SPECS = {   # name -> (article, one-line description)
    "bangbang_2dof": ("Fig. 3, Sect. 7.1", "Hamiltonian Bang-Bang, planar 2-DOF arm, θref = (20°, 30°)"),
    "pd_2dof": ("Fig. 4, Sect. 7.2.1", "momentum PD (Eq. 90), planar 2-DOF arm, θd = (20°, 30°)"),
    "smc_2dof": ("Fig. 5, Sect. 7.2.2", "sliding modes (Eq. 91), planar 2-DOF arm, from (45°, 10°) home"),
    "bangbang_4dof": ("Fig. 7, Sect. 7.3", "Hamiltonian Bang-Bang, double spherical pendulum, to x_d"),
    "ismc_4dof": ("Fig. 8, Sect. 7.4", "computed torque + integral sliding modes (super-twisting), to x_d"),
    "ismc_tracking_4dof": ("Fig. 9, Sect. 7.4", "computed torque + integral sliding modes, tracking a 3-D curve"),
}
_BUILDERS = {"bangbang_2dof": bangbang_2dof, "pd_2dof": pd_2dof, "smc_2dof": smc_2dof,
             "bangbang_4dof": bangbang_4dof, "ismc_4dof": ismc_4dof,
             "ismc_tracking_4dof": ismc_tracking_4dof}
#: the preset names, in the article's order
NAMES = tuple(_BUILDERS)


def list_names():
    """The preset names, in the article's order."""
    return list(NAMES)


def get(name, backend="ga", model_backend=None):
    """Build a preset.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    backend : str
        A registered backend (:func:`motordyn.dynamics.contract.registry.names`).
        Backend of the plant.
    model_backend : str, optional
        Backend of the controller's model (default: ``backend``).

    Returns
    -------
    Experiment
    """
    if name not in _BUILDERS:
        raise ValueError(f"unknown experiment {name!r}; expected one of {', '.join(NAMES)}")
    return _BUILDERS[name](backend=backend, model_backend=model_backend)


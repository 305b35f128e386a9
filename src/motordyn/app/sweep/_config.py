"""Settings of the sweep: robots, controllers, scenarios, gains, metrics, failure."""

from __future__ import annotations

import math

from motordyn.app.presets import ARTICLE_GAINS

DEG = math.pi / 180
#: robot -> (preset giving target and start, half-width of the q0 perturbation, rad)
ROBOTS = {"planar_2dof": ("pd_2dof", 10 * DEG), "spherical_4dof_regularized": ("ismc_4dof", 5 * DEG)}
CONTROLLERS = ("HamiltonianBangBang", "MomentumPD", "SlidingMode", "ComputedTorque",
               "IntegralSlidingMode", "PDGravity", "LQR")
SCENARIOS = ("nominal", "matched", "mass_0.8", "mass_1.2", "noise", "saturation")
_PERTURBED = ("matched", "mass_0.8", "mass_1.2", "noise")      # claim 1's perturbations
NOISE_STD = (0.005, 0.05)                                      # rad, rad/s
SAT_FACTOR, SAT_FLOOR = 1.5, 0.5                               # x |g(q_d)|, N·m
_ISMC = ARTICLE_GAINS["ismc_4dof"]
_KP4 = [12.5, 43.7, 1.06, 9.01]                                # 25 diag M(x_d), 4-DOF
#: gains per robot and controller.  The article's: Bang-Bang (both presets), MomentumPD and
#: SlidingMode on the 2-DOF (Sects. 7.2.1-7.2.2), ISMC on the 4-DOF (Sect. 7.4).  Chosen:
#: SlidingMode's 2-DOF gains reused on the 4-DOF; CT = the ISMC's K_p, K_d; 2-DOF ISMC =
#: Sect. 7.4's with α1 = 3 (its polar-joint value); PDGravity 150/50 on the 2-DOF; on the
#: 4-DOF MomentumPD and PDGravity get CT's bandwidth per joint (K_p = 25 diag M(x_d),
#: K_v = 10 1/s, K_d = 10 diag M(x_d)), as the 2-DOF's K_p = 150 diverges there at 1 ms
#: (the φ2 azimuth inertia is 0.01-0.04 kg·m²); LQR: its defaults Q = diag(100 I, I), R = I.
GAINS = {"planar_2dof": dict(
    HamiltonianBangBang=ARTICLE_GAINS["bangbang_2dof"], MomentumPD=ARTICLE_GAINS["pd_2dof"],
    SlidingMode=ARTICLE_GAINS["smc_2dof"], ComputedTorque=dict(kp=25.0, kd=10.0),
    IntegralSlidingMode=dict(_ISMC, alpha1=3.0), PDGravity=dict(kp=150.0, kd=50.0), LQR={}),
    "spherical_4dof_regularized": dict(
    HamiltonianBangBang=ARTICLE_GAINS["bangbang_4dof"], MomentumPD=dict(kp=_KP4, kv=10.0),
    SlidingMode=ARTICLE_GAINS["smc_2dof"], ComputedTorque=dict(kp=25.0, kd=10.0),
    IntegralSlidingMode=_ISMC, PDGravity=dict(kp=_KP4, kd=[5.02, 17.5, 0.424, 3.60]), LQR={})}
#: the metrics of :func:`motordyn.control.metrics.summary` kept per cell
METRICS = ("rms_error", "settling_time", "chattering", "control_effort", "final_error",
           "steady_state_error", "max_error", "overshoot", "iae", "max_abs_u")
#: per-joint chattering columns ``chattering_j1..`` kept per cell (the largest robot's n)
MAX_JOINTS = 4
#: final error norm (rad) above which a run counts as failed (1°)
FAIL_ERROR = 1 * DEG
QUICK_SEEDS, QUICK_T_FINAL = 8, 1.0
#: claim 3 holds if ISMC's steady-state error under ``matched`` is <= this x CT's
REJECT_FRACTION = 0.1
_COLS = ("rms_error", "settling_time", "chattering", "control_effort")

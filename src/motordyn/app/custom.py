"""Any robot under any of motordyn's controllers, as an :class:`~motordyn.app._experiment.Experiment`.

``motordyn simulate ROBOT --controller NAME --gains k=v,... --target q1,...`` runs through
:func:`experiment`.  The controllers are those of :mod:`motordyn.control.controllers`, by the
names of :data:`CONTROLLERS`; each has default gains, chosen so that it runs on any robot
(``computed_torque``'s are per unit of mass, ``pd_gravity``'s are in N·m/rad).

>>> from motordyn.app import custom
>>> exp = custom.experiment("planar_2dof", "computed_torque", target=[0.3, -0.2], t_final=1.0)
>>> bool(abs(exp.run().q[-1, 0] - [0.3, -0.2]).max() < 1e-3)
True
"""

from __future__ import annotations

import difflib

import numpy as np

from motordyn.app._experiment import Experiment
from motordyn.control import controllers as ctl
from motordyn.control.references import Constant
from motordyn.dynamics.contract import registry
from motordyn.dynamics.contract.loading import load

__all__ = ["ARTICLE", "CONTROLLERS", "experiment", "parse_gains"]

#: the ``article`` field of a run that is not one of the article's presets
ARTICLE = "custom run"
#: ``name: (class, default gains, what it is)``; the gains are the class's keyword arguments
CONTROLLERS = {
    "computed_torque": (ctl.ComputedTorque, dict(kp=100.0, kd=20.0),
                        "u = M(q̈_d + K_p e + K_d ė) + C q̇ + g; kp = ω² (1/s²), kd = 2ω (1/s)"),
    "pd_gravity": (ctl.PDGravity, dict(kp=100.0, kd=10.0),
                   "u = K_p e + K_d ė + g(q); kp (N·m/rad), kd (N·m·s/rad)"),
    "momentum_pd": (ctl.MomentumPD, dict(kp=150.0, kv=50.0),
                    "the article's decentralized momentum PD (Eq. 90); kp (N·m/rad), kv (1/s)"),
    "sliding_mode": (ctl.SlidingMode, dict(k=1.0, ks=50.0),
                     "the article's decentralized sliding modes (Eq. 91); k (N·m), ks (1/s)"),
    "bangbang": (ctl.HamiltonianBangBang, dict(u_max=5.0),
                 "the article's Hamiltonian Bang-Bang (Eqs. 80-85); u_max (N·m)"),
    "ismc": (ctl.IntegralSlidingMode, dict(kp=100.0, kd=20.0, alpha1=1.0, alpha2=1.0, lam=1.0),
             "computed torque with integral sliding modes (Eqs. 123-136)"),
    "lqr": (ctl.LQR, {}, "LQR on the exact linearization at the target (weights diag(100, 1) and 1)"),
    "passive": (ctl.Passive, {}, "no torque: the robot falls under gravity"),
}


def _names(kind, known, got):
    near = difflib.get_close_matches(got, known, n=3, cutoff=0.5)
    hint = f"; did you mean {' or '.join(near)}?" if near else ""
    return f"unknown {kind} {got!r}{hint} (known: {', '.join(known)})"


def parse_gains(text, controller, defaults=None):
    """``"kp=100,kd=20"`` → ``{"kp": 100.0, "kd": 20.0}``, checked against the controller.

    A gain is one number (the same on every joint) or numbers joined by ``:``, one a joint
    (``kp=100:100:50``).

    Parameters
    ----------
    text : str or None
        Comma-separated ``name=value`` pairs.
    controller : str or type
        A key of :data:`CONTROLLERS`, or a :class:`~motordyn.control.controllers.Controller` class.
    defaults : dict, optional
        The gains ``text`` overrides (default: those of :data:`CONTROLLERS`).

    Returns
    -------
    dict
        ``defaults`` with the gains of ``text`` replacing them.

    Raises
    ------
    ValueError
        An unknown controller or gain name, a pair without ``=``, a value that is not a
        finite number.
    """
    if isinstance(controller, str):
        if controller not in CONTROLLERS:
            raise ValueError("--controller: " + _names("controller", list(CONTROLLERS), controller))
        cls, label = CONTROLLERS[controller][0], controller
        defaults = CONTROLLERS[controller][1] if defaults is None else defaults
    else:
        cls, label = controller, controller.__name__
    gains = dict(defaults or {})
    if not text:
        return gains
    code = cls.__init__.__code__
    allowed = list(code.co_varnames[3:code.co_argcount])      # after self, model, reference
    for pair in text.split(","):
        name, eq, value = (x.strip() for x in pair.partition("="))
        if not eq or not name:
            raise ValueError(f"--gains: expected name=value pairs such as kp=100,kd=20, got {pair!r}")
        if name not in allowed:
            raise ValueError(f"--gains: {label}: " + _names("gain", allowed, name))
        try:
            x = np.array([float(v) for v in value.split(":")])
        except ValueError:
            raise ValueError(f"--gains: {name}: expected a number or numbers joined by ':', got {value!r}") from None
        if not np.all(np.isfinite(x)):
            raise ValueError(f"--gains: {name}: expected finite numbers, got {value!r}")
        gains[name] = float(x[0]) if x.size == 1 else x
    return gains


def _vector(x, n, what, robot):
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected {n} numbers for {robot}, got {x!r}") from None
    if v.shape != (n,):
        raise ValueError(f"{what}: expected {n} numbers for {robot}, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{what}: expected finite numbers, got {v.tolist()}")
    return v


def _weight(x, n, name):
    x = np.asarray(x, dtype=float)
    if x.ndim == 2:
        return x
    if x.size not in (1, n):
        raise ValueError(f"--gains: {name}: expected 1 or {n} numbers (its diagonal), got {x.size}")
    return np.diag(np.broadcast_to(x, (n,)).astype(float))


def experiment(robot, controller="computed_torque", gains=None, target=None, q0=None, v0=None, *,
               t_final=2.0, dt=1e-3, backend="ga", model_backend=None):
    """A run of ``controller`` on ``robot``, from ``q0`` to the fixed ``target``.

    Parameters
    ----------
    robot : str or Path
        Any source :func:`motordyn.load` reads: a bundled or example-robot-data name, a URDF path.
    controller : str
        A key of :data:`CONTROLLERS` (default ``"computed_torque"``).
    gains : dict or str, optional
        The controller's keyword arguments, or a :func:`parse_gains` string; defaults from
        :data:`CONTROLLERS`.
    target, q0 : array_like, shape (nq,), optional
        The target configuration and the start (default: both the robot's neutral
        configuration, so that the run holds it against gravity).
    v0 : array_like, shape (nv,), optional
        Initial velocity (default 0).
    t_final, dt : float
        Duration and step (s): 2 s and 1 ms by default.
    backend, model_backend : str
        Backends of the plant and of the controller's model (default ``"ga"``, then ``backend``).

    Returns
    -------
    Experiment
        Named ``"<controller> on <robot>"``; :meth:`~Experiment.run` simulates it.

    Raises
    ------
    ValueError
        An unknown controller, gain or backend, a target or state of the wrong size, or a law
        that cannot act on the robot (a floating base under a fully actuated law).
    """
    model_backend = backend if model_backend is None else model_backend
    for what, b in (("backend", backend), ("model_backend", model_backend)):
        if b not in registry.names():
            raise ValueError(f"{what}: " + _names("backend", list(registry.names()), b))
    if not isinstance(gains, dict):
        gains = parse_gains(gains, controller)
    elif controller not in CONTROLLERS:
        raise ValueError("--controller: " + _names("controller", list(CONTROLLERS), controller))
    plant = load(robot, backend=backend)
    model = plant if model_backend == backend else load(robot, backend=model_backend)
    name = str(robot)
    neutral = np.asarray(plant.neutral(), dtype=float)
    qd = neutral if target is None else _vector(target, plant.nq, "--target", name)
    q0 = neutral if q0 is None else _vector(q0, plant.nq, "--q0", name)
    v0 = np.zeros(plant.nv) if v0 is None else _vector(v0, plant.nv, "v0", name)
    cls = CONTROLLERS[controller][0]
    for k, x in gains.items():
        if cls is not ctl.LQR and np.ndim(x) == 1 and np.size(x) != plant.nv:
            raise ValueError(f"--gains: {k}: expected one value, or {plant.nv} joined by ':' (one a "
                             f"velocity coordinate of {name}), got {np.size(x)}")
    if cls is ctl.LQR:                      # weights given as numbers: s·I or diag(v)
        gains = {k: _weight(v, 2 * plant.nv if k == "Q" else plant.nv, k) for k, v in gains.items()}
    exp = Experiment(name=f"{controller} on {robot}", article=ARTICLE,
                     description=CONTROLLERS[controller][2], robot=str(robot), backend=backend,
                     model_backend=model_backend, plant=plant, model=model, controller=cls,
                     gains=gains, q0=q0, v0=v0, reference=Constant(qd, nv=plant.nv), t_final=float(t_final), dt=float(dt),
                     assumptions=(f"gains {gains}", f"target {qd.tolist()}", f"q0 {q0.tolist()}"))
    exp.make_controller()                   # refuse here a law that cannot act on this robot
    return exp

"""Joint damping and Coulomb friction: read from URDF ``<dynamics>`` and MJCF, applied by the simulator on request.

``dyn.passive_torque(q, v) = Gᵀ(-D G v - F sign(G v))`` on every backend, each from its own
reading (motordyn's readers, Pinocchio's ``model.damping``/``model.friction``, MuJoCo's
``dof_damping``/``dof_frictionloss``); the rigid-body terms leave it out;
``simulate(..., passive=True)`` adds it, and then the energy falls by exactly what the damper
dissipates, ``∫ vᵀ D v dt``.
"""

from __future__ import annotations

import numpy as np
import pytest

import motordyn
from motordyn.control.controllers import Passive
from motordyn.control.simulate import simulate

mujoco = pytest.importorskip("mujoco")
HERE = __import__("pathlib").Path(__file__).parent


def damped(tmp_path, damping=(0.7, 0.2), friction=(0.3, 0.0)):
    """planar_2dof with a ``<dynamics>`` on each joint."""
    text = motordyn.resolve("planar_2dof").read_text()
    parts = text.split('<axis xyz="1 0 0"/>')
    assert len(parts) == 3, "planar_2dof has two joints about x"
    out = parts[0]
    for k, rest in enumerate(parts[1:]):
        out += f'<axis xyz="1 0 0"/><dynamics damping="{damping[k]}" friction="{friction[k]}"/>' + rest
    path = tmp_path / "damped.urdf"
    path.write_text(out)
    return path


def test_urdf_dynamics_are_read_and_agree(tmp_path):
    """motordyn's reading stores ``<dynamics>``; the three backends give the same ``-D v - F sign(v)``."""
    path = damped(tmp_path)
    ga = motordyn.load(path, fast=False)
    assert ga.model.damping.tolist() == [0.7, 0.2] and ga.model.frictionloss.tolist() == [0.3, 0.0]
    q, v = ga.random_configuration(seed=1, size=4), np.random.default_rng(2).standard_normal((4, 2))
    v[0, 0] = 0.0                                              # no friction at rest
    expected = -np.array([0.7, 0.2]) * v - np.array([0.3, 0.0]) * np.sign(v)
    for backend in ("ga", "pinocchio", "mujoco"):
        dyn = ga if backend == "ga" else motordyn.load(path, backend)
        np.testing.assert_allclose(dyn.passive_torque(q, v), expected, rtol=1e-14, atol=0, err_msg=backend)
        np.testing.assert_allclose(dyn.passive_torque(q[0], v[0]), expected[0], rtol=1e-14, atol=0)


def test_rigid_body_terms_leave_them_out(tmp_path):
    """τ, M and q̈ of the damped file equal those of the bare one, on every backend."""
    path = damped(tmp_path)
    for backend in ("ga", "pinocchio", "mujoco"):
        kw = {"fast": False} if backend == "ga" else {}
        dyn, bare = motordyn.load(path, backend, **kw), motordyn.load("planar_2dof", backend, **kw)
        q, v = dyn.random_configuration(seed=3, size=3), np.ones((3, 2))
        np.testing.assert_allclose(dyn.inverse_dynamics(q, v, v), bare.inverse_dynamics(q, v, v), rtol=1e-13)
        np.testing.assert_allclose(dyn.forward_dynamics(q, v, v), bare.forward_dynamics(q, v, v), rtol=1e-12)
        assert not np.any(bare.passive_torque(q, v))


@pytest.mark.parametrize("name", ["panda", "talos"])
def test_example_robots_agree_with_pinocchio(name):
    """panda (damping on every joint, a mimic finger: ``Gᵀ(-D G v)``) and talos (damping and friction)."""
    ga, pin = motordyn.load(name, fast=False), motordyn.load(name, "pinocchio")
    assert np.any(ga.model.damping)
    q, v = ga.random_configuration(seed=5, size=3), np.random.default_rng(6).standard_normal((3, ga.nv))
    np.testing.assert_allclose(ga.passive_torque(q, v), pin.passive_torque(q, v), rtol=1e-13, atol=1e-15)


def test_mjcf_damping_and_frictionloss():
    """tests/mjcf/armature.xml (from defaults and joints, on hinge, slide and ball joints): motordyn's reading
    and MuJoCo's agree; Pinocchio's reading has none on the ball joint
    (``test_ball_joint_damping_and_frictionloss_are_ignored`` in ``tests/test_pinocchio_mjcf.py``)."""
    path = HERE / "mjcf" / "armature.xml"
    ga, mj, pin = motordyn.load(path, fast=False), motordyn.load(path, "mujoco"), motordyn.load(path, "pinocchio")
    assert ga.model.damping.tolist() == [0.4, 0.1, 0.1, 0.1, 0.1, 0.1]
    assert ga.model.frictionloss.tolist() == [0.25, 0.0, 1.5, 0.0, 0.0, 0.0]
    q, v = ga.random_configuration(seed=7, size=3), np.random.default_rng(8).standard_normal((3, ga.nv))
    np.testing.assert_allclose(ga.passive_torque(q, v), mj.passive_torque(q, v), rtol=1e-14, atol=0)
    np.testing.assert_allclose(ga.passive_torque(q, v)[:, :3], pin.passive_torque(q, v)[:, :3], rtol=1e-14, atol=0)
    assert not np.any(pin.passive_torque(q, v)[:, 3:])


def test_simulate_dissipates_what_the_damper_takes(tmp_path):
    """A free damped pendulum (no friction): with ``passive=True`` the energy falls by ``∫ vᵀ D v dt``
    (RK4 at 1 ms, trapezoid on the record, within 1e-6 relative), never rises; without it, it is
    conserved."""
    path = damped(tmp_path, damping=(0.7, 0.2), friction=(0.0, 0.0))
    dyn = motordyn.load(path, fast=False)
    q0 = np.array([1.0, -0.5])
    D = np.array([0.7, 0.2])
    for passive in (False, True):
        r = simulate(dyn, Passive(dyn), q0=q0, t_final=1.0, dt=1e-3, integrator="rk4", passive=passive)
        q, v = r.q[:, 0], r.v[:, 0]
        E = dyn.kinetic_energy(q, v) + dyn.potential_energy(q)
        if not passive:
            assert np.ptp(E) < 1e-9 * np.abs(E).max()
            continue
        power = (D * v * v).sum(-1)
        lost = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(r.t))])
        assert lost[-1] > 0.1 * np.abs(E[0] - E.min() + 1e-12)        # the damper does take energy
        np.testing.assert_allclose(E[0] - E, lost, rtol=0, atol=1e-6 * np.abs(E).max())
        assert np.all(np.diff(E) <= 1e-12 * np.abs(E).max())


def test_friction_stops_a_slow_joint(tmp_path):
    """Coulomb friction only, on a joint with no gravity torque at rest: from a small speed the joint
    slows at the rate ``F / M`` and then stays within one step's chatter of rest."""
    path = damped(tmp_path, damping=(0.0, 0.0), friction=(0.5, 0.5))
    dyn = motordyn.load(path, fast=False, gravity=(0, 0, 0))
    r = simulate(dyn, Passive(dyn), q0=np.zeros(2), v0=np.array([0.2, 0.0]), t_final=1.0, dt=1e-3,
                 passive=True, integrator="rk4")
    v = r.v[:, 0]
    assert abs(v[-1, 0]) < 0.2 * 1e-2 and np.abs(v[:, 0]).max() <= 0.2 + 1e-12
    free = simulate(dyn, Passive(dyn), q0=np.zeros(2), v0=np.array([0.2, 0.0]), t_final=1.0, dt=1e-3,
                    integrator="rk4")
    assert abs(free.v[-1, 0, 0]) > 0.05                            # without friction it keeps moving


def test_cli_simulate_passive_switch(tmp_path, capsys):
    """``motordyn simulate ROBOT --passive``: the damped run ends with less energy than the free one
    (the same file, the same start), and the JSON says which it was."""
    import json

    from motordyn import cli

    path = damped(tmp_path, damping=(2.0, 1.0), friction=(0.0, 0.0))
    for flag in ((), ("--passive",)):
        code = cli.main(["simulate", str(path), "--controller", "passive", "--q0", "1.0,0.5", "--t-final", "0.5",
                         "--backend", "ga", "--save", str(tmp_path / f"run{len(flag)}.npz"), "--json", *flag])
        assert code == 0
        assert json.loads(capsys.readouterr().out)["passive"] is bool(flag)
    free, damp = (np.load(tmp_path / f"run{k}.npz") for k in (0, 1))
    assert abs(free["H"][-1, 0] - free["H"][0, 0]) < 1e-2 * abs(free["H"][0, 0])   # free: conserved (Euler)
    assert damp["H"][-1, 0] < free["H"][-1, 0] - 0.1 * abs(free["H"][0, 0])         # damped: it lost energy

"""``motordyn.load`` takes a ``RobotModel``, motordyn's own reading of a robot, as it is (GA backend only)."""

import dataclasses
import pickle

import numpy as np
import pytest

import motordyn
from motordyn.model import builder
from motordyn.model.robots import resolve
from motordyn.model.urdf import read_urdf


def _states(dyn, n=4, seed=0):
    rng = np.random.default_rng(seed)
    return dyn.random_configuration(rng, n), rng.uniform(-1, 1, (n, dyn.nv)), rng.uniform(-1, 1, (n, dyn.nv))


@pytest.mark.parametrize("name", ["ur5", "solo12"])
@pytest.mark.parametrize("fast", [True, False])
def test_a_reading_loads_the_robot_of_its_file(name, fast):
    from_name = motordyn.load(name, fast=fast)
    model = read_urdf(resolve(name), floating_base=from_name.floating_base)
    dyn = motordyn.load(model, fast=fast)
    assert type(dyn) is type(from_name)
    assert (dyn.joint_names, dyn.nq, dyn.nv, dyn.floating_base) == \
        (from_name.joint_names, from_name.nq, from_name.nv, from_name.floating_base)
    assert dyn.source == model.source
    q, v, a = _states(dyn)
    np.testing.assert_array_equal(dyn.mass_matrix(q), from_name.mass_matrix(q))
    np.testing.assert_array_equal(dyn.inverse_dynamics(q, v, a), from_name.inverse_dynamics(q, v, a))
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(dyn)).mass_matrix(q), dyn.mass_matrix(q))


def test_a_changed_reading_is_loaded_as_changed():
    """Every body twice as heavy, its inertia too: M, g and τ double (the GA reads the model given)."""
    model = read_urdf(resolve("ur5"))
    heavy = motordyn.load(dataclasses.replace(model, mass=2 * model.mass, inertia_com=2 * model.inertia_com))
    base = motordyn.load(model)
    q, v, a = _states(base, seed=1)
    np.testing.assert_allclose(heavy.mass_matrix(q), 2 * base.mass_matrix(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(heavy.gravity(q), 2 * base.gravity(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(heavy.inverse_dynamics(q, v, a), 2 * base.inverse_dynamics(q, v, a),
                               rtol=1e-12, atol=1e-12)
    assert not np.allclose(heavy.gravity(q), base.gravity(q))


def test_a_builder_robots_model_loads():
    d = builder.double_spherical_pendulum()
    from_builder, from_model = motordyn.load(d), motordyn.load(d.robot_model())
    q, v, a = _states(from_builder, seed=2)
    np.testing.assert_array_equal(from_model.inverse_dynamics(q, v, a), from_builder.inverse_dynamics(q, v, a))


def test_another_backend_is_refused_with_the_reason():
    model = read_urdf(resolve("ur5"))
    for backend in ("pinocchio", "mujoco"):
        with pytest.raises(ValueError, match=f"for backend 'ga' only, not '{backend}'.*reads the robot itself"):
            motordyn.load(model, backend)


@pytest.mark.parametrize("option", [{"gravity": (0.0, 0.0, -1.0)}, {"mimic": "independent"},
                                    {"strict": False}, {"floating_base": True}])
def test_reading_options_cannot_change_a_reading(option):
    model = read_urdf(resolve("ur5"))
    with pytest.raises(ValueError, match=f"{next(iter(option))} cannot change a RobotModel"):
        motordyn.load(model, **option)


def test_reading_options_equal_to_the_models_own_are_accepted():
    model = read_urdf(resolve("ur5"))
    dyn = motordyn.load(model, floating_base=False, gravity=[0, 0, -9.81], mimic="couple", strict=True)
    assert dyn.nv == 6


def test_each_reader_parses_once_then_the_shared_builder_builds(monkeypatch, tmp_path):
    """A URDF, an MJCF file and a RobotDescription all reach motordyn.model.assembly.build once; a URDF's
    links are each read once (one pass over the file)."""
    from motordyn.model import _urdf_xml, assembly, builder, mjcf, urdf

    built, read = [], []
    real_build, real_inertial = assembly.build, _urdf_xml._Reader.inertial
    for module in (urdf, mjcf, builder):
        monkeypatch.setattr(module, "build", lambda d, m=module.__name__: built.append(m) or real_build(d))
    monkeypatch.setattr(_urdf_xml._Reader, "inertial", lambda self, el, where: read.append(where) or
                        real_inertial(self, el, where))
    model = urdf.read_urdf(motordyn.resolve("ur5"))
    assert built == ["motordyn.model.urdf"] and len(read) == len(set(read)) == len(model.frame_names)
    (tmp_path / "m.xml").write_text('<mujoco><worldbody><body name="b"><joint name="j"/><geom size="0.1"/>'
                                    '</body></worldbody></mujoco>')
    mjcf.read_mjcf(tmp_path / "m.xml")
    builder.double_spherical_pendulum().robot_model()
    assert built == ["motordyn.model.urdf", "motordyn.model.mjcf", "motordyn.model.builder"]

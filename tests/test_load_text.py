"""``motordyn.load`` takes URDF text: the same robot as its file, named by its robot in errors."""

import pickle

import numpy as np
import pytest

import motordyn
from motordyn.model.robots import resolve
from motordyn.model.urdf import URDFError

TEXT = resolve("planar_2dof").read_text()


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_text_gives_the_robot_of_its_file(backend):
    from_file, from_text = motordyn.load("planar_2dof", backend), motordyn.load(TEXT, backend)
    q = from_file.random_configuration(np.random.default_rng(0), 4)
    v = np.random.default_rng(1).uniform(-1, 1, (4, from_file.nv))
    assert from_text.joint_names == from_file.joint_names
    np.testing.assert_array_equal(from_text.mass_matrix(q), from_file.mass_matrix(q))
    np.testing.assert_array_equal(from_text.inverse_dynamics(q, v, v), from_file.inverse_dynamics(q, v, v))
    assert from_text.source.startswith("<URDF text: robot ") and "<link" not in from_text.source
    copied = pickle.loads(pickle.dumps(from_text))
    np.testing.assert_array_equal(copied.mass_matrix(q), from_file.mass_matrix(q))


def test_bad_text_is_named_by_its_label_not_echoed():
    bad = TEXT.replace("</robot>", "")                          # unclosed root element
    with pytest.raises(URDFError) as e:
        motordyn.load(bad)
    msg = str(e.value)
    assert msg.startswith("<URDF text: robot ") and "malformed XML" in msg
    assert "<link" not in msg and "motordyn-urdf-" not in msg and len(msg) < 300


def test_text_without_a_robot_name_is_labelled_plainly():
    with pytest.raises(URDFError) as e:
        motordyn.load("<robot><link name='a'/>")
    assert str(e.value).startswith("<URDF text>")

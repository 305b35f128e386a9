"""``motordyn.robots()`` lists the loadable robot names, and an unknown name suggests the nearest."""

import pytest
from example_robot_data.robots_loader import ROBOTS

import motordyn
from motordyn.model.robots import BUILT, BUNDLED, resolve


def test_robots_lists_the_bundled_then_example_robot_data_by_urdf():
    names = motordyn.robots()
    assert names[:len(BUNDLED)] == BUNDLED
    erd = names[len(BUNDLED):]
    assert list(erd) == sorted(erd) and len(set(names)) == len(names)
    assert set(erd) == {n for n, L in ROBOTS.items() if L.urdf_filename}
    assert "ur5" in erd and "cassie" not in erd                     # cassie: SDF only


def test_every_listed_name_resolves_to_a_file():
    for name in motordyn.robots():
        if name in BUILT:
            continue                                                # built in code, not read from a file
        assert resolve(name).is_file(), name


@pytest.mark.parametrize("typo, near", [("ur55", "'ur5'"), ("panda_arm", "'panda'"), ("solo_12", "'solo12'"),
                                        ("planar2dof", "'planar_2dof'")])
def test_an_unknown_name_suggests_the_nearest(typo, near):
    with pytest.raises(ValueError, match="did you mean") as e:
        motordyn.load(typo)
    assert near in str(e.value) and "motordyn.robots()" in str(e.value)


def test_a_name_near_nothing_suggests_nothing():
    with pytest.raises(ValueError) as e:
        motordyn.load("zzzz-not-a-robot")
    assert "did you mean" not in str(e.value) and "motordyn.robots()" in str(e.value)

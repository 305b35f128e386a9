"""Named frames: every URDF link kept by motordyn's own reader, the API's shapes and its errors.

The values against Pinocchio are in ``test_frames_pinocchio.py``, the identities that need no
reference in ``test_frames_identities.py``.
"""

import copy
import dataclasses
import pickle
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pinocchio as pin
import pytest

import example_backend
import motordyn
from motordyn import algebra as ga
from motordyn.dynamics.contract.base import NotProvidedError
from motordyn.model.frames import FrameTable, frame_index
from motordyn.model.urdf import read_urdf, rpy_matrix
from pin_support import pinocchio_model, urdf_links

BACKENDS = ("ga", "pinocchio")
ROBOTS = ("ur5", "go1", "talos", "solo12", "panda", "baxter")


def _load(name, backend="ga"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return motordyn.load(name, backend, **({"fast": False} if backend == "ga" else {}))


@pytest.mark.parametrize("name", ROBOTS)
def test_every_urdf_link_is_a_frame_bodies_first(name):
    """``frame_names``: every link of the file, the moving joints' own links first, in body order."""
    dyn = _load(name)
    links = urdf_links(name)
    assert set(dyn.frame_names) == set(links) and len(dyn.frame_names) == len(links)
    own = {moving: link for link, (_, moving, _) in links.items() if moving is not None}
    assert dyn.frame_names[:dyn.n_bodies] == tuple(own[b] for b in dyn.body_names)
    table = dyn.model.frame_table
    for k, link in enumerate(dyn.frame_names):                 # on the world exactly when no moving joint
        assert (table.body[k] < 0) == links[link][2], link       # lies between the link and the root
    pm = pinocchio_model(name)                                   # Pinocchio's body frames: the same links
    body = [f.name for f in pm.frames if f.type == pin.FrameType.BODY]
    assert sorted(body) == sorted(dyn.frame_names)
    assert _load(name, "pinocchio").frame_names == dyn.frame_names


def test_fixed_children_keep_their_body_and_placement(tmp_path):
    """A chain of fixed joints below a moving one: each link on that body, at the composed origin."""
    inert = ('<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" '
             'izz="0.1"/></inertial>')
    urdf = f'''<robot name="r"><link name="base">{inert}</link><link name="stand"/><link name="arm">{inert}</link>
      <link name="wrist"/><link name="tool"/>
      <joint name="fix0" type="fixed"><parent link="base"/><child link="stand"/><origin xyz="0 0 0.3" rpy="0.2 0 0"/></joint>
      <joint name="j" type="revolute"><parent link="stand"/><child link="arm"/><origin xyz="0.1 0 0" rpy="0 0.3 0"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="fix1" type="fixed"><parent link="arm"/><child link="wrist"/><origin xyz="0 0.5 0" rpy="0 0 0.4"/></joint>
      <joint name="fix2" type="fixed"><parent link="wrist"/><child link="tool"/><origin xyz="0.2 0 0.1" rpy="0.1 0.2 0.3"/></joint>
    </robot>'''
    path = tmp_path / "r.urdf"
    path.write_text(urdf)
    model = read_urdf(path)
    table = model.frame_table
    assert table.names == ("arm", "base", "stand", "wrist", "tool")
    np.testing.assert_array_equal(table.body, [0, -1, -1, 0, 0])

    def H(xyz, rpy):
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = rpy_matrix(rpy), xyz
        return out
    stand = H((0, 0, 0.3), (0.2, 0, 0))
    wrist_in_arm = H((0, 0.5, 0), (0, 0, 0.4))
    tool_in_arm = wrist_in_arm @ H((0.2, 0, 0.1), (0.1, 0.2, 0.3))
    np.testing.assert_allclose(ga.to_matrix(table.placement), [np.eye(4), np.eye(4), stand, wrist_in_arm,
                                                               tool_in_arm], atol=1e-15)
    dyn = motordyn.load(path, fast=False)
    q = np.array([0.7])
    arm = stand @ H((0.1, 0, 0), (0, 0.3, 0)) @ H((0, 0, 0), (0, 0, 0.7))    # the joint turns about its z
    np.testing.assert_allclose(dyn.frame_placement(q, "tool"), arm @ tool_in_arm, atol=1e-14)
    np.testing.assert_allclose(dyn.frame_placement(q, "stand"), stand, atol=1e-15)
    np.testing.assert_allclose(dyn.frame_placements(q)[:1], dyn.body_placements(q), atol=1e-15)


def test_a_robot_built_in_code_lists_its_bodies():
    for backend in BACKENDS:
        dyn = _load("spherical_4dof_ball", backend)
        assert dyn.frame_names == dyn.body_names == ("ball1", "ball2")
        q = dyn.random_configuration(seed=1, size=3)
        np.testing.assert_allclose(dyn.frame_placements(q), dyn.body_placements(q), atol=1e-15)
    assert _load("spherical_4dof_ball").model.named_frames is None        # the default: its bodies


def test_the_reader_takes_no_parameter_from_pinocchio_or_mujoco():
    """The frame table comes from motordyn's own reading: with pinocchio and mujoco unimportable."""
    script = textwrap.dedent("""
        import sys
        sys.modules["pinocchio"] = sys.modules["mujoco"] = None      # an import of either fails
        import warnings; warnings.simplefilter("ignore")
        import motordyn
        from motordyn.model.urdf import read_urdf
        go1, ur5 = sys.argv[1:]
        m = read_urdf(go1, floating_base=True)
        assert "FL_foot" in m.frame_names and m.frame_table.body[m.frame_names.index("FL_foot")] == 3
        dyn = motordyn.load(ur5, fast=False)
        print(dyn.frame_placement(dyn.neutral(), "tool0")[:3, 3].round(6).tolist())
    """)
    paths = [str(motordyn.resolve(name)) for name in ("go1", "ur5")]       # (the loaders import pinocchio)
    out = subprocess.run([sys.executable, "-c", script, *paths], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[0.81725, 0.19145, -0.005491]"


def test_the_model_stays_immutable():
    dyn = _load("go1")
    model = dyn.model
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.named_frames = None
    with pytest.raises(ValueError, match="read-only"):
        model.frame_table.placement[0, 0] = 2.0
    with pytest.raises(ValueError, match="read-only"):
        model.frame_table.body[0] = 5
    scaled = dyn.with_mass_scale(2.0)
    assert scaled.frame_names == dyn.frame_names
    q = dyn.random_configuration(seed=0)
    np.testing.assert_array_equal(scaled.frame_placements(q), dyn.frame_placements(q))
    for other in (pickle.loads(pickle.dumps(dyn)), copy.deepcopy(_load("go1", "pinocchio"))):
        assert other.frame_names == dyn.frame_names
        np.testing.assert_allclose(other.frame_jacobian(q, "FL_foot"), dyn.frame_jacobian(q, "FL_foot"),
                                   rtol=0, atol=1e-14)


def test_frame_table_refuses_inconsistent_rows():
    with pytest.raises(ValueError, match="listed twice"):
        FrameTable(("a", "a"), [0, 0], np.tile(np.eye(8)[0], (2, 1)))
    with pytest.raises(ValueError, match="2 names, 1 bodies and 2 placements"):
        FrameTable(("a", "b"), [0], np.tile(np.eye(8)[0], (2, 1)))


# ----------------------------------------------------------------------------- shapes and batches
@pytest.mark.parametrize("backend", BACKENDS)
def test_shapes_one_state_and_batch(backend):
    dyn = _load("go1", backend)
    rng = np.random.default_rng(11)
    q = dyn.random_configuration(seed=11, size=4)
    v, a = rng.standard_normal((2, 4, dyn.nv))
    n, nf = dyn.nv, len(dyn.frame_names)
    one = {"placement": dyn.frame_placement(q[0], "FL_foot"), "placements": dyn.frame_placements(q[0]),
           "J": dyn.frame_jacobian(q[0], "FL_foot"), "v": dyn.frame_velocity(q[0], v[0], "FL_foot"),
           "a": dyn.frame_acceleration(q[0], v[0], a[0], "FL_foot"),
           "Jd": dyn.frame_jacobian_time_derivative(q[0], v[0], "FL_foot")}
    batch = {"placement": dyn.frame_placement(q, "FL_foot"), "placements": dyn.frame_placements(q),
             "J": dyn.frame_jacobian(q, "FL_foot"), "v": dyn.frame_velocity(q, v, "FL_foot"),
             "a": dyn.frame_acceleration(q, v, a, "FL_foot"),
             "Jd": dyn.frame_jacobian_time_derivative(q, v, "FL_foot")}
    shapes = {"placement": (4, 4), "placements": (nf, 4, 4), "J": (6, n), "v": (6,), "a": (6,), "Jd": (6, n)}
    for key, shape in shapes.items():
        assert one[key].shape == shape and batch[key].shape == (4,) + shape, key
        np.testing.assert_allclose(batch[key][0], one[key], rtol=0, atol=1e-13, err_msg=key)
    np.testing.assert_allclose(dyn.frame_velocity(q, v[0], "FL_foot")[1],            # (B, nq) with (nv,)
                               dyn.frame_velocity(q[1], v[0], "FL_foot"), rtol=0, atol=1e-13)
    assert dyn.frame_jacobian(q[:0], "FL_foot").shape == (0, 6, n)
    k = dyn.frame_names.index("FL_foot")
    np.testing.assert_array_equal(dyn.frame_jacobian(q, k), batch["J"])              # by index
    np.testing.assert_array_equal(dyn.frame_jacobian(q, np.int64(k)), batch["J"])


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize("backend", BACKENDS)
def test_an_unknown_frame_name_suggests_the_nearest(backend):
    dyn = _load("go1", backend)
    q = dyn.neutral()
    with pytest.raises(ValueError, match=r"frame: no frame named 'FL_fot'; nearest: 'FL_foot'.*"
                                         r"dyn.frame_names lists the 46 frames"):
        dyn.frame_jacobian(q, "FL_fot")
    with pytest.raises(ValueError, match=r"no frame named 'zzz' \(dyn.frame_names"):
        dyn.frame_placement(q, "zzz")
    with pytest.raises(ValueError, match=r"frame: index 46 out of range: expected 0 ≤ frame < 46 .*"
                                         "not a Pinocchio frame id"):
        dyn.frame_velocity(q, np.zeros(dyn.nv), 46)
    with pytest.raises(ValueError, match="index -1 out of range"):
        dyn.frame_jacobian(q, -1)
    for bad in (1.0, True, None, ["FL_foot"]):
        with pytest.raises(TypeError, match="frame: expected a frame name"):
            dyn.frame_jacobian(q, bad)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_bad_reference_or_flag_is_refused(backend):
    dyn = _load("ur5", backend)
    q, v = dyn.neutral(), np.zeros(dyn.nv)
    with pytest.raises(ValueError, match=r"reference: expected one of \('world', 'local', 'local_world_aligned'\), "
                                         r"got 'lcoal' \(did you mean 'local'\?\)"):
        dyn.frame_jacobian(q, "tool0", reference="lcoal")
    with pytest.raises(ValueError, match="reference: expected one of .* got 'WORLD'"):
        dyn.frame_velocity(q, v, "tool0", "WORLD")
    with pytest.raises(ValueError, match="reference: expected one of"):
        dyn.frame_jacobian_time_derivative(q, v, "tool0", reference=2)
    with pytest.raises(TypeError, match="classical: expected True or False, got 'yes'"):
        dyn.frame_acceleration(q, v, v, "tool0", classical="yes")


@pytest.mark.parametrize("backend", BACKENDS)
def test_wrong_shapes_name_the_argument(backend):
    dyn = _load("ur5", backend)
    q, v = dyn.neutral(), np.zeros(dyn.nv)
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(B, 6\), got \(7,\)"):
        dyn.frame_jacobian(np.zeros(7), "tool0")
    with pytest.raises(ValueError, match=r"v: expected shape \(6,\) or \(B, 6\), got \(2, 3, 6\)"):
        dyn.frame_velocity(q, np.zeros((2, 3, 6)), "tool0")
    with pytest.raises(ValueError, match="a: batch size 3 does not match 2"):
        dyn.frame_acceleration(np.zeros((2, 6)), v, np.zeros((3, 6)), "tool0")
    with pytest.raises(ValueError, match="q: contains NaN or inf"):
        dyn.frame_placements(np.full(6, np.nan))
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(B, 6\)"):
        dyn.frame_placement(np.zeros((1, 1, 6)), 0)


def test_a_backend_without_frames_says_so():
    dyn = example_backend.ClosedFormArm()
    assert not dyn.provides("frames")
    with pytest.raises(NotProvidedError, match="'closed_form' does not provide named frames "
                                               r"\(capability 'frames' not declared\)"):
        dyn.frame_names
    with pytest.raises(NotProvidedError, match="capability 'frames'"):
        dyn.frame_jacobian([0.1, 0.2], 0)
    with pytest.raises(NotProvidedError, match="does not provide frame placements"):
        dyn.frame_placements([0.1, 0.2])


def test_frame_index_alone():
    names = ("base", "FL_foot", "FR_foot")
    assert frame_index(names, "FR_foot") == 2 and frame_index(names, 1) == 1
    with pytest.raises(ValueError, match=r"robot: frame: no frame named 'fl_foot'; nearest: 'F[LR]_foot', 'F[LR]_foot' \("):
        frame_index(names, "fl_foot", "robot")

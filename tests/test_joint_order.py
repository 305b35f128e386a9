"""Joint order: motordyn orders a URDF's joints as Pinocchio does, and converts to any other order.

The rule (``docs/conventions.md``, §7): depth first from the root link, each link's child
joints -- fixed ones included -- sorted by name byte by byte (urdfdom's ``std::map``), a
child's whole subtree before its next sibling.  motordyn's reader applies it itself; these
tests compare with Pinocchio's own model of the same file, called directly, with no conversion
of the order.
"""

import warnings

import numpy as np
import pinocchio as pin
import pytest
from example_robot_data.robots_loader import ROBOTS

import motordyn
from motordyn.dynamics.ga.reference import GADynamics
from motordyn.dynamics.backends.pinocchio import PinocchioDynamics
from motordyn.model.joint_order import permutation, reorder_q, reorder_v
from motordyn.model.robots import resolve_with_flag
from motordyn.model.urdf import read_urdf
from pin_support import pin_layout as _pin_layout, pinocchio_model as _pinocchio

RTOL = 1e-9
#: every example-robot-data robot described by URDF (as tests/test_consistency.py enumerates them)
ERD = sorted(name for name, L in ROBOTS.items() if L.urdf_filename)


def _is_tree(name):
    """Some link has two moving children, or several moving joints hang from the fixed root."""
    path, ff = resolve_with_flag(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parent = read_urdf(path, floating_base=ff).parent
    return len(set(parent.tolist())) < len(parent)


TREES = [name for name in ERD if _is_tree(name)]


def _close(x, ref):
    return np.abs(x - ref).max() <= RTOL * np.abs(ref).max()


def test_the_rule_on_a_crafted_tree(tmp_path):
    """Siblings by byte order (upper case, ``_``, digits as text, UTF-8), fixed joints among them."""
    inert = ('<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" '
             'izz="0.1"/></inertial>')
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    edges = [("j2", "base", "L1"), ("é", "base", "L2"), ("b", "base", "L3"), ("j10", "base", "L4"),
             ("B", "base", "L5"), ("a_fix", "base", "F", "fixed"), ("z", "F", "L6"), ("_u", "base", "L7"),
             ("y", "L6", "L8"), ("x", "L6", "L9")]
    links = ["base", "F"] + [f"L{k}" for k in range(1, 10)]
    joints = "".join(f'<joint name="{e[0]}" type="{e[3] if len(e) > 3 else "revolute"}"><parent link="{e[1]}"/>'
                     f'<child link="{e[2]}"/>{lim if len(e) == 3 else ""}</joint>' for e in edges)
    path = tmp_path / "crafted.urdf"
    path.write_text('<?xml version="1.0" encoding="utf-8"?><robot name="crafted">'
                    + "".join(f'<link name="{nm}">{inert}</link>' for nm in links) + joints + "</robot>",
                    encoding="utf-8")
    expected = ["B", "_u", "z", "x", "y", "b", "j10", "j2", "é"]     # z's subtree at a_fix's place
    for ff in (False, True):
        head = ["root_joint"] if ff else []
        assert list(read_urdf(path, floating_base=ff).body_names) == head + expected
        pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()) if ff else pin.buildModelFromUrdf(str(path))
        assert list(pm.names)[1:] == head + expected


def test_every_tree_robot_is_tested():
    assert len(TREES) == 45 and {"go1", "talos", "baxter", "tiago", "solo12", "anymal", "romeo"} <= set(TREES)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name", TREES)
def test_q_v_tau_pass_unchanged_to_pinocchio(name):
    """Same names in the same order as ``model.names[1:]``; τ, g, M equal Pinocchio's own calls."""
    dyn = motordyn.load(name, fast=False)
    assert type(dyn) is GADynamics                           # the numpy reference
    pm = _pinocchio(name)
    pd = pm.createData()
    assert dyn.body_names == tuple(pm.names)[1:]
    assert dyn.joint_names == tuple(nm for nm in pm.names[1:] if nm not in dyn.mimic)
    rng = np.random.default_rng(26)
    q = dyn.random_configuration(seed=26)
    v, a = rng.normal(size=(2, dyn.nv))
    plain = pm.nq == dyn.nq and pm.nv == dyn.nv              # no continuous, planar or mimic joint
    if plain:
        qp, vp, ap, G = q, v, a, np.eye(dyn.nv)              # passed as they are
    else:
        qp, vp, G = _pin_layout(dyn, pm, q, v)
        ap = G @ a
    tau = G.T @ pin.rnea(pm, pd, qp, vp, ap)
    g = G.T @ pin.computeGeneralizedGravity(pm, pd, qp)
    M = pin.crba(pm, pd, qp)
    M = G.T @ (np.triu(M) + np.triu(M, 1).T) @ G
    assert _close(dyn.inverse_dynamics(q, v, a), tau)
    assert _close(dyn.gravity(q), g)
    assert _close(dyn.mass_matrix(q), M)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_go1_centre_of_mass_the_issue_symptom():
    """Issue #26: go1's ``q`` fed to ``pin.centerOfMass`` gave a wrong CoM with no error (FR was first)."""
    dyn = motordyn.load("go1", fast=False)
    pm = _pinocchio("go1")
    assert dyn.joint_names[1:4] == ("FL_hip_joint", "FL_thigh_joint", "FL_calf_joint")
    assert np.isclose(pm.inertias[0].mass, 0)                 # nothing on the universe: the CoM is the bodies'
    for seed in range(3):
        q = dyn.random_configuration(seed=seed)
        m = dyn.body_masses()
        com = m @ dyn.body_coms(q) / m.sum()
        ref = pin.centerOfMass(pm, pm.createData(), q)
        assert np.abs(com - ref).max() <= RTOL * np.abs(ref).max()


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name", ["go1", "baxter", "tiago", "talos"])
def test_pinocchio_backend_does_not_permute(name):
    """The backend's joints are Pinocchio's joints 1, 2, ... in order; on go1 and talos ``q`` is not touched."""
    p = motordyn.load(name, "pinocchio")
    assert p._jid == list(range(1, p.model.njoints))
    if name in ("go1", "talos"):
        assert p._identity and p._vid


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_pinocchio_backend_refuses_another_order():
    path, ff = resolve_with_flag("go1")
    model = read_urdf(path, floating_base=ff)
    names = list(model.joint_names)
    PinocchioDynamics.from_urdf(path, names, floating_base=ff)               # its own order: accepted
    swapped = [names[0], names[4], names[1], names[2], names[3]] + names[5:]
    with pytest.raises(ValueError, match=r"joint_names: not in Pinocchio's order \(at position 1: 'FR_hip_joint'"):
        PinocchioDynamics.from_urdf(path, swapped, floating_base=ff)
    with pytest.raises(ValueError, match="body_names: not in Pinocchio's order"):
        PinocchioDynamics.from_urdf(path, floating_base=ff, body_names=swapped)
    with pytest.raises(ValueError, match="body_names: joint names differ"):
        PinocchioDynamics.from_urdf(path, floating_base=ff, body_names=names[:-1])


# ----------------------------------------------------------------------------- reorder_q, reorder_v
@pytest.fixture(scope="module")
def solo():
    return motordyn.load("solo12", fast=False)


def test_reorder_known_permutation(solo):
    """Reversed order: the floating joint's 7 (q) and 6 (v) numbers move as one block."""
    names = solo.joint_names
    assert names[0] == "root_joint" and solo.nq == 19 and solo.nv == 18
    q = np.arange(19.0)
    v = np.arange(18.0)
    back = names[::-1]
    np.testing.assert_array_equal(reorder_q(q, solo, names, back), np.r_[q[7:][::-1], q[:7]])
    np.testing.assert_array_equal(reorder_v(v, solo, names, back), np.r_[v[6:][::-1], v[:6]])
    np.testing.assert_array_equal(permutation(solo, back, names, "nq"),
                                  np.r_[12:19, np.arange(12)[::-1]])


def test_reorder_ball_joints():
    dyn = motordyn.load("spherical_4dof_ball", fast=False)
    assert (dyn.nq, dyn.nv) == (8, 6)
    q, v = np.arange(8.0), np.arange(6.0)
    names, back = dyn.joint_names, dyn.joint_names[::-1]
    np.testing.assert_array_equal(reorder_q(q, dyn, names, back), np.r_[q[4:], q[:4]])
    np.testing.assert_array_equal(reorder_v(v, dyn, names, back), np.r_[v[3:], v[:3]])


def test_reorder_round_trip_batch(solo):
    rng = np.random.default_rng(3)
    other = tuple(rng.permutation(solo.joint_names))
    q = solo.random_configuration(seed=3, size=5)
    v = rng.normal(size=(5, solo.nv))
    qo, vo = reorder_q(q, solo, solo.joint_names, other), reorder_v(v, solo, solo.joint_names, other)
    assert qo.shape == (5, 19) and vo.shape == (5, 18) and not np.array_equal(qo, q)
    np.testing.assert_array_equal(reorder_q(qo, solo, other, solo.joint_names), q)
    np.testing.assert_array_equal(reorder_v(vo, solo, other, solo.joint_names), v)
    for k in range(5):                                       # batch = one state at a time
        np.testing.assert_array_equal(reorder_q(q[k], solo, solo.joint_names, other), qo[k])
    # the same map from the RobotModel
    np.testing.assert_array_equal(reorder_q(q, solo.model, solo.joint_names, other), qo)


def test_reorder_to_a_sorted_order(solo):
    """τ and q moved to an alphabetical order (as a ROS JointState lists them), block by block."""
    rng = np.random.default_rng(4)
    q = solo.random_configuration(seed=4)
    v, a = rng.normal(size=(2, solo.nv))
    tau = solo.inverse_dynamics(q, v, a)
    ros = sorted(solo.joint_names)
    assert ros != list(solo.joint_names)
    qb = {nm: q[iq:iq + j.nq] for nm, (j, iq, _) in zip(solo.joint_names, solo.cspace.joints)}
    tb = {nm: tau[iv:iv + j.nv] for nm, (j, _, iv) in zip(solo.joint_names, solo.cspace.joints)}
    np.testing.assert_array_equal(reorder_q(q, solo, solo.joint_names, ros), np.concatenate([qb[nm] for nm in ros]))
    np.testing.assert_array_equal(reorder_v(tau, solo, solo.joint_names, ros), np.concatenate([tb[nm] for nm in ros]))


def test_reorder_errors(solo):
    names = list(solo.joint_names)
    q = solo.random_configuration(seed=0)
    with pytest.raises(ValueError, match=r"target: unknown joint name\(s\) 'elbow'"):
        reorder_q(q, solo, names, names[:-1] + ["elbow"])
    with pytest.raises(ValueError, match=r"source: joint name\(s\) listed twice: 'FL_HFE'"):
        reorder_q(q, solo, names[:-1] + ["FL_HFE"], names)
    with pytest.raises(ValueError, match="target: 12 joint names for 13 joints; missing 'HR_KFE'"):
        reorder_v(np.zeros(18), solo, names, names[:-1])
    with pytest.raises(ValueError, match=r"q: expected shape \(nq,\) or \(B, nq\) with nq = 19, got \(18,\)"):
        reorder_q(np.zeros(18), solo, names, names)
    with pytest.raises(ValueError, match=r"v: expected shape \(nv,\) or \(B, nv\) with nv = 18, got \(2, 3, 18\)"):
        reorder_v(np.zeros((2, 3, 18)), solo, names, names)
    with pytest.raises(TypeError, match="source: expected a sequence of joint names, got the string"):
        reorder_q(q, solo, "root_joint", names)
    with pytest.raises(TypeError, match="layout: expected a Dynamics or a RobotModel, got list"):
        reorder_q(q, names, names, names)
    with pytest.raises(ValueError, match="which: expected 'nq' or 'nv'"):
        permutation(solo, names, names, "q")


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_reorder_names_a_coupled_mimic_joint():
    """baxter's Pinocchio model lists its two mimic finger joints; they have no coordinate here."""
    dyn = motordyn.load("baxter", fast=False)
    assert len(dyn.mimic) == 2
    pin_names = [nm for nm in _pinocchio("baxter").names[1:]]
    with pytest.raises(ValueError, match="coupled mimic joint, no coordinate of its own"):
        reorder_v(np.zeros(dyn.nv), dyn, dyn.joint_names, pin_names)

"""Frame terms against Pinocchio's own model of the same file, called directly.

``pin.buildModelFromUrdf`` (on a free-flyer where example-robot-data says so), its ``BODY``
frames found by name, and ``framesForwardKinematics``, ``computeFrameJacobian``,
``getFrameVelocity``, ``getFrameAcceleration``, ``getFrameClassicalAcceleration`` and
``getFrameJacobianTimeVariation`` at motordyn's ``q`` and ``v`` in Pinocchio's layout
(``pin_support.pin_layout``: the identity but on a mimic robot).  Both the GA backend (numpy
reference) and the Pinocchio backend are checked, on a batch of states and on one state, in the
three references.
"""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import motordyn
from motordyn.dynamics.ga.compiled.driver import FastGADynamics
from pin_support import pin_layout, pinocchio_model

RTOL = 1e-9
#: (robot, frames): fixed-joint frames (feet, tools, soles) and a body's own link; panda and
#: baxter have mimic joints (a finger follows the other)
CASES = [("go1", ("FL_foot", "RR_foot", "trunk", "base")),
         ("ur5", ("tool0", "ee_link", "world", "base_link", "wrist_3_link")),
         ("talos", ("left_sole_link", "right_sole_link", "torso_2_link")),
         ("solo12", ("FL_FOOT", "HR_FOOT", "base_link")),
         ("panda", ("panda_hand_tcp", "panda_rightfinger", "panda_link8")),
         ("baxter", ("l_gripper_r_finger_tip", "right_hand_camera_link", "head_camera_link", "torso"))]
REFERENCES = {"world": pin.ReferenceFrame.WORLD, "local": pin.ReferenceFrame.LOCAL,
              "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}
STATES = 3


def _load(name, backend):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return motordyn.load(name, backend, **({"fast": False} if backend == "ga" else {}))


def _close(x, ref, what):
    err = np.abs(np.asarray(x) - ref).max()
    assert err <= RTOL * max(1.0, np.abs(ref).max()), f"{what}: error {err:.3g}"


def _reference(name, frames):
    """Pinocchio's frame terms at seeded states: (q, v, a) and {(frame, term, reference): (B, ...)}."""
    dyn = _load(name, "ga")
    pm = pinocchio_model(name)
    pd = pm.createData()
    rng = np.random.default_rng(26)
    q = dyn.random_configuration(seed=26, size=STATES)
    v, a = rng.standard_normal((2, STATES, dyn.nv))
    out = {}
    for b in range(STATES):
        qp, vp, G = pin_layout(dyn, pm, q[b], v[b])
        ap = G @ a[b]
        for nm in frames:
            fid = pm.getFrameId(nm, pin.FrameType.BODY)
            row = {}
            pin.framesForwardKinematics(pm, pd, qp)
            row["placement", None] = pd.oMf[fid].homogeneous
            for ref, rf in REFERENCES.items():
                row["J", ref] = pin.computeFrameJacobian(pm, pd, qp, fid, rf) @ G
                pin.forwardKinematics(pm, pd, qp, vp, ap)
                row["v", ref] = pin.getFrameVelocity(pm, pd, fid, rf).vector
                row["a", ref] = pin.getFrameAcceleration(pm, pd, fid, rf).vector
                row["ac", ref] = pin.getFrameClassicalAcceleration(pm, pd, fid, rf).vector
                pin.computeJointJacobiansTimeVariation(pm, pd, qp, vp)
                pin.updateFramePlacements(pm, pd)
                row["Jd", ref] = pin.getFrameJacobianTimeVariation(pm, pd, fid, rf) @ G
            for (term, ref), x in row.items():
                out.setdefault((nm, term, ref), []).append(x)
    return q, v, a, {k: np.array(x) for k, x in out.items()}


def _ours(dyn, q, v, a, nm, term, ref):
    return {"placement": lambda: dyn.frame_placement(q, nm), "J": lambda: dyn.frame_jacobian(q, nm, ref),
            "v": lambda: dyn.frame_velocity(q, v, nm, ref), "a": lambda: dyn.frame_acceleration(q, v, a, nm, ref),
            "ac": lambda: dyn.frame_acceleration(q, v, a, nm, ref, classical=True),
            "Jd": lambda: dyn.frame_jacobian_time_derivative(q, v, nm, ref)}[term]()


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def case(request):
    name, frames = request.param
    return name, frames, _reference(name, frames)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_frame_terms_equal_pinocchios(case, backend):
    name, frames, (q, v, a, ref) = case
    dyn = _load(name, backend)
    assert all(nm in dyn.frame_names for nm in frames)
    for (nm, term, r), want in ref.items():
        _close(_ours(dyn, q, v, a, nm, term, r), want, f"{name} {backend} {nm} {term} {r} (batch)")
        _close(_ours(dyn, q[1], v[1], a[1], nm, term, r), want[1], f"{name} {backend} {nm} {term} {r} (one state)")


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_frame_placements_equal_oMf_for_every_link(case):
    """``frame_placements``: every body frame of Pinocchio's model, found by name."""
    name, _, (q, _, _, _) = case
    dyn = _load(name, "ga")
    pm = pinocchio_model(name)
    pd = pm.createData()
    X = dyn.frame_placements(q)
    for b in range(STATES):
        pin.framesForwardKinematics(pm, pd, pin_layout(dyn, pm, q[b], np.zeros(dyn.nv))[0])
        want = np.array([pd.oMf[pm.getFrameId(nm, pin.FrameType.BODY)].homogeneous for nm in dyn.frame_names])
        _close(X[b], want, f"{name} oMf, state {b}")


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_the_compiled_backend_agrees_with_the_reference():
    """``FastGADynamics``: its compiled frame Jacobian equals the numpy reference's to rounding,
    and its J̇ is the reference's own (no kernel of its own), bit for bit."""
    fast = motordyn.load("go1", fast=True)
    ref = _load("go1", "ga")
    assert isinstance(fast, FastGADynamics) and fast.frame_names == ref.frame_names
    q = fast.random_configuration(seed=3, size=2)
    v = np.random.default_rng(3).standard_normal((2, fast.nv))
    for r in REFERENCES:
        _close(fast.frame_jacobian(q, "FL_foot", r), ref.frame_jacobian(q, "FL_foot", r), f"go1 J {r}")
        np.testing.assert_array_equal(fast.frame_jacobian_time_derivative(q, v, "RR_foot", r),
                                      ref.frame_jacobian_time_derivative(q, v, "RR_foot", r))
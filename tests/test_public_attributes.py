"""A loaded Dynamics shows model facts as public attributes, never a backend's internal arrays."""

import warnings

import pytest

import motordyn

#: what a user reads off any backend's Dynamics (the contract's documented attributes), plus
#: ``model`` (the backend's own robot: a RobotModel, a ``pin.Model`` or an ``MjModel``),
#: ``parent`` (the GA's body tree) and ``clamped`` (MuJoCo's changes to the file's numbers)
FACTS = {"joint_names", "body_names", "frame_names", "cspace", "nq", "nv", "n", "n_bodies", "source",
         "floating_base", "mimic", "model", "parent", "clamped", "capabilities"}

BACKENDS = [("ga", {}), ("ga", {"fast": True}), ("pinocchio", {}), ("mujoco", {})]


@pytest.mark.parametrize("robot", ["ur5", "baxter", "solo12"])
@pytest.mark.parametrize("backend, options", BACKENDS, ids=["ga", "compiled", "pinocchio", "mujoco"])
def test_no_internal_public_attributes(robot, backend, options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dyn = motordyn.load(robot, backend=backend, **options)
    public = {a for a in vars(dyn) if not a.startswith("_")}
    assert public <= FACTS, f"{robot} on {backend}: internal attributes shown as public: {sorted(public - FACTS)}"
    assert {"joint_names", "nq", "nv", "model"} <= public

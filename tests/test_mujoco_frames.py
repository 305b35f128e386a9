"""The MuJoCo backend's frames and centre-of-mass terms, from MuJoCo's own functions, against the GA backend.

MuJoCo keeps every URDF link a body (``fusestatic="false"``): the same frame names; its
``mj_jacBody``, ``mj_objectVelocity``, ``mj_objectAcceleration``, ``mj_jacDot``, ``subtree_com``,
``mj_subtreeVel`` and ``mj_jacSubtreeCom`` agree with the GA backend to 1e-9 on a fixed base, a
mimic robot (panda) and a floating base (solo12, with motordyn's body-frame ``v``).  MuJoCo has
no rate of the centroidal map: not provided.
"""

import warnings

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import motordyn  # noqa: E402
from motordyn.dynamics.contract.base import NotProvidedError  # noqa: E402
from motordyn.dynamics.backends.mujoco import MujocoDynamics  # noqa: E402

RTOL = 1e-9
REFERENCES = ("world", "local", "local_world_aligned")


def _pair(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return motordyn.load(name, fast=False), motordyn.load(name, "mujoco")


def _close(x, ref, what):
    err = np.abs(x - ref).max()
    assert err <= RTOL * max(1.0, np.abs(ref).max()), f"{what}: {err:.3g}"


@pytest.mark.parametrize("name", ["planar_2dof", "ur5", "panda", "solo12"])
def test_frames_and_centroidal_terms_agree_with_ga(name):
    ga, mj = _pair(name)
    assert mj.frame_names == ga.frame_names and mj.provides("frames") and mj.provides("centroidal")
    rng = np.random.default_rng(12)
    q = ga.random_configuration(seed=12, size=3)
    v, a = rng.standard_normal((2, 3, ga.nv))
    _close(mj.frame_placements(q), ga.frame_placements(q), f"{name} placements")
    n = len(ga.frame_names)
    for k in sorted({0, ga.n_bodies - 1, n // 2, n - 1}):
        for ref in REFERENCES:
            for term, f in (("J", lambda d: d.frame_jacobian(q, k, ref)),
                            ("v", lambda d: d.frame_velocity(q, v, k, ref)),
                            ("a", lambda d: d.frame_acceleration(q, v, a, k, ref)),
                            ("a classical", lambda d: d.frame_acceleration(q, v, a, k, ref, classical=True)),
                            ("J dot", lambda d: d.frame_jacobian_time_derivative(q, v, k, ref))):
                _close(f(mj), f(ga), f"{name} {ga.frame_names[k]} {term} {ref}")
        _close(mj.frame_placement(q[0], k), ga.frame_placement(q[0], k), f"{name} one placement")
    assert abs(mj.total_mass - ga.total_mass) <= RTOL * ga.total_mass
    for term, f in (("c", lambda d: d.center_of_mass(q)), ("ċ", lambda d: d.com_velocity(q, v)),
                    ("J_c", lambda d: d.com_jacobian(q)), ("Ag", lambda d: d.centroidal_momentum_matrix(q)),
                    ("hg", lambda d: d.centroidal_momentum(q, v)), ("hg one", lambda d: d.centroidal_momentum(q[1], v[1]))):
        _close(f(mj), f(ga), f"{name} {term}")


def test_the_centroidal_rate_is_not_provided():
    _, mj = _pair("ur5")
    assert not mj.provides("centroidal_rate")
    with pytest.raises(NotProvidedError, match="'mujoco' does not provide the centroidal map's time derivative"):
        mj.centroidal_map_time_derivative(mj.neutral(), np.zeros(mj.nv))


def test_default_frames_are_mujocos_bodies():
    """Without motordyn's reading: the joints' bodies first, then every other body but the world."""
    ga, mj = _pair("ur5")
    alone = MujocoDynamics(mj.model, mj.joint_names)
    assert alone.frame_names[:ga.n_bodies] == ga.frame_names[:ga.n_bodies]
    assert set(alone.frame_names) == set(ga.frame_names) - {"world"}
    with pytest.raises(ValueError, match=r"frame_names: not bodies of MuJoCo's model: \['tool9'\]"):
        MujocoDynamics(mj.model, mj.joint_names, frame_names=("tool0", "tool9"))

"""Contact and impulse dynamics: the identities that need no Pinocchio, batching, and every refusal.

For the contact solution ``(q̈, λ)`` of ``dyn.contact_dynamics``: ``M q̈ + h = τ + Jᵀ λ`` (from
``mass_matrix``, ``bias`` and ``frame_jacobian``), and the held frames' accelerations at ``q̈``,
from ``frame_acceleration`` (a separate recursion, classical for a 3d contact and spatial for a
6d one), are zero (or the given ``constraint_acceleration``).  For an impulse ``(v⁺, Λ)``:
``M (v⁺ - v) = Jᵀ Λ`` and the frames' velocities after are ``-e`` times those before.  On the
GA backend (numpy reference) and the Pinocchio backend (whose contact solve is Pinocchio's own,
checked here against its own ``M`` and frame terms), on solo12, go1, talos and ur5.
"""

import warnings

import numpy as np
import pytest

import motordyn
from motordyn import Contact, RedundantContactsError
from motordyn.dynamics import NotProvidedError

RTOL = 1e-9
#: the contacts each robot stands on (quadrupeds on four feet, talos on its soles, ur5's tool held)
CASES = {"solo12": [Contact(f, "3d") for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")],
         "go1": [Contact(f, "3d") for f in ("FL_foot", "FR_foot", "RL_foot", "RR_foot")],
         "talos": [Contact("left_sole_link", "6d"), Contact("right_sole_link", "6d")],
         "ur5": [Contact("tool0", "6d")]}
STATES = 3
_CACHE = {}


def _load(name, backend="ga"):
    if (name, backend) not in _CACHE:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[name, backend] = motordyn.load(name, backend, **({"fast": False} if backend == "ga" else {}))
    return _CACHE[name, backend]


def _state(dyn, seed=26, size=STATES):
    rng = np.random.default_rng(seed)
    q = dyn.random_configuration(seed=seed, size=size)
    v, tau = rng.standard_normal((2, size, dyn.nv))
    return q, v, tau, rng


def _stack(dyn, q, contacts, term, *args):
    """The contacts' rows of a frame term, stacked: ``term(q, *args, frame)[..., :size]``."""
    return np.concatenate([term(q, *args, c.frame)[:, :c.size] for c in contacts], axis=1)


def _accelerations(dyn, q, v, a, contacts):
    """The held frames' accelerations at ``a``: classical (3d) or spatial (6d), local-world-aligned."""
    return np.concatenate([dyn.frame_acceleration(q, v, a, c.frame, classical=c.kind == "3d")[:, :c.size]
                           for c in contacts], axis=1)


def _rel(x, ref, scale=None):
    return np.abs(x - ref).max() / max(1.0, np.abs(ref).max() if scale is None else scale)


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("name", CASES)
def test_contact_solution_satisfies_both_equations(name, backend):
    dyn, contacts = _load(name, backend), CASES[name]
    q, v, tau, _ = _state(dyn)
    a, lam = dyn.contact_dynamics(q, v, tau, contacts)
    assert a.shape == (STATES, dyn.nv) and lam.shape == (STATES, sum(c.size for c in contacts))
    M, h, J = dyn.mass_matrix(q), dyn.bias(q, v), _stack(dyn, q, contacts, dyn.frame_jacobian)
    lhs = np.einsum("bij,bj->bi", M, a) + h
    rhs = tau + np.einsum("bmi,bm->bi", J, lam)
    assert _rel(lhs, rhs, np.abs(lhs).max() + np.abs(h).max()) <= RTOL, "M q̈ + h = τ + Jᵀλ"
    drift = _accelerations(dyn, q, v, np.zeros_like(v), contacts)           # γ
    assert _rel(_accelerations(dyn, q, v, a, contacts), 0 * drift, np.abs(drift).max()) <= RTOL, "J q̈ + γ = 0"
    # with the local-world-aligned rate J̇ (classical): J q̈ + J̇ v = 0 on a 3d contact's rows,
    # [ω × ṗ; 0] on a 6d contact's (its constraint is on the spatial acceleration)
    Jd = _stack(dyn, q, contacts, dyn.frame_jacobian_time_derivative, v)
    vel = [dyn.frame_velocity(q, v, c.frame) for c in contacts]
    want = np.concatenate([np.zeros((STATES, 3)) if c.kind == "3d" else
                           np.concatenate([np.cross(w[:, 3:], w[:, :3]), 0 * w[:, 3:]], 1)
                           for c, w in zip(contacts, vel)], axis=1)
    got = np.einsum("bmi,bi->bm", J, a) + np.einsum("bmi,bi->bm", Jd, v)
    assert _rel(got, want, np.abs(drift).max()) <= RTOL, "J q̈ + J̇ v = 0 (3d), [ω × ṗ; 0] (6d)"
    assert np.abs(lam).max() > 1e-3                                          # a real force, not zero


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("name", ["solo12", "ur5"])
def test_constraint_acceleration_is_met(name, backend):
    dyn, contacts = _load(name, backend), CASES[name]
    q, v, tau, rng = _state(dyn, seed=7)
    b = rng.standard_normal((STATES, sum(c.size for c in contacts)))
    a, lam = dyn.contact_dynamics(q, v, tau, contacts, constraint_acceleration=b)
    assert _rel(_accelerations(dyn, q, v, a, contacts), b) <= RTOL
    J = _stack(dyn, q, contacts, dyn.frame_jacobian)
    res = np.einsum("bij,bj->bi", dyn.mass_matrix(q), a) + dyn.bias(q, v) - tau - np.einsum("bmi,bm->bi", J, lam)
    assert _rel(res, 0 * tau, np.abs(tau).max() + np.abs(lam).max()) <= RTOL
    one = dyn.contact_dynamics(q[0], v[0], tau[0], contacts, constraint_acceleration=b[0])
    assert _rel(one[0], a[0]) <= RTOL and _rel(one[1], lam[0]) <= RTOL


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("restitution", [0.0, 0.6])
def test_impulse_stops_or_reverses_the_contacts(name, backend, restitution):
    dyn, contacts = _load(name, backend), CASES[name]
    q, v, _, _ = _state(dyn, seed=11)
    vp, imp = dyn.impulse_dynamics(q, v, contacts, restitution=restitution)
    J = _stack(dyn, q, contacts, dyn.frame_jacobian)
    momentum = np.einsum("bij,bj->bi", dyn.mass_matrix(q), vp - v)
    assert _rel(momentum, np.einsum("bmi,bm->bi", J, imp)) <= RTOL, "M (v⁺ - v) = Jᵀ Λ"
    before = _stack(dyn, q, contacts, dyn.frame_velocity, v)
    after = _stack(dyn, q, contacts, dyn.frame_velocity, vp)
    assert _rel(after, -restitution * before, np.abs(before).max()) <= RTOL, "J v⁺ = -e J v"


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_batch_equals_loop_and_one_state_gives_one_state(backend):
    dyn, contacts = _load("solo12", backend), CASES["solo12"]
    q, v, tau, _ = _state(dyn, seed=3, size=4)
    a, lam = dyn.contact_dynamics(q, v, tau, contacts)
    for k in range(4):
        ak, lk = dyn.contact_dynamics(q[k], v[k], tau[k], contacts)
        assert ak.shape == (dyn.nv,) and lk.shape == (12,)
        assert _rel(ak, a[k]) <= RTOL and _rel(lk, lam[k]) <= RTOL
    ab, lb = dyn.contact_dynamics(q[0], v, tau, contacts)                  # one q against a batch
    assert ab.shape == (4, dyn.nv) and _rel(ab[0], a[0]) <= RTOL
    az, lz = dyn.contact_dynamics(q, v, tau, contacts, constraint_acceleration=np.zeros(12))   # one b, broadcast
    assert _rel(az, a) <= RTOL and _rel(lz, lam) <= RTOL
    vp, imp = dyn.impulse_dynamics(q, v, contacts)
    one = dyn.impulse_dynamics(q[2], v[2], contacts)
    assert _rel(one[0], vp[2]) <= RTOL and _rel(one[1], imp[2]) <= RTOL
    empty = dyn.contact_dynamics(q[:0], v[:0], tau[:0], contacts)
    assert empty[0].shape == (0, dyn.nv) and empty[1].shape == (0, 12)


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_no_contact_is_forward_dynamics(backend):
    dyn = _load("ur5", backend)
    q, v, tau, _ = _state(dyn)
    a, lam = dyn.contact_dynamics(q, v, tau, [])
    assert lam.shape == (STATES, 0) and _rel(a, dyn.forward_dynamics(q, v, tau)) <= RTOL
    vp, imp = dyn.impulse_dynamics(q[0], v[0], ())
    assert imp.shape == (0,) and np.array_equal(vp, v[0])


def test_a_single_contact_and_a_frame_index_are_accepted():
    dyn = _load("ur5")
    q, v, tau, _ = _state(dyn)
    a1, l1 = dyn.contact_dynamics(q, v, tau, Contact("tool0", "6d"))
    a2, l2 = dyn.contact_dynamics(q, v, tau, [Contact(dyn.frame_index("tool0"), "6d")])
    assert np.array_equal(a1, a2) and np.array_equal(l1, l2)


def test_mimic_robot_on_pinocchio_uses_the_reduced_system():
    """panda's second finger follows the first: Pinocchio's model has it independent, so the
    backend solves the reduced system from Pinocchio's terms; both backends agree."""
    ga, pn = _load("panda"), _load("panda", "pinocchio")
    contacts = [Contact("panda_hand_tcp", "6d")]
    q, v, tau, _ = _state(ga)
    (a1, l1), (a2, l2) = ga.contact_dynamics(q, v, tau, contacts), pn.contact_dynamics(q, v, tau, contacts)
    assert _rel(a1, a2) <= 1e-8 and _rel(l1, l2) <= 1e-8
    assert _rel(_accelerations(pn, q, v, a2, contacts), 0 * l2, 1.0) <= 1e-8


# ------------------------------------------------------------------------------ refusals
@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("contacts, named", [
    ([Contact("FL_FOOT", "3d"), Contact("FL_FOOT", "3d")], ["FL_FOOT"]),           # the same point twice
    ([Contact("FL_FOOT", "3d"), Contact("FL_LOWER_LEG", "6d")], ["FL_FOOT", "FL_LOWER_LEG"]),   # one body
    ([Contact("HR_FOOT", "3d"), Contact("base_link", "6d"), Contact("FL_FOOT", "6d")], ["base_link", "FL_FOOT"]),
])
def test_redundant_contacts_are_refused_by_name(backend, contacts, named):
    dyn = _load("solo12", backend)
    q, v, tau, _ = _state(dyn)
    for call in (lambda: dyn.contact_dynamics(q, v, tau, contacts), lambda: dyn.impulse_dynamics(q, v, contacts)):
        with pytest.raises(RedundantContactsError, match="redundant contacts") as err:
            call()
        assert isinstance(err.value, ValueError)
        assert sorted({c.frame for c in err.value.contacts}) == sorted(named)
        assert "HR_FOOT" not in str(err.value).split("constrain")[0]                # an innocent one is not named


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_a_frame_fixed_to_the_world_is_refused(backend):
    dyn = _load("ur5", backend)
    q, v, tau, _ = _state(dyn)
    with pytest.raises(RedundantContactsError, match="'world' \\(3d\\)"):
        dyn.contact_dynamics(q, v, tau, [Contact("world", "3d")])


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_a_singular_state_of_a_batch_is_named(backend):
    """ur5 at a wrist singularity (wrist_2 = 0): the tool's 6d contact has a rank-5 Jacobian."""
    dyn = _load("ur5", backend)
    q, v, tau, _ = _state(dyn, size=4)
    q[2, 4] = 0.0
    with pytest.raises(RedundantContactsError, match="batch index 2; 1 of 4 states refused") as err:
        dyn.contact_dynamics(q, v, tau, [Contact("tool0", "6d")])
    assert err.value.bad.tolist() == [False, False, True, False]
    a, lam = dyn.contact_dynamics(q[[0, 1, 3]], v[[0, 1, 3]], tau[[0, 1, 3]], [Contact("tool0", "6d")])
    assert np.isfinite(a).all() and np.isfinite(lam).all()


def test_arguments_are_checked_by_name():
    dyn = _load("solo12")
    q, v, tau, _ = _state(dyn)
    with pytest.raises(ValueError, match="kind: expected one of \\('3d', '6d'\\), got '2d'"):
        Contact("FL_FOOT", "2d")
    with pytest.raises(TypeError, match="frame: expected a frame name"):
        Contact(1.5, "3d")
    with pytest.raises(ValueError, match="contacts\\[1\\]: .*no frame named 'FL_FOT'; nearest: 'FL_FOOT'"):
        dyn.contact_dynamics(q, v, tau, [Contact("HR_FOOT", "3d"), Contact("FL_FOT", "3d")])
    with pytest.raises(ValueError, match="contacts\\[0\\]: .*index 99 out of range"):
        dyn.contact_dynamics(q, v, tau, [Contact(99, "3d")])
    with pytest.raises(TypeError, match="contacts\\[0\\]: expected a motordyn.Contact"):
        dyn.contact_dynamics(q, v, tau, [("FL_FOOT", "3d")])
    with pytest.raises(TypeError, match="contacts: expected a sequence"):
        dyn.contact_dynamics(q, v, tau, "FL_FOOT")
    with pytest.raises(ValueError, match="tau: expected shape \\(18,\\) or \\(B, 18\\)"):
        dyn.contact_dynamics(q, v, tau[:, :12], [Contact("FL_FOOT", "3d")])
    with pytest.raises(ValueError, match="constraint_acceleration: expected shape \\(3,\\) or \\(B, 3\\)"):
        dyn.contact_dynamics(q, v, tau, [Contact("FL_FOOT", "3d")], constraint_acceleration=np.zeros(6))
    with pytest.raises(ValueError, match="constraint_acceleration: batch size 2 does not match 3"):
        dyn.contact_dynamics(q, v, tau, [Contact("FL_FOOT", "3d")], constraint_acceleration=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="constraint_acceleration: contains NaN"):
        dyn.contact_dynamics(q, v, tau, [Contact("FL_FOOT", "3d")], constraint_acceleration=[0, np.nan, 0])
    for e in (-0.1, 1.5, "0", np.nan):
        with pytest.raises(ValueError, match="restitution: expected a number in \\[0, 1\\]"):
            dyn.impulse_dynamics(q, v, [Contact("FL_FOOT", "3d")], restitution=e)


def test_mujoco_does_not_provide_contacts():
    pytest.importorskip("mujoco")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mj = motordyn.load("ur5", "mujoco")
    assert not mj.provides("contacts") and mj.provides("frames")
    q, v, tau, _ = _state(mj)
    for call in (lambda: mj.contact_dynamics(q, v, tau, [Contact("tool0", "6d")]),
                 lambda: mj.impulse_dynamics(q, v, [Contact("tool0", "6d")])):
        with pytest.raises(NotProvidedError, match="capability 'contacts' not declared"):
            call()


def test_compiled_backend_agrees_with_the_reference():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = motordyn.load("go1")
    ref, contacts = _load("go1"), CASES["go1"]
    q, v, tau, _ = _state(ref)
    (a1, l1), (a2, l2) = fast.contact_dynamics(q, v, tau, contacts), ref.contact_dynamics(q, v, tau, contacts)
    assert _rel(a1, a2) <= RTOL and _rel(l1, l2) <= RTOL

"""Interface behaviour: batches, identities between terms, and the article's closed forms."""

import numpy as np
import pytest

import motordyn

BACKENDS = ["ga", "pinocchio"]
G0 = 9.81
M1 = M2 = 0.25
L1 = L2 = 1.2


@pytest.fixture(scope="module", params=BACKENDS)
def panda(request):
    with pytest.warns(UserWarning, match="panda_finger_joint2"):
        return motordyn.load("panda", request.param, mimic="independent")


def _methods(dyn, q, v, a):
    p = dyn.momenta(q, v)
    return {
        "inverse_dynamics": dyn.inverse_dynamics(q, v, a), "mass_matrix": dyn.mass_matrix(q),
        "coriolis_matrix": dyn.coriolis_matrix(q, v), "gravity": dyn.gravity(q),
        "bias": dyn.bias(q, v), "forward_dynamics": dyn.forward_dynamics(q, v, a),
        "momenta": p, "velocities": dyn.velocities(q, p), "body_twists": dyn.body_twists(q, v),
        "body_momenta": dyn.body_momenta(q, v), "body_placements": dyn.body_placements(q),
        "frame_placements": dyn.frame_placements(q),
        "kinetic_energy": dyn.kinetic_energy(q, v), "potential_energy": dyn.potential_energy(q),
        "hamiltonian": dyn.hamiltonian(q, p), "dH_dq": dyn.hamiltonian_gradient(q, p)[0],
        "dH_dp": dyn.hamiltonian_gradient(q, p)[1], "momentum_rate": dyn.momentum_rate(q, p, a),
        "local_hamiltonians": dyn.local_hamiltonians(q, v),
        "telescoping_hamiltonians": dyn.telescoping_hamiltonians(q, v),
    }


def test_batch_equals_loop(panda):
    rng = np.random.default_rng(7)
    q, v, a = rng.uniform(-2, 2, (3, 5, panda.n))
    batch = _methods(panda, q, v, a)
    singles = [_methods(panda, *x) for x in zip(q, v, a)]
    n, nb = panda.n, panda.n_bodies
    shapes = {"mass_matrix": (n, n), "coriolis_matrix": (n, n), "body_twists": (nb, 6),
              "body_momenta": (nb, 6), "body_placements": (nb, 4, 4),
              "frame_placements": (len(panda.frame_names), 4, 4), "kinetic_energy": (),
              "potential_energy": (), "hamiltonian": ()}
    for name, x in batch.items():
        assert x.shape == (5,) + shapes.get(name, (n,)), name
        loop = np.array([s[name] for s in singles])
        np.testing.assert_allclose(x, loop, rtol=1e-12, atol=1e-12 * max(1, np.abs(loop).max()),
                                   err_msg=name)


def test_single_state_broadcasts_against_batch(panda):
    rng = np.random.default_rng(8)
    q = rng.uniform(-2, 2, panda.n)
    v = rng.normal(size=(4, panda.n))
    np.testing.assert_allclose(panda.momenta(q, v), panda.momenta(np.tile(q, (4, 1)), v), rtol=1e-13)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("source", ["planar_2dof", "spherical_4dof_regularized", "ur5"])
def test_identities(source, backend):
    """Ṁ = C + Cᵀ (finite differences), p = M v, T = ½ vᵀ M v, forward ∘ inverse = id."""
    dyn = motordyn.load(source, backend)
    rng = np.random.default_rng(9)
    q, v, a = rng.uniform(-2, 2, (3, 6, dyn.n))
    M, C = dyn.mass_matrix(q), dyn.coriolis_matrix(q, v)
    h = 1e-6
    Mdot = (dyn.mass_matrix(q + h * v) - dyn.mass_matrix(q - h * v)) / (2 * h)
    np.testing.assert_allclose(C + np.swapaxes(C, 1, 2), Mdot, atol=1e-7 * np.abs(M).max())
    np.testing.assert_allclose(dyn.momenta(q, v), np.einsum("bij,bj->bi", M, v), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.kinetic_energy(q, v), 0.5 * np.einsum("bi,bij,bj->b", v, M, v),
                               rtol=1e-12)
    tau = dyn.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(dyn.forward_dynamics(q, v, tau), a, rtol=1e-9, atol=1e-9)
    dHdq = dyn.hamiltonian_gradient(q, dyn.momenta(q, v))[0]
    p = dyn.momenta(q, v)
    fd = np.array([(dyn.hamiltonian(q + h * e, p) - dyn.hamiltonian(q - h * e, p)) / (2 * h)
                   for e in np.eye(dyn.n)]).T
    np.testing.assert_allclose(dHdq, fd, atol=1e-6 * max(1, np.abs(fd).max()))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("frozen", ["outer", "inner"])
def test_telescoping_sums_and_normalisation(backend, frozen):
    dyn = motordyn.load("spherical_4dof_regularized", backend)
    rng = np.random.default_rng(10)
    q, v = rng.uniform(-2, 2, (2, 6, 4))
    Hk = dyn.telescoping_hamiltonians(q, v, frozen=frozen)
    H0 = dyn.hamiltonian(np.zeros(4), np.zeros(4))
    np.testing.assert_allclose(Hk.sum(-1), dyn.hamiltonian(q, dyn.momenta(q, v)) - H0, rtol=1e-12)
    np.testing.assert_allclose(dyn.telescoping_hamiltonians(np.zeros(4), np.zeros(4), frozen=frozen),
                               0, atol=1e-15)
    np.testing.assert_allclose(dyn.local_hamiltonians(q, v).sum(-1),
                               dyn.hamiltonian(q, dyn.momenta(q, v)), rtol=1e-12)  # Eq. 70


# ------------------------------------------------------------------ the article's closed forms
def _planar(q, v):
    """Absolute angles of Eq. 75 from the URDF's relative ones: θ = J q, J = [[1, 0], [1, 1]]."""
    J = np.array([[1.0, 0.0], [1.0, 1.0]])
    return q @ J.T, v @ J.T, J


@pytest.mark.parametrize("backend", BACKENDS)
def test_eq75_mass_gravity_coriolis(backend):
    """Eq. 75 in absolute angles, mapped to joint angles: M = Jᵀ M_θ J, g = Jᵀ G_θ, c = Jᵀ c_θ."""
    dyn = motordyn.load("planar_2dof", backend)
    rng = np.random.default_rng(11)
    q, v = rng.uniform(-np.pi, np.pi, (2, 8, 2))
    th, thd, J = _planar(q, v)
    c12, s12 = np.cos(th[:, 0] - th[:, 1]), np.sin(th[:, 0] - th[:, 1])
    Mth = np.stack([np.stack([np.full_like(c12, (M1 + M2) * L1**2), M2 * L1 * L2 * c12], -1),
                    np.stack([M2 * L1 * L2 * c12, np.full_like(c12, M2 * L2**2)], -1)], -2)
    Gth = np.stack([(M1 + M2) * G0 * L1 * np.sin(th[:, 0]), M2 * G0 * L2 * np.sin(th[:, 1])], -1)
    cth = np.stack([M2 * L1 * L2 * thd[:, 1] ** 2 * s12, -M2 * L1 * L2 * thd[:, 0] ** 2 * s12], -1)
    np.testing.assert_allclose(dyn.mass_matrix(q), J.T @ Mth @ J, rtol=1e-12)
    np.testing.assert_allclose(dyn.gravity(q), Gth @ J, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.bias(q, v) - dyn.gravity(q), cth @ J, rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_eqs76_79_two_dof_hamiltonians(backend):
    """Eqs. 78 + 79 (absolute angles) sum to H - H(0); the 'inner' telescoping split gives
    Eq. 78 with the joint angle q2 in place of the absolute θ2 (docs/dynamics.md)."""
    dyn = motordyn.load("planar_2dof", backend)
    rng = np.random.default_rng(12)
    q, v = rng.uniform(-np.pi, np.pi, (2, 8, 2))
    th, thd, _ = _planar(q, v)
    H78 = 0.5 * M2 * L2**2 * thd[:, 1] ** 2 + M2 * G0 * L2 * (1 - np.cos(th[:, 1]))
    H79 = (0.5 * (M1 + M2) * L1**2 * thd[:, 0] ** 2
           + M2 * L1 * L2 * thd[:, 0] * thd[:, 1] * np.cos(th[:, 0] - th[:, 1])
           + (M1 + M2) * G0 * L1 * (1 - np.cos(th[:, 0])))
    H = dyn.hamiltonian(q, dyn.momenta(q, v)) - dyn.hamiltonian(np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(H78 + H79, H, rtol=1e-12)
    Hk = dyn.telescoping_hamiltonians(q, v, frozen="inner")
    np.testing.assert_allclose(Hk[:, 1], 0.5 * M2 * L2**2 * v[:, 1] ** 2
                               + M2 * G0 * L2 * (1 - np.cos(q[:, 1])), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("backend", BACKENDS)
def test_eqs111_112_four_dof_hamiltonians(backend):
    """The outer spherical joint's 'inner' telescoping terms are Eqs. 111-112 (the article
    labels the outer link 1; here it is joints 3-4, in joint angles, with H_j(0) = 0).

    Differences of O(1) energies: absolute tolerance 1e-12, i.e. relative to max(1, |H|)."""
    dyn = motordyn.load("spherical_4dof_regularized", backend)
    r2 = 0.4 * M2 * 0.05**2                                       # sphere bob about its centre
    rng = np.random.default_rng(13)
    q, v = rng.uniform(-np.pi, np.pi, (2, 8, 4))
    Hk = dyn.telescoping_hamiltonians(q, v, frozen="inner")
    th, thd, phd = q[:, 3], v[:, 3], v[:, 2]
    np.testing.assert_allclose(Hk[:, 3], 0.5 * (M2 * L2**2 + r2) * thd**2
                               + M2 * G0 * L2 * (1 - np.cos(th)), rtol=1e-12, atol=1e-12)  # Eq. 111
    np.testing.assert_allclose(Hk[:, 2], 0.5 * (M2 * L2**2 * np.sin(th) ** 2 + r2) * phd**2,
                               rtol=1e-12, atol=1e-12)                                      # Eq. 112

"""Numerical checks behind docs/paper-audit.md: verified equations and corrected errata.

The equations are those of the article "Newton–Euler modeling and Hamiltonians for robot
control in the geometric algebra" (``motordyn.ARTICLE``), numbered as printed.

Each test names the equation(s) it checks. Where the article is wrong, the test asserts
the corrected form and shows that the printed one fails.
"""

import numpy as np
import pytest

import motordyn
from motordyn import algebra as ga

G0, M1, M2, L1, L2 = 9.81, 0.25, 0.25, 1.2, 1.2


def rng(seed):
    return np.random.default_rng(seed)


# ------------------------------------------------------------------ Section 2-3: the algebra
def test_eq2_printed_rotor_turns_the_other_way():
    """Eq. 2: ``e^{θ/2 n} = cos(θ/2) + sin(θ/2) n`` holds (n² = -1) but, sandwiched, turns by -θ."""
    th, n = 0.7, np.array([0.0, 0.0, 1.0])
    R_printed = np.r_[np.cos(th / 2), np.sin(th / 2) * n, 0, 0, 0, 0]
    np.testing.assert_allclose(ga.exp(np.r_[th / 2 * n, 0, 0, 0]), R_printed, atol=1e-15)
    ex = ga.sandwich(R_printed, [1, 0, 0, 0, 0, 0])[:3]
    np.testing.assert_allclose(ex, [np.cos(th), -np.sin(th), 0], atol=1e-15)          # -θ
    np.testing.assert_allclose(ga.sandwich(ga.rotor(n, th), [1, 0, 0, 0, 0, 0])[:3],
                               [np.cos(th), np.sin(th), 0], atol=1e-15)               # rotor(): +θ


def test_eq3_printed_translator_moves_by_minus_t():
    """Eq. 3: ``T = 1 + ½ I t`` translates by -t; ``1 - ½ I t`` (translator()) by +t."""
    t = np.array([0.3, -1.2, 2.0])
    printed = np.r_[1.0, 0, 0, 0, 0.5 * t, 0.0]
    np.testing.assert_allclose(ga.translation(printed), -t, atol=1e-15)
    np.testing.assert_allclose(ga.translation(ga.translator(t)), t, atol=1e-15)


def test_eqs8_10_twist_sign_under_eq9():
    """Eq. 9 ``M(t) = e^{-s t/2} M(0)`` gives ``s = -2 Ṁ M̃``; Eqs. 8, 10 print ``+2 Ṁ M̃``."""
    r = rng(1)
    s, M0 = r.normal(size=6), ga.exp(r.normal(size=6))
    h = 1e-6
    Md = (ga.gp(ga.exp(-s * h / 2), M0) - ga.gp(ga.exp(s * h / 2), M0)) / (2 * h)
    np.testing.assert_allclose(ga.bivector_part(-2 * ga.gp(Md, ga.reverse(M0))), s, atol=1e-8)


def test_eq16_pairing_has_no_half():
    """Eq. 16: ``N(ṡ)·s = ṡᵀ N s`` (= d/dt ½ sᵀNs for constant N); the printed ½ is wrong."""
    r = rng(2)
    N = ga.inertia(1.3, r.normal(size=3), np.diag([0.2, 0.3, 0.4]))
    s, sd = r.normal(size=6), r.normal(size=6)
    h = 1e-6
    dEK = (0.5 * (s + h * sd) @ N @ (s + h * sd) - 0.5 * (s - h * sd) @ N @ (s - h * sd)) / (2 * h)
    assert ga.pair(N @ sd, s) == pytest.approx(dEK, rel=1e-8)
    assert abs(0.5 * sd @ N @ s - dEK) > 0.1 * abs(dEK)


def test_eqs18_19_bracket_sign():
    """Eqs. 18-19 (``e^{+st/2}``, ``½(s_i s_j - s_j s_i)``) give -Eq. 20; Eq. 9's sign gives Eq. 20."""
    r = rng(3)
    a, b = r.normal(size=(2, 6))
    h = 1e-6
    d_eq18 = (ga.sandwich(ga.exp(a * h / 2), b) - ga.sandwich(ga.exp(-a * h / 2), b)) / (2 * h)
    eq19 = 0.5 * ga.bivector_part(ga.gp(ga.embed(a), ga.embed(b)) - ga.gp(ga.embed(b), ga.embed(a)))
    np.testing.assert_allclose(d_eq18, eq19, atol=1e-8)
    np.testing.assert_allclose(eq19, -ga.bracket(a, b), atol=1e-14)                   # Eq. 20


def test_eq54_gravity_wrench_is_N_of_G():
    """Eqs. 52-54: ``N_j(G)`` with ``G = [0; g]`` is the weight ``[c × m g; m g]`` at the centre of mass."""
    r = rng(4)
    m, c = 0.7, r.normal(size=3)
    g = np.array([0.0, 0.0, -G0])
    NG = ga.inertia(m, c, np.diag([0.1, 0.2, 0.3])) @ np.r_[0, 0, 0, g]
    np.testing.assert_allclose(NG, np.r_[np.cross(c, m * g), m * g], atol=1e-14)


# ------------------------------------------------------------------ Section 7.1-7.2: 2-DOF closed forms
@pytest.fixture(scope="module")
def planar():
    return motordyn.load("planar_2dof", "ga")


def _planar_terms(dyn, q):
    """World lines ``L1, L2`` and inertia maps ``N1, N2`` of the arm at ``q`` (via the reference model)."""
    from motordyn.dynamics.ga.reference import GADynamics
    _, L, N, _ = GADynamics(dyn.model)._kinematics(q[None])
    return L[0], N[0]


def test_eq75_coriolis_matrix_is_christoffel(planar):
    """Eq. 75's ``C`` (absolute angles) is the Christoffel matrix: ``C_q = Jᵀ C_θ J`` element-wise."""
    r = rng(5)
    J = np.array([[1.0, 0.0], [1.0, 1.0]])
    for _ in range(5):
        q, v = r.uniform(-np.pi, np.pi, (2, 2))
        th, thd = J @ q, J @ v
        sn = np.sin(th[0] - th[1])
        C_th = M2 * L1 * L2 * np.array([[0, thd[1] * sn], [-thd[0] * sn, 0]])
        np.testing.assert_allclose(planar.coriolis_matrix(q, v), J.T @ C_th @ J, atol=1e-13)


def test_eqs92_97_99_two_dof_torques(planar):
    """Eqs. 92-97 and 99: the 2-DOF torques in lines ``L_i`` and inertias ``N_i`` equal RNEA."""
    r = rng(6)
    G = np.r_[0, 0, 0, 0, 0, -G0]
    for _ in range(5):
        q, v, a = r.uniform(-2, 2, (3, 2))
        (La, Lb), (Na, Nb) = _planar_terms(planar, q)
        br = ga.bracket(La, Lb)
        Ga, Gb = Na @ G, Nb @ G
        tau1 = (La @ Na @ La * a[0] + La @ Nb @ La * a[0] + La @ Nb @ Lb * a[1]
                + 2 * La @ Nb @ br * v[0] * v[1] + Lb @ Nb @ br * v[1] ** 2 - Ga @ La - Gb @ La)  # Eq. 96
        tau2 = La @ Nb @ Lb * a[0] + Lb @ Nb @ Lb * a[1] - La @ Nb @ br * v[0] ** 2 - Gb @ Lb  # Eq. 97
        np.testing.assert_allclose([tau1, tau2], planar.inverse_dynamics(q, v, a), atol=1e-12)
        B99 = [2 * La @ Nb @ br * v[0] * v[1] + Lb @ Nb @ br * v[1] ** 2, -La @ Nb @ br * v[0] ** 2]
        np.testing.assert_allclose(B99, planar.bias(q, v) - planar.gravity(q), atol=1e-12)  # Eq. 99
        s1, s2 = La * v[0], La * v[0] + Lb * v[1]                                             # Eq. 94-95
        eq92 = (La @ Na @ La * a[0] + s1 @ Na @ ga.bracket(La, s1) - Ga @ La
                + (La * a[0] + Lb * a[1] + br * v[0] * v[1]) @ Nb @ La + s2 @ Nb @ ga.bracket(La, s2)
                - Gb @ La)
        assert eq92 == pytest.approx(tau1, abs=1e-12)


def test_eq101_second_surface_has_a_typo(planar):
    """Eq. 101: ``S1 = p1 + θ1`` holds; ``S2``'s printed ``L1ᵀN1L2 θ̇1`` must be ``L1ᵀN2L2 θ̇1``."""
    r = rng(7)
    q, v = r.uniform(-2, 2, (2, 2))
    (La, Lb), (Na, Nb) = _planar_terms(planar, q)
    p = planar.momenta(q, v)
    S1 = La @ Na @ La * v[0] + La @ Nb @ La * v[0] + La @ Nb @ Lb * v[1]
    assert S1 == pytest.approx(p[0], abs=1e-12)
    assert La @ Nb @ Lb * v[0] + Lb @ Nb @ Lb * v[1] == pytest.approx(p[1], abs=1e-12)
    assert abs(La @ Na @ Lb * v[0] + Lb @ Nb @ Lb * v[1] - p[1]) > 1e-3


# ------------------------------------------------------------------ Section 7.3: 4-DOF energies
def _u(th, ph):
    return np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), -np.cos(th)])


def _double_spherical(x, xd):
    """Point-mass kinematics of Fig. 6 in the article's labels: link 2 inner, link 1 outer."""
    th1, ph1, th2, ph2 = x
    h = 1e-6
    r2 = lambda x: L2 * _u(x[2], x[3])                              # noqa: E731  inner mass (m2)
    r1 = lambda x: r2(x) + L1 * _u(x[0], x[1])                      # noqa: E731  outer mass (m1)
    v1 = (r1(x + h * xd) - r1(x - h * xd)) / (2 * h)
    v2 = (r2(x + h * xd) - r2(x - h * xd)) / (2 * h)
    T = 0.5 * M1 * v1 @ v1 + 0.5 * M2 * v2 @ v2
    V = M1 * G0 * r1(x)[2] + M2 * G0 * r2(x)[2]
    return T, V


def _eq103(x, xd, printed):
    th1, ph1, th2, ph2 = x
    dth1, dph1, dth2, dph2 = xd
    k = M1 * L1 * L2
    a = np.sin(ph1) * np.sin(ph2) if printed else np.sin(th1) * np.sin(th2)
    b = dph1 * dph2 if printed else dph1 * dth2
    return (0.5 * (M1 + M2) * L2**2 * (dth2**2 + np.sin(th2) ** 2 * dph2**2)
            + 0.5 * M1 * L1**2 * (dth1**2 + np.sin(th1) ** 2 * dph1**2)
            + k * dth1 * dth2 * np.sin(th1) * np.sin(th2)
            + k * np.cos(ph2 - ph1) * (np.cos(th1) * np.cos(th2) * dth1 * dth2 + a * dph1 * dph2)
            + k * np.sin(ph2 - ph1) * (np.cos(th2) * np.sin(th1) * b - np.sin(th2) * np.cos(th1) * dph2 * dth1))


def test_eqs103_104_double_spherical_energy():
    """Eq. 104 (V) holds; Eq. 103 (T) holds once ``sin φ1 sin φ2`` → ``sin θ1 sin θ2`` and the
    first ``φ̇1 φ̇2`` of the last term → ``φ̇1 θ̇2``."""
    r = rng(8)
    worst_printed = 0.0
    for _ in range(20):
        x, xd = r.uniform(-2, 2, (2, 4))
        T, V = _double_spherical(x, xd)
        V104 = -(M1 + M2) * G0 * L2 * np.cos(x[2]) - M1 * G0 * L1 * np.cos(x[0])
        assert V104 == pytest.approx(V, abs=1e-12)
        assert _eq103(x, xd, printed=False) == pytest.approx(T, rel=1e-8, abs=1e-10)
        worst_printed = max(worst_printed, abs(_eq103(x, xd, printed=True) - T))
    assert worst_printed > 0.1


def _article_state(dyn, q, v, h=1e-6):
    """The article's ``x = (θ1, φ1, θ2, φ2)`` and ``ẋ`` of motordyn's ``spherical_4dof`` at ``(q, v)``.

    From the plant's own mass positions (``body_placements``): link 2 (inner) is motordyn's
    link 1, link 1 (outer) the vector from it to motordyn's second mass.
    """
    def x(q):
        X = dyn.body_placements(q)
        inner = X[1][:3, :3] @ [0, 0, -L2] + X[1][:3, 3]
        outer = X[3][:3, :3] @ [0, 0, -L1] + X[3][:3, 3] - inner
        ang = lambda r, l: [np.arccos(-r[2] / l), np.arctan2(r[1], r[0])]   # noqa: E731
        return np.array(ang(outer, L1) + ang(inner, L2))
    return x(q), (x(q + h * v) - x(q - h * v)) / (2 * h)


def eq109(x, xd):
    """Eq. 109 with Eq. 103's two corrections and its last ``φ̇2 φ̇1`` read as ``φ̇2 θ̇1``."""
    th1, ph1, th2, ph2 = x
    dth1, dph1, dth2, dph2 = xd
    k = M1 * L1 * L2
    return (0.5 * (M1 + M2) * L2**2 * dth2**2 + k * dth1 * dth2 * np.sin(th1) * np.sin(th2)
            + k * np.cos(ph2 - ph1) * (np.cos(th1) * np.cos(th2) * dth1 * dth2
                                       + np.sin(th1) * np.sin(th2) * dph1 * dph2)
            + k * np.sin(ph2 - ph1) * (np.cos(th2) * np.sin(th1) * dph1 * dth2
                                       - np.sin(th2) * np.cos(th1) * dph2 * dth1)
            - (M1 + M2) * G0 * L2 * np.cos(th2))


def eq110(x, xd):
    return 0.5 * (M1 + M2) * L2**2 * np.sin(x[2]) ** 2 * xd[3] ** 2


def eq111(x, xd):
    return 0.5 * M1 * L1**2 * xd[0] ** 2 - M1 * G0 * L1 * np.cos(x[0])


def eq112(x, xd):
    return 0.5 * M1 * L1**2 * np.sin(x[0]) ** 2 * xd[1] ** 2


def check_eqs109_112(H109=eq109, H110=eq110, H111=eq111, H112=eq112, seed=9):
    """``H4 + H3 + H2 + H1`` (Eqs. 109-112) equals the plant's ``T + V`` at the same state."""
    dyn = motordyn.load("spherical_4dof", "ga")
    for q, v in zip(*rng(seed).uniform(0.3, 1.3, (2, 10, 4))):
        x, xd = _article_state(dyn, q, v)
        total = sum(H(x, xd) for H in (H109, H110, H111, H112))
        assert total == pytest.approx(dyn.kinetic_energy(q, v) + dyn.potential_energy(q), rel=1e-8, abs=1e-10)


def test_eqs109_112_sum_to_the_plants_hamiltonian():
    """Eqs. 109-112 (Eq. 109 corrected as Eq. 103) sum to motordyn's ``H``; a change fails."""
    check_eqs109_112()
    for mutation in (dict(H110=lambda x, xd: eq110(x, xd) + 123.0),
                     dict(H109=lambda x, xd: eq109(x, xd) + 0.5 * M1 * L1**2 * xd[0] ** 2),
                     dict(H112=lambda x, xd: 0.5 * M1 * L1**2 * np.sin(x[1]) ** 2 * xd[1] ** 2)):
        with pytest.raises(AssertionError):
            check_eqs109_112(**mutation)


# ------------------------------------------------------------------ Section 7.4: the ISMC design
def test_eq129_gains_are_critically_damped():
    """Eq. 129: ``K_p = ω², K_d = 2ω`` puts a double pole at ``-ω`` (corrected Eq. 128)."""
    w = 5.0
    A = np.array([[0.0, 1.0], [-w**2, -2 * w]])
    np.testing.assert_allclose(np.linalg.eigvals(A), [-w, -w], rtol=1e-6)


# Eqs. 122-136 are checked along a simulated run of the plant: tests/test_audit_control.py.


# ------------------------------------------------------------------ Section 8: the future work
def test_sec8_future_work_momentum_observer(planar):
    """§8's observers: the momentum observer on the article's PD run (Fig. 4, Eq. 90) rests on
    ``ṗ = τ − ∂H/∂q = τ + Cᵀq̇ − g`` (Eqs. 63, 88): no external torque, no residual; a step
    ``τ_ext`` from 1 s is recovered as the discrete lag ``(1 − (1 − K dt)^k) τ_ext``.  With Eq. 99's
    ``C q̇`` in place of ``Cᵀ q̇`` (the Coriolis torque, not the momentum's rate) it fails."""
    from motordyn.app import presets as experiments
    from motordyn.control import MomentumObserver, observer
    from motordyn.control.disturbances import Step

    exp = experiments.get("pd_2dof", backend="ga")
    K, dt, t0, ext = 40.0, 1e-3, 1.0, np.array([0.4, -0.3])
    tr = exp.run(t_final=1.5, disturbance=Step(ext, t0=t0), progress=False)
    assert tr.t[1] - tr.t[0] == pytest.approx(dt)

    def residual():
        return MomentumObserver(planar, K, dt).run(tr.q[:, 0], tr.v[:, 0], tr.tau[:, 0])

    k = np.round((tr.t - t0) / dt)
    expect = np.where(k[:, None] > 0, 1 - (1 - K * dt) ** np.maximum(k, 0)[:, None], 0.0) * ext
    scale = np.abs(tr.p).max() + np.abs(tr.tau).max()
    assert np.abs(residual() - expect).max() <= 1e-9 * scale
    with pytest.MonkeyPatch.context() as mp:                  # Eq. 99's C q̇ for Cᵀ q̇
        mp.setattr(observer, "_drift", lambda C, v, g: np.einsum("bij,bj->bi", C, v) - g)
        assert np.abs(residual() - expect).max() > 1e-3

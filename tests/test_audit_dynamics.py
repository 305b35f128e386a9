"""Audit rows of the algebra and the Hamiltonians (Eqs. 2-3, 8-10, 18-19, 57, 66-69, 86).

As in ``test_audit_control.py``: each check takes the formula under test as a callable and
raises ``AssertionError`` when it is wrong; ``test_mutation_fails`` reruns every check on a
mutated formula and requires it to fail.
"""

import numpy as np
import pytest

import motordyn
from motordyn import algebra as ga

from audit_support import LENGTH, MASS, close, planar_lines, rng

G0 = 9.81


@pytest.fixture(scope="module")
def robots():
    return {name: motordyn.load(name, "ga") for name in ("planar_2dof", "spherical_4dof")}


# ------------------------------------------------------------------ Eqs. 2-3, 8-10, 18-19: one convention
# ``sigma`` is the sign with which a 6-vector (angular-first) is read as a bivector: motordyn
# reads x as embed(x) (sigma = +1); the opposite reading (sigma = -1) is the article's if
# all of Eqs. 2, 3, 8, 10, 18, 19 hold under it.  Each formula returns (value, truth); the
# truths are physical: a +θ turn about z, a +t shift, and the motion of twist s, whose action
# on lines moves them at the rate ``[s, ·]`` of Eq. 20 (= ``pin.Motion.cross``, test_algebra).
_S, _X = rng(20).normal(size=(2, 6))
_M0 = ga.exp(rng(21).normal(size=6))
_H = 1e-6


def _rot(th):
    c, s = np.cos(th), np.sin(th)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return np.block([[R, np.zeros((3, 3))], [np.zeros((3, 3)), R]])


def _motion(t):
    """The motion of twist ``_S`` from ``_M0``: Eq. 9 in motordyn's reading (checked below)."""
    return ga.gp(ga.exp(-_S * t / 2), _M0)


def eq2(sig, th=0.7):
    R = ga.exp(sig * np.r_[th / 2 * np.array([0, 0, 1.0]), 0, 0, 0])      # cos + sin n
    return ga.sandwich(R, _X), _rot(th) @ _X


def eq3(sig, t=np.array([0.3, -1.2, 2.0])):
    T = np.r_[1.0, 0, 0, 0, sig * 0.5 * t, 0.0]                           # 1 + ½ I t
    a, m = _X[:3], _X[3:]
    return ga.sandwich(T, _X), np.r_[a, m + np.cross(t, a)]


def eq8(sig, t=0.4):
    Mdot = (_motion(t + _H) - _motion(t - _H)) / (2 * _H)
    return Mdot, 0.5 * sig * ga.gp(ga.embed(_S), _motion(t))              # Ṁ = ½ s M


def eq9(sig, t=0.4):
    M = lambda t: ga.gp(ga.exp(-sig * _S * t / 2), _M0)                    # noqa: E731
    rate = (ga.sandwich(M(t + _H), _X) - ga.sandwich(M(t - _H), _X)) / (2 * _H)
    return rate, ga.bracket(_S, ga.sandwich(M(t), _X))


def eq10(sig, t=0.4):
    Mdot = (_motion(t + _H) - _motion(t - _H)) / (2 * _H)
    return sig * ga.bivector_part(2 * ga.gp(Mdot, ga.reverse(_motion(t)))), _S   # s = 2 Ṁ M̃


def eq18(sig, t=0.4):
    """``s_j(t) = e^{½ s_i t} s_j e^{-½ s_i t}`` vs ``s_j`` carried by the motion of ``s_i``."""
    return ga.sandwich(ga.exp(sig * _S * t / 2), _X), ga.sandwich(ga.exp(-_S * t / 2), _X)


def eq19(sig):
    a, b = ga.embed(sig * _S), ga.embed(sig * _X)
    return sig * ga.bivector_part(0.5 * (ga.gp(a, b) - ga.gp(b, a))), ga.bracket(_S, _X)


def check_convention(formula, sig):
    value, truth = formula(sig)
    close(value, truth, 1e-8, f"{formula.__name__} read with sigma = {sig:+d}")


ARTICLE = {"2": eq2, "3": eq3, "8": eq8, "10": eq10, "18": eq18, "19": eq19}


@pytest.mark.parametrize("eq", ARTICLE)
def test_eqs2_3_8_10_18_19_hold_in_one_reading(eq):
    """All six hold with sigma = -1 and fail with motordyn's sigma = +1: one convention."""
    check_convention(ARTICLE[eq], -1)
    with pytest.raises(AssertionError):
        check_convention(ARTICLE[eq], +1)


def _holds(formula, sig):
    try:
        check_convention(formula, sig)
        return True
    except AssertionError:
        return False


def test_eq9_is_the_one_sign_slip():
    """Eq. 9 holds only in motordyn's reading, so Eqs. 8 and 9 never hold together."""
    assert [_holds(eq9, s) for s in (+1, -1)] == [True, False]
    assert not any(_holds(eq8, s) and _holds(eq9, s) for s in (+1, -1))


# ------------------------------------------------------------------ Eq. 57: p_i from the total L
def lagrangian_total(dyn, q, v):
    """``L = T - V`` for every joint."""
    return np.full(dyn.n, dyn.kinetic_energy(q, v) - dyn.potential_energy(q))


def lagrangian_local(dyn, q, v):
    """Body ``i``'s own ``L_i = T_i - V_i`` (from ``local_hamiltonians``: ``H_i = T_i + V_i``)."""
    return dyn.local_hamiltonians(q, v) - 2 * dyn.local_hamiltonians(q, np.zeros_like(v))


def lagrangian_telescoping(dyn, q, v):
    """``L_k = T_k - V_k`` of the Bang-Bang split (``frozen="inner"``)."""
    return dyn.telescoping_hamiltonians(q, v, "inner") - 2 * dyn.telescoping_hamiltonians(
        q, np.zeros_like(v), "inner")


def check_eq57(dyn, lagrangian, seed=22, h=1e-5):
    """``p_i = ∂L_i/∂q̇_i`` for every joint, ``p`` from ``dyn.momenta``."""
    for q, v in zip(*rng(seed).uniform(0.2, 1.5, (2, 4, dyn.n))):
        dL = [(lagrangian(dyn, q, v + h * e)[i] - lagrangian(dyn, q, v - h * e)[i]) / (2 * h)
              for i, e in enumerate(np.eye(dyn.n))]
        close(dL, dyn.momenta(q, v), 1e-8, f"Eq. 57 with {lagrangian.__name__}")


@pytest.mark.parametrize("name", ["planar_2dof", "spherical_4dof"])
def test_eq57_momentum_is_the_total_lagrangians(robots, name):
    check_eq57(robots[name], lagrangian_total)


# ------------------------------------------------------------------ Eqs. 66-69: the telescoping split
def _reduced(dyn, q, v, k):
    """``Σ_{j<=k} p_j q̇_j - L`` of the system of joints ``1..k``, the others at ``q = q̇ = 0``."""
    keep = np.arange(dyn.n) < k
    qm, vm = q * keep, v * keep
    return dyn.momenta(qm, vm) @ vm - dyn.kinetic_energy(qm, vm) + dyn.potential_energy(qm)


def h_reduced(dyn, q, v, k):
    """Eqs. 68-69 as printed, for any k: each bracket is a reduced system's Hamiltonian."""
    return _reduced(dyn, q, v, k) - _reduced(dyn, q, v, k - 1)


def h_same_lagrangian(dyn, q, v, k):
    """Eqs. 66-67 as printed: both brackets hold the full ``L``; the result is ``p_k q̇_k``."""
    p, L = dyn.momenta(q, v), dyn.kinetic_energy(q, v) - dyn.potential_energy(q)
    return (p[:k] @ v[:k] - L) - (p[:k - 1] @ v[:k - 1] - L)


def h69_full_momentum(dyn, q, v, k):
    """Eq. 69 with the full system's ``p_1`` (a mutation)."""
    keep = np.arange(dyn.n) < k
    qm, vm = q * keep, v * keep
    return dyn.momenta(q, v)[:k] @ vm[:k] - dyn.kinetic_energy(qm, vm) + dyn.potential_energy(qm)


def check_telescoping(dyn, formula, k, seed=23):
    """``formula``'s ``H_k`` (normalised to ``H_k(0) = 0``) equals ``telescoping(frozen="outer")``."""
    z = np.zeros(dyn.n)
    for q, v in zip(*rng(seed).uniform(0.2, 1.5, (2, 4, dyn.n))):
        ref = dyn.telescoping_hamiltonians(q, v, "outer")[k - 1]
        close(formula(dyn, q, v, k) - formula(dyn, z, z, k), ref, 1e-10, f"Eq. 66-69, H_{k}")


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_eqs68_69_reduced_brackets_give_the_outer_split(robots, k):
    check_telescoping(robots["spherical_4dof"], h_reduced, k)


@pytest.mark.parametrize("k", [3, 4])
def test_eqs66_67_as_printed_fail(robots, k):
    with pytest.raises(AssertionError):
        check_telescoping(robots["spherical_4dof"], h_same_lagrangian, k)


# ------------------------------------------------------------------ Eq. 86: H with N⁻¹ and the potential
def _bodies(dyn, q):
    """Point-mass maps ``N_j`` and centres ``c_j`` of the planar arm (Table I)."""
    L, N = planar_lines(dyn, q)
    c = np.array([x[:3, :3] @ [0, 0, -LENGTH] + x[:3, 3] for x in dyn.body_placements(q)])
    return N, c


def h86(inverse, with_mass):
    def H(dyn, q, v):
        N, c = _bodies(dyn, q)
        P = dyn.body_momenta(q, v)
        g = np.array([0, 0, -G0])
        kin = sum(0.5 * Pj @ inverse(Nj) @ Pj for Pj, Nj in zip(P, N))
        return kin - sum((MASS if with_mass else 1.0) * g @ cj for cj in c)
    H.__name__ = f"h86({inverse.__name__}, with_mass={with_mass})"
    return H


def check_eq86(dyn, H, seed=24):
    """``H(q, p)`` of the plant equals the formula; ``N_j`` rank 3 (point masses)."""
    for q, v in zip(*rng(seed).uniform(-2, 2, (2, 4, 2))):
        N, _ = _bodies(dyn, q)
        np.testing.assert_allclose(dyn.body_momenta(q, v), np.einsum("jab,jb->ja", N, dyn.body_twists(q, v)),
                                   atol=1e-12)
        assert all(np.linalg.matrix_rank(Nj) == 3 for Nj in N)
        try:
            value = H(dyn, q, v)
        except np.linalg.LinAlgError as exc:
            raise AssertionError(f"Eq. 86: {H.__name__} cannot be evaluated: {exc}") from exc
        close(value, dyn.hamiltonian(q, dyn.momenta(q, v)), 1e-9, f"Eq. 86 with {H.__name__}")


def test_eq86_needs_the_pseudo_inverse_and_the_mass(robots):
    check_eq86(robots["planar_2dof"], h86(np.linalg.pinv, True))


# ------------------------------------------------------------------ mutations: every check must fail
def _flip(formula):
    return lambda sig: formula(-sig)


MUTATIONS = {
    **{f"eq{eq}_sign": (lambda r, f=f: check_convention(_flip(f), -1)) for eq, f in ARTICLE.items()},
    "eq9_sign": lambda r: check_convention(_flip(eq9), +1),
    "eq57_local_L": lambda r: check_eq57(r["spherical_4dof"], lagrangian_local),
    "eq57_telescoping_L": lambda r: check_eq57(r["planar_2dof"], lagrangian_telescoping),
    "eq66_full_L": lambda r: check_telescoping(r["spherical_4dof"], h_same_lagrangian, 4),
    "eq67_full_L": lambda r: check_telescoping(r["spherical_4dof"], h_same_lagrangian, 3),
    "eq68_full_L": lambda r: check_telescoping(r["spherical_4dof"], h_same_lagrangian, 2),
    "eq69_full_p": lambda r: check_telescoping(r["spherical_4dof"], h69_full_momentum, 1),
    "eq86_no_mass": lambda r: check_eq86(r["planar_2dof"], h86(np.linalg.pinv, False)),
    "eq86_inverse": lambda r: check_eq86(r["planar_2dof"], h86(np.linalg.inv, True)),
}


@pytest.mark.parametrize("name", MUTATIONS)
def test_mutation_fails(robots, name):
    with pytest.raises(AssertionError):
        MUTATIONS[name](robots)

"""Property tests of :mod:`motordyn.algebra`: group laws, exp/log, matrices, Pinocchio.

The geometric product itself is checked against kingdon in ``test_algebra_oracle.py``.
Pinocchio is linear-first (``Motion(v, ω)``, ``Force(f, τ)``); we are angular-first.
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import motordyn.algebra as ga
from motordyn.algebra import (bivector_part, bracket, cobracket, embed, exp, from_matrix, gp,
                              inertia, inertia_inverse, log, norm, pair, reverse, rotation_matrix,
                              rotor, sandwich, to_matrix, translator)

ONE = np.eye(8)[0]
bivectors = arrays(np.float64, 6, elements=st.floats(-3, 3, allow_subnormal=False))
small_w = arrays(np.float64, 6, elements=st.floats(-0.9, 0.9, allow_subnormal=False))  # |ω|<π/2


def close(actual, expected, scale=None, tol=1e-12):
    """Assert ``|actual - expected| <= tol * scale`` (scale defaults to ``max(1, |expected|)``)."""
    scale = max(1.0, np.abs(expected).max()) if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=0, atol=tol * scale)


def close_pm(a, b, **kw):
    """Assert motors ``a == ±b`` (same rigid motion), sign chosen per motor."""
    sign = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    close(a, sign * b, **kw)


def motors(rng, n=64, ang=3.0, lin=3.0):
    """Random unit motors ``exp(B)``, ``B`` uniform with the given angular/linear sizes."""
    return exp(np.concatenate([rng.uniform(-ang, ang, (n, 3)), rng.uniform(-lin, lin, (n, 3))], -1))


SWAP = np.r_[3:6, 0:3]


def swap(x):
    """Angular-first ``[ω; v]`` <-> linear-first ``[v; ω]`` on the last axis."""
    return np.asarray(x)[..., SWAP]


def se3(m):
    """Pinocchio ``SE3`` of a motor."""
    H = to_matrix(m)
    return pin.SE3(H[:3, :3], H[:3, 3])


def skew(c):
    return np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])


def body(rng):
    """Random physically valid ``(m, c, Ic)`` (principal moments obey the triangle rule)."""
    p = rng.uniform(0.1, 1.0, 3)
    moments = np.array([p[1] + p[2], p[0] + p[2], p[0] + p[1]])
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    Ic = Q @ np.diag(moments) @ Q.T
    return rng.uniform(0.5, 5.0), rng.uniform(-1, 1, 3), 0.5 * (Ic + Ic.T)


# 1. Motor group laws ------------------------------------------------------------------------

@given(bivectors, bivectors, bivectors)
def test_group_laws(a, b, c):
    """Associativity, unit norm, identity, inverse = reverse, sandwich is a group action."""
    A, B, C = exp(a), exp(b), exp(c)
    close(gp(gp(A, B), C), gp(A, gp(B, C)), scale=10.0)
    close(np.array(norm(A)), [1.0, 0.0], scale=4.0)
    close(gp(A, ONE), A, tol=0)
    close(gp(ONE, A), A, tol=0)
    close(gp(A, reverse(A)), ONE, scale=4.0)
    close(gp(reverse(A), A), ONE, scale=4.0)
    close(sandwich(gp(A, B), c), sandwich(A, sandwich(B, c)), scale=100.0)


def test_motor_class_aliases():
    """``Motor`` operators are the module functions."""
    A, B = motors(np.random.default_rng(1), 2)
    x = np.arange(6.0)
    MA, MB = ga.Motor(A), ga.Motor(B)
    np.testing.assert_array_equal((MA * MB).v, gp(A, B))
    np.testing.assert_array_equal((~MA).v, reverse(A))
    np.testing.assert_array_equal(MA(x), sandwich(A, x))
    np.testing.assert_array_equal(MA.log(), log(A))
    np.testing.assert_array_equal(MA.matrix(), to_matrix(A))
    np.testing.assert_array_equal(ga.Motor.exp(x).v, exp(x))
    np.testing.assert_array_equal(ga.Motor.from_matrix(to_matrix(A)).v, from_matrix(to_matrix(A)))


# 2. exp / log ------------------------------------------------------------------------------

@given(bivectors)
def test_exp_log_round_trip(b):
    """``exp(log(M)) == ±M`` for any unit motor."""
    M = exp(b)
    close_pm(exp(log(M)), M, scale=4.0)


@given(small_w)
def test_log_exp_round_trip(b):
    """``log(exp(B)) == B`` for ``|ω| < π/2``."""
    close(log(exp(b)), b, scale=4.0)


@pytest.mark.parametrize("size", [0.0, 1e-300, 1e-12, 1e-8, 9e-5, 1.1e-4, 1e-3])
def test_log_exp_small_angle_and_translation(size):
    """Both sides of the small-angle switch (``|ω| = 1e-4``) and pure translations (``ω = 0``)."""
    rng = np.random.default_rng(2)
    w = rng.normal(size=(32, 3))
    b = np.concatenate([size * w / np.linalg.norm(w, axis=-1, keepdims=True),
                        rng.uniform(-3, 3, (32, 3))], -1)
    close(log(exp(b)), b, scale=4.0)


@given(arrays(np.float64, 6, elements=st.floats(-2, 2, allow_subnormal=False)))
def test_exp_equals_power_series(b):
    """``exp(B) == Σ B^k / k!`` with the geometric product (60 terms)."""
    term, total, scale = ONE.copy(), ONE.copy(), 1.0
    for k in range(1, 60):
        term = gp(term, embed(b)) / k
        total, scale = total + term, scale + np.abs(term).max()
    close(exp(b), total, scale=scale)


# 3. Homogeneous matrices --------------------------------------------------------------------

def test_composition_is_matrix_product():
    """``to_matrix`` is a homomorphism, ``from_matrix`` its inverse, ``R`` is in SO(3)."""
    rng = np.random.default_rng(3)
    A, B = motors(rng), motors(rng)
    close(to_matrix(gp(A, B)), to_matrix(A) @ to_matrix(B), scale=50.0)
    close_pm(from_matrix(to_matrix(A)), A, scale=4.0)
    R = rotation_matrix(A)
    close(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape))
    close(np.linalg.det(R), np.ones(len(R)))


@pytest.mark.parametrize("eps", [0.0, 1e-12, 1e-8, 1e-5, 1e-2])
def test_from_matrix_near_half_turn(eps):
    """``from_matrix`` is accurate for rotations by ``π - eps`` (trace ≈ -1)."""
    rng = np.random.default_rng(4)
    axis, t = rng.normal(size=(64, 3)), rng.uniform(-3, 3, (64, 3))
    M = gp(translator(t), rotor(axis, np.full(64, np.pi - eps)))
    H = to_matrix(M)
    close(np.trace(H[:, :3, :3], axis1=1, axis2=2), np.full(64, -1.0), tol=1.0, scale=eps**2 + 1e-14)
    close_pm(from_matrix(H), M, scale=4.0)
    close(to_matrix(from_matrix(H)), H, scale=4.0)


def test_rotor_right_handed_and_translator():
    """``rotor(n, θ)`` rotates by ``+θ`` about ``n`` (Rodrigues); ``translator(t)`` is ``[1, t]``."""
    rng = np.random.default_rng(5)
    for _ in range(32):
        n, th, x, t = rng.normal(size=3), rng.uniform(-4, 4), rng.normal(size=3), rng.normal(size=3)
        K = skew(n / np.linalg.norm(n))
        rod = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
        close(rotation_matrix(rotor(n, th)) @ x, rod @ x, scale=4.0)
        close(to_matrix(translator(t)), np.block([[np.eye(3), t[:, None]], [np.zeros((1, 3)), 1]]))
    close(rotation_matrix(rotor([0, 0, 1], np.pi / 2)) @ [1, 0, 0], [0, 1, 0])  # x -> y about z


# 4. Sandwich = product = Pinocchio's adjoint ------------------------------------------------

def test_sandwich_is_the_product():
    """The closed form equals ``M X M̃``, whose scalar and pseudoscalar parts vanish."""
    rng = np.random.default_rng(6)
    M, x = motors(rng), rng.uniform(-3, 3, (64, 6))
    close(gp(gp(M, embed(x)), reverse(M)), embed(sandwich(M, x)), scale=100.0)


def test_sandwich_on_twist_matches_pinocchio_motion_act():
    """``sandwich(M, [ω; v])`` equals ``SE3.act(Motion(v, ω))``."""
    rng = np.random.default_rng(7)
    for m, s in zip(motors(rng), rng.uniform(-3, 3, (64, 6))):
        ref = se3(m).act(pin.Motion(s[3:], s[:3]))
        close(sandwich(m, s), np.r_[ref.angular, ref.linear], scale=100.0)


def test_sandwich_on_wrench_matches_pinocchio_force_act():
    """``sandwich(M, [τ; f])`` should equal ``SE3.act(Force(f, τ))`` (wrench layout, Eq. 14).

    FAILS (source bug): the sandwich applies the twist adjoint to ``[τ; f]``, so the torque
    picks up no ``t × R f`` term; the wrench line is ``f + I τ`` (see next test).
    """
    rng = np.random.default_rng(8)
    for m, w in zip(motors(rng), rng.uniform(-3, 3, (64, 6))):
        ref = se3(m).act(pin.Force(w[3:], w[:3]))
        close(sandwich(m, w), np.r_[ref.angular, ref.linear], scale=100.0)


def test_wrench_as_line_f_plus_I_tau_matches_pinocchio_force_act():
    """Acting on the wrench written as a line ``f + I τ`` (``swap``) is Pinocchio's ``act``."""
    rng = np.random.default_rng(8)
    for m, w in zip(motors(rng), rng.uniform(-3, 3, (64, 6))):
        ref = se3(m).act(pin.Force(w[3:], w[:3]))
        close(swap(sandwich(m, swap(w))), np.r_[ref.angular, ref.linear], scale=100.0)


# 5. Bracket and co-bracket ------------------------------------------------------------------

@given(bivectors, bivectors, bivectors)
def test_bracket_algebra(a, b, c):
    """``[a, b] = ½(b a - a b)``, antisymmetric, Jacobi, and preserved by the sandwich."""
    close(0.5 * (gp(embed(b), embed(a)) - gp(embed(a), embed(b))), embed(bracket(a, b)), scale=10.0)
    close(bracket(b, a), -bracket(a, b), tol=0)
    jac = bracket(a, bracket(b, c)) + bracket(b, bracket(c, a)) + bracket(c, bracket(a, b))
    close(jac, np.zeros(6), scale=100.0)
    M = exp(c)
    close(sandwich(M, bracket(a, b)), bracket(sandwich(M, a), sandwich(M, b)), scale=1e3)


@given(bivectors, bivectors, bivectors)
def test_cobracket_duality(s, w, t):
    """``pair({s, w}, t) == -pair(w, [s, t])``."""
    close(pair(cobracket(s, w), t), -pair(w, bracket(s, t)), scale=100.0)


def test_bracket_and_cobracket_match_pinocchio_cross():
    """``bracket`` is ``Motion.cross(Motion)``, ``cobracket`` is ``Motion.cross(Force)``."""
    rng = np.random.default_rng(9)
    for a, b in rng.uniform(-3, 3, (64, 2, 6)):
        ref = pin.Motion(a[3:], a[:3]).cross(pin.Motion(b[3:], b[:3]))
        close(bracket(a, b), np.r_[ref.angular, ref.linear], scale=10.0)
        ref = pin.Motion(a[3:], a[:3]).cross(pin.Force(b[3:], b[:3]))
        close(cobracket(a, b), np.r_[ref.angular, ref.linear], scale=10.0)


def test_pairing_is_ad_invariant():
    """``pair(sandwich(M, w), sandwich(M, s)) == pair(w, s)`` as the brief states it.

    FAILS (same source bug as the wrench ``act``): with the wrench moved by the twist adjoint
    the pairing is not invariant; it is once the wrench is moved as the line ``f + I τ``.
    """
    rng = np.random.default_rng(10)
    M, w, s = motors(rng), rng.uniform(-3, 3, (64, 6)), rng.uniform(-3, 3, (64, 6))
    close(pair(swap(sandwich(M, swap(w))), sandwich(M, s)), pair(w, s), scale=100.0)  # holds
    close(pair(sandwich(M, w), sandwich(M, s)), pair(w, s), scale=100.0)


def test_bracket_is_derivative_of_sandwich():
    """``d/dt sandwich(exp(-t a / 2), b)|₀ == [a, b]`` (Eq. 9 / Eq. 19 sign convention)."""
    rng = np.random.default_rng(11)
    a, b, h = rng.uniform(-2, 2, (64, 6)), rng.uniform(-2, 2, (64, 6)), 1e-5
    fd = (sandwich(exp(-h / 2 * a), b) - sandwich(exp(h / 2 * a), b)) / (2 * h)
    close(fd, bracket(a, b), tol=1e-8)


# 6. Inertia map N (Eq. 11) ------------------------------------------------------------------

def test_inertia_matches_pinocchio_and_kinetic_energy():
    """``N`` is SPD, Pinocchio's ``Inertia.matrix()`` (swapped), ``N⁻¹ N = 1``, ½ sᵀNs by hand."""
    rng = np.random.default_rng(12)
    for _ in range(64):
        m, c, Ic = body(rng)
        N, s = inertia(m, c, Ic), rng.uniform(-3, 3, 6)
        close(N, N.T)
        assert np.linalg.eigvalsh(N).min() > 0
        close(N, pin.Inertia(m, c, Ic).matrix()[np.ix_(SWAP, SWAP)], scale=10.0)
        close(N[:3, :3], Ic - m * skew(c) @ skew(c), scale=10.0)
        close(inertia_inverse(N) @ N, np.eye(6), scale=np.linalg.cond(N))
        vc = s[3:] + np.cross(s[:3], c)  # velocity of the centre of mass
        close(0.5 * s @ N @ s, 0.5 * m * vc @ vc + 0.5 * s[:3] @ Ic @ s[:3], scale=100.0)


# 7. Eq. 22 erratum --------------------------------------------------------------------------

def test_eq22_as_printed_fails_gyroscopic_term():
    """Verdict: Eq. 22, ``{s_i, N s_j} = N([s_i, s_j])``, is FALSE; the duality is what holds.

    With ``s_i = s_j = s`` the right side is ``N([s, s]) = 0`` while the gyroscopic wrench
    ``{s, N s}`` is not.  What does hold is ``pair({s_i, N s_j}, t) = -pair(N s_j, [s_i, t])``
    (so ``{s, N s}`` does no work: ``pair({s, N s}, s) = 0``).
    """
    rng = np.random.default_rng(13)
    m, c, Ic = body(rng)
    N = inertia(m, c, Ic)
    si, sj, t = rng.uniform(-3, 3, (3, 6))
    assert np.abs(cobracket(si, N @ sj) - N @ bracket(si, sj)).max() > 1.0
    assert np.abs(cobracket(si, N @ si)).max() > 1.0
    assert not np.any(N @ bracket(si, si))
    close(pair(cobracket(si, N @ sj), t), -pair(N @ sj, bracket(si, t)), scale=1e3)
    close(pair(cobracket(si, N @ si), si), 0.0, scale=1e3)


# 8. Batch broadcasting (gp's own broadcasting is in test_algebra_oracle.py) -----------------

def test_every_function_broadcasts():
    """Each function on (4, 3, ...) batches equals the per-element loop."""
    rng = np.random.default_rng(14)
    M, x, y = motors(rng, 12).reshape(4, 3, 8), rng.normal(size=(4, 3, 6)), rng.normal(size=(4, 3, 6))
    bodies = [body(rng) for _ in range(12)]
    mass = np.array([b[0] for b in bodies]).reshape(4, 3)
    com = np.array([b[1] for b in bodies]).reshape(4, 3, 3)
    Ic = np.array([b[2] for b in bodies]).reshape(4, 3, 3, 3)
    N = inertia(mass, com, Ic)
    cases = {
        "reverse": (reverse, M), "norm": (lambda m: np.stack(norm(m), -1), M),
        "exp": (exp, x), "log": (log, M), "embed": (embed, x), "bivector_part": (bivector_part, M),
        "rotor": (rotor, x[..., :3], x[..., 3]), "translator": (translator, x[..., :3]),
        "rotation_matrix": (rotation_matrix, M), "translation": (ga.translation, M),
        "to_matrix": (to_matrix, M), "from_matrix": (from_matrix, to_matrix(M)),
        "sandwich": (sandwich, M, x), "bracket": (bracket, x, y), "cobracket": (cobracket, x, y),
        "pair": (pair, x, y), "inertia": (inertia, mass, com, Ic), "inertia_inverse": (inertia_inverse, N),
    }
    for name, (fn, *args) in cases.items():
        batch = fn(*args)
        loop = np.array([[fn(*(a[i, j] for a in args)) for j in range(3)] for i in range(4)])
        assert batch.shape == loop.shape, name
        close(batch, loop, scale=10.0, tol=1e-14)

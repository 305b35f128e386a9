"""Property tests of :mod:`motordyn.algebra`: group laws, exp/log, matrices, Pinocchio.

``gp`` itself is checked against kingdon in ``test_algebra_oracle.py``.  Pinocchio is
linear-first (``Motion(v, ω)``, ``Force(f, τ)``); motordyn is angular-first ``[ω; v]``.
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import motordyn.algebra as ga
from motordyn.algebra import (bracket, cobracket, embed, exp, from_matrix, gp, inertia,
                              inertia_inverse, log, norm, pair, reverse, rotation_matrix, rotor,
                              sandwich, to_matrix, translator)

ONE, SWAP = np.eye(8)[0], np.r_[3:6, 0:3]
bivectors = arrays(np.float64, 6, elements=st.floats(-3, 3, allow_subnormal=False))
small_w = arrays(np.float64, 6, elements=st.floats(-0.9, 0.9, allow_subnormal=False))  # |ω|<π/2


def close(actual, expected, scale=None, tol=1e-12):
    """Assert ``|actual - expected| <= tol * scale``; ``scale`` defaults to ``max(1, |expected|)``."""
    scale = max(1.0, np.abs(expected).max()) if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=0, atol=tol * scale)


def mag(*xs):
    """Size of a product of terms, ``Π max(1, |x|)``: the scale for results that may be ~0."""
    return float(np.prod([max(1.0, np.abs(x).max()) for x in xs]))


def close_pm(a, b, **kw):
    """Assert motors ``a == ±b`` (the same rigid motion), sign chosen per motor."""
    close(a, np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b), **kw)


def motors(rng, n=64):
    """Random unit motors ``exp(B)``, ``B`` uniform in ``[-3, 3]⁶``."""
    return exp(rng.uniform(-3, 3, (n, 6)))


def swap(x):
    """Angular-first ``[ω; v]`` <-> linear-first ``[v; ω]`` on the last axis."""
    return np.asarray(x)[..., SWAP]


def pin6(x):
    """Pinocchio ``Motion`` or ``Force`` → angular-first 6-vector."""
    return np.r_[x.angular, x.linear]


def se3(m):
    """Pinocchio ``SE3`` of a motor."""
    H = to_matrix(m)
    return pin.SE3(H[:3, :3], H[:3, 3])


def skew(c):
    return np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])


def body(rng):
    """Random physical ``(m, c, Ic)``: principal moments obey the triangle inequality."""
    p, Q = rng.uniform(0.1, 1.0, 3), np.linalg.qr(rng.normal(size=(3, 3)))[0]
    Ic = Q @ np.diag(p.sum() - p) @ Q.T
    return rng.uniform(0.5, 5.0), rng.uniform(-1, 1, 3), 0.5 * (Ic + Ic.T)


# 1. Motor group laws ------------------------------------------------------------------------

@given(bivectors, bivectors, bivectors)
def test_group_laws(a, b, c):
    """Associativity, unit norm, identity, inverse = reverse, sandwich is a group action."""
    A, B, C = exp(a), exp(b), exp(c)
    close(gp(gp(A, B), C), gp(A, gp(B, C)))
    close(np.array(norm(A)), [1.0, 0.0], scale=mag(A))
    np.testing.assert_array_equal(gp(A, ONE), A)
    np.testing.assert_array_equal(gp(ONE, A), A)
    close(gp(A, reverse(A)), ONE, scale=mag(A))
    close(gp(reverse(A), A), ONE, scale=mag(A))
    close(sandwich(gp(A, B), c), sandwich(A, sandwich(B, c)))


# 2. exp / log ------------------------------------------------------------------------------

@given(bivectors)
def test_exp_log_round_trip(b):
    """``exp(log(M)) == ±M`` for any unit motor."""
    close_pm(exp(log(exp(b))), exp(b))


@given(small_w)
def test_log_exp_round_trip(b):
    """``log(exp(B)) == B`` for ``|ω| < π/2``."""
    close(log(exp(b)), b)


@pytest.mark.parametrize("size", [0.0, 1e-300, 1e-12, 1e-8, 9e-5, 1.1e-4, 1e-3])
def test_log_exp_small_angle_and_translation(size):
    """Both sides of the small-angle switch at ``|ω| = 1e-4``, and pure translations."""
    rng = np.random.default_rng(2)
    w = rng.normal(size=(32, 3))
    b = np.c_[size * w / np.linalg.norm(w, axis=-1, keepdims=True), rng.uniform(-3, 3, (32, 3))]
    close(log(exp(b)), b)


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
    close(to_matrix(gp(A, B)), to_matrix(A) @ to_matrix(B))
    close_pm(from_matrix(to_matrix(A)), A)
    R = rotation_matrix(A)
    close(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape))
    close(np.linalg.det(R), np.ones(len(R)))


@pytest.mark.parametrize("eps", [0.0, 1e-12, 1e-8, 1e-5, 1e-2])
def test_from_matrix_near_half_turn(eps):
    """``from_matrix`` is accurate for rotations by ``π - eps`` (trace ≈ -1)."""
    rng = np.random.default_rng(4)
    M = gp(translator(rng.uniform(-3, 3, (64, 3))), rotor(rng.normal(size=(64, 3)), np.pi - eps))
    H = to_matrix(M)
    assert np.all(np.trace(H[:, :3, :3], axis1=1, axis2=2) < -1 + 2e-4)
    close_pm(from_matrix(H), M)
    close(to_matrix(from_matrix(H)), H)


def test_rotor_right_handed_and_translator():
    """``rotor(n, θ)`` rotates by ``+θ`` about ``n`` (Rodrigues); ``translator(t)`` is ``[1, t]``."""
    rng = np.random.default_rng(5)
    for n, x, t, th in zip(*rng.normal(size=(3, 32, 3)), rng.uniform(-4, 4, 32)):
        K = skew(n / np.linalg.norm(n))
        rodrigues = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
        close(rotation_matrix(rotor(n, th)) @ x, rodrigues @ x)
        close(to_matrix(translator(t)), np.block([[np.eye(3), t[:, None]], [np.zeros((1, 3)), 1]]))
    close(rotation_matrix(rotor([0, 0, 1], np.pi / 2)) @ [1, 0, 0], [0, 1, 0])  # x -> y about z


# 4. Sandwich = product = Pinocchio's adjoint ------------------------------------------------

def test_sandwich_is_product_and_pinocchio_motion_act():
    """``sandwich`` equals ``M X M̃`` (no scalar/``I`` part) and ``SE3.act(Motion(v, ω))``."""
    rng = np.random.default_rng(6)
    M, x = motors(rng), rng.uniform(-3, 3, (64, 6))
    close(gp(gp(M, embed(x)), reverse(M)), embed(sandwich(M, x)))
    for m, s in zip(M, x):
        close(sandwich(m, s), pin6(se3(m).act(pin.Motion(s[3:], s[:3]))))


def test_sandwich_wrench_matches_pinocchio_force_act():
    """``sandwich_wrench(M, [τ; f]) == SE3.act(Force(f, τ))``: the wrench acts as the line ``f + I τ``.

    ``sandwich`` applied to ``τ + I f`` as Eq. 17 prints moves it like a twist (an erratum).
    """
    rng = np.random.default_rng(8)
    for m, w in zip(motors(rng), rng.uniform(-3, 3, (64, 6))):
        ref = pin6(se3(m).act(pin.Force(w[3:], w[:3])))
        close(ga.sandwich_wrench(m, w), ref)
        close(swap(sandwich(m, swap(w))), ref)
    assert np.abs(sandwich(m, w) - ref).max() > 1e-3     # Eq. 17 as printed, for wrenches


# 5. Bracket and co-bracket ------------------------------------------------------------------

@given(bivectors, bivectors, bivectors)
def test_bracket_algebra(a, b, c):
    """``[a, b] = ½(b a - a b)``, antisymmetry, Jacobi, sandwich is an automorphism, duality."""
    A, B = embed(a), embed(b)
    close(0.5 * (gp(B, A) - gp(A, B)), embed(bracket(a, b)), scale=mag(a, b))
    np.testing.assert_array_equal(bracket(b, a), -bracket(a, b))
    jac = bracket(a, bracket(b, c)) + bracket(b, bracket(c, a)) + bracket(c, bracket(a, b))
    close(jac, np.zeros(6), scale=mag(a, b, c))
    M, (sa, sb) = exp(c), sandwich(exp(c), [a, b])
    close(sandwich(M, bracket(a, b)), bracket(sa, sb), scale=mag(sa, sb))
    close(pair(cobracket(a, b), c), -pair(b, bracket(a, c)), scale=mag(a, b, c))


def test_bracket_and_cobracket_match_pinocchio_cross():
    """``bracket`` is ``Motion.cross(Motion)``, ``cobracket`` is ``Motion.cross(Force)``."""
    for a, b in np.random.default_rng(9).uniform(-3, 3, (64, 2, 6)):
        ma = pin.Motion(a[3:], a[:3])
        close(bracket(a, b), pin6(ma.cross(pin.Motion(b[3:], b[:3]))), scale=mag(a, b))
        close(cobracket(a, b), pin6(ma.cross(pin.Force(b[3:], b[:3]))), scale=mag(a, b))


def test_pairing_is_ad_invariant():
    """``pair(sandwich_wrench(M, w), sandwich(M, s)) == pair(w, s)``."""
    rng = np.random.default_rng(10)
    M, w, s = motors(rng), rng.uniform(-3, 3, (64, 6)), rng.uniform(-3, 3, (64, 6))
    wl, st_ = ga.sandwich_wrench(M, w), sandwich(M, s)
    close(pair(wl, st_), pair(w, s), scale=mag(wl, st_))


def test_bracket_is_derivative_of_sandwich():
    """``d/dt sandwich(exp(-t a / 2), b)|₀ == [a, b]`` (the Eq. 9 / Eq. 19 sign convention)."""
    rng = np.random.default_rng(11)
    a, b, h = rng.uniform(-2, 2, (64, 6)), rng.uniform(-2, 2, (64, 6)), 1e-5
    fd = (sandwich(exp(-h / 2 * a), b) - sandwich(exp(h / 2 * a), b)) / (2 * h)
    close(fd, bracket(a, b), tol=1e-8)


# 6. Inertia map N (Eq. 11) ------------------------------------------------------------------

def test_inertia_matches_pinocchio_and_kinetic_energy():
    """``N`` is SPD, is Pinocchio's ``Inertia.matrix()`` swapped, ``N⁻¹ N = 1``, ½ sᵀNs by hand."""
    rng = np.random.default_rng(12)
    for _ in range(64):
        (m, c, Ic), s = body(rng), rng.uniform(-3, 3, 6)
        N = inertia(m, c, Ic)
        close(N, N.T)
        assert np.linalg.eigvalsh(N).min() > 0
        close(N, pin.Inertia(m, c, Ic).matrix()[np.ix_(SWAP, SWAP)])
        close(N[:3, :3], Ic - m * skew(c) @ skew(c))
        close(inertia_inverse(N) @ N, np.eye(6), scale=np.linalg.cond(N))
        vc = s[3:] + np.cross(s[:3], c)  # velocity of the centre of mass
        close(0.5 * s @ N @ s, 0.5 * m * vc @ vc + 0.5 * s[:3] @ Ic @ s[:3])


def test_inertia_parts_inverts_inertia():
    """``(m, c, I_c)`` back from ``N``, a batch at once; a massless map has its centre at the origin."""
    rng = np.random.default_rng(13)
    parts = [body(rng) for _ in range(16)]
    m, c, Ic = (np.array(x) for x in zip(*parts))
    m2, c2, Ic2 = ga.inertia_parts(inertia(m, c, Ic))
    close(m2, m)
    close(c2, c)
    close(Ic2, Ic)
    z = ga.inertia_parts(np.zeros((6, 6)))
    assert z[0] == 0 and np.array_equal(z[1], np.zeros(3)) and np.array_equal(z[2], np.zeros((3, 3)))


# 7. Eq. 22 erratum --------------------------------------------------------------------------

def test_eq22_as_printed_fails_gyroscopic_term():
    """Verdict: Eq. 22, ``{s_i, N s_j} = N([s_i, s_j])``, is FALSE; the duality holds instead.

    With ``s_i = s_j = s`` the right side is ``N([s, s]) = 0`` while the gyroscopic wrench
    ``{s, N s}`` is not.  What holds is ``pair({s_i, N s_j}, t) = -pair(N s_j, [s_i, t])``,
    so the gyroscopic wrench does no work: ``pair({s, N s}, s) = 0``.
    """
    rng = np.random.default_rng(13)
    N = inertia(*body(rng))
    si, sj, t = rng.uniform(-3, 3, (3, 6))
    assert np.abs(cobracket(si, N @ sj) - N @ bracket(si, sj)).max() > 1.0
    assert np.abs(cobracket(si, N @ si)).max() > 1.0
    assert not np.any(N @ bracket(si, si))
    close(pair(cobracket(si, N @ sj), t), -pair(N @ sj, bracket(si, t)), scale=mag(N, si, sj, t))
    close(pair(cobracket(si, N @ si), si), 0.0, scale=mag(N, si, si, si))


# 8. Batch broadcasting (gp's own is in test_algebra_oracle.py) ------------------------------

def test_every_function_broadcasts():
    """Each function on (4, 3, ...) batches equals the per-element loop."""
    rng = np.random.default_rng(14)
    M, x, y = motors(rng, 12).reshape(4, 3, 8), rng.normal(size=(4, 3, 6)), rng.normal(size=(4, 3, 6))
    bodies = zip(*[body(rng) for _ in range(12)])
    mass, com, Ic = (np.reshape(z, (4, 3) + np.shape(z[0])) for z in bodies)
    cases = [
        (ga.reverse, M), (lambda m: np.stack(norm(m), -1), M), (exp, x), (log, M), (embed, x),
        (ga.bivector_part, M), (rotor, x[..., :3], x[..., 3]), (translator, x[..., :3]),
        (rotation_matrix, M), (ga.translation, M), (to_matrix, M), (from_matrix, to_matrix(M)),
        (sandwich, M, x), (bracket, x, y), (cobracket, x, y), (pair, x, y),
        (inertia, mass, com, Ic), (inertia_inverse, inertia(mass, com, Ic)),
    ]
    for fn, *args in cases:
        batch = fn(*args)
        loop = np.array([[fn(*(a[i, j] for a in args)) for j in range(3)] for i in range(4)])
        assert batch.shape == loop.shape, fn
        close(batch, loop, tol=1e-14)

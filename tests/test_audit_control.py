"""Audit rows of the control laws (Eqs. 91, 100-101, 122-136), checked on motordyn's plant.

Every check takes the formula under test as a callable and raises ``AssertionError`` when
the formula disagrees with the plant.  ``test_<row>`` runs it on the form recorded in
``docs/paper-audit.md``; ``test_mutation_fails`` reruns every check on a mutated formula
(the printed form where it is wrong, otherwise a sign or factor change) and requires it to
fail, so that no verdict rests on a check that cannot fail.
"""

import numpy as np
import pytest

import motordyn
from motordyn import algebra as ga
from motordyn.control import controllers as ctl
from motordyn.control import disturbances
from motordyn.app import presets as experiments
from motordyn.control.references import Constant, Sinusoid

from audit_support import close as _close
from audit_support import planar_lines as _lines
from audit_support import rng

K, KS = 1.0, 50.0                      # Sect. 7.2.2's gains
RTOL = 1e-7                            # central differences of step 1e-5 along the plant's flow



@pytest.fixture(scope="module")
def planar():
    return motordyn.load("planar_2dof", "ga")



# ------------------------------------------------------------------ Eq. 91 (and the law of Eq. 100)
def PrintedSlidingMode(*args, **kw):
    """Eq. 91 as printed: ``+θ̃`` where motordyn has ``+θ̃̇``."""
    return ctl.SlidingMode(*args, printed=True, **kw)


def _surface(dyn, ref, t, q, v):
    """Eq. 91's surface ``S = θ̃ + p̃`` with ``p̃ = M (q̇_d - q̇)``."""
    qd, vd, _ = ref(t)
    return (qd - q) + np.einsum("...ij,...j->...i", dyn.mass_matrix(q), vd - v)


def check_eq91(dyn, law, h=1e-5, seed=11):
    """``Ṡ = -K sign S - K_S S`` along the plant's flow under ``law`` (a SlidingMode class)."""
    ref = Sinusoid(center=[0.3, -0.2], amplitude=[0.4, 0.3], omega=[1.3, 2.1], phase=[0.2, 1.0])
    c = law(dyn, ref, k=K, ks=KS)
    c.reset(0.0, np.zeros((1, 2)), np.zeros((1, 2)), 1e-3)
    for q, v, t in zip(*rng(seed).uniform(-1.5, 1.5, (2, 5, 2)), (0.1, 0.7, 1.3, 2.2, 3.1)):
        tau = c(t, q[None], v[None])[0]
        a = dyn.forward_dynamics(q, v, tau)
        S = _surface(dyn, ref, t, q, v)
        Sdot = (_surface(dyn, ref, t + h, q + h * v, v + h * a)
                - _surface(dyn, ref, t - h, q - h * v, v - h * a)) / (2 * h)
        _close(Sdot, -K * np.sign(S) - KS * S, RTOL, "Eq. 91: dS/dt vs -K sign S - K_S S")



def eq101_B(L, N, v):
    """Eq. 101's ``B(x2)``."""
    br = ga.bracket(L[0], L[1])
    return np.array([2 * L[0] @ N[1] @ br * v[0] * v[1] + L[1] @ N[1] @ br * v[1] ** 2,
                     L[1] @ N[1] @ br * v[0] * v[1]])


def eq99_B(L, N, v):
    """Eq. 99's ``B(θ̇)`` (a mutation of Eq. 101's row 2)."""
    br = ga.bracket(L[0], L[1])
    return np.array([2 * L[0] @ N[1] @ br * v[0] * v[1] + L[1] @ N[1] @ br * v[1] ** 2,
                     -L[0] @ N[1] @ br * v[0] ** 2])


def check_eq101_B(dyn, B, h=1e-5, seed=12):
    """``B(x2) = Ṁ x2`` with ``Ṁ`` the plant's mass matrix differentiated along ``q̇``."""
    for q, v in zip(*rng(seed).uniform(-2, 2, (2, 5, 2))):
        L, N = _lines(dyn, q)
        np.testing.assert_allclose(dyn.body_twists(q, v)[1], L[0] * v[0] + L[1] * v[1], atol=1e-12)
        Mdot = (dyn.mass_matrix(q + h * v) - dyn.mass_matrix(q - h * v)) / (2 * h)
        _close(B(L, N, v), Mdot @ v, RTOL, "Eq. 101: B(x2) vs Mdot x2")


def eq100_corrected(L, N, M, q, v):
    """Eq. 100 with ``-x2 - B(x2)`` inside ``M⁻¹[...]`` and ``K_S S``; ``S = p + θ`` (Eq. 101)."""
    S = M @ v + q
    return np.linalg.solve(M, -K * np.sign(S) - KS * S - v - eq101_B(L, N, v))


def eq100_printed(L, N, M, q, v):
    """Eq. 100 as printed: ``K_S`` without ``S``; ``-x2 - B(x2)`` outside ``M⁻¹``."""
    S = M @ v + q
    return np.linalg.solve(M, -K * np.sign(S) - KS) - v - eq101_B(L, N, v)


def check_eq100(dyn, closed_loop, law=ctl.SlidingMode, seed=13):
    """The plant's ``q̈`` under ``law`` regulating to home equals ``closed_loop``."""
    c = law(dyn, Constant(np.zeros(2)), k=K, ks=KS)
    for q, v in zip(*rng(seed).uniform(-1.5, 1.5, (2, 5, 2))):
        a = dyn.forward_dynamics(q, v, c(0.0, q[None], v[None])[0])
        L, N = _lines(dyn, q)
        _close(a, closed_loop(L, N, dyn.mass_matrix(q), q, v), 1e-9, "Eq. 100: plant q̈")


@pytest.mark.slow
def test_eq91_corrected_law_gives_the_reaching_law(planar):
    check_eq91(planar, ctl.SlidingMode)


def test_eq101_B_is_Mdot_x2(planar):
    check_eq101_B(planar, eq101_B)


def test_eq100_corrected_closed_loop(planar):
    check_eq100(planar, eq100_corrected)


# ------------------------------------------------------------------ Eqs. 122-136 along a trajectory
@pytest.fixture(scope="module")
def ismc_run():
    """ISMC (Sect. 7.4) on the 4-DOF plant under the matched disturbance, Euler in (q, q̇).

    In joint coordinates explicit Euler gives ``(x_{k+1} - x_k)/dt`` = the plant's rates at
    step ``k`` up to rounding, so forward differences of ``e2``, ``z`` and ``s`` are the
    derivatives the equations describe.
    """
    exp = experiments.get("ismc_4dof", backend="ga")
    q0 = exp.q0 + rng(14).uniform(-0.05, 0.05, (3, 4))
    d = disturbances.matched(4)
    tr = exp.run(q0=q0, v0=np.zeros_like(q0), t_final=1.5, coords="joint", disturbance=d,
                 progress=False)
    plant, g = exp.plant, exp.gains
    k = slice(0, len(tr.t) - 1)
    q, v = tr.q[k], tr.v[k]
    T, Bt, n = q.shape
    qs, vs = q.reshape(-1, n), v.reshape(-1, n)
    Minv = np.linalg.inv(plant.mass_matrix(qs))
    run = dict(dt=tr.t[1] - tr.t[0], e1=tr.q_ref[k] - q, e2=-v, s=tr.signals["s"][k],
               z=tr.signals["z"], sfull=tr.signals["s"], u1=tr.signals["u1"][k],
               tau=tr.tau[k], vfull=tr.v,
               f=-np.einsum("bij,bj->bi", Minv, plant.bias(qs, vs)).reshape(T, Bt, n),
               Minv=Minv.reshape(T, Bt, n, n), h=None, xdd=np.zeros((T, Bt, n)),
               kp=g["kp"], kd=g["kd"], lam=g["lam"], a1=g["alpha1"], a2=g["alpha2"])
    dist = np.array([d(t, qq, vv) for t, qq, vv in zip(tr.t[k], q, v)])
    B = lambda x: np.einsum("tbij,tbj->tbi", run["Minv"], x)  # noqa: E731
    run["B"], run["h"], run["u0"] = B, -B(dist), run["tau"] - run["u1"]   # h of Eq. 122: -M⁻¹ d
    return run


def _fd(x, dt):
    return (x[1:] - x[:-1]) / dt


def _e2dot(r):
    return -_fd(r["vfull"], r["dt"])


def _sdot(r):
    return _fd(r["sfull"], r["dt"])


def eq125(r):
    """Eq. 125's result ``ė2 = ẍ_d - a_d + h`` (with ``u1``'s term), ``a_d`` of Eq. 126 corrected."""
    ad = r["xdd"] + r["kp"] * r["e1"] + r["kd"] * r["e2"]
    return r["xdd"] - ad - r["B"](r["u1"]) + r["h"]


def eq125_line1(r):
    """Eq. 125's first line: ``ẍ_d - f + B u0 + h`` (the sign of ``B u0`` flipped)."""
    return r["xdd"] - r["f"] + r["B"](r["u0"]) - r["B"](r["u1"]) + r["h"]


def eq126_printed(r):
    ad = r["xdd"] - r["kp"] * r["e1"] - r["kd"] * r["e2"]
    return r["xdd"] - ad - r["B"](r["u1"]) + r["h"]


def eq122(r):
    return r["xdd"] - r["f"] - r["B"](r["u0"]) - r["B"](r["u1"]) + r["h"]


def eq122_mutated(r):
    return r["xdd"] - r["f"] - r["B"](r["u0"]) - r["B"](r["u1"]) - r["h"]


def eq131(sign_h):
    def f(r):
        return (r["lam"] * r["e2"] + r["xdd"] - r["f"] - r["B"](r["u0"]) - r["B"](r["u1"])
                + sign_h * r["h"] + _fd(r["z"], r["dt"]))
    return f


def eq132(sign_c):
    def f(r):
        return sign_c * r["lam"] * r["e2"] + r["f"] + r["B"](r["u0"]) - r["xdd"]
    return f


def eq133(sign_h):
    return lambda r: -r["B"](r["u1"]) + sign_h * r["h"]


def eq135(a1_factor):
    def f(r):
        s = r["s"]
        w = np.concatenate([np.zeros_like(s[:1]), np.cumsum(r["dt"] * r["a2"] * np.sign(s), 0)[:-1]])
        u1 = a1_factor * r["a1"] * np.sqrt(np.abs(s)) * np.sign(s) + w          # Eq. 134, 136
        return -r["B"](u1) + r["h"]
    return f


#: (row, the derivative measured on the run, the formula as recorded, its mutation)
CHAIN = {
    "122": (_e2dot, eq122, eq122_mutated),
    "125": (_e2dot, eq125, eq125_line1),
    "126": (_e2dot, eq125, eq126_printed),
    "131": (_sdot, eq131(+1), eq131(-1)),
    "132": (lambda r: _fd(r["z"], r["dt"]), eq132(-1), eq132(+1)),
    "133": (_sdot, eq133(+1), eq133(-1)),
    "135": (_sdot, eq135(1.0), eq135(0.5)),
}


def check_chain(run, measured, formula):
    """A derivative measured along the run equals the formula evaluated on the same run."""
    _close(measured(run), formula(run), 1e-8, "finite difference vs formula")


@pytest.mark.parametrize("row", CHAIN)
def test_eqs122_135_along_the_plant(ismc_run, row):
    measured, formula, _ = CHAIN[row]
    check_chain(ismc_run, measured, formula)


def test_eq130_surface_and_disturbance_is_felt(ismc_run):
    """Eq. 130 ``s = C e1 + e2 + z`` is the controller's surface, and ``h`` is not negligible."""
    r = ismc_run
    np.testing.assert_allclose(r["s"], r["lam"] * r["e1"] + r["e2"] + r["z"][:-1], atol=1e-13)
    assert np.abs(r["h"]).max() > 0.1 and np.abs(_sdot(r)).max() > 0.1


# ------------------------------------------------------------------ mutations: every check must fail
MUTATIONS = {
    "eq91_printed": lambda d, run: check_eq91(d, PrintedSlidingMode),
    "eq101_row2_is_Cx2": lambda d, run: check_eq101_B(d, eq99_B),
    "eq100_printed": lambda d, run: check_eq100(d, eq100_printed),
    "eq100_with_printed_eq91": lambda d, run: check_eq100(d, eq100_corrected, law=PrintedSlidingMode),
    **{f"eq{row}_mutated": (lambda d, run, row=row: check_chain(run, CHAIN[row][0], CHAIN[row][2]))
       for row in CHAIN},
}


@pytest.mark.parametrize("name", MUTATIONS)
def test_mutation_fails(planar, ismc_run, name):
    with pytest.raises(AssertionError):
        MUTATIONS[name](planar, ismc_run)

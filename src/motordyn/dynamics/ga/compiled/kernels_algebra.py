"""Small algebra of the compiled kernels (:mod:`motordyn.dynamics.ga.compiled.kernels`), one state at a time.

Motors are 8-arrays ``[1, e23, e31, e12, e41, e42, e43, I]``, lines and twists 6-vectors
(angular-first), a body inertia is ``(m, h = m c, I_o)`` so that
``N s = [I_o ω + h × v; m v - h × ω]`` (Eq. 11).  Every function writes into ``out``
arrays it is given, so the recursions allocate their scratch once per state.

numba caches the batch drivers on disk next to this file (or in ``NUMBA_CACHE_DIR`` or
the user's cache directory); where none of them is writable they are compiled in every
process instead, with one warning (:data:`CACHE`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import types
import warnings
from pathlib import Path

import numpy as np
from numba import njit

#: joint kinds of the kernels: a precomputed joint motor, one line (turn or slide), or a
#: ball, floating or planar joint (:mod:`motordyn.model.joints`)
MOTOR, TURN, SLIDE, BALL, FLOAT, PLANAR = 0, 1, 2, 3, 4, 5


def _probe():
    return 0


def _cache_works():
    """Whether numba can cache functions of this directory (it decides at decoration)."""
    try:
        njit(cache=True)(_probe)
    except RuntimeError as e:                      # "cannot cache function ...: no locator available"
        warnings.warn(f"motordyn's compiled kernels cannot be cached on disk ({e}); they are compiled "
                      "in this process at first use (set NUMBA_CACHE_DIR to a writable directory "
                      "to keep them)", RuntimeWarning, stacklevel=2)
        return False
    return True


#: whether the batch drivers are cached on disk (``False``: no writable cache location); the
#: functions they call are compiled into them, so only the drivers are cached
CACHE = _cache_works()
#: compile options of every kernel: IEEE arithmetic except fused multiply-adds
JIT = dict(fastmath={"contract"}, error_model="numpy", nogil=True)


def compiled(fns, module, flags=JIT, serial=True):
    """Serial and ``prange``-parallel compilations of the batch drivers ``fns`` (name → Python
    function) of ``module``, cached on disk (:data:`CACHE`) under names that carry
    :func:`source_tag` of ``module`` (the one-state drivers, ``*_one``, serial only).

    ``flags``: their numba options.  ``serial=False``: the batch drivers are compiled
    ``prange``-parallel only (``SERIAL`` then holds the one-state drivers alone): the block
    modules' drivers inline their term's whole recursion, so a serial copy would compile it
    again (:data:`~motordyn.dynamics.ga.compiled.tuning.PARALLEL_BATCH` says what it would buy).

    numba checks a cached function against its own file only, and the functions a driver calls are compiled into it; the digest in its name makes an
    edit of any file it calls into miss the cache, and only those: an edit recompiles the
    drivers of the modules that depend on the edited file, no others.
    """
    tag = source_tag(module)
    return ({k: njit(cache=CACHE, **flags)(renamed(f, "_" + tag)) for k, f in fns.items()
             if serial or k.endswith("_one")},
            {k: njit(parallel=True, cache=CACHE, **flags)(renamed(f, "_parallel_" + tag))
             for k, f in fns.items() if not k.endswith("_one")})


def source_tag(module):
    """A 12-digit digest of the source of ``module`` (a dotted name under :mod:`motordyn`) and of
    every compiled-code module it imports from, transitively (:func:`numba_sources`)."""
    h = hashlib.sha1()
    for path in numba_sources(module):
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


_ROOT = Path(__file__).resolve().parents[3]          # the motordyn package (this is dynamics/ga/compiled/)


def _path(module):
    path = _ROOT.joinpath(*module.split(".")[1:])
    py = path.with_suffix(".py")
    return py if py.is_file() else path / "__init__.py"


#: plain-Python modules whose functions compiled code jits itself (the singular-M rule,
#: :mod:`motordyn.dynamics.ga.compiled.singular`) or whose constants it compiles in (the block
#: width, :mod:`motordyn.dynamics.ga.compiled.tuning`): followed as numba code
_JITTED_PLAIN = {_path("motordyn.dynamics.contract.solve"), _path("motordyn.dynamics.ga.compiled.tuning")}


@functools.cache
def numba_sources(module):
    """The files of ``module`` and of the modules of numba code (a file that imports :mod:`numba`)
    it imports from, transitively through such modules, as a sorted tuple of paths."""
    seen, todo = set(), [module]
    while todo:
        path = _path(todo.pop())
        if path in seen or not path.is_file():
            continue
        tree = ast.parse(path.read_text())
        if path != _path(module) and not _imports_numba(tree) and path not in _JITTED_PLAIN:
            continue
        seen.add(path)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("motordyn"):
                for alias in node.names:                 # ``from motordyn.a import b``: module a.b or a
                    sub = f"{node.module}.{alias.name}"
                    todo.append(sub if _path(sub).is_file() else node.module)
    return tuple(sorted(seen))


def _imports_numba(tree):
    return any(isinstance(n, ast.Import) and any(a.name.split(".")[0] == "numba" for a in n.names)
               or isinstance(n, ast.ImportFrom) and (n.module or "").split(".")[0] == "numba"
               for n in tree.body)


def renamed(f, suffix):
    """A copy of ``f`` under another qualified name: numba's on-disk cache is keyed by the name,
    so the serial and parallel compilations of one driver, or those of different sources,
    must not share it."""
    g = types.FunctionType(f.__code__, f.__globals__, f.__name__ + suffix, f.__defaults__,
                           f.__closure__)
    g.__qualname__ = f.__qualname__ + suffix
    return g


@njit(inline="always", **JIT)
def dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@njit(inline="always", **JIT)
def add_into(out, x):
    """``out += x`` for 1-d arrays, in a plain loop (no array temporaries)."""
    for k in range(out.shape[0]):
        out[k] += x[k]


@njit(inline="always", **JIT)
def add_into2(out, x):
    """``out += x`` for 2-d arrays, in plain loops."""
    for r in range(out.shape[0]):
        for k in range(out.shape[1]):
            out[r, k] += x[r, k]


@njit(inline="always", **JIT)
def zero(out):
    """``out[:] = 0`` for 1-d arrays, in a plain loop."""
    for k in range(out.shape[0]):
        out[k] = 0.0


@njit(inline="always", **JIT)
def zero2(out):
    """``out[:, :] = 0`` for 2-d arrays, in plain loops."""
    for r in range(out.shape[0]):
        for k in range(out.shape[1]):
            out[r, k] = 0.0


@njit(inline="always", **JIT)
def copy_into(out, x):
    """``out[:] = x`` for 1-d arrays, in a plain loop."""
    for k in range(out.shape[0]):
        out[k] = x[k]


@njit(inline="always", **JIT)
def gp(A, B, out):
    """Geometric product of even multivectors ``[1, e23, e31, e12, e41, e42, e43, I]``."""
    a0, a1, a2, a3, ad1, ad2, ad3, ad0 = A[0], A[1], A[2], A[3], A[4], A[5], A[6], A[7]
    b0, b1, b2, b3, bd1, bd2, bd3, bd0 = B[0], B[1], B[2], B[3], B[4], B[5], B[6], B[7]
    # rotor part: (a0 + a)(b0 + b) = a0 b0 - a·b + a0 b + b0 a - a × b   (e23 e31 = -e12)
    out[0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    out[1] = a0 * b1 + b0 * a1 - (a2 * b3 - a3 * b2)
    out[2] = a0 * b2 + b0 * a2 - (a3 * b1 - a1 * b3)
    out[3] = a0 * b3 + b0 * a3 - (a1 * b2 - a2 * b1)
    # dual part: A B' + A' B
    out[7] = (a0 * bd0 - a1 * bd1 - a2 * bd2 - a3 * bd3) + (ad0 * b0 - ad1 * b1 - ad2 * b2 - ad3 * b3)
    out[4] = (a0 * bd1 + bd0 * a1 - (a2 * bd3 - a3 * bd2)) + (ad0 * b1 + b0 * ad1 - (ad2 * b3 - ad3 * b2))
    out[5] = (a0 * bd2 + bd0 * a2 - (a3 * bd1 - a1 * bd3)) + (ad0 * b2 + b0 * ad2 - (ad3 * b1 - ad1 * b3))
    out[6] = (a0 * bd3 + bd0 * a3 - (a1 * bd2 - a2 * bd1)) + (ad0 * b3 + b0 * ad3 - (ad1 * b2 - ad2 * b1))


#: ``|x|`` up to which :func:`sincos` reduces its argument exactly enough (``n π/2`` with
#: ``|n| < 2¹⁹``: the first three parts of ``π/2`` below have 33 bits, so ``n`` times each is exact)
SINCOS_LIMIT = 2.0 ** 19 * 1.5707963267948966
_PIO2 = (1.57079632673412561417e+00, 6.07710050630396597660e-11, 2.02226624871116645580e-21,  # π/2 in 4 parts
         8.47842766036889956997e-32)
_SIN = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
        2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_COS = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
        -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


@njit(inline="always", **JIT)
def sincos(x):
    """``(cos x, sin x)`` without a branch or a call, for ``|x| ≤`` :data:`SINCOS_LIMIT`.

    A loop over a block's states of ``np.cos`` and ``np.sin`` is two libm calls per state
    (numba vectorizes them only with Intel's SVML, which llvmlite's wheels do not link);
    this one the compiler turns into packed instructions.  ``x = n π/2 + r``, ``|r| ≤ π/4``
    (Cody-Waite, ``π/2`` in four parts), then fdlibm's minimax polynomials of ``sin r`` and
    ``cos r`` (``k_sin.c``, ``k_cos.c``), swapped and signed by the quadrant ``n mod 4``.
    Measured against libm on 10⁶ uniform ``x`` in ±4 (±10⁴): within 1 (2) ulp, absolute error at
    most 1.1e-16, and equal to libm in 87 % (83 %) of them.  Beyond the limit the reduction loses
    accuracy: a caller checks ``|x|`` and takes libm there
    (:func:`motordyn.dynamics.ga.compiled.kernels_simd.line_motors`).
    """
    n = np.floor(x * 0.636619772367581382433 + 0.5)             # x · 2/π, rounded
    r = (((x - n * _PIO2[0]) - n * _PIO2[1]) - n * _PIO2[2]) - n * _PIO2[3]
    z = r * r
    s = r + r * z * (_SIN[0] + z * (_SIN[1] + z * (_SIN[2] + z * (_SIN[3] + z * (_SIN[4] + z * _SIN[5])))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_COS[0] + z * (_COS[1] + z * (_COS[2] + z * (_COS[3] + z * (
        _COS[4] + z * _COS[5]))))))
    k = n - 4.0 * np.floor(0.25 * n)                            # the quadrant, 0 … 3
    odd = k == 1.0 or k == 3.0
    sa, ca = (c, s) if odd else (s, c)
    return (-ca if k == 1.0 or k == 2.0 else ca), (-sa if k >= 2.0 else sa)


@njit(inline="always", **JIT)
def line_motor(kind, th, L0, E):
    """``exp(-½ θ L0)`` of a unit line: ``cos ½θ - sin ½θ L0`` (turn) or ``1 - ½θ L0`` (slide), Eq. 9."""
    if kind == TURN:
        cs, sn = np.cos(0.5 * th), np.sin(0.5 * th)
    else:
        cs, sn = 1.0, 0.5 * th
    E[0] = cs
    for k in range(6):
        E[1 + k] = -sn * L0[k]
    E[7] = 0.0


@njit(inline="always", **JIT)
def group_motor(kind, q, k, F, T, Q, E):
    """``E = F Q(q) F̃`` of a ball, floating or planar joint with coordinates ``q[k:]``.

    As :mod:`motordyn.model.joints`: a quaternion ``(x, y, z, w)`` is the rotor
    ``[w, -x, -y, -z]``, a translation ``t`` the translator ``1 - ½ I t``; floating is
    ``T(t) R(quat)``, planar ``T(x, y, 0) exp(-½ θ e12)``.  ``T``, ``Q`` are scratch 8-arrays.
    """
    for r in range(8):
        T[r] = 0.0
    T[0] = 1.0
    for r in range(4, 8):
        Q[r] = 0.0
    if kind == PLANAR:                                 # exp(-½ θ e12): a turn about the z axis
        Q[0], Q[1], Q[2], Q[3] = np.cos(0.5 * q[k + 2]), 0.0, 0.0, -np.sin(0.5 * q[k + 2])
        T[4], T[5] = -0.5 * q[k], -0.5 * q[k + 1]
    else:
        r0 = k if kind == BALL else k + 3
        Q[0], Q[1], Q[2], Q[3] = q[r0 + 3], -q[r0], -q[r0 + 1], -q[r0 + 2]
        if kind == FLOAT:
            T[4], T[5], T[6] = -0.5 * q[k], -0.5 * q[k + 1], -0.5 * q[k + 2]
    gp(T, Q, E)                                        # Q(q) = T R
    gp(F, E, Q)
    for r in range(1, 7):                              # F̃: the bivector part flips
        T[r] = -F[r]
    T[0], T[7] = F[0], F[7]
    gp(Q, T, E)


@njit(inline="always", **JIT)
def rotation_translation(D, R, t):
    """Rotation matrix and translation of a unit motor ``D = T R``."""
    w, x, y, z = D[0], -D[1], -D[2], -D[3]
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - z * w)
    R[0, 2] = 2 * (x * z + y * w)
    R[1, 0] = 2 * (x * y + z * w)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - x * w)
    R[2, 0] = 2 * (x * z - y * w)
    R[2, 1] = 2 * (y * z + x * w)
    R[2, 2] = 1 - 2 * (x * x + y * y)
    a0, a1, a2, a3, d1, d2, d3, d0 = D[0], D[1], D[2], D[3], D[4], D[5], D[6], D[7]
    # t = -2 (a0 d - d0 a + d × a)
    t[0] = -2 * (a0 * d1 - d0 * a1 + d2 * a3 - d3 * a2)
    t[1] = -2 * (a0 * d2 - d0 * a2 + d3 * a1 - d1 * a3)
    t[2] = -2 * (a0 * d3 - d0 * a3 + d1 * a2 - d2 * a1)


@njit(inline="always", **JIT)
def moved_line(R, t, L0, out):
    """``D L0 D̃`` for ``D = (R, t)``: ``[R ω; R v + t × R ω]`` (Eq. 17)."""
    for r in range(3):
        out[r] = R[r, 0] * L0[0] + R[r, 1] * L0[1] + R[r, 2] * L0[2]
        out[3 + r] = R[r, 0] * L0[3] + R[r, 1] * L0[4] + R[r, 2] * L0[5]
    out[3] += t[1] * out[2] - t[2] * out[1]
    out[4] += t[2] * out[0] - t[0] * out[2]
    out[5] += t[0] * out[1] - t[1] * out[0]


@njit(inline="always", **JIT)
def moved_inertia(m, com, Ic, R, t, h, Io):
    """First moment ``h = m c`` and inertia about the origin ``I_o = R I_c Rᵀ + m ([c]×)ᵀ[c]×`` of a moved body."""
    c0 = R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2] + t[0]
    c1 = R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2] + t[1]
    c2 = R[2, 0] * com[0] + R[2, 1] * com[1] + R[2, 2] * com[2] + t[2]
    c = (c0, c1, c2)
    h[0], h[1], h[2] = m * c0, m * c1, m * c2
    cc = c0 * c0 + c1 * c1 + c2 * c2
    for r in range(3):
        a0 = R[r, 0] * Ic[0, 0] + R[r, 1] * Ic[1, 0] + R[r, 2] * Ic[2, 0]      # (R I_c)[r]
        a1 = R[r, 0] * Ic[0, 1] + R[r, 1] * Ic[1, 1] + R[r, 2] * Ic[2, 1]
        a2 = R[r, 0] * Ic[0, 2] + R[r, 1] * Ic[1, 2] + R[r, 2] * Ic[2, 2]
        for k in range(r, 3):
            Io[r, k] = a0 * R[k, 0] + a1 * R[k, 1] + a2 * R[k, 2] - h[r] * c[k]
        Io[r, r] += m * cc
    for r in range(3):
        for k in range(r):
            Io[r, k] = Io[k, r]


@njit(inline="always", **JIT)
def bracket(a, b, out):
    """``[a, b] = [ωa × ωb; va × ωb + ωa × vb]`` (Eq. 20)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    out[3] = (a[4] * b[2] - a[5] * b[1]) + (a[1] * b[5] - a[2] * b[4])
    out[4] = (a[5] * b[0] - a[3] * b[2]) + (a[2] * b[3] - a[0] * b[5])
    out[5] = (a[3] * b[1] - a[4] * b[0]) + (a[0] * b[4] - a[1] * b[3])


@njit(inline="always", **JIT)
def cobracket_add(s, w, out):
    """``out += {s, w} = [ω × τ + v × f; ω × f]`` (Eq. 21)."""
    out[0] += (s[1] * w[2] - s[2] * w[1]) + (s[4] * w[5] - s[5] * w[4])
    out[1] += (s[2] * w[0] - s[0] * w[2]) + (s[5] * w[3] - s[3] * w[5])
    out[2] += (s[0] * w[1] - s[1] * w[0]) + (s[3] * w[4] - s[4] * w[3])
    out[3] += s[1] * w[5] - s[2] * w[4]
    out[4] += s[2] * w[3] - s[0] * w[5]
    out[5] += s[0] * w[4] - s[1] * w[3]


@njit(inline="always", **JIT)
def apply_N(m, h, Io, s, out):
    """``N s = [I_o ω + h × v; m v - h × ω]`` (Eq. 11)."""
    for r in range(3):
        out[r] = Io[r, 0] * s[0] + Io[r, 1] * s[1] + Io[r, 2] * s[2]
    out[0] += h[1] * s[5] - h[2] * s[4]
    out[1] += h[2] * s[3] - h[0] * s[5]
    out[2] += h[0] * s[4] - h[1] * s[3]
    out[3] = m * s[3] - (h[1] * s[2] - h[2] * s[1])
    out[4] = m * s[4] - (h[2] * s[0] - h[0] * s[2])
    out[5] = m * s[5] - (h[0] * s[1] - h[1] * s[0])


@njit(inline="always", **JIT)
def inertia_matrix(m, h, Io, N):
    """The 6x6 matrix of ``N = [[I_o, [h]×], [-[h]×, m 1]]`` (Eq. 11)."""
    zero2(N)
    N[:3, :3] = Io
    N[0, 4], N[0, 5], N[1, 3], N[1, 5], N[2, 3], N[2, 4] = -h[2], h[1], h[2], -h[0], -h[1], h[0]
    N[3:, :3] = -N[:3, 3:]
    for r in range(3, 6):
        N[r, r] = m


@njit(inline="always", **JIT)
def matvec6(A, x, out, transpose):
    """``out = A x`` (or ``Aᵀ x``) for a 6x6 ``A``."""
    for r in range(6):
        acc = 0.0
        for k in range(6):
            acc += (A[k, r] if transpose else A[r, k]) * x[k]
        out[r] = acc


@njit(inline="always", **JIT)
def cholesky_factor(M, Lc):
    """Leaves-first Cholesky factor ``M = U Uᵀ`` (``U`` upper triangular) into ``Lc``; returns
    ``(min, max)`` of its diagonal.

    The pivots are taken from the last coordinate back, as the rule of :mod:`motordyn.dynamics.contract.solve`
    does: in the tree's order they are the articulated-body pivots ``D_i`` of the ABA.  A
    non-positive pivot returns ``(0, 1)`` (refused by :func:`motordyn.dynamics.contract.solve.diagonal_rule`).
    """
    n = M.shape[0]
    zero2(Lc)
    dmin, dmax = np.inf, 0.0
    for j in range(n - 1, -1, -1):
        d = M[j, j]
        for k in range(j + 1, n):
            d -= Lc[j, k] * Lc[j, k]
        if not d > 0.0:
            return 0.0, 1.0
        d = np.sqrt(d)
        Lc[j, j] = d
        dmin, dmax = min(dmin, d), max(dmax, d)
        for i in range(j):
            acc = M[i, j]
            for k in range(j + 1, n):
                acc -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = acc / d
    return dmin, dmax


@njit(inline="always", **JIT)
def upper_solve(Lc, b, x):
    """``x = U⁻¹ b`` by back substitution (``U = Lc`` upper triangular)."""
    n = Lc.shape[0]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for k in range(i + 1, n):
            acc -= Lc[i, k] * x[k]
        x[i] = acc / Lc[i, i]


@njit(inline="always", **JIT)
def upper_t_solve(Lc, x):
    """``x ← U⁻ᵀ x`` in place by forward substitution."""
    for i in range(Lc.shape[0]):
        acc = x[i]
        for k in range(i):
            acc -= Lc[k, i] * x[k]
        x[i] = acc / Lc[i, i]


@njit(inline="always", **JIT)
def cholesky_subst(Lc, b, x):
    """``x = (U Uᵀ)⁻¹ b`` (``U = Lc`` from :func:`cholesky_factor`): :func:`upper_solve`, then
    :func:`upper_t_solve`."""
    upper_solve(Lc, b, x)
    upper_t_solve(Lc, x)


@njit(inline="always", **JIT)
def cholesky_solve(M, b, x):
    """Solve ``M x = b`` by a Cholesky factor; returns ``(min, max)`` of its diagonal.

    A non-positive pivot returns ``(0, 1)`` (refused by :func:`motordyn.dynamics.contract.solve.diagonal_rule`).
    """
    n = M.shape[0]
    Lc = np.empty((n, n))
    rng = cholesky_factor(M, Lc)
    if rng[0] > 0.0:
        cholesky_subst(Lc, b, x)
    return rng

"""The lean path of a one-state call of ``τ``, ``M`` and ``q̈`` on the compiled GA backend.

A call of one state, ``q`` of shape ``(nq,)`` and the others ``(nv,)`` (or a batch of one, every
argument ``(1, k)``), all float64 C-contiguous writable ndarrays, and no ``out=``, is the common
case of a control loop.  On it the general
path (:meth:`motordyn.Dynamics._call`) spends more time in Python than the kernel computes:
validating in Python, batching, finding the driver, allocating.  The lean path checks the
shapes and types in Python and hands the arrays to a driver of
:mod:`motordyn.dynamics.ga.compiled.kernels_one`, which checks finiteness and the quaternions itself.

The checks are those of the general path, and so is the result, bit for bit (the same
one-lane block).  Where anything is unusual (another type, dtype, layout or shape; a NaN or
inf; a quaternion that is not unit; a mass matrix the Cholesky rule refuses) the lean path
returns ``None`` and the caller takes the general path, which converts the input, or names
the argument and says what is wrong.  The lean path calls the driver's compiled entry point,
without numba's dispatcher (which costs 0.2-0.45 µs a call in typing the arguments): its
Python checks (an ndarray, not a subclass; float64; the shape; C-contiguous, aligned and
writable) are exactly the type the entry point was compiled for.  The two bounds, the quaternion tolerance
(:data:`motordyn.dynamics.contract.inputs.QUATERNION_TOLERANCE`) and the singular-``M`` bound
(:data:`motordyn.dynamics.contract.solve.MAX_CONDITION`), are read at every call, as the general path does.
"""

from __future__ import annotations

import threading
import warnings

import numpy as np

from motordyn.dynamics.contract import inputs, solve

__all__ = ["lean_call", "KernelFallbackWarning", "HOOKS", "PENDING"]


class KernelFallbackWarning(RuntimeWarning):
    """A compiled kernel could not be compiled; the numpy reference recursion runs instead.

    (Re-exported by :mod:`motordyn.dynamics.ga.compiled.driver`, whose kernels raise it too.)
    """


#: hook attribute of :class:`motordyn.dynamics.contract._interface.PublicInterface` → the term of its lean call
HOOKS = {"_one_rnea": "rnea", "_one_mass": "mass", "_one_forward": "forward"}

def PENDING(*xs):
    """What :func:`_prime` and :func:`lean_call` return while the driver compiles in the background
    (:mod:`~motordyn.dynamics.ga.compiled.background`): a lean call that always answers ``None``
    (the general path serves), which the caller must not keep."""
    return None


#: driver name → its compiled entry point for the canonical types, or ``None`` where it failed
#: to compile (the general path serves); set at the first call of a process
_ENTRY = {}
_LOCK = threading.Lock()


def _prime(name, args):
    """The entry point of the driver ``name`` of :mod:`~motordyn.dynamics.ga.compiled.kernels_one`, compiled
    (or loaded from the cache) for the types of ``args``, canonical arrays made for it; ``None``
    where it does not compile."""
    with _LOCK:
        if name not in _ENTRY:
            from motordyn.dynamics.ga.compiled import background, kernels_one
            from motordyn.dynamics.ga.compiled.kernel_cache import first_call
            kernel = kernels_one.SERIAL[name]
            if background.pending(kernel, args, (kernels_one.__name__, "SERIAL", name), name):
                return PENDING                        # compiling in the background
            try:
                first_call(kernel, args, name)
                _ENTRY[name] = kernel.overloads[tuple(kernel.typeof_pyval(a) for a in args)].entry_point
                background.mark(kernel, args)
            except Exception as e:                    # noqa: BLE001 - any compile failure falls back
                _ENTRY[name] = None
                warnings.warn(f"motordyn's one-state kernel {name!r} failed to compile ({e!r}); one-state "
                              "calls take the general path (same results, slower)",
                              KernelFallbackWarning, stacklevel=6)
        return _ENTRY[name]


def packed_one(dyn):
    """The packed robot of the one-state drivers (:func:`motordyn.dynamics.ga.compiled.kernels_one.packed_one`) of ``dyn``.

    Parameters
    ----------
    dyn : FastGADynamics

    Returns
    -------
    tuple
    """
    from motordyn.dynamics.ga.compiled import kernels_one

    return kernels_one.packed_one(dyn._pk, dyn._inputs.quat[:, 0])


def lean_call(dyn, hook):
    """The lean one-state call of ``dyn`` for ``hook`` (a key of :data:`HOOKS`), its driver primed.

    :class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics` computes each of its hooks ``_one_rnea(q, v, a)``,
    ``_one_mass(q)`` and ``_one_forward(q, v, tau)`` (of :class:`motordyn.dynamics.contract._interface.PublicInterface`)
    by this function at its first use, and keeps it.  Each lean call returns the result or ``None``
    (then the general path decides).  The first call of a process primes the driver
    (:func:`_prime`: compiled, or loaded from the cache).  Where the kernels do not make every
    joint motor themselves, where the driver does not compile, and for ``_one_forward`` where forward
    dynamics takes the ABA, the call always returns ``None``.

    Parameters
    ----------
    dyn : FastGADynamics
    hook : str

    Returns
    -------
    callable
    """
    from motordyn.dynamics.ga.aba import aba_applies
    from motordyn.dynamics.ga.compiled.tuning import ABA_MIN_DOF_COMPILED

    if hook not in HOOKS:
        raise ValueError(f"hook: expected one of {sorted(HOOKS)}, got {hook!r}")
    if dyn._numpy_motors or (hook == "_one_forward" and aba_applies(dyn, ABA_MIN_DOF_COMPILED)):
        return _none
    nd, empty, f64 = np.ndarray, np.empty, np.dtype(np.float64)
    nv, sq, sv, smm = dyn.nv, (dyn.nq,), (dyn.nv,), (dyn.nv, dyn.nv)
    sq1, sv1 = (1, dyn.nq), (1, dyn.nv)
    pk = dyn._pk_one
    tol = inputs.QUATERNION_TOLERANCE                  # (the priming calls' value; calls read it anew)
    zq, zv = np.zeros(sq), np.zeros(sv)

    def plain(x, shape):
        return type(x) is nd and x.shape == shape and x.dtype is f64 and x.flags.carray

    def state(entry, rule):
        """The lean call of ``τ(q, v, a)`` or (``rule``: with the singular-``M`` bound) ``q̈(q, v, τ)``:
        one state, or a batch of one ``(1, nq)``, ``(1, nv)`` (given as its row's views)."""
        def run(q, v, a, out):
            if rule:
                return entry(q, v, a, pk, inputs.QUATERNION_TOLERANCE, solve.MAX_CONDITION, out)
            return entry(q, v, a, pk, inputs.QUATERNION_TOLERANCE, out)

        def call(q, v, a):
            if (type(q) is nd and type(v) is nd and type(a) is nd and q.shape == sq and v.shape == sv
                    and a.shape == sv and q.dtype is f64 and v.dtype is f64 and a.dtype is f64
                    and q.flags.carray and v.flags.carray and a.flags.carray):
                out = empty(nv)
                total = run(q, v, a, out)
            elif plain(q, sq1) and plain(v, sv1) and plain(a, sv1):
                out = empty(sv1)
                total = run(q[0], v[0], a[0], out[0])
            else:
                return None
            return out if total - total == 0.0 else None  # (NaN: not finite, or a check failed)
        return call

    def mass(entry):
        def mass(q):
            if type(q) is nd and q.shape == sq and q.dtype is f64 and q.flags.carray:
                out = empty(smm)
                total = entry(q, pk, inputs.QUATERNION_TOLERANCE, out)
            elif plain(q, sq1):
                out = empty((1, nv, nv))
                total = entry(q[0], pk, inputs.QUATERNION_TOLERANCE, out[0])
            else:
                return None
            return out if total - total == 0.0 else None
        return mass

    make, name, args = {
        "_one_rnea": (lambda entry: state(entry, False), "rnea_state_one", (zq, zv, zv, pk, tol, empty(sv))),
        "_one_mass": (mass, "mass_state_one", (zq, pk, tol, empty(smm))),
        "_one_forward": (lambda entry: state(entry, True), "forward_state_one",
                         (zq, zv, zv, pk, tol, solve.MAX_CONDITION, empty(sv)))}[hook]
    entry = _prime(name, args)
    return entry if entry is PENDING else _none if entry is None else make(entry)


def _none(*xs):
    return None

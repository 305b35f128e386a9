"""The GA backend on compiled kernels (:mod:`motordyn.dynamics.ga.compiled.kernels`), same interface and results.

:class:`FastGADynamics` replaces the numpy recursion's hot terms by numba kernels of the
same recursion, for every joint type; the readable :class:`~motordyn.dynamics.ga.reference.GADynamics`
stays the source of truth and the two are tested equal to 1e-12 relative.  Batches of at
least ``PARALLEL_BATCH`` states run on all cores, smaller ones on the caller's thread.  Inputs
reach the kernels C-contiguous, writable and float64, so each driver compiles once.  If a kernel fails to compile, the
numpy reference computes the term instead (one warning, :class:`KernelFallbackWarning`).
"""

from __future__ import annotations

import functools
import math
import warnings
from functools import cached_property

import numpy as np

from motordyn import algebra as ga
from motordyn.dynamics.ga.compiled import kernels as K
from motordyn.dynamics.ga.compiled import kernels_aba as KA
from motordyn.dynamics.ga.compiled import background, driver_one
from motordyn.dynamics.ga.compiled.driver_one import KernelFallbackWarning
from motordyn.dynamics.ga.compiled import kernels_derivatives as KD
from motordyn.dynamics.ga.compiled import kernels_simd as KS
from motordyn.dynamics.ga.compiled import kernels_simd_hamilton as KH
from motordyn.dynamics.ga.compiled import kernels_simd_solve as KL
from motordyn.dynamics.ga.compiled import kernels_whole_body as KW
from motordyn.dynamics.ga.compiled.kernels_algebra import BALL, FLOAT, MOTOR, PLANAR, SLIDE, TURN
from motordyn.dynamics.ga.compiled.kernel_cache import first_call
from motordyn.dynamics.ga.compiled.tuning import ABA_MIN_DOF_COMPILED, FRESH_PAGES_BYTES, PARALLEL_BATCH, STREAM_BYTES
from motordyn.dynamics.contract.solve import diagonal_rule, refuse, refused_any
from motordyn.dynamics.contract.base import Dynamics, _chunked, writes_into
from motordyn.dynamics.ga.reference import GADynamics
from motordyn.dynamics.ga.aba import aba_applies

__all__ = ["FastGADynamics", "KernelFallbackWarning"]


#: kernels that failed to compile in this process (the numpy reference serves them)
_FAILED = {}
#: driver → its compiled entry point, once it has run in this process (compiled or loaded
#: from the cache); calling that skips the dispatcher's typing of the arguments (~3 µs, most
#: of it the :class:`~motordyn.dynamics.ga.compiled.kernels.Robot` tuple), exact because :meth:`FastGADynamics._run`
#: always passes the same types (C-contiguous, writable float64 arrays, one ``Robot`` layout)
_READY = {}


def _entry_point(kernel, args):
    """The compiled entry point of ``kernel`` for the types of ``args`` (or the dispatcher itself).

    The dispatcher stands in where numba keeps no overload for exactly these types (an
    argument that it would convert), so a call never runs code compiled for other types.
    """
    sig = tuple(kernel.typeof_pyval(a) for a in args)
    cres = kernel.overloads.get(sig)
    return kernel if cres is None else cres.entry_point


#: joint types whose motors the kernels compute; any other runs :meth:`Joint.motor` in numpy
GROUP_KINDS = {"spherical": BALL, "floating": FLOAT, "planar": PLANAR}
#: one-line joint types: a turn ``exp(-½ θ L)`` about a line or a slide along it
LINE_KINDS = {"revolute": TURN, "continuous": TURN, "prismatic": SLIDE}


def _canonical(x):
    """``x`` as a C-contiguous, aligned, writable float64 array (one compiled signature per driver)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.flags.carray:
        return x                                      # the common case, in 0.1 µs
    x = np.ascontiguousarray(x, dtype=np.float64)
    return x if x.flags.writeable else x.copy()


_F64 = np.dtype(np.float64)
#: the frame references as the kernels number them
_REFERENCES = {"world": KW.WORLD, "local_world_aligned": KW.LOCAL_WORLD_ALIGNED, "local": KW.LOCAL}
def _compilations(m, name):
    """Driver ``name`` of module ``m`` for one state, for fewer than ``PARALLEL_BATCH`` states and for
    more: the ``*_one`` driver, else the small batches' one, for one state; for small batches the
    serial driver, or the parallel one in a block module (compiled parallel only,
    :func:`~motordyn.dynamics.ga.compiled.kernels_algebra.compiled`)."""
    small = m.SERIAL.get(name, m.PARALLEL[name])
    return m.SERIAL.get(name + "_one", small), small, m.PARALLEL[name]


#: driver name → its (one-state, small-batch, large-batch) compilations (:func:`_compilations`)
_DRIVERS = {name: _compilations(m, name) for m in (K, KA, KD, KS, KH, KL, KW) for name in m.PARALLEL}

#: the block terms, whose batch driver is parallel only (a batch below ``PARALLEL_BATCH`` runs it on one thread)
_PARALLEL_ONLY = frozenset(name for name, d in _DRIVERS.items() if d[1] is d[2])


#: numba's threading layer's own calls that read and set the calling thread's thread count, once
#: the layer runs (0.2 and 0.4 µs here, against 0.7 and 1.5 µs for ``numba.get_num_threads`` and
#: ``numba.set_num_threads``, which check their argument and the layer first)
_THREAD_CALLS = []


def _thread_count_calls():
    """The pair of :data:`_THREAD_CALLS`, or numba's public calls before the layer runs."""
    if not _THREAD_CALLS:
        import numba
        from numba.np.ufunc import parallel
        get, put = getattr(parallel, "_get_num_threads", None), getattr(parallel, "_set_num_threads", None)
        if not (callable(get) and callable(put)):
            return numba.get_num_threads, numba.set_num_threads
        _THREAD_CALLS[:] = get, put
    return _THREAD_CALLS


def _on_one_thread(entry, args):
    """``entry(*args)`` with the calling thread's numba thread count at one for the call.

    A batch smaller than ``PARALLEL_BATCH`` on a block term's driver (compiled parallel only,
    :func:`~motordyn.dynamics.ga.compiled.kernels_algebra.compiled`) runs on the calling thread, as
    a serial driver would: a worker of a process pool does not wait on threads of its own.
    """
    get, put = _thread_count_calls()
    n = get()
    put(1)
    try:
        entry(*args)
    finally:
        put(n)


def _robot(model, col, Gc, Gr):
    """The model's constant arrays for the kernels (:class:`motordyn.dynamics.ga.compiled.kernels.Robot`).

    Returns them and the ``(body, joint, q index)`` of the joints whose motors are
    precomputed (types outside :data:`GROUP_KINDS` and :data:`LINE_KINDS`), in their order.
    """
    nb = model.n_bodies
    if np.any(np.diff(col) < 0) or not np.array_equal(np.unique(col), np.arange(nb)):
        raise ValueError(f"{model.source}: every body needs its columns, in body order")
    kind, jq, jmu, joff = np.full(nb, MOTOR), np.zeros(nb, int), np.ones(nb), np.zeros(nb)
    lb, lq, lmu, loff = model.line_joints
    jq[lb], jmu[lb], joff[lb] = lq, lmu, loff
    for i, j in enumerate(model.joints):
        if i in lb:
            kind[i] = LINE_KINDS.get(j.kind, MOTOR)
            if kind[i] == MOTOR and model.mimic[i] is not None:
                raise ValueError(f"{model.source}: the kernels cannot couple a mimic joint of type {j.kind!r}")
        else:
            kind[i], jq[i] = GROUP_KINDS.get(j.kind, MOTOR), model.idx_q[i]
    numpy_motors = [(i, model.joints[i], model.idx_q[i]) for i in np.flatnonzero(kind == MOTOR)]
    motor = np.full(nb, -1)
    motor[[i for i, _, _ in numpy_motors]] = np.arange(len(numpy_motors))
    G = model.columns[2] if Gc is None else Gc
    gi = np.abs(G).argmax(axis=1)
    gm = G[np.arange(len(G)), gi]
    if not np.array_equal(np.eye(G.shape[1])[gi] * gm[:, None], G):
        raise ValueError(f"{model.source}: the kernels need one coupling coefficient per column")
    i64 = lambda x: np.ascontiguousarray(x, dtype=np.int64)          # noqa: E731
    f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)        # noqa: E731
    rb = K.Robot(i64(model.parent), i64(kind), i64(jq), f64(jmu), f64(joff), f64(model.frames),
                 i64(motor), i64(np.searchsorted(col, np.arange(nb + 1))), i64(col),
                 f64(model.columns[0]), i64(gi), f64(gm), Gc is None, f64(model.mass), f64(model.com),
                 f64(model.inertia_com), f64(Gr), f64(model.gravity), f64(model.armature))
    return rb, numpy_motors


class _LeanHook:
    """The lean one-state call ``hook`` of :mod:`~motordyn.dynamics.ga.compiled.driver_one`, made at the
    first call on one state (or a batch of one) and then kept in the instance's ``__dict__`` (a
    non-data descriptor: the kept value wins).  A batch call never makes it, so a batch does not
    compile the one-state driver; while that driver compiles in the background the hook is not kept."""

    def __init__(self, hook):
        self.hook = hook

    def __get__(self, dyn, cls=None):
        return self if dyn is None else functools.partial(self._first, dyn)

    def _first(self, dyn, q, *xs):
        if np.ndim(q) != 1 and np.shape(q)[:1] != (1,):
            return None                               # a batch: the general path
        call = driver_one.lean_call(dyn, self.hook)
        if call is not driver_one.PENDING:
            dyn.__dict__[self.hook] = call
        return call(q, *xs)


class FastGADynamics(GADynamics):
    """:class:`GADynamics` with its recursions compiled by numba (``pip install motordyn[fast]``).

    Parameters
    ----------
    model : RobotModel
    """


    #: the compiled terms run their own kinematics: no numpy pass to share
    _terms = Dynamics._terms

    def __init__(self, model):
        super().__init__(model)
        self._rb, self._numpy_motors = _robot(model, self._col, self._Gc, self._Gr)
        self._pk = K.pack(self._rb)                    # what the drivers take
        self._pk_free = K.pack(self._rb._replace(Gr=np.zeros(6)))   # the same robot without gravity
        self._em1 = np.empty((1, 0, 8))                # one state's motors when the kernels make all

    # ------------------------------------------------------------ the lean one-state calls (driver_one.py)
    # Each hook of PublicInterface is computed at its first use and kept in the instance's __dict__
    # (as a cached_property keeps it): later calls find it there, as fast as an attribute.  While
    # its driver compiles in the background the hook is made anew at each use, and not kept.
    # Nothing of it is pickled: an unpickled or copied FastGADynamics is rebuilt from its model
    # (Dynamics.__reduce__).
    @cached_property
    def _pk_one(self):
        """The packed robot of the one-state drivers (:mod:`~motordyn.dynamics.ga.compiled.kernels_one`)."""
        return driver_one.packed_one(self)

    _one_rnea = _LeanHook("_one_rnea")
    _one_mass = _LeanHook("_one_mass")
    _one_forward = _LeanHook("_one_forward")

    # ------------------------------------------------------------ calling the kernels
    def kernel_robot(self):
        """The robot as the compiled kernels take it, for compiled code built on them.

        Returns
        -------
        Robot or None
            The packed robot (:mod:`motordyn.dynamics.ga.compiled.kernels_robot`), or ``None``
            where the kernels do not compute every joint's motor themselves (a joint type
            they do not know: its motor comes from numpy at each call).  The compiled closed
            loop (:mod:`motordyn.control.rollout`) takes it.
        """
        return None if self._numpy_motors else self._rb

    def _motors(self, q):
        """Joint motors ``F Q(q) F̃`` of the joints the kernels do not know, (B, k, 8)."""
        if not self._numpy_motors:
            return self._em1 if len(q) == 1 else np.empty((len(q), 0, 8))
        Em = np.empty((len(q), len(self._numpy_motors), 8))
        for k, (i, j, iq) in enumerate(self._numpy_motors):
            F = self.model.frames[i]
            Em[:, k] = ga.gp(ga.gp(F, j.motor(q[:, iq:iq + j.nq])), ga.reverse(F))
        return Em

    def _run(self, name, q, inputs, outputs, pk=None):
        """Run driver ``name`` on ``q`` (its motors added), the other ``inputs`` and ``outputs``
        (on the packed robot ``pk``, by default the model's own).

        Returns ``False`` where the driver cannot be compiled in this process (the caller
        then computes the term with the numpy reference).
        """
        if name in _FAILED:
            return False
        B = len(q)
        kernel = _DRIVERS[name][0 if B == 1 else 1 if B < PARALLEL_BATCH else 2]
        q = _canonical(q)
        args = (q, self._motors(q), *map(_canonical, inputs), self._pk if pk is None else pk, *outputs)
        entry = _READY.get(kernel)
        if entry is not None:
            if 1 < B < PARALLEL_BATCH and name in _PARALLEL_ONLY:
                _on_one_thread(entry, args)
            else:
                entry(*args)
            return True
        if background.pending(kernel, args, (__name__, "_DRIVERS", name, _DRIVERS[name].index(kernel)), name):
            return False                              # compiling in the background: the reference
        try:
            first_call(kernel, args, name)            # compiles, or loads (or repairs) the cache
        except Exception as e:                        # noqa: BLE001 - any compile failure falls back
            _FAILED[name] = repr(e)
            warnings.warn(f"motordyn's compiled kernel {name!r} failed to compile ({e!r}); the numpy "
                          "reference recursion computes it instead (same results, slower)",
                          KernelFallbackWarning, stacklevel=4)
            return False
        _READY[kernel] = _entry_point(kernel, args)
        background.mark(kernel, args)
        return True

    def _reference(self, term, *xs):
        """The numpy reference ``term`` on ``xs``, chunk by chunk (a kernel that did not compile).

        The compiled terms run a batch in one call (their scratch is per block of states);
        the numpy recursion they fall back to needs chunks to keep its memory bounded.
        """
        return _chunked(lambda *c: term(self, *c), xs, len(xs[0]), self.chunk_states())

    def _check(self, q, diag):
        """Raise, by the one rule of :mod:`motordyn.dynamics.contract.solve`, where the Cholesky diagonal shows a bad M."""
        if refused_any(diag):
            refuse(q, diagonal_rule(diag[:, 0], diag[:, 1]), self.source)

    # ------------------------------------------------------------ terms
    @writes_into(bounded=True)
    def _rnea(self, q, v, a, out=None):
        out = np.empty((len(q), self.nv)) if out is None else out
        return out if self._run("rnea", q, (v, a), (out,)) else self._reference(GADynamics._rnea, q, v, a)

    @writes_into(bounded=True)
    def _gravity(self, q, out=None):
        z = np.zeros((len(q), self.nv))
        return self._rnea(q, z, z, out)

    @writes_into(bounded=True)
    def _mass(self, q, out=None):
        shape = (len(q), self.nv, self.nv)
        nbytes = 8 * math.prod(shape)                    # above the caches: streamed, unless new
        stream = nbytes > STREAM_BYTES and (out is not None or nbytes <= FRESH_PAGES_BYTES)
        out = np.empty(shape) if out is None else out
        return out if self._run("mass_matrix", q, (), (out, stream)) else self._reference(GADynamics._mass, q)

    @writes_into(bounded=True)
    def _coriolis(self, q, v, out=None):
        out = np.empty((len(q), self.nv, self.nv)) if out is None else out
        return out if self._run("coriolis", q, (v,), (out,)) else self._reference(GADynamics._coriolis, q, v)

    @writes_into(bounded=True)
    def _forward(self, q, v, tau, out=None):
        out = np.empty((len(q), self.nv)) if out is None else out
        diag = np.empty((len(q), 2))
        if (aba_applies(self, ABA_MIN_DOF_COMPILED) and self._run("aba", q, (v, tau), (out, diag))
                and not refused_any(diag)):
            return out                                # a refused pivot: the Cholesky route decides
        if not self._run("forward", q, (v, tau), (out, diag)):
            return self._reference(GADynamics._forward, q, v, tau)
        self._check(q, diag)
        return out

    def _free_aba(self, q, b, out, diag):
        """Whether ``out = M⁻¹ b`` came from the ABA (``q̈`` at ``v = 0``, ``τ = b``, no gravity): only
        where ``forward_dynamics`` takes it, and where no pivot was refused."""
        return (aba_applies(self, ABA_MIN_DOF_COMPILED)
                and self._run("aba", q, (np.zeros_like(out), b), (out, diag), self._pk_free)
                and not refused_any(diag))

    def _mass_solve(self, q, b):
        out, diag = np.empty((len(q), self.nv)), np.empty((len(q), 2))
        if self._free_aba(q, b, out, diag):
            return out
        if not self._run("mass_solve", q, (b,), (out, diag)):
            return GADynamics._mass_solve(self, q, b)
        self._check(q, diag)
        return out

    def _hamilton(self, q, p):
        """``(∂H/∂q, ṗ - τ, q̇)`` from the kernels, or ``None`` (no compiled kernel).

        Where ``forward_dynamics`` takes the ABA, ``q̇ = M⁻¹ p`` is its ``q̈`` at ``v = 0``, ``τ = p``
        and no gravity, and the Hamilton kernel takes it as given; a refused pivot leaves the
        decision to the Cholesky route, as in :meth:`_forward`.
        """
        dq, pd, qd = np.empty((3, len(q), self.nv))
        diag = np.empty((len(q), 2))
        if not self._run("hamilton", q, (p,), (self._free_aba(q, p, qd, diag), dq, pd, qd, diag)):
            return None
        self._check(q, diag)
        return dq, pd, qd

    def _hamiltonian_gradient(self, q, p):
        h = self._hamilton(q, p)
        return GADynamics._hamiltonian_gradient(self, q, p) if h is None else (h[0], h[2])

    def _momentum_rate(self, q, p, tau):
        h = self._hamilton(q, p)
        return GADynamics._momentum_rate(self, q, p, tau) if h is None else tau + h[1]

    @writes_into(bounded=True)
    def _momenta(self, q, v, out=None):
        out = np.empty((len(q), self.nv)) if out is None else out
        return out if self._run("momenta", q, (v,), (out,)) else self._reference(GADynamics._momenta, q, v)

    def _body_energies(self, q, v):
        nb = self.model.n_bodies
        T, V = np.empty((len(q), nb)), np.empty((len(q), nb))
        return (T, V) if self._run("energies", q, (v,), (T, V)) else GADynamics._body_energies(self, q, v)

    # ------------------------------------------------------------ derivatives (kernels_derivatives.py)
    def _rnea_derivatives(self, q, v, a):
        dq, dv = np.empty((2, len(q), self.nv, self.nv))
        if self._run("rnea_derivatives", q, (v, a), (dq, dv)):
            return dq, dv
        return GADynamics._rnea_derivatives(self, q, v, a)

    def _gravity_derivative(self, q):
        dg = np.empty((len(q), self.nv, self.nv))
        return dg if self._run("gravity_derivative", q, (), (dg,)) else GADynamics._gravity_derivative(self, q)

    def _forward_derivatives(self, q, v, tau):
        dq, dv, Minv = np.empty((3, len(q), self.nv, self.nv))
        diag = np.empty((len(q), 2))
        if not self._run("forward_derivatives", q, (v, tau), (dq, dv, Minv, diag)):
            return GADynamics._forward_derivatives(self, q, v, tau)
        self._check(q, diag)
        return dq, dv, Minv

    def _hamiltonian_blocks(self, q, p):
        out = np.empty((6, len(q), self.nv, self.nv))
        diag = np.empty((len(q), 2))
        if not self._run("hamiltonian_blocks", q, (p,), (*out, diag)):
            return GADynamics._hamiltonian_blocks(self, q, p)
        self._check(q, diag)
        return tuple(out)

    def _jacobians(self, q, frame):
        J = np.zeros((len(q), self.model.n_bodies, 6, self.nv))
        if self._run("jacobians", q, (), (frame != "world", J)):
            return J
        return GADynamics._jacobians(self, q, frame)

    def _jacobians_dot(self, q, v, frame):
        J = np.zeros((len(q), self.model.n_bodies, 6, self.nv))
        if self._run("jacobians_dot", q, (v,), (frame != "world", J)):
            return J
        return GADynamics._jacobians_dot(self, q, v, frame)

    # ------------------------------------------------------------ whole-body terms (kernels_whole_body.py)
    def _frame_row(self, k, code):
        """Frame ``k`` as the kernels take it: ``[body, code, H_f]`` (``code`` a reference or a size)."""
        return np.concatenate([[self.model.frame_table.body[k], code], self._frame_home[k]])

    def _frame_jacobian(self, q, k, reference):
        J = np.empty((len(q), 6, self.nv))
        if self._run("frame_jacobian", q, (self._frame_row(k, _REFERENCES[reference]),), (J,)):
            return J
        return GADynamics._frame_jacobian(self, q, k, reference)

    def _centroidal_map(self, q):
        Ag = np.empty((len(q), 6, self.nv))
        if self._run("centroidal_map", q, (), (Ag,)):
            return Ag
        return GADynamics._centroidal_map(self, q)

    def _contact_dynamics(self, q, v, tau, contacts, ks, b):
        if not contacts:
            return GADynamics._contact_dynamics(self, q, v, tau, contacts, ks, b)
        rows = np.array([self._frame_row(k, c.size) for c, k in zip(contacts, ks)])
        B, m = len(q), int(rows[:, 1].sum())
        qdd, lam, diag = np.empty((B, self.nv)), np.empty((B, m)), np.empty((B, 4))
        bacc = np.zeros((B, m)) if b is None else b
        M, h = self._mass(q), self._rnea(q, v, np.zeros_like(v))     # the batch kernels: M and h = τ(q, v, 0)
        if not self._run("contact_dynamics", q, (v, tau, bacc, rows, M, h), (qdd, lam, diag)):
            return GADynamics._contact_dynamics(self, q, v, tau, contacts, ks, b)
        self._check(q, diag[:, :2])
        if refused_any(diag[:, 2:]):                 # redundant contacts: the reference names them
            return GADynamics._contact_dynamics(self, q, v, tau, contacts, ks, b)
        return qdd, lam

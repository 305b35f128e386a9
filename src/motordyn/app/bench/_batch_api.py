"""The second anchor: Pinocchio's own batch API (``pin.ModelPool``, ``pin.*InParallel``).

Pinocchio evaluates a whole batch in C++ with ``pin.rneaInParallel(threads, pool, q, v, a,
out)`` and ``pin.abaInParallel(threads, pool, q, v, tau, out)``, on column-major
(Fortran-ordered) batches ``q`` of shape ``(model.nq, B)`` and ``v, a, tau, out`` of shape
``(model.nv, B)``, with a ``pin.ModelPool`` of one model/data pair per thread.  There it
is compared with the GA at the same thread count (``numba.set_num_threads``).  The other
terms (``crba``, ``computeCoriolisMatrix``, the Hamiltonian gradient) have no batch
function: their anchor stays the per-call Python loop.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from motordyn.app.bench._config import API_OPS, API_THREADS

#: the Pinocchio batch function of each op, and which of the states it reads after ``q, v``
_CALL = {"inverse_dynamics": ("rneaInParallel", "a"), "forward_dynamics": ("abaInParallel", "tau")}


def has_batch_api(op, mimic=False):
    """Whether ``op`` gets the batch-API anchor (``forward_dynamics`` not for a mimic robot).

    Parameters
    ----------
    op : str
        A :data:`~motordyn.app.bench.OPS` name.
    mimic : bool
        The robot has mimic joints: ``pin.abaInParallel`` on Pinocchio's model of
        independent joints ignores the coupling, so its forward dynamics is another model's.

    Returns
    -------
    bool
    """
    return op in API_OPS and not (mimic and op == "forward_dynamics")


def thread_counts():
    """The counts of :data:`API_THREADS` numba can run (all of them up to ``NUMBA_NUM_THREADS``)."""
    if importlib.util.find_spec("numba") is None:
        return API_THREADS[:1]
    import numba
    return tuple(t for t in API_THREADS if t <= numba.config.NUMBA_NUM_THREADS)


def with_threads(fn, threads):
    """``fn`` run with numba limited to ``threads`` threads (restored afterwards)."""
    if importlib.util.find_spec("numba") is None:
        return fn
    import numba

    def call():
        n = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            return fn()
        finally:
            numba.set_num_threads(n)
    return call


def column_major(rows):
    """States ``(B, k)`` (an array, or a list of vectors) → a Fortran-ordered ``(k, B)`` array."""
    return np.asfortranarray(np.asarray(rows, dtype=float).T)


class PinBatch:
    """One batch in the layout of Pinocchio's batch API, with its model pool and output.

    Parameters
    ----------
    model : pinocchio.Model
    q : array_like, (B, model.nq)
        Configurations in Pinocchio's format.
    v, a, tau : array_like, (B, model.nv)
        In Pinocchio's velocity order.
    pool_size : int
        Model/data pairs of the pool: at least the largest thread count used.
    """

    def __init__(self, model, q, v, a, tau, pool_size=max(API_THREADS)):
        import pinocchio as pin
        self.pool = pin.ModelPool(model, int(pool_size))
        self.states = {"q": column_major(q), "v": column_major(v), "a": column_major(a),
                       "tau": column_major(tau)}
        self.B = self.states["q"].shape[1]
        self.out = np.zeros((model.nv, self.B), order="F")

    def call(self, op, threads):
        """A no-argument callable: the batch function of ``op`` on ``threads`` threads into ``out``."""
        import pinocchio as pin
        name, last = _CALL[op]
        fn, pool, out = getattr(pin, name), self.pool, self.out
        q, v, x = self.states["q"], self.states["v"], self.states[last]
        return lambda: fn(threads, pool, q, v, x, out)


def calls(op, robot, P, ga_call, threads):
    """Named callables of the batch-API comparison of one op: ``ga{t}`` and ``api{t}`` per thread count.

    Parameters
    ----------
    op : str
    robot : motordyn.app.bench._measure._Robot
    P : dict
        Pinocchio-format state rows of the batch (``q, v, a, tau``).
    ga_call : callable
        The GA call of ``op`` on the same batch.
    threads : sequence of int

    Returns
    -------
    dict
        ``{}`` when :func:`has_batch_api` says no.
    """
    if not has_batch_api(op, bool(robot.ga.model.mimic_names)):
        return {}
    batch = PinBatch(robot.model, P["q"], P["v"], P["a"], P["tau"], max(threads))
    out = {}
    for t in threads:
        out[f"ga{t}"] = with_threads(ga_call, t)
        out[f"api{t}"] = batch.call(op, t)
    return out


def row_fields(t):
    """The batch-API columns of a row from the seconds per state ``t`` (keys of :func:`calls`).

    ``ratio_api{k} = ga{k} / api{k}``: the GA over Pinocchio's batch API, both on ``k``
    threads; ``None`` where not measured.
    """
    us = {k: (None if t.get(k) is None else t[k] * 1e6) for k in t}
    out = {}
    for k in API_THREADS:
        ga, api = us.get(f"ga{k}"), us.get(f"api{k}")
        if k != 1:                                  # ga1_us_per_state is the row's 1-thread column
            out[f"ga{k}_us_per_state"] = ga
        out[f"pin_api{k}_us_per_state"] = api
        out[f"ratio_api{k}"] = None if ga is None or api is None else ga / api
    return out

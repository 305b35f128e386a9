"""Validation of the arrays a :class:`~motordyn.Dynamics` method takes.

One rule for every backend: each argument is one state ``(k,)`` or a batch ``(B, k)``;
real numbers only (no strings, dates, masked or complex arrays), finite; single states
broadcast against batches.  Quaternion blocks of ``q`` must be unit (to 1e-6; they are
then normalized).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["all_finite", "as_states", "Validator"]

#: up to this many entries per argument, finiteness is checked entry by entry on Python floats
#: (about 1 µs for a state, against 3-4 µs for numpy's reductions on tiny arrays)
_SMALL = 256
#: a quaternion block of q whose norm is further than this from 1 is refused
QUATERNION_TOLERANCE = 1e-6


def all_finite(*xs):
    """Whether every entry of the arrays is finite: one sum each on the common path.

    Parameters
    ----------
    *xs : ndarray

    Returns
    -------
    bool
    """
    total = 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        for x in xs:
            total += x.sum()
    return math.isfinite(total) or all(np.isfinite(x).all() for x in xs)


def _small_finite(xs):
    """:func:`all_finite` for small arrays, on Python floats: one sum, entry by entry only
    where the sum is not finite (a NaN or inf, or finite entries whose sum overflows)."""
    total = 0.0
    for x in xs:
        total += sum(x.ravel().tolist())
    return math.isfinite(total) or all(all(map(math.isfinite, x.ravel().tolist())) for x in xs)


def _real_array(name, x):
    """``x`` as a float array, refusing what is not a real number."""
    if isinstance(x, np.ma.MaskedArray):
        raise ValueError(f"{name}: masked arrays are not accepted (the mask would be ignored)")
    a = np.asarray(x)
    if a.dtype.kind in "biuf":
        return a.astype(float, copy=False)
    if a.dtype.kind == "c":
        raise ValueError(f"{name}: complex values are not accepted")
    raise ValueError(f"{name}: expected real numbers, got an array of dtype {a.dtype}")


def as_states(name, x, k):
    """``x`` as a float array of shape (k,) or (B, k), naming ``name`` on failure.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    x : array_like
    k : int
        The expected last dimension.

    Returns
    -------
    ndarray
    """
    a = _real_array(name, x)
    if a.ndim not in (1, 2) or a.shape[-1] != k:
        raise ValueError(f"{name}: expected shape ({k},) or (B, {k}), got {a.shape}")
    return a


class Validator:
    """Checks and batches the arguments of one robot's methods.

    Parameters
    ----------
    nq, nv : int
    quaternions : sequence of int
        Start of every unit-quaternion block of ``q``.
    """

    def __init__(self, nq, nv, quaternions=()):
        self.nq, self.nv = nq, nv
        self.quat = np.array([i + k for i in quaternions for k in range(4)], dtype=int).reshape(-1, 4)

    def __call__(self, sizes=None, **arrays):
        """Validate arguments; ``q``-named ones are (…, nq), those named in ``sizes`` (…, sizes[name]),
        the others (…, nv).

        Returns
        -------
        list of ndarray, shape (B, k), C-contiguous, and the batch size (``None`` when every
        argument was a single state).
        """
        sizes = sizes or {}
        one = self._one_state(arrays, sizes)
        if one is not None:
            return one
        out, lead, small = [], None, True
        for name, x in arrays.items():
            k = sizes.get(name, self.nq if name[0] == "q" else self.nv)
            if type(x) is np.ndarray and x.dtype.char == "d" and x.ndim in (1, 2) and x.shape[-1] == k:
                a = x                                 # the common case: no conversion
            else:
                a = as_states(name, x, k)
            if a.ndim == 2:
                if lead is not None and lead != a.shape[0]:
                    raise ValueError(f"{name}: batch size {a.shape[0]} does not match {lead}")
                lead = a.shape[0]
            small = small and a.size <= _SMALL
            out.append(a)
        finite = _small_finite(out) if small else all_finite(*out)
        if not finite:                           # one check for all; then name the argument
            name, x = next((nm, x) for nm, x in zip(arrays, out) if not np.all(np.isfinite(x)))
            bad = np.argwhere(~np.isfinite(x))[0]
            raise ValueError(f"{name}: contains NaN or inf (at index {tuple(int(i) for i in bad)})")
        if lead is None:
            out = [x[None] for x in out]
        else:
            out = [x if x.ndim == 2 and x.flags.c_contiguous else
                   np.ascontiguousarray(x) if x.ndim == 2 else np.tile(x, (lead, 1)) for x in out]
        if self.quat.size:
            out = [self._unit(nm, x) if nm[0] == "q" else x for nm, x in zip(arrays, out)]
        return out, lead

    def _one_state(self, arrays, sizes=None):
        """The fast path of one state: every argument a finite float64 ndarray of shape (k,) or (1, k).

        Returns the (1, k) arrays and the batch size (``None`` where every argument was (k,),
        else 1), or ``None`` where any argument is something else (then the general path
        converts it, or names what is wrong).
        """
        total, lead, out, sizes = 0.0, None, [], sizes or {}
        for name, x in arrays.items():
            if type(x) is not np.ndarray or x.dtype.char != "d":
                return None
            k = sizes.get(name, self.nq if name[0] == "q" else self.nv)
            if x.shape == (k,):
                out.append(x[None])
                row = x
            elif x.shape == (1, k) and x.flags.c_contiguous:
                out.append(x)
                row, lead = x[0], 1
            else:
                return None
            total += sum(row.tolist())
        if not math.isfinite(total):                  # a NaN or inf, or an overflow: the general path
            return None
        if self.quat.size:
            out = [self._unit(nm, x) if nm[0] == "q" else x for nm, x in zip(arrays, out)]
        return out, lead

    def _unit(self, name, q):
        """Normalize the quaternion blocks of ``q``, refusing ones that are not unit."""
        if len(q) == 1:                               # one state: on Python floats (µs less)
            row = q[0].tolist()
            norms = [math.sqrt(sum(row[i] * row[i] for i in blk)) for blk in self.quat.tolist()]
            if all(abs(n - 1.0) <= QUATERNION_TOLERANCE for n in norms):
                for blk, n in zip(self.quat.tolist(), norms):
                    row[blk[0]:blk[0] + 4] = [row[i] / n for i in blk]
                return np.array([row])
        norms = np.linalg.norm(q[:, self.quat], axis=-1)                    # (B, k)
        off = np.abs(norms - 1.0) > QUATERNION_TOLERANCE
        if off.any():
            b, k = np.argwhere(off)[0]
            raise ValueError(f"{name}: the quaternion q[{self.quat[k, 0]}:{self.quat[k, 0] + 4}] has norm "
                             f"{norms[b, k]:.9g}, not 1 (batch index {b}); quaternions are (x, y, z, w)")
        q = q.copy()
        q[:, self.quat] /= norms[..., None]
        return q

"""The first call of a compiled kernel in a process, and the repair of an unreadable cache entry.

numba compiles a kernel at its first call in a process, or loads it from its on-disk cache
(:data:`motordyn.dynamics.ga.compiled.kernels_algebra.CACHE`).  Several processes may fill one cache at
once: numba writes each entry to a temporary file and renames it into place.  An entry that
cannot be read (a truncated or corrupted file) makes numba raise while unpickling it;
:func:`first_call` then drops the entry, recompiles the kernel (which writes a good entry) and
warns once.  This module holds no compiled code, so editing it recompiles nothing.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from motordyn.dynamics.ga.compiled.kernels_algebra import CACHE

__all__ = ["CacheRepairWarning", "first_call"]


class CacheRepairWarning(RuntimeWarning):
    """A compiled kernel's entry in the on-disk cache could not be read; it was recompiled."""


_CACHING_PY = str(Path("numba", "core", "caching.py"))


def _from_cache(e):
    """Whether the exception ``e`` was raised while numba read its on-disk cache."""
    tb = e.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.endswith(_CACHING_PY):
            return True
        tb = tb.tb_next
    return False


def first_call(kernel, args, name):
    """Call the numba dispatcher ``kernel`` on ``args`` the first time in a process.

    The call compiles ``kernel`` or loads it from the on-disk cache.  A cache entry that cannot
    be read (a truncated or corrupted file: numba raises while unpickling it) is dropped and the
    kernel recompiled, which writes a good entry in its place, with one
    :class:`CacheRepairWarning`; any other failure propagates (the caller falls back).

    Parameters
    ----------
    kernel : numba.core.registry.CPUDispatcher
        A driver compiled with ``cache=True`` (:func:`compiled`).
    args : tuple
        Its arguments.
    name : str
        The kernel's name in the warning (the term it computes).

    Returns
    -------
    object
        What ``kernel`` returns.
    """
    try:
        return kernel(*args)
    except Exception as e:                              # noqa: BLE001 - sorted below
        if not (CACHE and _from_cache(e)):
            raise
        kernel._cache.flush()                           # numba's own Cache.flush: an empty index
        warnings.warn(f"motordyn's compiled kernel {name!r} could not be read from numba's cache in "
                      f"{kernel.stats.cache_path} ({type(e).__name__}: {e}); it was recompiled and its "
                      "cache entry rewritten", CacheRepairWarning, stacklevel=3)
        return kernel(*args)

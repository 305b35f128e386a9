"""Compiling the kernels in the background: a first result at once, the compiled speed minutes later.

A numba kernel compiles at its first call in a process unless numba's on-disk cache holds it:
for the GA backend 9 to 90 s a kernel on a 2-core machine, and 661-723 s for all of them
(``motordyn warmup``).  So that no user waits for it, a kernel that is neither compiled in this process nor in
the cache is not compiled in the caller's thread.  Instead:

1. its first call is computed by the numpy reference recursion (the same results, to the
   tests' 1e-12; tens of times slower), and one :class:`KernelsCompilingWarning` says so;
2. a compiler process is started in the background (at the lowest priority, in a new
   session: it outlives the caller), which compiles the kernels asked for, in the order asked,
   into numba's cache, then exits;
3. every later call looks for the kernel's *ready* mark next to its cache entry (one
   ``stat``), and from the first call after the mark appears, loads the kernel from the
   cache (well under a second) and runs compiled.

Which kernel is ready is recorded in the kernel's cache folder (``kernel.stats.cache_path``):
``motordyn-ready-<key>`` for a kernel in the cache (written by whichever process compiled or
loaded it), ``motordyn-want-<key>`` for one asked for, ``motordyn-failed-<key>`` for one the
compiler could not compile, or died on twice (the caller then compiles it itself, and falls
back to the reference as before where that fails too), ``motordyn-trying-<key>`` for the one
being compiled;
``motordyn-compile.lock`` is held by the running compiler, and ``motordyn-compile.log`` keeps
its output.  The key is a digest of everything numba's cache keys an entry by (the kernel's
name, which carries the digest of its sources, its bytecode, its source file's stamp, the
argument types, the CPU and numba's and Python's versions), so a mark does not outlive the code
it was made for.  (Where a cache entry was deleted and its mark kept, the caller compiles the
kernel itself, as in the foreground mode.)

The environment variable ``MOTORDYN_COMPILE`` chooses:

- ``background`` (the default): as above;
- ``foreground``: compile in the calling thread at the first call, and wait (the test suite,
  the benchmarks, and ``motordyn warmup``'s workers use this).

Where numba cannot cache (no writable cache folder) or the platform has no ``fcntl`` file
locks, kernels compile in the foreground whatever the setting.  This module holds no numba
code and imports none: editing it recompiles nothing, and importing it needs no numba.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import os
import pickle
import subprocess
import sys
import threading
import time
import traceback
import warnings
from pathlib import Path

try:
    import fcntl
except ImportError:                                  # pragma: no cover - not POSIX
    fcntl = None

__all__ = ["KernelsCompilingWarning", "MODES", "mode", "foreground", "pending", "mark", "compiling", "wait", "main"]

#: the values of ``MOTORDYN_COMPILE``
MODES = ("background", "foreground")
_LOCK_FILE, _LOG_FILE = "motordyn-compile.lock", "motordyn-compile.log"


class KernelsCompilingWarning(UserWarning):
    """A compiled kernel is compiling in the background; the numpy reference computes meanwhile."""


def mode():
    """The compile mode, from ``MOTORDYN_COMPILE`` (read at each decision): one of :data:`MODES`.

    Returns
    -------
    str
        ``"background"`` or ``"foreground"``; ``"foreground"`` wherever the background cannot
        keep its work (no on-disk cache, no file locks).
    """
    value = os.environ.get("MOTORDYN_COMPILE", "background").strip().lower() or "background"
    if value not in MODES:
        raise ValueError(f"MOTORDYN_COMPILE: expected one of {', '.join(MODES)}, got {value!r}")
    from motordyn.dynamics.ga.compiled.kernels_algebra import CACHE

    return value if CACHE and fcntl is not None else "foreground"


@contextlib.contextmanager
def foreground():
    """Within this context, kernels compile at their first call, in the calling thread (for
    timings, which must not time the numpy reference; ``MOTORDYN_COMPILE`` is restored after)."""
    before = os.environ.get("MOTORDYN_COMPILE")
    os.environ["MOTORDYN_COMPILE"] = "foreground"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MOTORDYN_COMPILE", None)
        else:
            os.environ["MOTORDYN_COMPILE"] = before


def _key(kernel, sig):
    """The digest naming the marks of ``kernel`` compiled for the argument types ``sig``."""
    import numba

    f = kernel.py_func
    st = os.stat(f.__code__.co_filename)
    parts = (f.__module__, f.__qualname__, str(tuple(sig)), kernel.targetctx.codegen().magic_tuple(),
             hashlib.sha256(f.__code__.co_code).hexdigest(), st.st_mtime_ns, st.st_size,
             numba.__version__, sys.version)
    return hashlib.sha1(repr(parts).encode()).hexdigest()[:20]


def _sig(kernel, args):
    return tuple(kernel.typeof_pyval(a) for a in args)


#: (folder, key) → term, of the kernels this process asked for
_ASKED = {}
#: folder → when this process last started its compiler (it takes a second to lock the folder)
_STARTED = {}
#: seconds before a folder whose compiler was started but holds no lock gets another
RESTART_S = 30.0
_GUARD = threading.Lock()
_WARNED = []


def mark(kernel, args):
    """Record that ``kernel`` for the types of ``args`` is in numba's cache (after its first call).

    Parameters
    ----------
    kernel : numba.core.registry.CPUDispatcher
    args : tuple
    """
    from motordyn.dynamics.ga.compiled.kernels_algebra import CACHE

    if CACHE:
        folder = Path(kernel.stats.cache_path)
        try:
            (folder / f"motordyn-ready-{_key(kernel, _sig(kernel, args))}").touch()
        except OSError:                              # a cache folder that stopped being writable
            pass


def pending(kernel, args, where, name):
    """Whether ``kernel`` on ``args`` is still compiling in the background (the caller then
    computes its term with the numpy reference).

    ``False`` in the foreground mode, and wherever the kernel is ready in the cache or the
    background compiler failed on it: the caller then calls it (which compiles it, or loads it
    from the cache) and :func:`mark` s it.  ``True`` otherwise, after asking the background
    compiler for it (started if none is running) and, once in a process, warning.

    Parameters
    ----------
    kernel : numba.core.registry.CPUDispatcher
    args : tuple
        Its arguments (only their types matter).
    where : tuple
        Where the compiler finds the kernel: ``(module, attribute, key, ...)`` for
        ``importlib.import_module(module).attribute[key]...``.
    name : str
        The term, for the warning.

    Returns
    -------
    bool
    """
    if mode() == "foreground":
        return False
    sig = _sig(kernel, args)
    folder, key = Path(kernel.stats.cache_path), _key(kernel, sig)
    if (folder / f"motordyn-ready-{key}").exists() or (folder / f"motordyn-failed-{key}").exists():
        _ASKED.pop((folder, key), None)
        return False
    with _GUARD:
        if (folder, key) not in _ASKED:
            _ASKED[(folder, key)] = name
            want = folder / f"motordyn-want-{key}"
            folder.mkdir(parents=True, exist_ok=True)
            tmp = want.with_name(f"{want.name}.{os.getpid()}.tmp")
            tmp.write_bytes(pickle.dumps({"where": tuple(where), "sig": sig, "key": key}))
            os.replace(tmp, want)
        pid = _start(folder)
        if not _WARNED:
            _WARNED.append(name)
            warnings.warn(
                f"motordyn's compiled kernel {name!r} is not in numba's cache yet: it is compiling in the "
                f"background{'' if pid is None else f' (process {pid})'}, into {folder}; until it is ready "
                "the numpy reference computes this term (the same results, slower). Set "
                "MOTORDYN_COMPILE=foreground to compile at the first call and wait instead",
                KernelsCompilingWarning, stacklevel=5)
    return True


def compiling():
    """The terms this process asked the background compiler for that are not ready yet.

    Returns
    -------
    list of str
    """
    return sorted({name for (folder, key), name in _ASKED.items()
                   if not (folder / f"motordyn-ready-{key}").exists()
                   and not (folder / f"motordyn-failed-{key}").exists()})


def wait(timeout=None, poll=0.5):
    """Wait until every kernel this process asked the background compiler for is ready.

    Parameters
    ----------
    timeout : float, optional
        Seconds; default no limit.
    poll : float, optional
        Seconds between looks.

    Returns
    -------
    bool
        Whether all of them are ready (``False``: the timeout passed first).
    """
    t0 = time.monotonic()
    while compiling():
        if timeout is not None and time.monotonic() - t0 > timeout:
            return False
        for folder in {folder for folder, _ in _ASKED}:
            _start(folder)                           # (a compiler that died is replaced)
        time.sleep(poll)
    return True


def _held(folder):
    """Whether a compiler holds the lock of ``folder``."""
    with open(folder / _LOCK_FILE, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
        return False


def _start(folder):
    """Start the compiler of ``folder`` unless one runs or was just started; its process id, or ``None``."""
    if time.monotonic() - _STARTED.get(folder, -RESTART_S) < RESTART_S or _held(folder):
        return None
    _STARTED[folder] = time.monotonic()
    root = str(Path(__file__).resolve().parents[4])   # the folder that holds the motordyn package
    env = dict(os.environ, MOTORDYN_COMPILE="foreground",
               PYTHONPATH=os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])]))
    with open(folder / _LOG_FILE, "ab") as log:      # detached: started by a process that exits at once
        starter = subprocess.run(
            [sys.executable, "-c", "import subprocess, sys; print(subprocess.Popen(sys.argv[1:], "
             "start_new_session=True, stdin=subprocess.DEVNULL, stdout=sys.stderr, stderr=sys.stderr).pid)",
             sys.executable, "-m", __name__, str(folder)],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=log, env=env, check=False)
    out = starter.stdout.decode().strip()
    return int(out) if out.isdigit() else None


def _compile(folder, want):
    """Compile the kernel asked for in the file ``want``; mark it ready, or failed."""
    try:
        w = pickle.loads(want.read_bytes())
    except (OSError, EOFError, pickle.UnpicklingError):
        return                                        # (taken or half-written: looked at again)
    if any((folder / f"motordyn-{s}-{w['key']}").exists() for s in ("ready", "failed")):
        return want.unlink(missing_ok=True)
    trying = folder / f"motordyn-trying-{w['key']}"
    if trying.exists():                               # a compiler died on it: once more, then give up
        if trying.read_text() == "2":
            (folder / f"motordyn-failed-{w['key']}").write_text("the compiler process died on it twice")
            return want.unlink(missing_ok=True)
        trying.write_text("2")
    else:
        trying.write_text("1")
    t0 = time.perf_counter()
    try:
        module, attribute, *keys = w["where"]
        kernel = getattr(importlib.import_module(module), attribute)
        for k in keys:
            kernel = kernel[k]
        if _key(kernel, w["sig"]) != w["key"]:
            raise RuntimeError("the kernel's source changed since it was asked for")
        kernel.compile(w["sig"])
    except Exception:                                 # noqa: BLE001 - the caller compiles it itself
        (folder / f"motordyn-failed-{w['key']}").write_text(traceback.format_exc())
        print(f"{w['where']}: failed\n{traceback.format_exc()}", flush=True)
    else:
        (folder / f"motordyn-ready-{w['key']}").touch()
        print(f"{w['where']}: {time.perf_counter() - t0:.1f} s", flush=True)
    want.unlink(missing_ok=True)
    trying.unlink(missing_ok=True)


def main(folder):
    """The background compiler: compile what is asked for in ``folder``, oldest first, until
    nothing is left (``python -m motordyn.dynamics.ga.compiled.background FOLDER``).

    Parameters
    ----------
    folder : str or Path
        A kernel cache folder.
    """
    folder = Path(folder)
    if hasattr(os, "nice"):
        os.nice(19)
    with open(folder / _LOCK_FILE, "a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return                                    # another compiler serves this folder
        while True:
            wants = sorted((_age(p), p) for p in folder.glob("motordyn-want-*") if not p.name.endswith(".tmp"))
            if not wants:
                return
            _compile(folder, wants[0][1])


def _age(path):
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return 0


if __name__ == "__main__":
    main(sys.argv[1])

"""Shared fixtures: each article-figure script runs once per session, in quick mode."""

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

# The tests check the compiled kernels, so they compile at their first call and wait, in this
# process and in every process it starts (tests/test_background.py checks the background mode)
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")

#: node ids marked slow here rather than in their modules (tests/slow_tests.txt: the fast set's slowest)
SLOW = tuple(line.strip() for line in (Path(__file__).parent / "slow_tests.txt").read_text().splitlines()
             if line.strip() and not line.startswith("#"))


def pytest_collection_modifyitems(config, items):
    """Mark :data:`SLOW` slow; a listed id missing from a collected module is an error (a stale list)."""
    ids = {item.nodeid: item for item in items}
    files = {item.nodeid.split("::")[0] for item in items}
    stale = [s for s in SLOW if s.split("::")[0] in files and s not in ids
             and not config.getoption("keyword") and not config.getoption("markexpr")]
    if stale and all("::" not in a for a in config.args):
        raise pytest.UsageError("tests/slow_tests.txt names tests that do not exist: " + ", ".join(stale))
    for s in SLOW:
        if s in ids:
            ids[s].add_marker(pytest.mark.slow)


#: a run of at least this many tests starts :data:`_COMPILER` (a whole or fast-set run, not one file)
COMPILER_MIN_TESTS = 500
#: the suite's second compiler: ``motordyn warmup``'s tasks in a process of their own (numba compiles
#: on one core per process), so that the kernels compile on both cores of a cold cache instead
#: of one; each test still compiles what it needs itself, or loads what this process cached
#: first.  ``MOTORDYN_TEST_COMPILER=0`` turns it off.  It leaves when this process does.
_COMPILER = """
import os, sys, threading, time
parent = int(sys.argv[1])
def watch():
    while os.getppid() == parent:
        time.sleep(1)
    os._exit(0)
threading.Thread(target=watch, daemon=True).start()
from motordyn.app.warmup import TASKS, warm_task
for task in TASKS:
    warm_task(task)
"""
_compiler = []


def pytest_collection_finish(session):
    """Start :data:`_COMPILER` beside a large run of tests whose kernels compile in the foreground."""
    if (len(session.items) < COMPILER_MIN_TESTS or os.environ.get("MOTORDYN_TEST_COMPILER") == "0"
            or os.environ.get("MOTORDYN_COMPILE") != "foreground"):
        return
    try:
        import numba  # noqa: F401
    except ImportError:
        return
    _compiler.append(subprocess.Popen([sys.executable, "-c", _COMPILER, str(os.getpid())],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))


def pytest_sessionfinish(session, exitstatus):
    for proc in _compiler:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="session")
def quick_figure(tmp_path_factory):
    """``quick_figure(script) -> (out_dir, printed)``: the script run once by
    :func:`motordyn.app.reproduce.run_figure` with ``quick=True``, then reused
    (``test_comparisons`` checks the outputs, ``test_reproduce`` indexes them)."""
    from motordyn.app import reproduce

    run_figure = reproduce.run_figure                # the real one, even where a test patches it
    cache = {}

    def get(script):
        if script not in cache:
            out = tmp_path_factory.mktemp(script)
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                run_figure(script, out, quick=True)
            cache[script] = out, buf.getvalue()
        return cache[script]
    return get

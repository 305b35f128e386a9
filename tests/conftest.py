"""Shared fixtures: each article-figure script runs once per session, in quick mode."""

import contextlib
import io
import os

import pytest

# The tests check the compiled kernels, so they compile at their first call and wait, in this
# process and in every process it starts (tests/test_background.py checks the background mode)
os.environ.setdefault("MOTORDYN_COMPILE", "foreground")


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

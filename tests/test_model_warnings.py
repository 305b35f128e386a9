"""A caveat on load is one line naming the file and the element, in the Python API as in the CLI."""

import subprocess
import sys
import warnings

import pytest

import motordyn
from motordyn.model.notices import ModelWarning

#: go1's base link breaks the triangle inequality (example-robot-data's file, as shipped)
SCRIPT = "import motordyn; motordyn.load('go1'); motordyn.load('go1', backend='pinocchio')"


def _stderr(code, *flags):
    run = subprocess.run([sys.executable, *flags, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return [line for line in run.stderr.splitlines() if line.strip()]


def test_a_load_warning_is_one_line_naming_file_and_element():
    lines = _stderr(SCRIPT)                            # two caveats, each on one line, once a process
    assert len(lines) == 2 and all(line.startswith("motordyn:0: ModelWarning: ") for line in lines), lines
    assert all("go1.urdf: " in line and line.endswith(": link 'base'") for line in lines), lines


def test_always_shows_each_load():
    assert len(_stderr(SCRIPT, "-W", "always")) == 4   # each load of the two


def test_the_category_filters_and_is_a_user_warning():
    assert issubclass(ModelWarning, UserWarning) and motordyn.ModelWarning is ModelWarning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.filterwarnings("ignore", category=ModelWarning)
        motordyn.load("go1")
    assert not [w for w in caught if issubclass(w.category, ModelWarning)]
    with pytest.warns(ModelWarning, match=r"go1\.urdf: principal moments .* link 'base'"):
        warnings.simplefilter("always")
        motordyn.load("go1")


def test_the_cli_prints_the_same_line():
    code = "from motordyn.cli import main; main(['check', 'go1', '--states', '1'])"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    warned = [line for line in run.stderr.splitlines() if "triangle inequality" in line]
    assert len(warned) == 1 and "go1.urdf" in warned[0] and "link 'base'" in warned[0], run.stderr

"""Each module's compiled drivers are cached under a digest of the files they depend on.

numba checks a cached function against its own file only, and the functions a driver calls
are compiled into it; :func:`motordyn.dynamics.ga.compiled.kernels_algebra.compiled` names the drivers by a
digest of their module and of every numba module it imports from, transitively.  An edit then
misses the cache of exactly the drivers whose code it can change.
"""

import importlib.util
import shutil
import sys

import pytest

pytest.importorskip("numba")

from motordyn.dynamics.ga.compiled import kernels_algebra as KA  # noqa: E402

D = "motordyn.dynamics.ga.compiled."
KERNELS = ("dynamics", "ga", "compiled")                    # their folder, under the package


def names(module):
    return {p.name for p in KA.numba_sources(module)}


def test_dependencies_follow_the_imports():
    simd = names(D + "kernels_simd")
    assert simd == {"kernels_simd.py", "kernels_algebra.py", "kernels_robot.py", "kernels_stream.py", "tuning.py"}
    assert names(D + "kernels_simd_solve") == simd | {"kernels_simd_solve.py"}
    deriv = names(D + "kernels_derivatives")
    assert {"kernels_derivatives.py", "kernels.py", "kernels_simd.py"} <= deriv
    for m in ("kernels", "kernels_simd", "kernels_simd_solve", "kernels_simd_hamilton", "kernels_aba", "kernels_one"):
        assert "kernels_derivatives.py" not in names(D + m), m         # an edit there recompiles its drivers only
    assert "kernels_aba.py" not in names(D + "kernels_derivatives")
    rollout = names("motordyn.control.rollout")
    assert {"rollout.py", "_laws_compiled.py", "kernels.py"} <= rollout
    assert not {"driver.py", "simulate.py", "controllers.py"} & rollout           # no numba there: not followed


def _tags(root):
    """The digests of every driver module of a copy of the package at ``root``."""
    spec = importlib.util.spec_from_file_location("_ka_copy", root.joinpath(*KERNELS, "kernels_algebra.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mods = ("kernels", "kernels_simd", "kernels_simd_solve", "kernels_simd_hamilton", "kernels_aba",
            "kernels_derivatives", "kernels_one")
    return {m: mod.source_tag(D + m) for m in mods}


@pytest.mark.slow
def test_an_edit_changes_the_digests_of_its_dependents_only(tmp_path):
    root = tmp_path / "motordyn"
    shutil.copytree(KA._ROOT, root, ignore=shutil.ignore_patterns("__pycache__"))
    before = _tags(root)
    f = root.joinpath(*KERNELS, "kernels_simd_solve.py")
    f.write_text(f.read_text() + "\n# an edit\n")
    after = _tags(root)
    changed = {m for m in before if before[m] != after[m]}
    assert changed == {"kernels_simd_solve", "kernels_simd_hamilton", "kernels", "kernels_aba",
                       "kernels_derivatives", "kernels_one"}
    f = root.joinpath(*KERNELS, "kernels_derivatives.py")
    f.write_text(f.read_text() + "\n# an edit\n")
    last = _tags(root)
    assert {m for m in after if last[m] != after[m]} == {"kernels_derivatives"}
    f = root.joinpath(*KERNELS, "tuning.py")                  # the block width is compiled in: all
    f.write_text(f.read_text() + "\n# an edit\n")
    assert {m for m in last if _tags(root)[m] != last[m]} == set(last)

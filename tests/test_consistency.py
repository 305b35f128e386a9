"""The consistency suite: every GA term equals Pinocchio's to 1e-9 relative."""

import numpy as np
import pytest

from motordyn.consistency import TOLERANCE, compare
from motordyn.random_urdf import write_random_urdf

ERD = ["ur3", "ur5", "ur10", "panda", "talos_arm", "kinova", "double_pendulum",
       "finger_edu", "baxter"]
BUNDLED = ["planar_2dof", "spherical_4dof", "spherical_4dof_regularized"]
TERMS = {"frame placements", "world twists s_j", "tau", "M", "C", "C v", "g", "forward dynamics",
         "p", "body momenta P_j", "T", "V", "H", "H_j (local)", "ΣH_j - H", "dH/dp", "dH/dq",
         "p dot"}


def assert_passes(report):
    assert {r.term for r in report.rows} == TERMS
    failing = [f"{r.term}: rel {r.max_rel:.2e}" for r in report.rows if not r.passed]
    assert not failing, f"{report.source}: " + "; ".join(failing)
    assert all(r.tol == TOLERANCE == 1e-9 for r in report.rows)


@pytest.mark.parametrize("fast", [None, False], ids=["default", "numpy-reference"])
@pytest.mark.parametrize("source", BUNDLED)
def test_bundled(source, fast):
    assert_passes(compare(source, states=25, seed=1, fast=fast))


@pytest.mark.filterwarnings("ignore:.*mimic joints loaded as independent")
@pytest.mark.parametrize("source", ERD)
def test_example_robot_data(source):
    assert_passes(compare(source, states=10, seed=2))


@pytest.mark.parametrize("tree", [False, True], ids=["chain", "tree"])
@pytest.mark.parametrize("n", [1, 3, 7, 12])
@pytest.mark.parametrize("seed", range(3))
def test_random_robot(tmp_path, seed, n, tree):
    rng = np.random.default_rng(1000 * seed + n)
    path = write_random_urdf(tmp_path / "r.urdf", rng, n, tree=tree, n_fixed=3)
    assert_passes(compare(path, states=8, seed=seed))


def test_suite_catches_a_wrong_model(tmp_path, monkeypatch):
    """The suite can fail: a GA model read from a file with one mass off by 1e-6 is caught."""
    import motordyn
    from motordyn import consistency

    text = motordyn.resolve("planar_2dof").read_text()
    wrong = tmp_path / "wrong.urdf"
    wrong.write_text(text.replace('<mass value="0.25"/>', '<mass value="0.250001"/>', 1))
    real_load = consistency.load
    monkeypatch.setattr(consistency, "load", lambda src, backend, **kw: real_load(
        wrong if backend == "ga" else src, backend, **kw))
    report = compare("planar_2dof", states=4, seed=0)
    failed = {r.term for r in report.rows if not r.passed}
    assert not report.passed and "FAIL" in report.format()
    assert {"tau", "M", "g", "V", "H"} <= failed and "frame placements" not in failed


def test_report_json_roundtrip():
    d = compare("planar_2dof", states=2, seed=3).to_dict()
    assert d["passed"] and len(d["rows"]) == len(TERMS) and d["states"] == 2

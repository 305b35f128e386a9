"""The command line refuses early and in one line (issue 13 item 15, issue 14 §4): outputs and
sizes are checked before any work; exit 1 = a result failed, 2 = could not run."""

import json

import numpy as np
import pytest

from motordyn import __version__
from motordyn.app import bench
from motordyn.cli import _checks as _cli_checks
from motordyn import cli
from motordyn.analysis import consistency
from motordyn.app import reproduce


def run_cli(argv, capsys):
    try:
        code = cli.main(argv)
    except SystemExit as e:             # argparse errors, --version
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the long-running work starts."""
    def refuse(*a, **k):
        raise AssertionError("the work started before the arguments were refused")
    for mod, name in ((bench, "run"), (reproduce, "run"), (consistency, "compare")):
        monkeypatch.setattr(mod, name, refuse)


def one_error_line(err, prog):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


def test_version(capsys):
    code, out, _ = run_cli(["--version"], capsys)
    assert code == 0 and out.strip() == f"motordyn {__version__}"


def test_help_documents_the_exit_codes(capsys):
    code, out, _ = run_cli(["--help"], capsys)
    assert code == 0
    text = " ".join(out.split())
    assert "1 the command ran and a result failed" in text and "2 it could not run" in text


@pytest.mark.parametrize("argv, prog, match", [
    (["bench", "--quick", "--out", "/dev/null/x"], "motordyn bench", "--out: cannot write into /dev/null/x"),
    (["reproduce", "--quick", "--out", __file__], "motordyn reproduce", "exists and is not a directory"),
    (["check", "--states", "0"], "motordyn check", "argument --states: expected a positive integer"),
    (["check", "--states", "x"], "motordyn check", "argument --states"),
    (["check", "--seed", "-1"], "motordyn check", "argument --seed: expected a non-negative integer"),
])
def test_bad_outputs_and_counts_are_refused_before_work(argv, prog, match, capsys, no_work):
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and out == ""
    assert match in one_error_line(err, prog)


def test_check_refuses_too_many_states(capsys, monkeypatch, no_work):
    monkeypatch.setattr(_cli_checks, "_available_memory", lambda: 8 * 2**30)
    code, _, err = run_cli(["check", "planar_2dof", "--states", "1e8"], capsys)   # float notation
    line = one_error_line(err, "motordyn check")
    assert code == 2 and "--states 100000000 need about 429 GiB" in line and "reduce --states" in line


def test_check_refuses_a_robot_too_large_for_the_memory(tmp_path, capsys, monkeypatch, no_work):
    n = 1000
    links = ['<link name="l0"/>'] + [
        f'<link name="l{k}"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" '
        f'iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link><joint name="j{k}" type="continuous">'
        f'<parent link="l{k - 1}"/><child link="l{k}"/><origin xyz="0 0 -0.1"/></joint>'
        for k in range(1, n + 1)]
    path = tmp_path / "chain.urdf"
    path.write_text(f'<robot name="chain">{"".join(links)}</robot>')
    monkeypatch.setattr(_cli_checks, "_available_memory", lambda: 16 * 2**30)
    code, _, err = run_cli(["check", str(path)], capsys)
    line = one_error_line(err, "motordyn check")
    assert code == 2 and f"{n} joints" in line and "29.8 GiB of it for Pinocchio's data" in line
    assert _cli_checks.check_bytes(n, 0) == 32 * n**3


def test_check_out_of_memory_is_could_not_run(capsys, monkeypatch):
    def oom(*a, **k):
        raise MemoryError
    monkeypatch.setattr(consistency, "compare", oom)
    code, _, err = run_cli(["check", "planar_2dof", "--states", "2"], capsys)
    assert code == 2 and "out of memory" in one_error_line(err, "motordyn check")


def test_check_failing_term_is_exit_1(capsys, monkeypatch):
    real = consistency.compare
    monkeypatch.setattr(consistency, "compare", lambda *a, **k: real(*a, **{**k, "tol": 0.0}))
    code, out, _ = run_cli(["check", "spherical_4dof", "--states", "3"], capsys)
    assert code == 1 and "failing: spherical_4dof" in out


def test_simulate_refuses_an_unbounded_trace(capsys):
    code, out, err = run_cli(["simulate", "pd_2dof", "--dt", "1e-9"], capsys)
    line = one_error_line(err, "motordyn simulate")
    assert code == 2 and out == "" and "--record-dt: recording 5000000001 samples" in line
    assert "633 GiB" in line and "--record-dt 3.17e-07 s" in line


def test_simulate_record_dt(tmp_path, capsys):
    npz = tmp_path / "run.npz"
    code, out, err = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--t-final", "0.2",
                              "--record-dt", "0.01", "--save", str(npz), "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["status"] == "ok" and f"trajectory written to {npz}" in err
    with np.load(npz) as f:
        assert f["q"].shape == (21, 1, 2)
        np.testing.assert_allclose(f["t"], np.linspace(0, 0.2, 21), rtol=1e-12)


def test_simulate_plot_without_a_file_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--t-final", "0.05",
                              "--plot"], capsys)
    assert code == 0, err
    assert "plot written to pd_2dof.png" in out
    assert (tmp_path / "pd_2dof.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_check_takes_built_and_floating_robots(capsys):
    code, out, _ = run_cli(["check", "spherical_4dof_ball", "solo12", "--states", "2"], capsys)
    assert code == 0 and "2/2 robots pass every term" in out
    assert "solo12: nq = 19, nv = 18, floating base" in out

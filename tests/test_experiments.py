"""The Section 7 presets, their overrides, and the ``motordyn simulate`` command."""

import json
import math

import numpy as np
import pytest

from motordyn import cli
from motordyn.control import controllers
from motordyn.control import disturbances
from motordyn.app import presets as E
from motordyn.control.references import Constant

DEG = math.pi / 180
SHORT = 0.2                                    # s: every short run
KEYS = {"experiment", "backend", "model_backend", "t_final", "dt", "passive", "diverged", "status", "metrics",
        "units"}
METRICS = {"final_error", "rms_error", "max_error", "settling_time", "overshoot",
           "control_effort", "chattering", "max_abs_u"}


@pytest.fixture(scope="module")
def pd():
    return E.get("pd_2dof", backend="pinocchio")


@pytest.fixture(scope="module")
def pd_run(pd):
    return pd.run(t_final=SHORT)


# ------------------------------------------------------------------------------------ presets
def test_names():
    assert E.list_names() == list(E.NAMES) == [
        "bangbang_2dof", "pd_2dof", "smc_2dof", "bangbang_4dof", "ismc_4dof",
        "ismc_tracking_4dof"]
    assert set(E.ASSUMPTIONS) == set(E.NAMES)


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
@pytest.mark.parametrize("name", E.NAMES)
def test_every_preset_builds_and_runs_briefly(name, backend):
    exp = E.get(name, backend=backend)
    assert exp.name == name and exp.backend == exp.model_backend == backend
    assert exp.plant.backend == exp.model.backend == backend
    assert exp.robot == ("planar_2dof" if name.endswith("2dof") else "spherical_4dof_regularized")
    assert exp.q0.shape == exp.v0.shape == (exp.n,)
    assert exp.dt == 1e-3 and exp.integrator == "euler"
    assert list(exp.assumptions) == E.ASSUMPTIONS[name] and len(exp.assumptions) >= 2
    assert "Fig." in exp.article and "Fig." in getattr(E, name).__doc__
    tr = exp.run(t_final=SHORT)
    assert tr.q.shape == (201, 1, exp.n) and not tr.diverged.any()
    assert np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.tau))
    m = E.summary(tr)
    assert METRICS <= set(m) and all(isinstance(m[k], float) for k in METRICS)


@pytest.mark.parametrize("name", ["pd_2dof", "ismc_4dof"])
def test_plant_and_model_backends_can_differ(name):
    exp = E.get(name, backend="ga", model_backend="pinocchio")
    assert (exp.plant.backend, exp.model.backend) == ("ga", "pinocchio")
    same = E.get(name, backend="ga")
    a, b = exp.run(t_final=SHORT), same.run(t_final=SHORT)
    if name == "pd_2dof":
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
    else:
        # The super-twisting loop sampled at 1 ms is unstable near s = 0 where the azimuth
        # inertia is small (gain dt α1 / λ_min(M) > 1), so it amplifies the backends'
        # rounding differences (1e-16) into a chattering phase difference: compare the
        # trajectories only to the chattering amplitude.
        assert np.abs(a.q - b.q).max() < 1e-4                      # measured 1.9e-5 rad


def test_article_angles_are_converted_to_joint_angles():
    """2-DOF: absolute (θ1, θ2) → q = (θ1, θ2 - θ1); 4-DOF: x1 used as q."""
    pd = E.get("pd_2dof", backend="pinocchio")
    bb = E.get("bangbang_2dof", backend="pinocchio")
    smc = E.get("smc_2dof", backend="pinocchio")
    np.testing.assert_allclose(pd.reference(0)[0], [20 * DEG, 10 * DEG])
    np.testing.assert_allclose(bb.reference(0)[0], [20 * DEG, 10 * DEG])
    np.testing.assert_allclose(smc.q0, [45 * DEG, -35 * DEG])
    np.testing.assert_allclose(smc.reference(0)[0], [0, 0])
    # the plant's link 2 then points at the article's absolute θ2 = 30° from the vertical
    R2 = pd.plant.body_placements(pd.reference(0)[0])[1, :3, :3]
    down = R2 @ np.array([0.0, 0.0, -1.0])
    assert math.degrees(math.atan2(down[1], -down[2])) == pytest.approx(30.0)
    ismc = E.get("ismc_4dof", backend="pinocchio")
    np.testing.assert_allclose(ismc.reference(0)[0], [np.pi / 12, 5 * np.pi / 36, np.pi / 6, np.pi / 9])
    assert ismc.gains["kp"] == 25 and ismc.gains["kd"] == 10 and ismc.gains["lam"] == 1
    np.testing.assert_array_equal(ismc.gains["alpha1"], [3, 3, 1.5, 1.8])
    assert pd.gains == {"kp": 150.0, "kv": 50.0}
    assert smc.gains == {"k": 1.0, "ks": 50.0}


def test_tracking_preset_starts_on_its_smooth_reference():
    exp = E.get("ismc_tracking_4dof", backend="pinocchio")
    assert exp.tracking
    qd, vd, _ = exp.reference(0.0)
    np.testing.assert_array_equal(exp.q0, qd)
    np.testing.assert_array_equal(exp.v0, vd)
    ts = np.linspace(0, 5, 501)
    path = np.array([exp.reference(t)[0] for t in ts])
    assert np.ptp(path, axis=0).min() > 0.3                       # every joint moves (rad)
    np.testing.assert_allclose(path[-1], path[0], atol=1e-12)      # closed curve, 5 s lap
    assert path[:, [1, 3]].min() > 9.9 * DEG                       # away from θ = 0
    tr = exp.run(t_final=SHORT)
    np.testing.assert_allclose(tr.q_ref[:, 0], [exp.reference(t)[0] for t in tr.t], rtol=1e-15)
    assert E.summary(tr)["max_error"] < 1e-3                       # on the curve throughout (rad)


# ---------------------------------------------------------------------------------- overrides
def test_reference_override(pd):
    target = np.array([0.3, -0.2])
    tr = pd.run(reference=target, t_final=SHORT)
    np.testing.assert_array_equal(tr.q_ref[-1, 0], target)
    assert E.summary(tr)["max_error"] == pytest.approx(np.linalg.norm(target))  # from q = 0
    ref = Constant(target)
    np.testing.assert_array_equal(pd.run(reference=ref, t_final=SHORT).q, tr.q)


def test_mass_scale_changes_the_plant_only(pd, pd_run):
    heavy = pd.run(mass_scale=2.0, t_final=SHORT)
    assert not np.allclose(heavy.q, pd_run.q)
    # the plant's energy doubles at the same state; the model (controller) is nominal
    q, v = heavy.q[-1, 0], heavy.v[-1, 0]
    assert heavy.H[-1, 0] == pytest.approx(2 * pd.plant.hamiltonian(q, pd.plant.momenta(q, v)))
    np.testing.assert_allclose(heavy.tau[0], pd_run.tau[0])       # same state, same model
    assert pd.plant.mass_matrix(np.zeros(2))[0, 0] == pytest.approx(1.8)   # untouched


def test_mass_mismatch_is_rejected_by_the_ismc_not_by_computed_torque():
    ismc = E.get("ismc_4dof", backend="pinocchio")
    ct = ismc.with_settings(controller=controllers.ComputedTorque, gains=dict(kp=25.0, kd=10.0))
    e_ismc = E.summary(ismc.run(mass_scale=1.3, t_final=2.0))["final_error"]
    e_ct = E.summary(ct.run(mass_scale=1.3, t_final=2.0))["final_error"]
    assert e_ismc < 0.1 * e_ct                                     # measured 5e-5 vs 0.09 rad


def test_noise_override(pd, pd_run):
    a, b = pd.run(noise=0.01, t_final=SHORT, seed=3), pd.run(noise=0.01, t_final=SHORT, seed=3)
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.allclose(a.tau, pd_run.tau)
    assert E.summary(a)["chattering"] > 5 * E.summary(pd_run)["chattering"]


def test_disturbance_override(pd, pd_run):
    np.testing.assert_array_equal(pd.run(disturbance="none", t_final=SHORT).q, pd_run.q)
    m = pd.run(disturbance="matched", t_final=SHORT)
    own = pd.run(disturbance=disturbances.matched(2), t_final=SHORT)
    np.testing.assert_array_equal(m.q, own.q)
    assert not np.allclose(m.q, pd_run.q)
    const = pd.run(disturbance=disturbances.Step([0.5, 0.0]), t_final=SHORT)
    assert not np.allclose(const.q[:, 0, 0], pd_run.q[:, 0, 0])


def test_saturation_override(pd):
    tr = pd.run(saturation=5.0, t_final=SHORT)
    assert np.abs(tr.tau).max() == pytest.approx(5.0)
    assert pd.run(saturation=[5.0, 1.0], t_final=SHORT).tau[..., 1].max() <= 1.0


def test_integrator_dt_and_coords_overrides(pd, pd_run):
    rk4 = pd.run(integrator="rk4", t_final=SHORT)
    assert not np.array_equal(rk4.q, pd_run.q)
    assert np.abs(rk4.q - pd_run.q).max() < 1e-2                    # same motion, other scheme
    coarse = pd.run(dt=2e-3, t_final=SHORT)
    assert len(coarse.t) == 101 and coarse.t[-1] == pytest.approx(SHORT)
    joint = pd.run(coords="joint", integrator="rk4", t_final=SHORT)
    np.testing.assert_allclose(joint.q, rk4.q, atol=1e-9)


def test_batch_initial_states(pd):
    q0 = np.array([[0.0, 0.0], [0.1, -0.1], [-0.2, 0.3]])
    tr = pd.run(q0=q0, t_final=SHORT)
    assert tr.q.shape == (201, 3, 2)
    one = pd.run(q0=q0[2], t_final=SHORT)
    np.testing.assert_allclose(tr.q[:, 2], one.q[:, 0], atol=1e-12)
    m = E.summary(tr)
    assert len(m["final_error"]) == 3


@pytest.mark.parametrize("kw, match", [
    (dict(reference=[0.1, 0.2, 0.3]), "2 joint angles"),
    (dict(reference=[0.1, float("nan")]), "finite"),
    (dict(disturbance="wind"), "disturbance"),
    (dict(noise=-0.1), "noise"),
    (dict(mass_scale=0.0), "mass_scale"),
    (dict(saturation=-1.0), "saturation"),
    (dict(integrator="leapfrog"), "integrator"),
    (dict(dt=-1e-3), "dt"),
    (dict(q0=[0.1, 0.2, 0.3]), "q0"),
])
def test_bad_overrides_raise_value_error(pd, kw, match):
    with pytest.raises(ValueError, match=match):
        pd.run(t_final=SHORT, **kw)


def test_tracking_preset_refuses_a_target_vector():
    exp = E.get("ismc_tracking_4dof", backend="pinocchio")
    with pytest.raises(ValueError, match="time-varying"):
        exp.run(reference=[0.1, 0.2, 0.3, 0.4], t_final=SHORT)


@pytest.mark.parametrize("args, match", [
    (("nope",), "unknown experiment"),
    (("pd_2dof", "julia"), "backend"),
    (("pd_2dof", "ga", "julia"), "model_backend"),
])
def test_get_rejects_bad_names(args, match):
    with pytest.raises(ValueError, match=match):
        E.get(*args)


# ----------------------------------------------------------------------------------- the CLI
def run_cli(argv, capsys):
    try:
        code = cli.main(argv)
    except SystemExit as e:             # argparse errors
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json(capsys):
    code, out, err = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--t-final", "0.5",
                              "--json"], capsys)
    assert code == 0
    obj = json.loads(out)                                           # exactly one JSON object
    assert set(obj) == KEYS
    assert obj["experiment"] == "pd_2dof" and obj["backend"] == obj["model_backend"] == "pinocchio"
    assert obj["t_final"] == 0.5 and obj["dt"] == 0.001 and obj["diverged"] is False
    assert METRICS <= set(obj["metrics"]) and obj["status"] == "ok"
    assert set(obj["units"]) == set(obj["metrics"]) | {"t_final", "dt"}
    assert obj["units"]["final_error"] == "rad" and obj["units"]["settling_time"] == "s"
    m = obj["metrics"]
    assert 0 < m["final_error"] < m["max_error"] == pytest.approx(math.radians(20) * math.hypot(1, 0.5))
    assert m["settling_time"] is None                               # not settled at 0.5 s: null


def test_cli_json_with_overrides(capsys):
    code, out, _ = run_cli(["simulate", "ismc_4dof", "--backend", "pinocchio", "--model-backend",
                            "ga", "--t-final", "0.3", "--disturbance", "matched", "--mass-scale",
                            "1.2", "--noise", "0.001", "--reference", "0.3,0.4,0.5,0.2",
                            "--integrator", "rk4", "--dt", "0.002", "--json"], capsys)
    assert code == 0
    obj = json.loads(out)
    assert (obj["backend"], obj["model_backend"], obj["dt"], obj["t_final"]) == ("pinocchio", "ga", 0.002, 0.3)
    e0 = np.linalg.norm(np.array([0.3, 0.4, 0.5, 0.2]) - E.Q0_4DOF)   # the new target's error
    assert e0 <= obj["metrics"]["max_error"] < 1.05 * e0


def test_cli_summary_plot_and_save(capsys, tmp_path):
    png, npz, csv = tmp_path / "run.png", tmp_path / "run.npz", tmp_path / "run.csv"
    code, out, err = run_cli(["simulate", "smc_2dof", "--backend", "pinocchio", "--t-final", "0.1",
                              "--plot", str(png), "--save", str(npz)], capsys)
    assert code == 0, err
    assert "final error" in out and "chattering" in out and "smc_2dof" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with np.load(npz) as f:
        assert f["q"].shape == (101, 1, 2) and "signal_S" in f.files
    code, _, _ = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--t-final", "0.05",
                          "--save", str(csv)], capsys)
    assert code == 0
    assert np.loadtxt(csv, delimiter=",", skiprows=1).shape[0] == 51


@pytest.mark.parametrize("argv, match", [
    (["nope"], "'nope': not a URDF path"),
    (["pd_2dof", "--reference", "a,b"], "--reference"),
    (["pd_2dof", "--reference", "0.1,0.2,0.3"], "2 joint angles"),
    (["ismc_tracking_4dof", "--reference", "0.1,0.2,0.3,0.4"], "time-varying"),
    (["pd_2dof", "--dt", "-0.001"], "--dt"),
    (["pd_2dof", "--t-final", "0"], "--t-final"),
    (["pd_2dof", "--dt", "0.5", "--t-final", "0.1"], "dt"),
    (["pd_2dof", "--mass-scale", "-1"], "--mass-scale"),
    (["pd_2dof", "--noise", "x"], "--noise"),
    (["pd_2dof", "--disturbance", "wind"], "--disturbance"),
    (["pd_2dof", "--integrator", "leapfrog"], "--integrator"),
    (["pd_2dof", "--save", "run.txt"], "--save"),
    (["pd_2dof", "--plot", "run.pdf"], "--plot"),
    (["pd_2dof", "--seed", "-1"], "--seed"),
    (["pd_2dof", "--record-dt", "0.0025"], "--record-dt: expected a positive multiple of dt"),
    (["pd_2dof", "--save", "/nonexistent-dir/run.npz"], "--save"),
])
def test_cli_bad_arguments_exit_2_with_one_line(argv, match, capsys):
    extra = [] if "--t-final" in argv else ["--t-final", "0.1"]
    code, out, err = run_cli(["simulate", *argv, "--backend", "pinocchio", *extra], capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert match in lines[0] and lines[0].startswith("motordyn simulate: error:")


def test_cli_reports_a_divergence_with_exit_1(capsys):
    """Explicit Euler at dt = 50 ms is unstable under the article's PD gains."""
    code, out, err = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--dt", "0.05",
                              "--t-final", "2", "--json"], capsys)
    assert code == 1
    obj = json.loads(out)
    assert obj["diverged"] is True and obj["metrics"]["settling_time"] is None
    assert "diverged" in err
    code, out, err = run_cli(["simulate", "pd_2dof", "--backend", "pinocchio", "--dt", "0.05",
                              "--t-final", "2"], capsys)
    assert code == 1 and "DIVERGED" in out and err == ""


def test_cli_check_is_still_there(capsys):
    code, out, err = run_cli(["check", "--states", "0"], capsys)
    assert code == 2 and err.startswith("motordyn check: error: argument --states")

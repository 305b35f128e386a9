"""The article-figure scripts (comparisons/fig*.py) run, and motordyn.app.plots's kinematics is exact."""

import json

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import motordyn  # noqa: E402
from motordyn.app import plots as plotting
from motordyn.app import reproduce  # noqa: E402

SCRIPTS = {script: preset for script, preset, _ in reproduce.FIGURES}


@pytest.mark.parametrize("script", SCRIPTS)
def test_script_quick(script, quick_figure):
    tmp_path, printed = quick_figure(script)
    name = SCRIPTS[script]
    assert (tmp_path / f"{name}.png").stat().st_size > 20_000
    out = json.loads((tmp_path / f"{name}.json").read_text())
    assert set(out["backends"]) == {"ga", "pinocchio"}
    assert out["t_final"] == pytest.approx(plotting.QUICK_T)
    for s in out["backends"].values():
        assert np.isfinite(s["final_error"]) and np.isfinite(s["chattering"])
    assert 0 <= out["max_abs_diff_q"] < 1e-3           # the backends agree over 1 s
    ulp = out["max_abs_diff_q_ulp"]                     # the law's own amplification of rounding
    if name == "ismc_4dof":                             # |s|^½ sign(s) at s = ±1 ulp: ~1e-8
        assert ulp > 1e-9 and out["max_abs_diff_q"] < 1e3 * ulp, (ulp, out["max_abs_diff_q"])
    if name in ("pd_2dof", "ismc_tracking_4dof"):       # rounding stays rounding
        assert ulp < 1e-12 and out["max_abs_diff_q"] < 1e-12, (ulp, out["max_abs_diff_q"])
    assert out["assumptions"]
    assert printed.count("final_error") == 2 and "chattering" in printed


def test_unknown_script_is_named(tmp_path):
    assert len(SCRIPTS) == 6
    with pytest.raises(ValueError, match="script='fig0'"):
        reproduce.run_figure("fig0", tmp_path)


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_mass_positions_planar(backend):
    dyn = motordyn.load("planar_2dof", backend=backend)
    q = np.random.default_rng(0).uniform(-3, 3, (5, 2))
    t1, t2 = plotting.absolute_angles_2dof(q).T
    l1 = l2 = 1.2
    m1 = np.c_[0 * t1, l1 * np.sin(t1), -l1 * np.cos(t1)]
    m2 = m1 + np.c_[0 * t2, l2 * np.sin(t2), -l2 * np.cos(t2)]
    pts = plotting.mass_positions(dyn, q, base=True)
    np.testing.assert_allclose(pts, np.stack([np.zeros_like(m1), m1, m2], axis=1), atol=1e-12)
    np.testing.assert_allclose(plotting.mass_positions(dyn, q[0]), pts[0, 1:], atol=1e-12)


@pytest.mark.parametrize("backend", ["ga", "pinocchio"])
def test_mass_positions_spherical(backend):
    dyn = motordyn.load("spherical_4dof_regularized", backend=backend)
    q = np.random.default_rng(1).uniform(-3, 3, (5, 4))
    def rz(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    def rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    down = np.array([0.0, 0.0, -1.2])                 # docs/robots.md, l1 = l2 = 1.2 m
    R1 = [rz(p1) @ rx(t1) for p1, t1 in q[:, :2]]
    m1 = np.array([R @ down for R in R1])
    m2 = m1 + np.array([R @ rz(p2) @ rx(t2) @ down for R, (p2, t2) in zip(R1, q[:, 2:])])
    m = plotting.mass_positions(dyn, q)
    assert m.shape == (5, 2, 3)                       # only the two bobs carry mass
    np.testing.assert_allclose(m, np.stack([m1, m2], axis=1), atol=1e-12)
    other = motordyn.load("spherical_4dof_regularized",
                          backend="pinocchio" if backend == "ga" else "ga")
    np.testing.assert_allclose(m, plotting.mass_positions(other, q), atol=1e-12)

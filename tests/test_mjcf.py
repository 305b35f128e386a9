"""motordyn's own MJCF reader (GA backend) against MuJoCo compiled from the same file.

Each fixture of ``tests/mjcf`` exercises features of the reader; for each, the body masses,
centres and inertias of :func:`motordyn.model.mjcf.read_bodies` match MuJoCo's compiled
``body_mass``, ``body_ipos`` and ``body_iquat``/``body_inertia``, and the GA backend's ``M(q)`` and
bias ``τ(q, v, 0)`` match MuJoCo's ``mj_fullM`` and ``qfrc_bias`` at seeded random states.

Conversion of a state (motordyn's layout, Pinocchio's, to MuJoCo's): hinge and slide coordinates
are equal; a ball joint's quaternion ``(x, y, z, w)`` is MuJoCo's ``(w, x, y, z)``, angular
velocity in the body frame in both; a free joint's ``q = (p, x, y, z, w)`` is MuJoCo's
``qpos = (p, w, x, y, z)`` (motordyn's free joint frame is the world, so ``p`` is the world
position), and ``v = (Rᵀṗ, ω)`` is MuJoCo's ``qvel = (ṗ, ω)``, ``R`` the body's rotation.  So
``qvel = W v`` with ``W = blockdiag(R, I)`` on a free joint (and a coupled joint's column the
multiplier times its leader's), ``qacc = W a + Ẇ v`` with ``Ẇ v = R (ω × v_lin)``, hence
``M = Wᵀ M_mj W`` and ``τ(q, v, 0) = Wᵀ (qfrc_bias + M_mj Ẇ v)``.  Both sides include the
file's armature (MuJoCo's ``mj_fullM`` has it; ``defaults.xml`` carries some).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import motordyn
from motordyn.model.mjcf import MJCFError, read_bodies, read_mjcf
from motordyn.model.notices import ModelWarning

mujoco = pytest.importorskip("mujoco")

HERE = Path(__file__).parent / "mjcf"
FIXTURES = ("frames", "radian", "defaults", "include", "multijoint", "masses", "equality", "welded", "ref", "armature")
TOL = 1e-9


def _quat_R(q):
    """Rotation of a quaternion ``(x, y, z, w)``."""
    from motordyn.model._mjcf_rotations import quat_matrix
    return quat_matrix(np.r_[q[3], q[:3]])


def couplings(mj):
    """MuJoCo's joint equalities ``{joint1: (joint2, c0, c1)}`` (linear ones, as compiled)."""
    out = {}
    for e in range(mj.neq):
        if mj.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
            out[int(mj.eq_obj1id[e])] = (int(mj.eq_obj2id[e]), *mj.eq_data[e][:2])
    return out


def to_mujoco(mj, model, q, v):
    """``qpos``, ``W`` (qvel = W v) and ``Ẇ v`` of a motordyn state (module docstring).

    A follower joint's ``qpos`` and ``W`` row come from MuJoCo's own compiled coupling
    (``eq_data``), not from the reader's, so that a misread ``polycoef`` shows.
    """
    qpos, W, Wdv = np.zeros(mj.nq), np.zeros((mj.nv, model.nv)), np.zeros(mj.nv)
    follow = couplings(mj)
    assert set(follow) == {i for i, m in enumerate(model.mimic) if m is not None}
    for i, nm in enumerate(model.body_names):
        jid = i                                       # the reader keeps MuJoCo's joint order
        assert mj.joint(jid).name in (nm, "")
        a, d = mj.jnt_qposadr[jid], mj.jnt_dofadr[jid]
        kind = model.joints[i].kind
        if jid in follow:
            continue
        iq, iv = model.idx_q[i], model.idx_v[i]
        if kind == "spherical":
            qpos[a:a + 4] = q[iq + np.array([3, 0, 1, 2])]
            W[d:d + 3, iv:iv + 3] = np.eye(3)
        elif kind == "floating":
            R = _quat_R(q[iq + 3:iq + 7])
            qpos[a:a + 7] = q[iq + np.array([0, 1, 2, 6, 3, 4, 5])]
            W[d:d + 3, iv:iv + 3], W[d + 3:d + 6, iv + 3:iv + 6] = R, np.eye(3)
            Wdv[d:d + 3] = R @ np.cross(v[iv + 3:iv + 6], v[iv:iv + 3])
        else:
            qpos[a], W[d, iv] = q[iq], 1.0
    done = set(range(mj.njnt)) - set(follow)
    while len(done) < mj.njnt:                        # chains: a leader before its followers
        for j1, (j2, c0, c1) in follow.items():
            if j2 in done and j1 not in done:
                a1, a2 = mj.jnt_qposadr[j1], mj.jnt_qposadr[j2]
                qpos[a1] = mj.qpos0[a1] + c0 + c1 * (qpos[a2] - mj.qpos0[a2])   # q1 - ref1 = c0 + c1 (q2 - ref2)
                W[mj.jnt_dofadr[j1]] = c1 * W[mj.jnt_dofadr[j2]]
                done.add(j1)
    return qpos, W, Wdv


def mujoco_terms(mj, model, q, v):
    """``Wᵀ M W`` and ``Wᵀ (qfrc_bias + M Ẇ v)`` from MuJoCo (its armature in ``M``)."""
    d = mujoco.MjData(mj)
    qpos, W, Wdv = to_mujoco(mj, model, q, v)
    d.qpos[:], d.qvel[:] = qpos, W @ v
    mujoco.mj_forward(mj, d)
    M = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, d, M)                         # (MuJoCo 4: from the data's own M)
    return W.T @ M @ W, W.T @ (d.qfrc_bias + M @ Wdv), d


def compiled(name):
    mj = mujoco.MjModel.from_xml_path(str(HERE / f"{name}.xml"))
    return mj


def close(a, b, tol=TOL):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.abs(a - b).max(initial=0.0) <= tol * max(1.0, np.abs(b).max(initial=0.0))


@pytest.mark.parametrize("name", FIXTURES)
def test_bodies_match_mujoco(name):
    """Every body's mass, centre (body frame) and inertia (body frame, about the centre), MuJoCo's order."""
    _check_bodies(HERE / f"{name}.xml")


def _check_bodies(path):
    mj = mujoco.MjModel.from_xml_path(str(path))
    name = path.stem
    bodies = read_bodies(path)[0]
    assert [b.name for b in bodies][:1] == ["world"] and len(bodies) == mj.nbody
    for k, b in enumerate(bodies):
        if mj.body(k).name:
            assert b.name == mj.body(k).name
        R = _quat_R(np.r_[mj.body_iquat[k][1:], mj.body_iquat[k][0]])
        I_mj = R @ np.diag(mj.body_inertia[k]) @ R.T
        assert close(b.mass, mj.body_mass[k]), (name, b.name, b.mass, mj.body_mass[k])
        if b.mass > 0:
            assert close(b.ipos, mj.body_ipos[k]), (name, b.name, b.ipos, mj.body_ipos[k])
        assert close(b.inertia, I_mj), (name, b.name, b.inertia, I_mj)


@pytest.mark.parametrize("name", FIXTURES)
def test_terms_match_mujoco(name):
    """``M(q)``, the bias ``τ(q, v, 0)``, the total mass and every body's placement, at seeded states."""
    mj = compiled(name)
    dyn = motordyn.load(HERE / f"{name}.xml", "ga", fast=False)
    model = dyn.model
    assert len(model.body_names) == mj.njnt
    assert all(mj.joint(j).name in (nm, "") for j, nm in enumerate(model.body_names))
    moving = [k for k in range(1, mj.nbody) if mj.body_weldid[k] != 0]
    assert close(dyn.total_mass, mj.body_mass[moving].sum())
    assert close(model.gravity, mj.opt.gravity)
    rng = np.random.default_rng(27)
    for s in range(4):
        q = dyn.random_configuration(rng)
        v = rng.standard_normal(dyn.nv)
        M_mj, b_mj, d = mujoco_terms(mj, model, q, v)
        assert close(dyn.mass_matrix(q), M_mj), (name, s)
        assert close(dyn.bias(q, v), b_mj), (name, s)
        X = dyn.frame_placements(q)
        for k in range(mj.nbody):
            f = dyn.frame_index(read_bodies(HERE / f"{name}.xml")[0][k].name) if s == 0 else k
            assert close(X[f][:3, 3], d.xpos[k]) and close(X[f][:3, :3], d.xmat[k].reshape(3, 3)), (name, k)


def test_reader_details():
    """Names, joint types, limits, couplings and passive parameters as the files give them."""
    m = read_mjcf(HERE / "defaults.xml")
    assert m.body_names == ("root_slide", "hip", "knee", "ankle", "shoulder")
    assert m.joint_types == ("prismatic",) + ("revolute",) * 4
    assert np.allclose(m.lower[1:2], -np.pi / 6) and np.allclose(m.upper[3], np.pi / 6)
    assert np.allclose(m.armature, [0.0, 0.01, 0.01, 0.05, 0.05])
    assert np.allclose(m.damping, 0.2) and np.allclose(m.frictionloss, [0, 0.3, 0.3, 0.3, 0.3])
    m = read_mjcf(HERE / "multijoint.xml")
    assert m.body_names == ("root", "ball", "e1", "joint_3", "e3", "joint_5")
    assert m.joint_types == ("floating", "spherical", "continuous", "continuous", "prismatic", "continuous")
    assert m.floating_base and m.parent.tolist() == [-1, 0, 1, 2, 3, 0]
    assert m.frame_names == ("world", "floor_marker", "trunk", "shoulder", "elbow", "hand", "tail")
    assert m.frame_table.body.tolist() == [-1, -1, 0, 1, 4, 4, 5]
    m = read_mjcf(HERE / "equality.xml")
    assert m.joint_names == ("lead", "slide")
    assert m.mimic[1].leader == "lead" and np.isclose(m.mimic[1].multiplier, -0.5) and np.isclose(m.mimic[1].offset, 0.1)
    assert m.mimic[3].leader == "lead" and np.isclose(m.mimic[3].multiplier, -1.0)
    assert np.isclose(m.mimic[3].offset, -0.2 + 2 * 0.1)
    assert np.allclose([m.lower[0], m.upper[0]], [-np.pi / 2, np.pi / 2]) and np.isnan(m.lower[1])
    m = read_mjcf(HERE / "radian.xml", gravity=(0, 0, -1))
    assert np.allclose(m.gravity, [0, 0, -1]) and np.allclose([m.lower[0], m.upper[0]], [-1, 1.2])


def test_armature_of_the_file_is_in_the_terms():
    """defaults.xml's armature (joint attributes and defaults) is in ``M``, as in MuJoCo's, without a warning;
    ``load(..., armature=0)`` takes it out, and ``M`` loses exactly ``diag(a)``."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelWarning)
        dyn = motordyn.load(HERE / "defaults.xml", fast=False)
    bare = motordyn.load(HERE / "defaults.xml", fast=False, armature=0.0)
    q = dyn.random_configuration(seed=4, size=3)
    a = [0.0, 0.01, 0.01, 0.05, 0.05]
    np.testing.assert_allclose(dyn.mass_matrix(q) - bare.mass_matrix(q), np.broadcast_to(np.diag(a), (3, 5, 5)),
                               rtol=0, atol=1e-15)
    mj = compiled("defaults")
    assert np.allclose(mj.dof_armature, a)
    for k in range(3):
        M_mj = mujoco_terms(mj, dyn.model, q[k], np.zeros(dyn.nv))[0]
        assert close(dyn.mass_matrix(q[k]), M_mj)


def test_load_routes_xml_to_the_mjcf_reader():
    """``motordyn.load(path.xml)``: the MJCF reader on backend "ga"; a URDF still goes to the URDF reader."""
    dyn = motordyn.load(HERE / "frames.xml", fast=False)
    assert dyn.model.source == str(HERE / "frames.xml") and dyn.nv == 5
    assert motordyn.load("planar_2dof", fast=False).nv == 2


# ------------------------------------------------------------------ errors
BAD = {
    "joint type": ('<mujoco><worldbody><body name="b"><joint name="j" type="hinj"/>'
                   '<geom size="1"/></body></worldbody></mujoco>', r"body 'b'/joint 'j': unknown joint type 'hinj'"),
    "number": ('<mujoco><worldbody><body name="b" pos="0 0 x"><joint/><geom size="1"/></body>'
               '</worldbody></mujoco>', r"body 'b': attribute pos='0 0 x' is not a list of 3 numbers"),
    "count": ('<mujoco><worldbody><body name="b" quat="1 0 0"><joint/><geom size="1"/></body>'
              '</worldbody></mujoco>', r"body 'b': attribute quat='1 0 0' is not a list of 4 numbers"),
    "class": ('<mujoco><worldbody><body name="b"><joint name="j" class="nope"/><geom size="1"/></body>'
              '</worldbody></mujoco>', r"body 'b'/joint 'j': unknown default class 'nope'"),
    "childclass": ('<mujoco><worldbody><body name="b" childclass="nope"><joint/><geom size="1"/></body>'
                   '</worldbody></mujoco>', r"body 'b': unknown default class 'nope' \(childclass\)"),
    "include": ('<mujoco><worldbody><include file="missing.xml"/></worldbody></mujoco>',
                r"<include file='missing.xml'>: cannot read the included file"),
    "mesh": ('<mujoco><asset><mesh name="m" file="m.stl"/></asset><worldbody><body name="b"><joint/>'
             '<geom name="g" type="mesh" mesh="m"/></body></worldbody></mujoco>',
             r"<mesh 'm'>: cannot read the mesh file .*m\.stl"),
    "polycoef": ('<mujoco><worldbody><body><joint name="a"/><geom size="1"/><body><joint name="b"/>'
                 '<geom size="1"/></body></body></worldbody><equality><joint joint1="b" joint2="a" '
                 'polycoef="0 1 0.5 0 0"/></equality></mujoco>', r"equality/<joint>: polycoef .* only a linear"),
    "root": ('<robot name="r"/>', r"<robot>: root element is not <mujoco>"),
    "xml": ('<mujoco><worldbody>', r"malformed XML"),
    "ball then hinge": ('<mujoco><worldbody><body name="b"><joint name="s" type="ball"/><joint type="slide"/>'
                        '<joint/><geom size="1"/></body></worldbody></mujoco>',
                        r"body 'b': ball joint 's' followed by a rotation"),
    "triangle": ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 3"/>'
                 '</body></worldbody></mujoco>', r"body 'b'/inertial: principal moments .* triangle inequality"),
    "free nested": ('<mujoco><worldbody><body name="a"><joint/><geom size="1"/><body name="b"><freejoint/>'
                    '<geom size="1"/></body></body></worldbody></mujoco>', r"body 'b': a free joint is allowed only"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_name_the_file_and_element(tmp_path, case):
    text, match = BAD[case]
    p = tmp_path / "bad.xml"
    p.write_text(text)
    with pytest.raises(MJCFError, match=match) as e:
        read_mjcf(p)
    assert str(e.value).startswith(str(p) + ": ")


#: files on the edge of what MuJoCo accepts: a moving body must weigh (mass and principal inertias at least
#: mjMINVAL, or a welded child that does), and a geom is checked even where the body's inertia ignores it
VERDICTS = {
    "jointed, massless": '<body name="a"><joint name="j"/></body>',
    "jointed, massless, welded child weighs": '<body><joint/><body pos="1 0 0"><geom size="0.1"/></body></body>',
    "jointed, massless, jointed child weighs": '<body><joint type="slide"/><body><joint/><geom size="0.1" pos="1 0 0"/>'
                                               '</body></body>',
    "jointed, massless welded leaf": '<body><joint/><geom size="0.1"/><body pos="1 0 0"/></body>',
    "zero inertial": '<body><joint/><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/></body>',
    "flat inertial": '<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 0"/></body>',
    "massless, bounded": '<body><joint/></body>',
    "bad geom beside an inertial": '<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
                                   '<geom type="box" size="0 0 0"/></body>',
    "good geom beside an inertial": '<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
                                    '<geom size="0.1"/></body>',
}


@pytest.mark.parametrize("case", sorted(VERDICTS))
def test_the_reader_accepts_what_mujoco_accepts(tmp_path, case):
    mujoco = pytest.importorskip("mujoco")
    compiler = '<compiler boundmass="0.1" boundinertia="0.01"/>' if "bounded" in case else ""
    p = tmp_path / "edge.xml"
    p.write_text(f"<mujoco>{compiler}<worldbody>{VERDICTS[case]}</worldbody></mujoco>")
    try:
        mujoco.MjModel.from_xml_path(str(p))
        theirs = None
    except ValueError as e:
        theirs = str(e)
    try:
        read_mjcf(p)
        ours = None
    except MJCFError as e:
        ours = str(e)
        assert ours.startswith(f"{p}: body ")                          # names the file and the body
    assert (ours is None) == (theirs is None), (ours, theirs)


def test_an_unread_geom_is_fine_with_an_inertial_or_on_a_static_body(tmp_path):
    """A geom whose inertia motordyn does not compute (a height field) is refused only where a moving body's
    inertia (or settotalmass) would need it."""
    p = tmp_path / "ok.xml"
    p.write_text('<mujoco><asset><hfield name="h" nrow="2" ncol="2" size="1 1 1 1"/></asset><worldbody>'
                 '<body name="base"><geom type="hfield" hfield="h"/><body name="b"><joint/>'
                 '<inertial pos="0 0 0" mass="2" diaginertia="1 1 1"/><geom type="hfield" hfield="h"/></body></body>'
                 '</worldbody></mujoco>')
    assert read_mjcf(p).mass.tolist() == [2.0]
    p.write_text(p.read_text().replace("<mujoco>", '<mujoco><compiler settotalmass="3"/>'))
    with pytest.raises(MJCFError, match=r"<compiler settotalmass>: the total mass needs the mass of body 'base'"):
        read_mjcf(p)


def test_include_cycle_and_errors_in_included_files(tmp_path):
    """A cycle names the chain; an error inside an included file names that file."""
    (tmp_path / "a.xml").write_text('<mujoco><include file="b.xml"/></mujoco>')
    (tmp_path / "b.xml").write_text('<mujoco><include file="a.xml"/></mujoco>')
    with pytest.raises(MJCFError, match=r"b\.xml: <include file='a.xml'>: include cycle \(a.xml → b.xml → a.xml\)"):
        read_mjcf(tmp_path / "a.xml")
    (tmp_path / "main.xml").write_text('<mujoco><worldbody><include file="part.xml"/></worldbody></mujoco>')
    (tmp_path / "part.xml").write_text('<mujoco><body name="p"><joint type="screw"/></body></mujoco>')
    with pytest.raises(MJCFError, match=r"part\.xml: body 'p'/joint \(unnamed\): unknown joint type 'screw'"):
        read_mjcf(tmp_path / "main.xml")


@pytest.mark.parametrize("name", FIXTURES)
def test_mujoco_backend_reads_mjcf_and_agrees(name):
    """``load(path.xml, "mujoco")`` compiles the file with MuJoCo; every term agrees with the GA reading
    (a body with several joints too: each joint's frame, twist, momentum and energy, the last one
    carrying the body)."""
    import warnings

    from motordyn.analysis.crosscheck import compare_backends
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        ga, mj = (motordyn.load(HERE / f"{name}.xml", b, fast=False) if b == "ga" else
                  motordyn.load(HERE / f"{name}.xml", b) for b in ("ga", "mujoco"))
    assert mj.frame_names == ga.frame_names and mj.body_names == ga.body_names
    report = compare_backends(HERE / f"{name}.xml", (ga, mj), states=3, seed=3)
    assert report.passed, [(row.term, row.errors) for row in report.rows if not row.passed]
    compared = {row.term for row in report.rows if row.status == ("ok",)}
    assert {"body placements", "world twists s_j", "body momenta P_j", "H_j (local)", "M", "tau"} <= compared


def test_backends_refuse_what_they_do_not_map(tmp_path):
    """Pinocchio's backend refuses a file where Pinocchio's reading has other joints than the file, naming them."""
    with pytest.raises(ValueError, match=r"joint names differ from Pinocchio's: \['j1', 'j2'\]"):
        motordyn.load(HERE / "include.xml", "pinocchio")         # Pinocchio does not expand <include>


@pytest.mark.parametrize("name", ["equality", "welded"])
def test_pinocchio_backend_reads_mjcf(name):
    """``load(path.xml, "pinocchio")`` is ``pin.buildModelFromMJCF``; on these files it agrees with the GA reading
    (on others it does not: docs/conventions.md, "Where Pinocchio's MJCF reading differs from MuJoCo's")."""
    ga, pn = motordyn.load(HERE / f"{name}.xml", "ga", fast=False), motordyn.load(HERE / f"{name}.xml", "pinocchio")
    rng = np.random.default_rng(4)
    q, v = ga.random_configuration(rng, 3), rng.standard_normal((3, ga.nv))
    assert close(pn.mass_matrix(q), ga.mass_matrix(q)) and close(pn.bias(q, v), ga.bias(q, v))


def test_missing_xml_and_routing(tmp_path):
    """A missing ``.xml`` is an MJCF error; a ``<mujoco>`` file after an XML declaration and a comment is MJCF."""
    from motordyn.model.mjcf import is_mjcf
    with pytest.raises(MJCFError, match=r"nope\.xml: cannot read file: no such MJCF file"):
        motordyn.load(str(tmp_path / "nope.xml"))
    p = tmp_path / "m.xml"
    p.write_text('<?xml version="1.0"?>\n<!-- a <robot> comment -->\n<mujoco model="m"><worldbody><body name="b">'
                 '<joint/><geom size="0.1"/></body></worldbody></mujoco>')
    assert is_mjcf(p) and not is_mjcf(Path(motordyn.model.robots.URDF_DIR) / "planar_2dof.urdf")
    assert motordyn.load(p, fast=False).model.name == "m"
    with pytest.raises(ValueError, match="declares its own free joints"):
        motordyn.load(p, floating_base=True)


def test_inertiafromgeom_false_and_group_range(tmp_path):
    """``inertiafromgeom="false"``: geoms never count (the bounded mass sits at the body's pos, as MuJoCo
    puts it); ``inertiagrouprange``: geoms of other groups do not count."""
    p = tmp_path / "nogeom.xml"
    p.write_text('<mujoco><compiler inertiafromgeom="false" boundmass="0.1" boundinertia="0.01"/><worldbody>'
                 '<body name="a" pos="0.1 0.2 0.3"><joint/><geom size="0.2"/><body name="b" pos="0.3 0 0">'
                 '<joint/><inertial pos="0.1 0 0" mass="1" diaginertia="0.1 0.2 0.3"/></body></body>'
                 '</worldbody></mujoco>')
    _check_bodies(p)
    p = tmp_path / "groups.xml"
    p.write_text('<mujoco><compiler inertiagrouprange="1 2"/><worldbody><body name="a"><joint/>'
                 '<geom size="0.2" group="3"/><geom type="box" size="0.1 0.2 0.3" pos="0.1 0 0" group="1"/>'
                 '</body></worldbody></mujoco>')
    _check_bodies(p)


@pytest.mark.parametrize("name", ["frames", "defaults", "equality", "include"])
def test_every_term_agrees_with_the_mujoco_backend(name):
    """The cross-check of every term (placements, Jacobians, frames, CoM, energies, ...) between the GA
    reading and the mujoco backend on the same MJCF file."""
    import warnings
    from motordyn.analysis.crosscheck import compare_backends
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        r = compare_backends(HERE / f"{name}.xml", ("ga", "mujoco"), states=3, fast=False)
    bad = [(x.term, x.errors) for x in r.rows if not x.passed]
    assert not bad and len(r.rows) >= 30, bad


def test_ga_backend_on_mjcf_conforms():
    """The contract's checks on an MJCF robot with a free joint, a ball joint and a body of three joints."""
    from motordyn.dynamics.contract.conformance import check_backend
    assert check_backend(motordyn.load(HERE / "multijoint.xml", fast=False)) == []


def test_pinocchio_backend_maps_a_body_with_several_joints(tmp_path):
    """Pinocchio's composite joint (three joints of one body) is three of motordyn's bodies: every term agrees
    with the GA reading (each inner joint's frame, twist, Jacobian and its rate, the massless inner bodies'
    momenta and energies) but the velocity products, which Pinocchio's composite Coriolis matrix gets wrong
    (``test_composite_joint_coriolis_breaks_its_identities`` in ``tests/test_pinocchio_mjcf.py``)."""
    import warnings

    from motordyn.analysis.crosscheck import compare_backends
    p = tmp_path / "three.xml"
    p.write_text('<mujoco><worldbody><body name="torso" pos="0 0 1"><joint name="x" type="slide" axis="1 0 0"/>'
                 '<joint name="z" type="slide" axis="0 0 1" pos="0 0.1 0"/><joint name="y" axis="0 1 0" pos="0.1 0 0.2"/>'
                 '<geom type="capsule" fromto="0 0 0 0.4 0 0.1" size="0.05"/><body name="leg" pos="0.4 0 0">'
                 '<joint name="knee" axis="0 1 0"/><geom type="box" size="0.05 0.1 0.2" pos="0 0 -0.2"/></body>'
                 '</body></worldbody></mujoco>')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        ga, pn = motordyn.load(p, fast=False), motordyn.load(p, "pinocchio")
    assert pn.body_names == ga.body_names == ("x", "z", "y", "knee")
    report = compare_backends(p, (ga, pn), states=3, seed=4)
    wrong = {row.term for row in report.rows if not row.passed}
    assert wrong <= {"C", "C v", "dH/dq", "p dot", "frame J dot", "Ag dot"} and "C" in wrong
    assert {"body placements", "world twists s_j", "body momenta P_j", "H_j (local)", "frame J (3 references)",
            "M", "tau"} <= {row.term for row in report.rows if row.status == ("ok",)}
    q = ga.random_configuration(seed=1, size=2)
    for frame in ("world", "local_world_aligned"):        # each body's own columns, at its own origin
        assert close(pn.jacobians(q, frame), ga.jacobians(q, frame), 1e-12)

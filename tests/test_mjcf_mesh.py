"""Mesh geoms' mass properties, as MuJoCo's compiler computes them (motordyn.model._mjcf_mesh).

On a closed convex mesh (a cube) every mode gives the solid's exact volume, centre and inertia
(``shell``: the surface's); on a non-convex one ``legacy`` (MuJoCo's default) overcounts the volume,
as MuJoCo does; the bodies of files with STL meshes match MuJoCo's compiled masses, centres and
inertias, dm_control's dog (162 meshes) included.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from motordyn.model._mjcf_mesh import mesh_mass_properties, read_mesh, read_msh, read_obj, read_stl
from motordyn.model.mjcf import MJCFError, read_bodies, read_mjcf

mujoco = pytest.importorskip("mujoco")

CUBE_FACES = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                       [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)


def write_stl(path, vertices, faces, ascii=False):
    """An STL file of the triangles ``vertices[faces]``."""
    T = vertices[faces].astype(np.float32)
    if ascii:
        rows = ["solid m"] + [f"facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in t)
                              + "endloop\nendfacet" for t in T] + ["endsolid m"]
        path.write_text("\n".join(rows))
        return path
    rec = np.zeros(len(T), np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    rec["v"] = T
    path.write_bytes(b"\0" * 80 + np.uint32(len(T)).tobytes() + rec.tobytes())
    return path


@pytest.mark.parametrize("ascii", [False, True])
def test_a_cube_in_every_mode(tmp_path, ascii):
    T = read_stl(write_stl(tmp_path / "cube.stl", CUBE, CUBE_FACES, ascii))
    assert T.shape == (12, 3, 3)
    for mode in ("legacy", "exact"):
        V, c, I = mesh_mass_properties(T, mode)
        assert np.isclose(V, 1.0, rtol=1e-14) and np.allclose(c, 0.5, rtol=1e-14)
        np.testing.assert_allclose(I, np.eye(3) / 6, rtol=1e-13, atol=1e-15)
    A, c, I = mesh_mass_properties(T, "shell")
    assert np.isclose(A, 6.0) and np.allclose(c, 0.5)
    np.testing.assert_allclose(I, np.eye(3) * 5 / 3, rtol=1e-13, atol=1e-15)    # ∫(y² + z²) dA over the six faces


def _u_shape():
    """Seven unit cubes in a U (a base of three, two arms of two): a closed mesh whose face centroid
    lies in the notch, outside the solid."""
    cells = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (2, 0, 1), (0, 0, 2), (2, 0, 2)]
    tris = []
    for cx, cy, cz in cells:
        for f in CUBE_FACES:
            tri = CUBE[f] + (cx, cy, cz)
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            centre = tri.mean(0) + 0.5 * n / np.linalg.norm(n)
            if tuple(np.floor(centre).astype(int)) not in cells:      # keep the outer faces only
                tris.append(tri)
    V = np.array(tris).reshape(-1, 3)
    return V, np.arange(len(V)).reshape(-1, 3)


def test_legacy_overcounts_a_non_convex_mesh_as_mujoco_does(tmp_path):
    """A U of seven unit cubes: ``exact`` gives volume 7, ``legacy`` more; each equals MuJoCo's body mass
    (density 1) with that ``<mesh inertia>``, and so do the centre and the inertia."""
    V, F = _u_shape()
    write_stl(tmp_path / "l.stl", V, F)
    T = read_stl(tmp_path / "l.stl")
    assert np.isclose(mesh_mass_properties(T, "exact")[0], 7.0) and mesh_mass_properties(T, "legacy")[0] > 7.1
    assert np.isclose(mesh_mass_properties(T, "convex")[0], 9.0)         # the hull: a 3 x 1 x 3 box
    for mode in ("legacy", "exact", "shell", "convex"):
        p = tmp_path / f"{mode}.xml"
        p.write_text(f'<mujoco><asset><mesh name="l" file="l.stl" inertia="{mode}"/></asset><worldbody>'
                     '<body name="b" pos="1 2 3" euler="10 20 30"><joint name="j"/>'
                     '<geom type="mesh" mesh="l" density="1" pos="0.1 -0.2 0.3" euler="40 0 -15"/></body>'
                     '</worldbody></mujoco>')
        _check(p)


def _check(path, tol=1e-9):
    mj = mujoco.MjModel.from_xml_path(str(path))
    bodies = read_bodies(path)[0]
    for k, b in enumerate(bodies[1:], start=1):
        if np.isnan(b.mass):
            continue
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, mj.body_iquat[k])
        I = R.reshape(3, 3) @ np.diag(mj.body_inertia[k]) @ R.reshape(3, 3).T
        scale = max(1.0, float(mj.body_mass[k]))
        assert abs(b.mass - mj.body_mass[k]) <= tol * scale, (path.name, b.name)
        assert np.abs(b.ipos - mj.body_ipos[k]).max() <= tol * max(1.0, np.abs(mj.body_ipos[k]).max())
        assert np.abs(b.inertia - I).max() <= 1e-7 * np.abs(I).max(), (path.name, b.name)   # dog: 1.2e-8 measured


def test_mesh_assets_refpos_refquat_scale_and_meshdir(tmp_path):
    (tmp_path / "meshes").mkdir()
    write_stl(tmp_path / "meshes" / "cube.stl", CUBE, CUBE_FACES)
    p = tmp_path / "m.xml"
    p.write_text('<mujoco><compiler meshdir="meshes"/><asset><mesh file="cube.stl" scale="0.5 2 1" '
                 'refpos="0.1 0.2 0.3" refquat="0.9 0.1 0.3 0.2"/></asset><worldbody><body name="b">'
                 '<joint name="j"/><geom type="mesh" mesh="cube" mass="3"/></body></worldbody></mujoco>')
    _check(p)


def test_missing_mesh_file_and_unread_modes_are_named(tmp_path):
    p = tmp_path / "m.xml"
    p.write_text('<mujoco><asset><mesh name="m" file="gone.stl"/></asset><worldbody><body name="b"><joint/>'
                 '<geom type="mesh" mesh="m"/></body></worldbody></mujoco>')
    with pytest.raises(MJCFError, match=r"m\.xml: <mesh 'm'>: cannot read the mesh file .*gone\.stl"):
        read_mjcf(p)
    write_stl(tmp_path / "gone.stl", CUBE, CUBE_FACES)
    p.write_text(p.read_text().replace('file="gone.stl"', 'file="gone.stl" inertia="hull"'))
    with pytest.raises(MJCFError, match=r"<mesh 'm'>: inertia='hull': expected one of legacy, exact, shell, convex"):
        read_mjcf(p)
    write_stl(tmp_path / "flat.stl", CUBE[:4], np.array([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]]))
    p.write_text(p.read_text().replace('file="gone.stl" inertia="hull"', 'file="flat.stl" inertia="convex"'))
    with pytest.raises(MJCFError, match=r"<mesh 'm'>: the convex hull of the mesh's 4 vertices has no volume"):
        read_mjcf(p)
    p.write_text(p.read_text().replace('file="flat.stl" inertia="convex"', 'file="m.ply"'))
    with pytest.raises(MJCFError, match=r"<mesh 'm'>: file 'm.ply': motordyn reads .stl, .obj, .msh mesh files"):
        read_mjcf(p)
    p.write_text(p.read_text().replace('mesh="m"', 'mesh="nope"'))
    with pytest.raises(MJCFError, match=r"mesh 'nope': no <mesh> asset of that name"):
        read_mjcf(p)


@pytest.mark.skipif(importlib.util.find_spec("dm_control") is None, reason="needs dm_control (motordyn[test])")
def test_dm_control_dog_matches_mujoco():
    """dm_control's dog: 63 bodies whose inertia comes from 162 STL meshes and capsules."""
    path = Path(importlib.util.find_spec("dm_control").origin).parent / "suite" / "dog.xml"
    _check(path)


def write_obj(path, vertices, faces):
    """An OBJ file of the triangles ``vertices[faces]``, with ``v/vt/vn`` corners, every other face by
    negative (relative) indices."""
    lines = [f"v {x} {y} {z}" for x, y, z in vertices] + ["vt 0 0", "vn 0 0 1"]
    n = len(vertices)
    for k, f in enumerate(faces):
        lines.append("f " + " ".join(f"{i - n if k % 2 else i + 1}/1/1" for i in f))
    path.write_text("# motordyn test\n" + "\n".join(lines) + "\n")
    return path


def write_msh(path, vertices, faces):
    """MuJoCo's legacy MSH file: counts, float32 vertices, normals (none), texture coordinates (none), faces."""
    head = np.array([len(vertices), 0, 0, len(faces)], "<i4").tobytes()
    path.write_bytes(head + vertices.astype("<f4").tobytes() + faces.astype("<i4").tobytes())
    return path


@pytest.mark.parametrize("fmt", ["obj", "msh"])
def test_obj_and_msh_files_match_mujoco(tmp_path, fmt):
    """The U of seven cubes as an OBJ file and as an MSH file: the triangles of the STL, and MuJoCo's body
    in every mode."""
    V, F = _u_shape()
    U, F = np.unique(V, axis=0, return_inverse=True)
    F = F.reshape(-1, 3)
    path = (write_obj if fmt == "obj" else write_msh)(tmp_path / f"u.{fmt}", U, F)
    np.testing.assert_array_equal(read_mesh(path), U[F])
    for mode in ("legacy", "exact", "convex"):
        p = tmp_path / f"{mode}.xml"
        p.write_text(f'<mujoco><asset><mesh name="u" file="u.{fmt}" inertia="{mode}"/></asset><worldbody>'
                     '<body name="b" pos="1 2 3" euler="10 20 30"><joint name="j"/>'
                     '<geom type="mesh" mesh="u" density="2" pos="0.1 -0.2 0.3" euler="40 0 -15"/></body>'
                     '</worldbody></mujoco>')
        _check(p)


def test_obj_polygons_are_fans(tmp_path):
    """A quad and a pentagon face: split into fans from their first corner."""
    p = tmp_path / "poly.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nf 1 2 3 4\nf 1 4 5 2 3\n")
    T = read_obj(p)
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 0.5, 0]], float)
    np.testing.assert_array_equal(T, V[[[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1], [0, 1, 2]]])
    quads = "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"    # a box of six quads
    (tmp_path / "box.obj").write_text("".join(f"v {x} {2 * y} {3 * z}\n" for x, y, z in CUBE) + quads)
    m = tmp_path / "box.xml"
    m.write_text('<mujoco><asset><mesh name="b" file="box.obj"/></asset><worldbody><body name="b"><joint name="j"/>'
                 '<geom type="mesh" mesh="b" euler="10 20 30"/></body></worldbody></mujoco>')
    _check(m)
    assert np.isclose(read_bodies(m)[0][1].mass, 6000.0)


@pytest.mark.parametrize("text, match", [
    ("v 0 0 0\nf 1 2 3\n", r"line 2: 'f 1 2 3': a face needs three vertices that exist"),
    ("v 0 0 x\n", r"line 1: 'v 0 0 x'"),
    ("v 0 0 0\n", r"an OBJ file without faces"),
])
def test_bad_obj_files_name_the_line(tmp_path, text, match):
    p = tmp_path / "bad.obj"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_obj(p)


def test_bad_msh_files_are_named(tmp_path):
    V, F = CUBE, CUBE_FACES
    p = write_msh(tmp_path / "c.msh", V, F)
    p.write_bytes(p.read_bytes()[:-4])
    with pytest.raises(ValueError, match=r"c\.msh: an MSH file whose size .* does not match its counts"):
        read_msh(p)
    write_msh(p, V, F + 1)
    with pytest.raises(ValueError, match=r"a face index out of range \(0\.\.7\)"):
        read_msh(p)

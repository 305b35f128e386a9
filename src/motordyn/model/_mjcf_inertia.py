"""Inertia of MJCF geoms, as MuJoCo's compiler computes it (solid bodies of uniform density).

Each geom's mass is its ``mass`` attribute, or ``density`` (default 1000 kg/m³) times its volume;
its inertia about its centre, in the geom frame, is that of a solid sphere, capsule, cylinder,
box or ellipsoid (MuJoCo's default ``shellinertia="false"``).  ``fromto`` places a capsule,
cylinder, box or ellipsoid between two points: the centre at the midpoint, the geom's z along
the segment by the smallest rotation, and the half-length from the segment (a box or an
ellipsoid then has ``size[0]`` as both other half-sizes, as MuJoCo makes it).
"""

from __future__ import annotations

import numpy as np

from motordyn.model._mjcf_mesh import MESH_FORMATS, MESH_INERTIA, mesh_mass_properties, read_mesh
from motordyn.model._mjcf_rotations import z_to_matrix

__all__ = ["geom_inertia", "SHAPES"]

#: geom types whose inertia is computed here, and how many ``size`` numbers each uses
SHAPES = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "ellipsoid": 3}


def _shape(kind, s):
    """Volume and unit-mass principal moments (geom frame) of a solid shape of sizes ``s``."""
    if kind == "sphere":
        r = s[0]
        return 4.0 / 3.0 * np.pi * r**3, np.full(3, 0.4 * r * r)
    if kind == "capsule":
        r, h = s[0], 2.0 * s[1]                      # h: the cylinder's full height
        v_cyl, v_sph = np.pi * r * r * h, 4.0 / 3.0 * np.pi * r**3
        V = v_cyl + v_sph
        mc, ms = v_cyl / V, v_sph / V                # unit mass split between cylinder and caps
        ixx = mc * (3 * r * r + h * h) / 12.0 + ms * (0.4 * r * r + h * (3 * r + 2 * h) / 8.0)
        izz = mc * r * r / 2.0 + ms * 0.4 * r * r
        return V, np.array([ixx, ixx, izz])
    if kind == "cylinder":
        r, h = s[0], 2.0 * s[1]
        ixx = (3 * r * r + h * h) / 12.0
        return np.pi * r * r * h, np.array([ixx, ixx, r * r / 2.0])
    if kind == "box":
        a, b, c = 2.0 * np.asarray(s[:3])
        return a * b * c, np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
    a, b, c = s[:3]                                   # ellipsoid
    return 4.0 / 3.0 * np.pi * a * b * c, np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 5.0


def geom_inertia(doc, el, where, attrs):
    """``(mass, centre, I_centre)`` of one geom in its body's frame.

    Parameters
    ----------
    doc : MJCFDocument
    el : Element
        The ``<geom>``.
    where : str
        Names it in errors.
    attrs : dict
        Its attributes, defaults resolved.

    Returns
    -------
    mass : float
    centre : ndarray, shape (3,)
    inertia : ndarray, shape (3, 3)
        About the centre, body-frame axes.
    """
    kind = attrs.get("type", "sphere")
    if kind == "mesh":
        return _mesh_geom(doc, el, where, attrs)
    if kind not in SHAPES:
        doc.fail(el, where, f"geom type {kind!r}: its inertia is not computed by motordyn yet "
                 "(sphere, capsule, cylinder, box, ellipsoid); give the body an <inertial>")
    if attrs.get("shellinertia", "false") == "true":
        doc.fail(el, where, "shellinertia='true' is not read yet; give the body an <inertial>")
    size = np.zeros(3)
    if "size" in attrs:
        s = doc.floats(el, "size", where, None, attrs=attrs)
        size[:min(3, len(s))] = s[:3]
    if "fromto" in attrs and kind != "sphere":
        ft = doc.floats(el, "fromto", where, 6, attrs=attrs)
        d = ft[3:] - ft[:3]
        L = np.linalg.norm(d)
        if not L > 0:
            doc.fail(el, where, "fromto: the two points coincide")
        if kind in ("capsule", "cylinder"):
            size[1] = L / 2.0
        else:                                         # MuJoCo: a box or ellipsoid is round about the segment
            size[1], size[2] = size[0], L / 2.0
        R, c = z_to_matrix(d), (ft[:3] + ft[3:]) / 2.0
    else:
        H = doc.placement(el, where, attrs)
        R, c = H[:3, :3], H[:3, 3]
    need = SHAPES[kind]
    if np.any(size[:need] <= 0):
        doc.fail(el, where, f"a {kind} needs {need} positive size number{'s' if need > 1 else ''}, "
                 f"got size {size[:need].tolist()}")
    V, unit = _shape(kind, size)
    if "mass" in attrs:
        m = doc.floats(el, "mass", where, 1, attrs=attrs)[0]
    else:
        m = doc.floats(el, "density", where, 1, (1000.0,), attrs=attrs)[0] * V
    if m < 0:
        doc.fail(el, where, f"negative mass {m}")
    I = R @ np.diag(m * unit) @ R.T
    if not (np.isfinite(m) and np.all(np.isfinite(I))):
        doc.fail(el, where, f"mass {m:g} or inertia is not finite (overflow from size {size.tolist()})")
    return m, c, I


def _mesh_geom(doc, el, where, attrs):
    """``(mass, centre, I_centre)`` of a mesh geom: its ``<mesh>`` asset's file, as MuJoCo reads it
    (:mod:`motordyn.model._mjcf_mesh`), placed by the geom's frame (the mesh file's frame)."""
    name = attrs.get("mesh")
    if name is None:
        doc.fail(el, where, "a mesh geom needs a 'mesh' attribute")
    asset = next((m for a in doc.root.iter("asset") for m in a.findall("mesh") if m.get("name", _stem(m)) == name),
                 None)
    if asset is None:
        doc.fail(el, where, f"mesh {name!r}: no <mesh> asset of that name")
    mw = f"<mesh '{name}'>"
    ma = doc.attributes(asset, mw, None)
    mode = ma.get("inertia", "legacy")
    if mode not in MESH_INERTIA:
        doc.fail(asset, mw, f"inertia={mode!r}: expected one of {', '.join(MESH_INERTIA)}")
    if asset.get("file") is None:
        doc.fail(asset, mw, "a mesh without a 'file' (vertices in the XML) is not read yet")
    folder = doc.compiler.meshdir or doc.compiler.assetdir or ""
    path = doc.path.parent / folder / asset.get("file")
    if path.suffix.lower() not in MESH_FORMATS:
        doc.fail(asset, mw, f"file {asset.get('file')!r}: motordyn reads {', '.join(MESH_FORMATS)} mesh files; "
                 "give the body an <inertial>")
    try:
        T = read_mesh(path)
    except OSError as e:
        doc.fail(asset, mw, f"cannot read the mesh file {path}: {e.strerror}")
    except ValueError as e:
        doc.fail(asset, mw, str(e))
    T = T - doc.floats(asset, "refpos", mw, 3, (0.0, 0.0, 0.0), attrs=ma)
    q = doc.floats(asset, "refquat", mw, 4, (1.0, 0.0, 0.0, 0.0), attrs=ma)
    if np.any(q != [1.0, 0.0, 0.0, 0.0]):
        from motordyn.model._mjcf_rotations import quat_matrix
        T = T @ quat_matrix(q / np.linalg.norm(q))               # each vertex by Rᵀ (MuJoCo's mulvecmatT)
    T = T * doc.floats(asset, "scale", mw, 3, (1.0, 1.0, 1.0), attrs=ma)
    try:
        V, com, I_unit = mesh_mass_properties(T, mode)
    except ValueError as e:                         # a convex hull without volume
        doc.fail(asset, mw, str(e))
    if not V > 0:
        doc.fail(asset, mw, f"mesh volume {V:g} is not positive (MuJoCo refuses it too)")
    m = (doc.floats(el, "mass", where, 1, attrs=attrs)[0] if "mass" in attrs
         else doc.floats(el, "density", where, 1, (1000.0,), attrs=attrs)[0] * V)
    if m < 0:
        doc.fail(el, where, f"negative mass {m}")
    H = doc.placement(el, where, attrs)
    R = H[:3, :3]
    return m, H[:3, 3] + R @ com, R @ (m / V * I_unit) @ R.T


def _stem(mesh):
    """MuJoCo's default name of a ``<mesh>``: its file name without the extension."""
    f = mesh.get("file", "")
    return f.rsplit("/", 1)[-1].rsplit(".", 1)[0]

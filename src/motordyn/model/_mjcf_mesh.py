"""Mass properties of MJCF mesh geoms, as MuJoCo's compiler computes them (``user_mesh.cc``).

A ``<mesh>`` asset is read from its file (STL, binary or ASCII; Wavefront OBJ, its polygons split
into fans of triangles; MuJoCo's legacy binary MSH; MuJoCo stores the vertices as float32), moved
by ``refpos`` and ``refquat`` and scaled by ``scale``, and its volume, centre and inertia come
from MuJoCo's pyramid sums over the faces:

- the face centroid ``f`` (the area-weighted mean of the triangle centres);
- the volume ``V = Σ (c_t − f) · n_t A_t / 3`` and the centre ``Σ V_t (¾ c_t + ¼ f) / V``;
- about that centre, ``P_ij = Σ V_t / 20 (2 Σ_k x_ki x_kj + Σ_{k≠l} x_ki x_lj)`` over the triangle's
  corners ``x_k``, and ``I = tr(P) 1 − P``.

``inertia="legacy"`` (MuJoCo's default) takes every pyramid's volume positive, which overcounts a
non-convex mesh; ``"exact"`` keeps the signs (a watertight, outward-oriented mesh); ``"shell"``
puts the mass on the surface (``V_t = A_t``, ``/12``); ``"convex"`` takes the exact sums over the
mesh's convex hull, from scipy's qhull (the library MuJoCo computes its hulls with).  No mesh
library is used otherwise: MuJoCo's legacy sums are not a standard mass-properties routine
(trimesh's exact volume of dm_control's dog bones is 2.0e-5 m³ where MuJoCo counts 3.6e-5), and
the three file formats are a few lines each.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MESH_INERTIA", "MESH_FORMATS", "read_mesh", "read_stl", "read_obj", "read_msh", "convex_hull",
           "mesh_mass_properties"]

#: the ``<mesh inertia>`` modes read (MuJoCo's default ``legacy``)
MESH_INERTIA = ("legacy", "exact", "shell", "convex")
#: the mesh file suffixes read
MESH_FORMATS = (".stl", ".obj", ".msh")


def read_mesh(path):
    """The triangles of a mesh file, by its suffix (:data:`MESH_FORMATS`), ``(n, 3, 3)`` float64.

    Parameters
    ----------
    path : Path

    Returns
    -------
    ndarray, shape (n, 3, 3)

    Raises
    ------
    ValueError
        An unknown suffix, or a file that is not of its format.
    OSError
        The file cannot be read.
    """
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ValueError(f"{path}: motordyn reads {', '.join(MESH_FORMATS)} mesh files, not {suffix or 'this one'}")
    return {".stl": read_stl, ".obj": read_obj, ".msh": read_msh}[suffix](path)


def read_obj(path):
    """The triangles of a Wavefront OBJ file: its ``v`` vertices and ``f`` faces (1-based or negative
    indices, ``v/vt/vn`` forms), each polygon split into a fan from its first corner.

    Parameters
    ----------
    path : Path

    Returns
    -------
    ndarray, shape (n, 3, 3)

    Raises
    ------
    ValueError
        A bad number, an index out of range, or no face.
    """
    verts, faces = [], []
    for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        words = line.split()
        try:
            if words[:1] == ["v"]:
                verts.append([float(x) for x in words[1:4]])
            elif words[:1] == ["f"]:
                idx = [int(w.split("/")[0]) for w in words[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                if len(idx) < 3 or not all(0 <= i < len(verts) for i in idx):
                    raise ValueError("a face needs three vertices that exist")
                faces += [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]
        except ValueError as e:
            raise ValueError(f"{path}: line {k}: {line.strip()!r}: {e}") from None
    if not faces:
        raise ValueError(f"{path}: an OBJ file without faces")
    V = np.asarray(verts, dtype=np.float32).astype(np.float64)
    return V[np.asarray(faces)]


def read_msh(path):
    """The triangles of MuJoCo's legacy binary MSH file: four int32 counts (vertices, normals,
    texture coordinates, faces), then float32 vertices, normals and texture coordinates, then
    int32 faces.

    Parameters
    ----------
    path : Path

    Returns
    -------
    ndarray, shape (n, 3, 3)

    Raises
    ------
    ValueError
        A file whose size does not match its counts, or a face index out of range.
    """
    data = path.read_bytes()
    if len(data) < 16:
        raise ValueError(f"{path}: not an MSH file (shorter than its header)")
    nv, nn, nt, nf = (int(x) for x in np.frombuffer(data, "<i4", 4))
    if min(nv, nn, nt, nf) < 0 or len(data) != 16 + 4 * (3 * nv + 3 * nn + 2 * nt + 3 * nf) or not nf:
        raise ValueError(f"{path}: an MSH file whose size {len(data)} does not match its counts "
                         f"({nv} vertices, {nn} normals, {nt} texture coordinates, {nf} faces)")
    V = np.frombuffer(data, "<f4", 3 * nv, 16).reshape(nv, 3).astype(np.float64)
    F = np.frombuffer(data, "<i4", 3 * nf, 16 + 4 * (3 * nv + 3 * nn + 2 * nt)).reshape(nf, 3)
    if F.min() < 0 or F.max() >= nv:
        raise ValueError(f"{path}: a face index out of range (0..{nv - 1})")
    return V[F]


def convex_hull(T):
    """The triangles of the convex hull of the mesh ``T``'s vertices, oriented outward (scipy's qhull).

    Parameters
    ----------
    T : ndarray, shape (n, 3, 3)

    Returns
    -------
    ndarray, shape (m, 3, 3)

    Raises
    ------
    ValueError
        Vertices with no volume (all on a plane, a line or a point).
    """
    from scipy.spatial import ConvexHull, QhullError

    V = np.unique(T.reshape(-1, 3), axis=0)
    try:
        hull = ConvexHull(V)
    except (QhullError, ValueError) as e:
        raise ValueError(f"the convex hull of the mesh's {len(V)} vertices has no volume "
                         f"({str(e).splitlines()[0]})") from None
    H = V[hull.simplices]
    n = np.cross(H[:, 1] - H[:, 0], H[:, 2] - H[:, 0])
    inward = np.einsum("ij,ij->i", n, hull.equations[:, :3]) < 0
    H[inward] = H[inward][:, [0, 2, 1]]
    return H


def read_stl(path):
    """The triangles of an STL file, ``(n, 3, 3)`` float64 (from MuJoCo's float32), binary or ASCII.

    Parameters
    ----------
    path : Path

    Returns
    -------
    ndarray, shape (n, 3, 3)

    Raises
    ------
    ValueError
        A file that is neither (its size does not match its triangle count, or no vertices).
    """
    data = path.read_bytes()
    if len(data) >= 84:
        n = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(data, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), n, 84)
            return rec["v"].astype(np.float64)
    words = data.decode("ascii", errors="replace").split()
    if not words or words[0] != "solid":
        raise ValueError(f"{path}: not an STL file (binary size or ASCII 'solid' header)")
    xyz = []
    for i, w in enumerate(words):
        if w == "vertex":
            xyz.append([float(x) for x in words[i + 1:i + 4]])
    if not xyz or len(xyz) % 3:
        raise ValueError(f"{path}: an ASCII STL file with {len(xyz)} vertices (not whole triangles)")
    return np.asarray(xyz, dtype=np.float32).astype(np.float64).reshape(-1, 3, 3)


def _triangles(T):
    """Areas, unit normals and centres of triangles ``T`` (MuJoCo's ``triangle``: faces below 1e-15 ignored)."""
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    length = np.linalg.norm(n, axis=1)
    keep = length >= 1e-15
    area = np.where(keep, length / 2.0, 0.0)
    unit = np.where(keep[:, None], n / np.where(keep, length, 1.0)[:, None], 0.0)
    return area, unit, T.mean(axis=1)


def mesh_mass_properties(T, mode="legacy"):
    """Volume (or area, ``"shell"``), centre and inertia per unit density of the mesh ``T``.

    Parameters
    ----------
    T : ndarray, shape (n, 3, 3)
        Triangles, in the mesh's frame (after ``refpos``, ``refquat`` and ``scale``).
    mode : {"legacy", "exact", "shell", "convex"}

    Returns
    -------
    volume : float
    centre : ndarray, shape (3,)
    inertia : ndarray, shape (3, 3)
        About the centre, per unit density (multiply by the density, or by mass / volume).
    """
    if mode == "convex":
        T, mode = convex_hull(T), "exact"
    area, unit, centre = _triangles(T)
    face = (area[:, None] * centre).sum(0) / area.sum()
    if mode == "shell":
        vol = area
        com = (area[:, None] * centre).sum(0) / area.sum()
    else:
        vol = np.einsum("ij,ij->i", centre - face, unit) * area / 3.0
        vol = np.abs(vol) if mode == "legacy" else vol
        com = (vol[:, None] * (0.75 * centre + 0.25 * face)).sum(0) / vol.sum()
    X = T - com
    area, unit, centre = _triangles(X)
    if mode == "shell":
        vol, C = area, 12.0
    else:
        vol, C = np.einsum("ij,ij->i", centre, unit) * area / 3.0, 20.0
        vol = np.abs(vol) if mode == "legacy" else vol
    S = np.einsum("t,tki,tkj->ij", vol, X, X)                       # Σ_k x_ki x_kj
    s = X.sum(axis=1)
    P = (S + np.einsum("t,ti,tj->ij", vol, s, s)) / C                 # 2 Σ_k + Σ_{k≠l} = Σ_k + (Σ_k)(Σ_l)
    return float(vol.sum()), com, np.trace(P) * np.eye(3) - P

"""MJCF's orientations as rotation matrices: ``quat`` (w, x, y, z), ``axisangle``, ``euler`` with
``eulerseq``, and the smallest rotation taking z to a direction (``zaxis``, ``fromto``)."""

from __future__ import annotations

import numpy as np

from motordyn import algebra as ga

__all__ = ["quat_matrix", "euler_matrix", "z_to_matrix"]


def quat_matrix(q):
    """Rotation matrix of a quaternion ``(w, x, y, z)`` (MJCF's order), normalized first.

    Parameters
    ----------
    q : array_like, shape (4,)

    Returns
    -------
    ndarray, shape (3, 3)
    """
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return ga.rotation_matrix(np.array([w, -x, -y, -z, 0.0, 0.0, 0.0, 0.0]))   # the rotor of (w, x, y, z)


def _axis_angle(axis, angle):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def euler_matrix(angles, seq):
    """MJCF ``euler`` rotation: the three turns of ``seq``, each about its axis.

    A lowercase letter turns about the axis of the frame turned so far (intrinsic: the matrix
    multiplies on the right); an uppercase letter about the fixed parent axis (extrinsic: on the
    left), as MuJoCo's ``eulerseq``.

    Parameters
    ----------
    angles : array_like, shape (3,)
        In radians.
    seq : str
        Three letters of ``xyzXYZ``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    R = np.eye(3)
    for ch, ang in zip(seq, angles):
        Ri = _axis_angle(np.eye(3)["xyz".index(ch.lower())], ang)
        R = R @ Ri if ch.islower() else Ri @ R
    return R


def z_to_matrix(v):
    """The smallest rotation taking ``z`` to the direction ``v`` (MuJoCo's ``zaxis`` and ``fromto``).

    Parameters
    ----------
    v : array_like, shape (3,)

    Returns
    -------
    ndarray, shape (3, 3)
    """
    v = np.asarray(v, dtype=float) / np.linalg.norm(v)
    axis = np.cross([0.0, 0.0, 1.0], v)
    s = np.linalg.norm(axis)
    if s < 1e-10:
        return np.eye(3) if v[2] > 0 else _axis_angle([1.0, 0.0, 0.0], np.pi)
    return _axis_angle(axis / s, np.arctan2(s, v[2]))

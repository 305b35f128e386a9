"""Named frames of a robot: every URDF link, fixed to a body (or to the world) at a placement.

A frame is a link of the robot.  The link of a moving joint is its body's own frame; a link
hanging from a fixed joint is rigidly attached to the body of its nearest moving ancestor
(the body it was merged into), or to the world where no moving joint lies between it and the
root.  :class:`FrameTable` stores, for each frame, that body (``-1`` for the world) and the
frame's placement relative to the body's frame, as a motor ``P`` (``docs/conventions.md``,
§1): at a configuration ``q`` the frame's world motor is ``X_f(q) = X_b(q) P``, with ``X_b``
the body (joint) frame's world motor, and ``P`` itself for a frame fixed to the world.

Order: the bodies' own links first, in body order (frame ``k < n_bodies`` is the link of
moving joint ``body_names[k]``), then every other link in the reader's depth-first order
(Pinocchio's order of the links).  A robot built in code has one frame per body, named as the
body.  :func:`frame_index` resolves a frame given by name or by index.
"""

from __future__ import annotations

import difflib
import numbers
from dataclasses import dataclass

import numpy as np

from motordyn import algebra as ga

__all__ = ["FrameTable", "frame_index", "bodies_only", "from_links"]


@dataclass(frozen=True, eq=False)
class FrameTable:
    """The named frames of a robot, each with its body and its placement on that body.

    Attributes
    ----------
    names : tuple of str
        One per frame, unique (the URDF link names).
    body : ndarray of int, shape (n_frames,)
        The body each frame is fixed to, ``-1`` for the world.
    placement : ndarray, shape (n_frames, 8)
        Motor of each frame relative to its body's (joint) frame; relative to the world for a
        frame fixed to the world.
    """

    names: tuple
    body: np.ndarray
    placement: np.ndarray

    def __post_init__(self):
        names = tuple(str(n) for n in self.names)
        body = np.array(self.body, dtype=int).reshape(-1)
        placement = np.array(self.placement, dtype=float).reshape(-1, 8)
        if not (len(names) == len(body) == len(placement)):
            raise ValueError(f"FrameTable: {len(names)} names, {len(body)} bodies and {len(placement)} "
                             "placements: expected one of each per frame")
        seen = set()
        for n in names:
            if n in seen:
                raise ValueError(f"FrameTable: frame name {n!r} listed twice")
            seen.add(n)
        body.setflags(write=False)
        placement.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "body", body)
        object.__setattr__(self, "placement", placement)

    def __len__(self):
        return len(self.names)

    def home(self, body_frames):
        """World motors of the frames at home, ``X_b(0) P`` (``P`` for a frame on the world).

        Parameters
        ----------
        body_frames : ndarray, shape (n_bodies, 8)
            The bodies' (joint) frames at home (``RobotModel.frames``).

        Returns
        -------
        ndarray, shape (n_frames, 8)
        """
        out = self.placement.copy()
        on = self.body >= 0
        if on.any():
            out[on] = ga.gp(np.asarray(body_frames)[self.body[on]], self.placement[on])
        return out


def bodies_only(body_names):
    """One frame per body, named as the body, at the body's own frame (a robot built in code).

    Parameters
    ----------
    body_names : sequence of str

    Returns
    -------
    FrameTable
    """
    n = len(body_names)
    identity = np.zeros((n, 8))
    identity[:, 0] = 1.0
    return FrameTable(tuple(body_names), np.arange(n), identity)


def from_links(links, body_link, body_home):
    """The frame table of a URDF: every link, the bodies' own links first.

    Parameters
    ----------
    links : sequence of (str, int, ndarray)
        Every link as the reader's depth-first walk reaches it: its name, the body it is
        fixed to (``-1`` for the world) and its world placement at home, a 4x4 matrix.
    body_link : sequence of str
        The link of each body (the child link of its moving joint), in body order.
    body_home : ndarray, shape (n_bodies, 4, 4)
        The bodies' frames at home (each is its own link's placement).

    Returns
    -------
    FrameTable
    """
    first = {name: k for k, name in enumerate(body_link)}
    order = list(body_link) + [name for name, _, _ in links if name not in first]
    by_name = {name: (body, H) for name, body, H in links}
    bodies, motors = [], []
    for name in order:
        body, H = by_name[name]
        bodies.append(body)
        if name in first:
            motors.append(np.eye(4))                 # the body's own link: its frame exactly
        elif body < 0:
            motors.append(H)
        else:
            motors.append(np.linalg.solve(body_home[body], H))
    return FrameTable(tuple(order), np.array(bodies, dtype=int),
                      ga.from_matrix(np.array(motors).reshape(-1, 4, 4)))


def frame_index(names, frame, source=""):
    """The index of ``frame`` (a name or an index into ``names``), or an error saying why not.

    Parameters
    ----------
    names : sequence of str
        The robot's frame names (``dyn.frame_names``).
    frame : str or int
        A frame name, or its index in ``names`` (``0 ≤ frame < len(names)``; not a Pinocchio
        frame id).
    source : str
        The robot, named in the message.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        An unknown name (the message suggests the nearest names, by :mod:`difflib`) or an
        index out of range.
    TypeError
        Neither a string nor an integer.
    """
    where = f"{source}: " if source else ""
    if isinstance(frame, str):
        try:
            return names.index(frame)
        except ValueError:
            pass
        near = difflib.get_close_matches(frame, names, n=3, cutoff=0.5)
        hint = f"; nearest: {', '.join(repr(n) for n in near)}" if near else ""
        raise ValueError(f"{where}frame: no frame named {frame!r}{hint} "
                         f"(dyn.frame_names lists the {len(names)} frames)") from None
    if isinstance(frame, numbers.Integral) and not isinstance(frame, (bool, np.bool_)):
        k = int(frame)
        if not 0 <= k < len(names):
            raise ValueError(f"{where}frame: index {k} out of range: expected 0 ≤ frame < {len(names)} "
                             "(an index into dyn.frame_names, not a Pinocchio frame id)")
        return k
    raise TypeError(f"{where}frame: expected a frame name (str) or an index into dyn.frame_names (int), "
                    f"got {type(frame).__name__}")

"""Joint orders: ``q`` and ``v`` moved between two orders of the same joints.

motordyn orders a URDF's joints as Pinocchio does (``docs/conventions.md``, §7), so its
``q``, ``v`` and ``τ`` pass unchanged to Pinocchio; another tool (a ROS ``JointState``, a
MuJoCo model, a controller's table) may list the same joints in another order.
:func:`reorder_q` moves configurations between two orders and :func:`reorder_v` velocities,
accelerations, torques and momenta; a joint keeps its whole block (four numbers of a ball
joint's quaternion, seven of a floating joint's ``q``, six of its ``v``), so the two differ
where ``nq ≠ nv``.  Both take one state ``(n,)`` or a batch ``(B, n)``.

>>> import numpy as np, motordyn
>>> from motordyn.model.joint_order import reorder_q
>>> dyn = motordyn.load("planar_2dof", fast=False)
>>> other = dyn.joint_names[::-1]
>>> q = np.array([0.1, 0.2])
>>> reorder_q(q, dyn, dyn.joint_names, other)          # motordyn's order → another
array([0.2, 0.1])
>>> reorder_q(reorder_q(q, dyn, dyn.joint_names, other), dyn, other, dyn.joint_names)
array([0.1, 0.2])
"""

from __future__ import annotations

import numpy as np

__all__ = ["reorder_q", "reorder_v", "permutation"]


def _sizes(layout, which):
    """Each joint with coordinates → its block size in ``q`` (``which="nq"``) or ``v``."""
    if hasattr(layout, "cspace"):                                  # a Dynamics
        joints = layout.cspace.joints
    elif hasattr(layout, "configuration_space"):                   # a RobotModel
        joints = layout.configuration_space()
    else:
        raise TypeError(f"layout: expected a Dynamics or a RobotModel, got {type(layout).__name__}")
    names = tuple(layout.joint_names)
    return dict(zip(names, (getattr(j, which) for j, _, _ in joints))), names


def _coupled(layout):
    """The coupled mimic joints' names (``Dynamics.mimic``, ``RobotModel.mimic_names``)."""
    if hasattr(layout, "mimic_names"):
        return set(layout.mimic_names)
    return set(getattr(layout, "mimic", ()))


def _names(order, argname, known, layout):
    """``order`` as a tuple of str, checked to list each joint of ``known`` exactly once."""
    if isinstance(order, str):
        raise TypeError(f"{argname}: expected a sequence of joint names, got the string {order!r}")
    order = tuple(order)
    bad = [nm for nm in order if not isinstance(nm, str)]
    if bad:
        raise TypeError(f"{argname}: expected joint names (str), got {bad[0]!r}")
    unknown = [nm for nm in order if nm not in known]
    if unknown:
        coupled = [nm for nm in unknown if nm in _coupled(layout)]
        why = (f"; {', '.join(repr(nm) for nm in coupled)} follow(s) a leader (coupled mimic joint, "
               "no coordinate of its own)" if coupled else "")
        raise ValueError(f"{argname}: unknown joint name(s) {', '.join(repr(nm) for nm in unknown)}; "
                         f"the joints with coordinates are {', '.join(known)}{why}")
    seen, dup = set(), []
    for nm in order:
        if nm in seen:
            dup.append(nm)
        seen.add(nm)
    if dup:
        raise ValueError(f"{argname}: joint name(s) listed twice: {', '.join(repr(nm) for nm in dup)}")
    missing = [nm for nm in known if nm not in seen]
    if missing:
        raise ValueError(f"{argname}: {len(order)} joint names for {len(known)} joints; missing "
                         + ", ".join(repr(nm) for nm in missing))
    return order


def permutation(layout, source, target, which="nq"):
    """The gather ``x_target = x_source[..., index]`` between two joint orders.

    Parameters
    ----------
    layout : Dynamics or RobotModel
        Gives each joint's block size (``joint_names`` and the configuration space).
    source, target : sequence of str
        Two orders of ``layout.joint_names`` (each joint with coordinates exactly once).
    which : {"nq", "nv"}
        Blocks of ``q`` or of ``v``.

    Returns
    -------
    ndarray of int, shape (nq,) or (nv,)

    Raises
    ------
    ValueError
        ``source`` or ``target`` names an unknown joint (a coupled mimic joint among them:
        it has no coordinate), lists one twice or misses one; ``which`` is not ``"nq"`` or ``"nv"``.
    TypeError
        ``layout`` is neither a Dynamics nor a RobotModel; an order is a string or holds a non-string.
    """
    if which not in ("nq", "nv"):
        raise ValueError(f"which: expected 'nq' or 'nv', got {which!r}")
    size, known = _sizes(layout, which)
    source = _names(source, "source", known, layout)
    target = _names(target, "target", known, layout)
    start, k = {}, 0
    for nm in source:
        start[nm] = k
        k += size[nm]
    return np.array([start[nm] + i for nm in target for i in range(size[nm])], dtype=int)


def _reorder(x, layout, source, target, which, argname):
    idx = permutation(layout, source, target, which)
    x = np.asarray(x, dtype=float)
    if x.ndim not in (1, 2) or x.shape[-1] != len(idx):
        raise ValueError(f"{argname}: expected shape ({which},) or (B, {which}) with {which} = {len(idx)}, "
                         f"got {x.shape}")
    return x[..., idx]


def reorder_q(q, layout, source, target):
    """Configurations laid out in the joint order ``source``, laid out in the order ``target``.

    Each joint's block of ``q`` moves whole (a floating joint's seven numbers, a ball joint's
    quaternion).  ``reorder_q(q, dyn, dyn.joint_names, other)`` goes from motordyn's order to
    ``other``; ``reorder_q(q, dyn, other, dyn.joint_names)`` comes back.

    Parameters
    ----------
    q : array_like, shape (nq,) or (B, nq)
    layout : Dynamics or RobotModel
        The robot (each joint's ``nq``).
    source, target : sequence of str
        The order of ``q``'s joints, and the order wanted: each an order of
        ``layout.joint_names`` (the joints with coordinates; coupled mimic joints have none).

    Returns
    -------
    ndarray, shape (nq,) or (B, nq)
        A new array.

    Raises
    ------
    ValueError
        ``q`` is not of shape ``(nq,)`` or ``(B, nq)``; ``source`` or ``target`` names an
        unknown joint, lists one twice or misses one (:func:`permutation`).
    """
    return _reorder(q, layout, source, target, "nq", "q")


def reorder_v(v, layout, source, target):
    """Velocities (or accelerations, torques, momenta) from the joint order ``source`` to ``target``.

    Each joint's block of ``v`` moves whole (a floating joint's six numbers, a ball joint's three).

    Parameters
    ----------
    v : array_like, shape (nv,) or (B, nv)
    layout : Dynamics or RobotModel
        The robot (each joint's ``nv``).
    source, target : sequence of str
        As in :func:`reorder_q`.

    Returns
    -------
    ndarray, shape (nv,) or (B, nv)
        A new array.

    Raises
    ------
    ValueError
        ``v`` is not of shape ``(nv,)`` or ``(B, nv)``; ``source`` or ``target`` names an
        unknown joint, lists one twice or misses one (:func:`permutation`).
    """
    return _reorder(v, layout, source, target, "nv", "v")

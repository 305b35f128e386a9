"""References that do not go through motordyn: Pinocchio's own model, and a plain reading of a URDF.

Shared by the tests that call ``pin`` functions directly on ``pin.buildModelFromUrdf`` of the
same file (``test_joint_order``, ``test_frames_pinocchio``, ``test_centroidal``), and by those
that check motordyn's frames and masses against the file itself (``urdf_links``).
"""

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from motordyn.model.robots import resolve_with_flag


def pinocchio_model(name):
    """``pin.buildModelFromUrdf`` of an example-robot-data robot, on a free-flyer where it has one."""
    path, ff = resolve_with_flag(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()) if ff else \
            pin.buildModelFromUrdf(str(path))


def pin_layout(dyn, pm, q, v):
    """motordyn's ``(q, v)`` in Pinocchio's layout, walking both in one order (no name lookup).

    Joint by joint, in order: a continuous or planar angle becomes ``(cos θ, sin θ)`` and a
    coupled mimic joint's coordinate is inserted (Pinocchio's model has it independent);
    every other block is copied where the cursor stands.  Also returns ``G``, Pinocchio's
    ``v = G v_ours``.
    """
    model = dyn.model
    own = {nm: (iq, iv) for nm, (_, iq, iv) in zip(dyn.joint_names, dyn.cspace.joints)}
    mimic = dict(zip(model.body_names, model.mimic))
    qp, G, iq, iv = [], np.zeros((pm.nv, dyn.nv)), 0, 0
    for k in range(1, pm.njoints):
        jm, nm = pm.joints[k], pm.names[k]
        if mimic[nm] is not None:
            m = mimic[nm]
            lq, lv = own[m.leader]
            th = m.multiplier * q[lq] + m.offset
            G[jm.idx_v, lv] = m.multiplier
        else:
            assert dyn.joint_names[len([n for n in pm.names[1:k] if mimic[n] is None])] == nm
            nq, nv = dyn.cspace.joints[list(own).index(nm)][0].nq, jm.nv
            assert own[nm] == (iq, iv)                      # the cursor stands on this joint
            G[jm.idx_v:jm.idx_v + nv, iv:iv + nv] = np.eye(nv)
            th = q[iq:iq + nq]
            iq, iv = iq + nq, iv + nv
        if jm.shortname() == "JointModelPlanar":
            qp.append(np.r_[th[:2], np.cos(th[2]), np.sin(th[2])])
        elif jm.nq == 2:
            qp.append(np.r_[np.cos(th), np.sin(th)].ravel())
        else:
            qp.append(np.atleast_1d(th))
    assert (iq, iv) == (dyn.nq, dyn.nv)
    return np.concatenate(qp), G @ v, G


def urdf_links(name):
    """The file's links, read with ElementTree alone: ``{link: (mass, moving parent joint or None,
    on the world)}``, where "on the world" means no moving joint lies between the link and the root."""
    path, ff = resolve_with_flag(name)
    root = ET.parse(str(path)).getroot()
    joints = {j.find("child").get("link"): (j.get("name"), j.get("type"), j.find("parent").get("link"))
              for j in root.findall("joint")}
    out = {}
    for link in root.findall("link"):
        nm, m = link.get("name"), link.find("inertial/mass")
        up, world = nm, True
        while up in joints:
            if joints[up][1] != "fixed":
                world = False
                break
            up = joints[up][2]
        moving = joints[nm][0] if nm in joints and joints[nm][1] != "fixed" else ("root_joint" if ff and
                                                                                     nm not in joints else None)
        out[nm] = (0.0 if m is None else float(m.get("value")), moving, world and not ff)
    return out

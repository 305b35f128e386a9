"""Article Fig. 9: integral sliding modes tracking a 3-D curve (Sect. 7.4), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's: (a) controls U_i, (b) space (x, y, z) tracking: the end mass's
path and the reference path (the end mass placed at q_d(t)), (c) x, y, z errors,
(d-g) angles φ1, φ2, θ1, θ2 with their references, (h) angle errors q - q_d(t),
(i) sequence of tracking (stick figures).  Joint angles q = (φ1, θ1, φ2, θ2).

    python comparisons/fig9_ismc_tracking_4dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "ismc_tracking_4dof"
JOINTS = ("φ1", "θ1", "φ2", "θ2")               # order of q
#: (article panel, joint index, grid cell) of the angle panels (d-g)
ANGLES = (("d", 0, (1, 0)), ("e", 2, (1, 1)), ("f", 1, (1, 2)), ("g", 3, (2, 0)))


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    pos, ref = plotting.end_mass_paths(exps, trajs)
    sticks = plotting.stick_figures(exps, trajs)
    q_ref = np.degrees(trajs["ga"].q_ref[:, 0])
    reference = {"reference path": (ref["ga"], dict(color="k", lw=1.0, ls=":"))}

    fig, gs = plotting.figure(exps["ga"], 3, 3, panel=(4.4, 2.9))
    plotting.overlay(fig.add_subplot(gs[0, 0]), t, {b: tr.tau[:, 0] for b, tr in trajs.items()},
                     [f"U{j + 1} ({s})" for j, s in enumerate(JOINTS)], "U", "N·m",
                     "(a) control signals U_i")
    ax = fig.add_subplot(gs[0, 2], projection="3d")       # 3-D panels in the last column
    plotting.draw_motion(ax, trajs["ga"].t, sticks, n=0, paths=reference)
    ax.set_title("(b) space (x, y, z) tracking of the end mass", fontsize=9)
    plotting.overlay(fig.add_subplot(gs[0, 1]), t, {b: pos[b] - ref[b] for b in pos},
                     ["x error", "y error", "z error"], "end-mass position error", "m",
                     "(c) space x, y, z errors")
    for panel, j, cell in ANGLES:
        plotting.overlay(fig.add_subplot(gs[cell]), t,
                         {b: np.degrees(tr.q[:, 0, j]) for b, tr in trajs.items()}, [JOINTS[j]],
                         JOINTS[j], "deg", f"({panel}) state angle {JOINTS[j]}", ref=q_ref[:, j],
                         ref_label=f"{JOINTS[j]}d(t)")
    plotting.overlay(fig.add_subplot(gs[2, 1]), t,
                     {b: np.degrees(tr.error[:, 0]) for b, tr in trajs.items()},
                     [f"{s} - {s}d" for s in JOINTS], "angle error q - q_d", "deg",
                     "(h) errors of the state angles")
    ax = fig.add_subplot(gs[2, 2], projection="3d")
    plotting.draw_motion(ax, trajs["ga"].t, sticks, n=10, paths=reference)
    ax.set_title("(i) sequence of tracking", fontsize=9)
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

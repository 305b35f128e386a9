"""Article Fig. 8: sliding modes + super-twisting to a 3-D point (Sect. 7.4), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's: (a) controls U1..U4, (b) x, y, z errors of the end mass (its
position minus its position at the target x_d), (c) motion in space, (d) angle errors
q - x_d, (e-h) angles φ1, φ2, θ1, θ2.  Joint angles q = (φ1, θ1, φ2, θ2), the article's x1.

    python comparisons/fig8_ismc_4dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "ismc_4dof"
JOINTS = ("φ1", "θ1", "φ2", "θ2")               # order of q
#: (article panel, joint index, grid cell) of the angle panels (e-h)
ANGLES = (("e", 0, (1, 1)), ("f", 2, (2, 0)), ("g", 1, (2, 1)), ("h", 3, (2, 2)))


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    pos, ref = plotting.end_mass_paths(exps, trajs)
    sticks = plotting.stick_figures(exps, trajs)
    q_d = np.degrees(trajs["ga"].q_ref[0, 0])

    fig, gs = plotting.figure(exps["ga"], 3, 3, panel=(4.4, 2.9))
    plotting.overlay(fig.add_subplot(gs[0, 0]), t, {b: tr.tau[:, 0] for b, tr in trajs.items()},
                     [f"U{j + 1} ({s})" for j, s in enumerate(JOINTS)], "U", "N·m",
                     "(a) control signals U1..U4")
    plotting.overlay(fig.add_subplot(gs[0, 1]), t, {b: pos[b] - ref[b] for b in pos},
                     ["x error", "y error", "z error"], "end-mass position error", "m",
                     "(b) space x, y, z errors of the end mass")
    ax = fig.add_subplot(gs[0:2, 2], projection="3d")
    plotting.draw_motion(ax, trajs["ga"].t, sticks, n=6, paths={
        "target (end mass at x_d)": (ref["ga"][:1], dict(marker="*", ms=12, ls="none", color="k"))})
    ax.set_title("(c) motion in space (x, y, z)", fontsize=9)
    plotting.overlay(fig.add_subplot(gs[1, 0]), t,
                     {b: np.degrees(tr.error[:, 0]) for b, tr in trajs.items()},
                     [f"{s} - {s}d" for s in JOINTS], "angle error q - x_d", "deg",
                     "(d) state angle errors")
    for panel, j, cell in ANGLES:
        plotting.overlay(fig.add_subplot(gs[cell]), t,
                         {b: np.degrees(tr.q[:, 0, j]) for b, tr in trajs.items()}, [JOINTS[j]],
                         JOINTS[j], "deg", f"({panel}) state angle {JOINTS[j]}", ref=q_d[j],
                         ref_label=f"{JOINTS[j]}d (target)")
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

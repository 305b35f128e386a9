"""Article Fig. 5: sliding modes (Eq. 91) on the planar 2-DOF arm (Sect. 7.2.2), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's: (a) angles x1 = θ (absolute: θ1 = q1, θ2 = q1 + q2), (b) angular
velocities x2 = dθ/dt, (c) sliding surfaces S = q̃ + p̃ (per joint), (d) robot motion.

    python comparisons/fig5_smc_2dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "smc_2dof"


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    theta = {b: np.degrees(plotting.absolute_angles_2dof(tr.q[:, 0])) for b, tr in trajs.items()}
    omega = {b: np.degrees(plotting.absolute_angles_2dof(tr.v[:, 0])) for b, tr in trajs.items()}
    surfaces = {b: tr.signals["S"][:, 0] for b, tr in trajs.items()}
    sticks = plotting.stick_figures(exps, trajs)

    fig, gs = plotting.figure(exps["ga"], 2, 2)
    plotting.overlay(fig.add_subplot(gs[0, 0]), t, theta, ["θ1", "θ2"], "angles x1 = θ", "deg",
                     "(a) states: angles x1 (target θd = 0)")
    plotting.overlay(fig.add_subplot(gs[0, 1]), t, omega, ["dθ1/dt", "dθ2/dt"],
                     "angular velocities x2 = dθ/dt", "deg/s", "(b) angular velocities x2")
    plotting.overlay(fig.add_subplot(gs[1, 0]), t, surfaces, ["S1", "S2"], "S = q̃ + p̃",
                     "rad + N·m·s", "(c) sliding surfaces (joint coordinates)")
    ax = fig.add_subplot(gs[1, 1])
    plotting.draw_motion(ax, trajs["ga"].t, sticks)
    ax.set_title("(d) robot motion (y-z plane; base at the origin)", fontsize=9)
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

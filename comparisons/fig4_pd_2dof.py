"""Article Fig. 4: momentum PD (Eq. 90) on the planar 2-DOF arm (Sect. 7.2.1), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's: (a) states, the angles x1 = θ (absolute: θ1 = q1, θ2 = q1 + q2)
and the angular velocities x2 = dθ/dt; (b) the robot's motion in its y-z plane.

    python comparisons/fig4_pd_2dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "pd_2dof"


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    theta = {b: np.degrees(plotting.absolute_angles_2dof(tr.q[:, 0])) for b, tr in trajs.items()}
    omega = {b: np.degrees(plotting.absolute_angles_2dof(tr.v[:, 0])) for b, tr in trajs.items()}
    sticks = plotting.stick_figures(exps, trajs)

    fig, gs = plotting.figure(exps["ga"], 2, 2)
    ax = fig.add_subplot(gs[0, 0])
    plotting.overlay(ax, t, theta, ["θ1", "θ2"], "angles x1 = θ", "deg", "(a) states: angles x1")
    for j, th in enumerate(np.degrees(plotting.absolute_angles_2dof(trajs["ga"].q_ref[0, 0]))):
        ax.axhline(th, color=f"C{j}", lw=0.8, ls=":", label=f"target θd{j + 1} = {th:.3g}°")
    ax.legend(fontsize=7, framealpha=0.7)
    plotting.overlay(fig.add_subplot(gs[1, 0]), t, omega, ["dθ1/dt", "dθ2/dt"],
                     "angular velocities x2 = dθ/dt", "deg/s", "(a) states: angular velocities x2")
    ax = fig.add_subplot(gs[0:2, 1])
    plotting.draw_motion(ax, trajs["ga"].t, sticks)
    ax.set_title("(b) robot motion (y-z plane; base at the origin)", fontsize=9)
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

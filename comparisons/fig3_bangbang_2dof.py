"""Article Fig. 3: Hamiltonian Bang-Bang on the planar 2-DOF arm (Sect. 7.1), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's: (a) state θ1, (b) control u1, (c) state θ2, (d) control u2, in
the article's absolute angles θ1 = q1, θ2 = q1 + q2.

    python comparisons/fig3_bangbang_2dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "bangbang_2dof"


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    theta = {b: np.degrees(plotting.absolute_angles_2dof(tr.q[:, 0])) for b, tr in trajs.items()}
    theta_ref = np.degrees(plotting.absolute_angles_2dof(trajs["ga"].q_ref[0, 0]))

    fig, gs = plotting.figure(exps["ga"], 2, 2)
    for j, (state, control) in enumerate((("a", "b"), ("c", "d"))):
        plotting.overlay(fig.add_subplot(gs[j, 0]), t, {b: th[:, j] for b, th in theta.items()},
                         [f"θ{j + 1}"], f"θ{j + 1}", "deg", f"({state}) state θ{j + 1}",
                         ref=theta_ref[j], ref_label=f"θref{j + 1}")
        plotting.overlay(fig.add_subplot(gs[j, 1]), t,
                         {b: tr.tau[:, 0, j] for b, tr in trajs.items()}, [f"u{j + 1}"],
                         f"u{j + 1}, joint {j + 1} torque", "N·m", f"({control}) control u{j + 1}")
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

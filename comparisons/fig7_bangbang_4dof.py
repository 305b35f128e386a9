"""Article Fig. 7: Hamiltonian Bang-Bang, double spherical pendulum (Sect. 7.3), GA vs Pinocchio.

The article: "Newton–Euler modeling and Hamiltonians for robot control in the geometric
algebra" (``motordyn.ARTICLE``).

Panels as the article's, each angle paired with its control: (a) θ1 and u1, (b) θ2 and
u2, (c) φ1 and u3, (d) φ2 and u4.  Joint angles q = (φ1, θ1, φ2, θ2) (the article's x1);
each control is the torque of its angle's joint.

    python comparisons/fig7_bangbang_4dof.py --out DIR [--quick]
"""

import numpy as np

from motordyn.app import plots as plotting

NAME = "bangbang_4dof"
#: (article panel, angle name, joint index in q, article control name)
PANELS = (("a", "θ1", 1, "u1"), ("b", "θ2", 3, "u2"),
          ("c", "φ1", 0, "u3"), ("d", "φ2", 2, "u4"))


def main(argv=None):
    args, exps, trajs = plotting.run_cli(NAME, argv, __doc__)
    t = {b: tr.t for b, tr in trajs.items()}
    q_d = np.degrees(trajs["ga"].q_ref[0, 0])

    fig, gs = plotting.figure(exps["ga"], 2, 4, panel=(3.5, 2.6))
    for col, (panel, angle, j, u) in enumerate(PANELS):
        plotting.overlay(fig.add_subplot(gs[0, col]), t,
                         {b: np.degrees(tr.q[:, 0, j]) for b, tr in trajs.items()}, [angle],
                         angle, "deg", f"({panel}) angle state {angle}", ref=q_d[j],
                         ref_label=f"{angle} target")
        plotting.overlay(fig.add_subplot(gs[1, col]), t,
                         {b: tr.tau[:, 0, j] for b, tr in trajs.items()}, [u],
                         f"{u} ({angle} joint torque)", "N·m", f"({panel}) control {u}")
    plotting.save(fig, args.out, NAME)
    return plotting.report(args.out, NAME, exps, trajs)


if __name__ == "__main__":
    main()

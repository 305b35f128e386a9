"""Eq. 91 two ways: the law motordyn uses (``+θ̃̇``) and the printed one (``+θ̃``), measured.

Runs the ``smc_2dof`` preset (Sect. 7.2.2: K = 1, K_S = 50, from the article's x1(0) to the
home position, Euler at 1 ms, 10 s) with each law and prints the final and steady-state
errors, the settling time, the chattering and the width of the band |S| stays in after 1 s.
The derivation behind the choice is in ``docs/paper-audit.md`` (row 91) and is asserted by
``tests/test_audit_control.py``.

    PYTHONPATH=src python comparisons/audit_eq91_laws.py
"""

import numpy as np

from motordyn.app import presets as experiments

if __name__ == "__main__":
    for printed in (False, True):
        exp = experiments.get("smc_2dof", backend="ga")
        exp = exp.with_settings(gains=dict(exp.gains, printed=printed))
        tr = exp.run(progress=False)
        s = experiments.summary(tr)
        band = np.abs(tr.signals["S"][tr.t >= 1.0]).max()
        print(f"{'printed +θ̃ ' if printed else 'motordyn +θ̃̇'}: final error {s['final_error']:.3g} rad, "
              f"steady-state {s['steady_state_error']:.3g} rad, settling {s['settling_time']:.4g} s, "
              f"chattering {s['chattering']:.4g} N·m/s, max |S| after 1 s {band:.3g}")

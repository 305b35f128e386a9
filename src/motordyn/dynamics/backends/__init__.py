"""The backends on other libraries' own reading of the same robot, each on the contract alone.

- :mod:`~motordyn.dynamics.backends.pinocchio`: Pinocchio (a dependency);
- :mod:`~motordyn.dynamics.backends.mujoco`: MuJoCo (the extra ``[mujoco]``), with its URDF import
  in ``_mujoco_import``.

They import :mod:`motordyn.dynamics.contract` and :mod:`motordyn.model` only, never the GA backend
(:mod:`motordyn.dynamics.ga`), and the GA backend never imports them: the registry
(:mod:`motordyn.dynamics.contract.registry`) names each by string.
"""

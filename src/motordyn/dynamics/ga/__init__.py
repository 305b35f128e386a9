"""The GA backend: the motor-algebra recursion, above the contract (:mod:`motordyn.dynamics.contract`).

- :mod:`~motordyn.dynamics.ga.reference`: :class:`~motordyn.dynamics.ga.reference.GADynamics`, the
  readable numpy recursion, the specification every other implementation is tested against;
- :mod:`~motordyn.dynamics.ga.aba` and :mod:`~motordyn.dynamics.ga.derivatives`: its articulated-body
  algorithm and its analytical derivatives;
- :mod:`motordyn.dynamics.ga.compiled`: the same recursion compiled by numba, a layer above the
  reference (which never imports it);
- :mod:`~motordyn.dynamics.ga.backend`: the registry factory, above both, which picks the compiled
  kernels or the reference.
"""

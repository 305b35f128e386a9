"""The GA backend compiled by numba: the kernels of the recursion and the backend that drives them.

- :mod:`~motordyn.dynamics.ga.compiled.driver`: :class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics`,
  the compiled GA backend (a :class:`~motordyn.dynamics.ga.reference.GADynamics` whose hot terms run
  the kernels; the numpy reference computes a term whose kernel fails to compile);
- :mod:`~motordyn.dynamics.ga.compiled.driver_one`: its lean one-state calls;
- :mod:`~motordyn.dynamics.ga.compiled.kernel_cache`: the first call of a kernel in a process, which
  repairs an unreadable cache entry;
- the numba kernels: ``kernels`` (one state at a time), ``kernels_aba``, ``kernels_derivatives``,
  ``kernels_one``, the batch-SIMD blocks ``kernels_simd``, ``kernels_simd_solve`` and
  ``kernels_simd_hamilton``, the whole-body ``kernels_whole_body`` (frame Jacobians, ``Ag``, contact
  dynamics), and the shared ``kernels_algebra``, ``kernels_robot`` and ``kernels_stream``.

This layer may import the reference it falls back to (:mod:`motordyn.dynamics.ga`) and the
contract; the reference never imports it.
"""

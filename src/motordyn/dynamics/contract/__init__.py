"""The backend contract, the lowest layer of :mod:`motordyn.dynamics`: what every backend implements
and every caller relies on, whatever the backend.

- :mod:`~motordyn.dynamics.contract.base`: the abstract :class:`~motordyn.Dynamics`, its public
  interface (``_interface``, ``_interface_derivatives``) and batch entry points
  (:mod:`~motordyn.dynamics.contract.batch`);
- :mod:`~motordyn.dynamics.contract.inputs`: the validation of every argument;
- :mod:`~motordyn.dynamics.contract.solve`: the one rule on a too singular ``M``;
- :mod:`~motordyn.dynamics.contract.registry` and :mod:`~motordyn.dynamics.contract.loading`: the
  backends by name, and ``motordyn.load``;
- :mod:`~motordyn.dynamics.contract.conformance`: the contract's own checks, on any backend.

Nothing here imports a backend: the registry names them by string and imports them on first use.
"""

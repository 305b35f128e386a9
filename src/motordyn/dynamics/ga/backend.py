"""The GA backend's registry factory: the compiled kernels where numba serves, else the numpy reference.

Kept apart from :mod:`motordyn.dynamics.ga.reference` (the numpy recursion) so that the reference never
imports the compiled backend built on it (:mod:`motordyn.dynamics.ga.compiled.driver` subclasses it).
"""

from __future__ import annotations

from motordyn.dynamics.ga.reference import GADynamics

__all__ = ["make"]


def make(spec):
    """Registry factory (:mod:`motordyn.dynamics.contract.registry`): the GA backend on motordyn's own reading.

    ``spec.options["fast"]``: compiled kernels (:class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics`, needs
    numba; every joint type) or the numpy reference; default compiled if numba is installed.
    Where numba is installed but cannot be imported or used, the numpy reference serves
    the robot (one warning).

    Parameters
    ----------
    spec : RobotSpec

    Returns
    -------
    GADynamics
        :class:`~motordyn.dynamics.ga.compiled.driver.FastGADynamics` or the numpy :class:`~motordyn.dynamics.ga.reference.GADynamics`.
    """
    import importlib.util

    if spec.model is None:
        raise ValueError(f"{spec.source}: the GA backend needs motordyn's own reading of the robot")
    fast = spec.options.get("fast")
    if fast is None:
        fast = importlib.util.find_spec("numba") is not None
    if fast and spec.model.n_bodies:                # a robot without bodies: nothing to compile
        try:
            from motordyn.dynamics.ga.compiled.driver import FastGADynamics
        except Exception as e:                      # noqa: BLE001 - a broken numba install
            _warn_numpy_once(e)
        else:
            return FastGADynamics(spec.model)
    return GADynamics(spec.model)


_WARNED = set()


def _warn_numpy_once(error):
    """One warning per failure: the compiled kernels are unavailable in this process."""
    if repr(error) not in _WARNED:
        _WARNED.add(repr(error))
        import warnings
        warnings.warn(f"the compiled GA kernels are unavailable ({error!r}); the numpy reference "
                      "recursion runs instead (same results, slower)", RuntimeWarning, stacklevel=4)

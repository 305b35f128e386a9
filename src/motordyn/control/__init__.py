"""The article's controllers, the simulator, disturbances, references, the experiments and the momentum observer."""

from motordyn.control.observer import MomentumObserver

__all__ = ["MomentumObserver"]

"""The article's controllers, the simulator, disturbances, references, the metrics and the momentum observer
(the article's experiments are presets of the application layer, :mod:`motordyn.app.presets`)."""

from motordyn.control.observer import MomentumObserver

__all__ = ["MomentumObserver"]

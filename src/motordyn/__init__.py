"""motordyn: Newton-Euler dynamics and Hamiltonians in the motor algebra G(3,0,1)+.

Implements the article "Newton–Euler modeling and Hamiltonians for robot control in the
geometric algebra" (:data:`ARTICLE`; "the article" throughout the documentation) and checks
every term against Pinocchio.

>>> import motordyn
>>> dyn = motordyn.load("planar_2dof", backend="ga")   # or backend="pinocchio"
>>> dyn.mass_matrix([0.1, 0.2]).shape
(2, 2)
"""

import importlib

from motordyn import algebra
from motordyn.dynamics.contract.base import Dynamics, SingularMassMatrixError
from motordyn.dynamics.contract.contacts import Contact, RedundantContactsError
from motordyn.dynamics.contract.loading import load
from motordyn.model.notices import ModelWarning
from motordyn.model.robots import BUNDLED, resolve, robots
from motordyn.model.urdf import RobotModel, URDFError, read_urdf

__all__ = ["algebra", "consistency", "Dynamics", "SingularMassMatrixError", "Contact", "RedundantContactsError",
           "ModelWarning", "BUNDLED", "load", "resolve", "robots", "RobotModel", "URDFError", "read_urdf", "ARTICLE"]
__version__ = "0.1.0"
#: the title of the article motordyn implements, by which the documentation cites it
ARTICLE = "Newton–Euler modeling and Hamiltonians for robot control in the geometric algebra"

#: attributes imported on first use (PEP 562): ``motordyn.consistency`` and ``motordyn.analysis``, so that ``import motordyn`` (and ``import motordyn.algebra``) does not load them
_LAZY = {"consistency": "motordyn.analysis.consistency", "analysis": "motordyn.analysis"}


def __getattr__(name):
    """``motordyn.consistency`` and ``motordyn.analysis``, imported on first use."""
    if name in _LAZY:
        module = importlib.import_module(_LAZY[name])
        globals()[name] = module
        return module
    raise AttributeError(f"module 'motordyn' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

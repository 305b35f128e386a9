"""Dynamics backends: the contract (:mod:`~motordyn.dynamics.contract.base`), the registry, the GA
reference recursion and its compiled kernels, and Pinocchio."""

from motordyn.dynamics.contract.base import (CAPABILITIES, MAX_CONDITION, Dynamics, NotProvidedError,  # noqa: F401
                                    SingularMassMatrixError, all_finite)

__all__ = ["Dynamics", "SingularMassMatrixError", "NotProvidedError", "all_finite", "MAX_CONDITION",
           "CAPABILITIES"]

"""Dynamics backends, one sub-package a layer (``docs/backends.md``, "Layout"): the contract and
the registry (:mod:`motordyn.dynamics.contract`), the GA reference recursion
(:mod:`motordyn.dynamics.ga`) and its compiled kernels (:mod:`motordyn.dynamics.ga.compiled`),
and Pinocchio and MuJoCo (:mod:`motordyn.dynamics.backends`).  This package exports the contract's
names."""

from motordyn.dynamics.contract.base import (CAPABILITIES, MAX_CONDITION, Dynamics, NotProvidedError,  # noqa: F401
                                             SingularMassMatrixError, all_finite)

__all__ = ["Dynamics", "SingularMassMatrixError", "NotProvidedError", "all_finite", "MAX_CONDITION",
           "CAPABILITIES"]

"""Force distribution for redundantly actuated closed chains.

A problem is Γ (..., r, d), the inverse rate kinematics of eq. (4) of Kumar &
Gardner (1990), and a wrench w (..., d); a solution is τ (..., r) with
Γᵀτ = w (eq. 7). Every method is a :class:`Distributor`::

    import distributors
    result = distributors.get("mu").distribute(gamma, wrench)
    result.torques, result.status, result.residual

:func:`names` lists the registered methods; :func:`register` adds one.
This package knows only arrays: nothing here depends on mechanisms or runs.
"""

from distributors.base import Capabilities, Distributor, SolveOutput
from distributors.distribution import Distribution, SolverReport, Status
from distributors.errors import (
    DistributorError,
    InvalidProblemError,
    SolverNotAvailableError,
    UnknownDistributorError,
)
from distributors.problem import Array, ForceProblem
from distributors.registry import (
    capabilities,
    describe,
    get,
    known,
    names,
    parse_spec,
    register,
    registration,
    solves,
    spec_name,
    unregister,
)

__all__ = [
    "Array",
    "Capabilities",
    "Distribution",
    "Distributor",
    "DistributorError",
    "ForceProblem",
    "InvalidProblemError",
    "SolveOutput",
    "SolverReport",
    "SolverNotAvailableError",
    "Status",
    "UnknownDistributorError",
    "capabilities",
    "describe",
    "get",
    "known",
    "names",
    "parse_spec",
    "register",
    "registration",
    "solves",
    "spec_name",
    "unregister",
]

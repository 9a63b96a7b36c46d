"""Force distribution for redundantly actuated closed chains.

A problem is Γ (..., r, d), the inverse rate kinematics of eq. (4) of Kumar &
Gardner (1990), and a wrench w (..., d); a solution is τ (..., r) with
Γᵀτ = w (eq. 7). Every method is a :class:`Distributor`::

    import distributors
    result = distributors.get("mu").distribute(gamma, wrench)
    result.torques, result.status, result.residual

For one instance per control cycle, ``prepare`` fixes the sizes and limits once
(:mod:`distributors.single`)::

    solve = distributors.get("qp-daqp").prepare(4, 2, lower=-1.0, upper=1.0)
    answer = solve(gamma, wrench)  # an InstanceResult: answer.torques, answer.status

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
from distributors.single import InstanceResult, PreparedCall

__all__ = [
    "Array",
    "Capabilities",
    "Distribution",
    "Distributor",
    "DistributorError",
    "ForceProblem",
    "InstanceResult",
    "InvalidProblemError",
    "PreparedCall",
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

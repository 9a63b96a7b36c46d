"""Force distribution for redundantly actuated closed chains.

A problem is Γ (..., r, d), the inverse rate kinematics of eq. (4) of Kumar &
Gardner (1990), and a wrench w (..., d); a solution is τ (..., r) with
Γᵀτ = w (eq. 7). Every method is a :class:`Distributor`::

    import distributors
    result = distributors.get("mu").distribute(gamma, wrench)
    result.torques, result.status, result.residual

For one instance per control cycle, ``prepare`` fixes the sizes and limits once
(:mod:`distributors.prepared.call`)::

    solve = distributors.get("qp-daqp").prepare(4, 2, lower=-1.0, upper=1.0)
    answer = solve(gamma, wrench)  # an InstanceResult: answer.torques, answer.status

:func:`names` lists the registered methods; :func:`register` adds one.
This package knows only arrays: nothing here depends on mechanisms or runs.
"""

from distributors import compat  # noqa: F401 - the modules' former places stay importable
from distributors.contract import check_distributor
from distributors.core.capabilities import Capabilities, Guarantees, Needs, Performance, Tolerances
from distributors.core.distribution import Distribution, SolverReport, Status
from distributors.core.distributor import Distributor, SolveOutput
from distributors.core.errors import (
    ConcurrentUseError,
    DistributorError,
    InvalidProblemError,
    SolverNotAvailableError,
    UnknownDistributorError,
)
from distributors.core.problem import Array, ForceProblem
from distributors.prepared.call import InstanceResult, PreparedCall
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
    "ConcurrentUseError",
    "Guarantees",
    "Needs",
    "Performance",
    "Tolerances",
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
    "check_distributor",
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

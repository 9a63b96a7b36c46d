"""QP backends: one module each, each declaring a :class:`Backend` record.

A record says what the suite needs to know of a backend: its settings for
accurate answers, the tolerance its answers are held to, the name of its own
time-limit setting, how to install it, whether it has a direct path (a call
of the backend itself rather than through qpsolvers), and whether it is
registered as a distributor ``qp-<name>``. Adding a qpsolvers backend is one
module here plus its name in :data:`MODULES`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from distributors.checks.pipeline import InstanceAnswer
from distributors.core.errors import SolverNotAvailableError
from distributors.core.problem import Array, ForceProblem

DirectPath = Callable[[Array, dict[str, Any]], Callable[[ForceProblem], Callable[[int], InstanceAnswer]]]
"""``direct(weights, settings)`` → ``prepare(problem)`` → ``solve(k)``: a backend called itself, on a unit-scale batch,
with its record's settings (and its own time limit, where it has one)."""


@dataclass(frozen=True)
class Backend:
    """What the suite knows of one QP backend.

    Attributes
    ----------
    name : str
        The backend's name in ``qpsolvers.available_solvers`` (and the module's name).
    install_hint : str
        The command that installs it.
    settings : dict
        Keyword settings for qpsolvers, chosen for accurate answers.
    rtol : float
        The relative equilibrium tolerance its answers are held to.
    time_limit_key : str or None
        The name of its own time-limit setting, if it has one (it then stops even inside C code).
    direct : callable or None
        A path that calls the backend itself (see :data:`DirectPath`).
    registered : bool
        Registered as the distributor ``qp-<name>``.
    cost : {'per-instance', 'slow'}
        ``per-instance`` for a fast dense call (tens of µs), ``slow`` for a
        generic path (0.2–1 ms per instance) that large cases leave out.
    cvxpy_settings : dict
        The same settings in cvxpy's spelling, for ``qp-cvxpy`` with this solver.
    certify_first : bool
        An iterative backend that may run to its iteration limit on an infeasible instance (OSQP at 1e-12
        infeasibility tolerances: up to 200,000 iterations): the instances that a certificate proves infeasible
        are settled before it runs (:attr:`distributors.checks.pipeline.Stage.certify_first`).
    """

    name: str
    install_hint: str
    settings: dict[str, Any] = field(default_factory=dict)
    rtol: float = 1e-9
    time_limit_key: str | None = None
    direct: DirectPath | None = None
    registered: bool = False
    cost: str = "slow"
    cvxpy_settings: dict[str, Any] = field(default_factory=dict)
    certify_first: bool = False


def finite_bounds_as_inequalities(lower: Array | None, upper: Array | None, n_actuators: int) -> tuple[Array | None, Array | None]:
    """G τ ≤ h from the finite entries of the limits (None when there are none)."""
    rows, bounds = [], []
    eye = np.eye(n_actuators)
    if upper is not None:
        finite = np.isfinite(upper)
        rows.append(eye[finite])
        bounds.append(upper[finite])
    if lower is not None:
        finite = np.isfinite(lower)
        rows.append(-eye[finite])
        bounds.append(-lower[finite])
    if not rows or sum(len(b) for b in bounds) == 0:
        return None, None
    return np.vstack(rows), np.concatenate(bounds)


def instance_rows(problem: ForceProblem, k: int) -> tuple[Array, Array, Array | None, Array | None]:
    """Instance ``k`` of ``problem`` as a QP's data: Γ (r, d), w (d,), and G τ ≤ h from its finite limits (None, None
    when it has none), as qpsolvers would build them."""
    lower = None if problem.lower is None else problem.lower[k]
    upper = None if problem.upper is None else problem.upper[k]
    inequality, bound = finite_bounds_as_inequalities(lower, upper, problem.n_actuators)
    return problem.gamma[k], problem.wrench[k], inequality, bound


MODULES = ("quadprog", "daqp", "osqp", "clarabel", "proxqp", "piqp", "scs", "highs", "ecos", "cvxopt", "gurobi", "mosek")
"""The backend modules, in the order their distributors are registered."""

BACKENDS: dict[str, Backend] = {}
for _module in MODULES:
    _record: Backend = importlib.import_module(f"distributors.backends.{_module}").BACKEND
    BACKENDS[_record.name] = _record


def backend(name: str) -> Backend:
    """The record of ``name`` (a generic record, held to 1e-9, for a qpsolvers backend without a module)."""
    return BACKENDS.get(name) or Backend(name=name, install_hint=f"pip install 'qpsolvers[{name}]'")


def require_qpsolvers_backend(name: str) -> Backend:
    """The record of ``name``, or :class:`SolverNotAvailableError` (listing the installed ones) unless qpsolvers has it."""
    import qpsolvers

    record = backend(name)
    if name in qpsolvers.available_solvers:
        return record
    raise SolverNotAvailableError(
        f"QP solver {name!r} is not installed. Installed backends: "
        f"{', '.join(sorted(qpsolvers.available_solvers))}. To install it: {record.install_hint}"
    )


def install_hint(name: str, default: str) -> str:
    """How to install the backend ``name`` (case-insensitive), or ``default`` when no module knows it."""
    record = BACKENDS.get(name.lower())
    return record.install_hint if record is not None else default

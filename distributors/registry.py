"""Registry of distributors by name: the names the CLI and CSV files use."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from distributors.base import Capabilities, Distributor
from distributors.errors import UnknownDistributorError

Factory = Callable[..., Distributor]


@dataclass(frozen=True)
class Entry:
    """A registered distributor: how to build it, one line about it, and the problem it solves exactly."""

    factory: Factory
    description: str
    defaults: dict[str, Any]
    solves: str | None = None


_REGISTRY: dict[str, Entry] = {}


def register(
    name: str, factory: Factory, *, description: str = "", solves: str | None = None, replace: bool = False, **defaults: Any
) -> None:
    """Register ``factory`` under ``name``.

    Parameters
    ----------
    name : str
        The name used by :func:`get`, the CLI and the CSV files.
    factory : callable
        Returns a :class:`Distributor`; called as ``factory(**defaults, **options)``.
    description : str
        One line for ``bench list``.
    solves : str, optional
        A label of the problem this registration solves exactly, shared by
        every registration that gives the same answers (e.g. 'QP' for the
        limits QP, whatever the backend): a benchmark draws only the first of
        them, and names the others where one is left out.
    replace : bool
        Allow overwriting an existing name (otherwise a ``ValueError``).
    **defaults
        Options bound to this name, e.g. ``power=2`` for ``mu2``.
    """
    if not name or not isinstance(name, str):
        raise ValueError(f"a distributor name must be a non-empty string; got {name!r}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"a distributor named {name!r} is already registered; pass replace=True to overwrite it")
    if not callable(factory):
        raise TypeError(f"factory for {name!r} must be callable; got {factory!r}")
    _REGISTRY[name] = Entry(factory=factory, description=description, defaults=dict(defaults), solves=solves)


def get(name: str, **options: Any) -> Distributor:
    """A new distributor registered as ``name``, with ``options`` overriding its defaults.

    Raises
    ------
    UnknownDistributorError
        ``name`` is not registered; the message lists the registered names.
    SolverNotAvailableError
        The distributor needs a solver that is not installed.
    """
    try:
        entry = _REGISTRY[name]
    except KeyError:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}") from None
    return entry.factory(**{**entry.defaults, **options})


def unregister(name: str) -> None:
    """Remove ``name`` from the registry (an ``UnknownDistributorError`` if it is not there)."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    del _REGISTRY[name]


def names() -> list[str]:
    """Registered names, in registration order."""
    return list(_REGISTRY)


def describe(name: str) -> str:
    """The one-line description of a registered name."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    return _REGISTRY[name].description


def solves(name: str) -> str | None:
    """The label of the problem ``name`` solves exactly, as registered (None if none was given)."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    return _REGISTRY[name].solves


def registration(name: str) -> tuple[Factory, dict[str, Any]]:
    """The factory and bound options of a registered name (what :func:`get` builds it from)."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    entry = _REGISTRY[name]
    return entry.factory, dict(entry.defaults)


def capabilities(name: str) -> Capabilities:
    """The :class:`~distributors.base.Capabilities` declared by the class behind ``name``."""
    return get(name).capabilities


def _register_builtins() -> None:
    from distributors.backends import BACKENDS
    from distributors.batched_qp import BatchedQuadraticProgram
    from distributors.min_max import MinimumPeak
    from distributors.min_norm import MinimumNorm
    from distributors.qp import QuadraticProgram
    from distributors.qp_cvxpy import CvxpyQuadraticProgram
    from distributors.smooth_qp import SmoothQuadraticProgram
    from distributors.switching import MasterSlave, Switching
    from distributors.weighted_average import AdjugateAverage, PrintedEquation15, WeightedAverage

    mu_weighted = "eq. (14), rho = mu"
    register(
        "mu",
        WeightedAverage,
        weighting="mu",
        power=1.0,
        solves=mu_weighted,
        description="eq. (14): basic solutions averaged with weights mu_S = |det Gamma_S|",
    )
    register(
        "mu2",
        WeightedAverage,
        weighting="mu",
        power=2.0,
        description="eq. (14) with weights mu_S^2 (equals min-norm by Cauchy-Binet)",
    )
    register("r", WeightedAverage, weighting="r", power=1.0, description="eq. (14) with weights r_S = 1/cond(Gamma_S)")
    register(
        "mu-adjugate",
        AdjugateAverage,
        solves=mu_weighted,
        description="eq. (15) with adjugates and the sign of det Gamma_S kept (equals mu)",
    )
    register(
        "eq15-as-printed",
        PrintedEquation15,
        description="eq. (15) exactly as printed, without sign(det Gamma_S): violates equilibrium",
    )
    register("switch-mu", Switching, criterion="mu", description="the single primary set with the largest mu_S; the others idle")
    register("switch-r", Switching, criterion="r", description="the single primary set with the largest r_S; the others idle")
    register("master-slave", MasterSlave, description="a fixed primary set (option primary=, default the first d actuators)")
    register("min-norm", MinimumNorm, description="minimum 2-norm torques, pseudo-inverse closed form")
    register(
        "qp",
        QuadraticProgram,
        unlimited="closed-form",
        solves="QP",
        description="min 1/2 tau'W tau with equilibrium and limits: the closed form where there are no limits, else quadprog "
        "called directly, daqp for what quadprog refuses (solver= any qpsolvers backend)",
    )
    for record in BACKENDS.values():
        if record.registered:
            how = "called directly" if record.direct is not None else "through qpsolvers"
            register(
                f"qp-{record.name}",
                QuadraticProgram,
                solver=record.name,
                fallback=None,  # each backend on its own, so that what it claims is its own
                solves="QP",
                description=f"the limits QP solved by {record.name}, {how}",
            )
    register(
        "qp-batched",
        BatchedQuadraticProgram,
        solves="QP",
        description="the limits QP for the whole batch at once: exact dual Newton, compiled, quadprog for what it leaves",
    )
    register(
        "qp-cvxpy",
        CvxpyQuadraticProgram,
        solves="QP",
        description="the limits QP as a parameterised cvxpy problem, built once and re-solved",
    )
    register("min-max", MinimumPeak, description="minimum peak |tau| (LP, HiGHS): the lower bound on peak torque")
    register(
        "smooth-qp",
        SmoothQuadraticProgram,
        description="min |tau_k|^2 + lambda |tau_k - tau_k-1|^2 along a trajectory, OSQP warm-started",
    )


_register_builtins()

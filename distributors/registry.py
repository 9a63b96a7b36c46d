"""Registry of distributors by name: the names the CLI and CSV files use."""

from __future__ import annotations

import re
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

    ``name`` may carry options itself, as a spec: ``'qp(solver=piqp)'``,
    ``'mu(power=3)'`` (see :func:`parse_spec`).

    Raises
    ------
    UnknownDistributorError
        ``name`` is not registered (the message lists the registered names),
        or a spec that cannot be read or names an option the method does not take.
    SolverNotAvailableError
        The distributor needs a solver that is not installed.
    """
    base, spec_options = parse_spec(name)
    entry = _REGISTRY[base]
    arguments = {**entry.defaults, **spec_options, **options}
    try:
        return entry.factory(**arguments)
    except TypeError as error:
        if not spec_options and not options:
            raise
        raise UnknownDistributorError(f"distributor {name!r}: {error}") from None


SPEC = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._+-]*)\s*\((.*)\)\s*\Z", re.DOTALL)
"""``base(key=value, ...)``: a registered name with options."""


def _split_top_level(text: str) -> list[str]:
    parts, depth, current = [], 0, []
    for character in text:
        depth += character in "[{(" and 1 or 0
        depth -= character in "]})" and 1 or 0
        if character == "," and depth == 0:
            parts.append("".join(current))
            current = []
        else:
            current.append(character)
    if "".join(current).strip():
        parts.append("".join(current))
    return parts


def _spec_value(text: str, name: str) -> Any:
    """An option's value: a TOML literal (number, string, list, true/false), or a bare word as a string."""
    import tomllib

    text = text.strip()
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.+-]*", text):
            return text
        raise UnknownDistributorError(f"distributor {name!r}: cannot read the option value {text!r}") from None


def parse_spec(name: str) -> tuple[str, dict[str, Any]]:
    """(registered name, options) of ``name``: a registered name, or a spec such as ``'qp(solver=piqp, time_limit=5)'``.

    Option values are TOML literals (``3``, ``0.5``, ``"piqp"``, ``[0, 2]``,
    ``true``) or bare words (``piqp``).
    """
    if not isinstance(name, str):
        raise UnknownDistributorError(f"a distributor name must be a string; got {name!r}")
    if name in _REGISTRY:
        return name, {}
    match = SPEC.match(name)
    if match is None or match.group(1) not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    options: dict[str, Any] = {}
    for part in _split_top_level(match.group(2)):
        key, equals, value = part.partition("=")
        key = key.strip()
        if not equals or not key.isidentifier():
            raise UnknownDistributorError(f"distributor {name!r}: expected key=value options; got {part.strip()!r}")
        options[key] = _spec_value(value, name)
    return match.group(1), options


def spec_name(base: str, options: dict[str, Any]) -> str:
    """The canonical spec of ``base`` with ``options`` (keys sorted), as results name it: ``qp(solver=piqp)``."""
    if not options:
        return base

    def written(value: Any) -> str:
        if isinstance(value, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.+-]*", value):
            return value
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, list | tuple):
            return "[" + ",".join(written(item) for item in value) + "]"
        return repr(value)

    return f"{base}({','.join(f'{key}={written(options[key])}' for key in sorted(options))})"


def known(name: str) -> bool:
    """Whether ``name`` is a registered name, or a spec of one whose options the method takes.

    A registered name is known even if it cannot be built here (a solver that is not installed): a run then records
    its instances as FAILED, with the reason.
    """
    from distributors.errors import SolverNotAvailableError

    try:
        _, options = parse_spec(name)
        if options:
            get(name)
    except SolverNotAvailableError:
        return True
    except Exception:  # noqa: BLE001 - an unreadable spec, or options the method refuses
        return False
    return True


def unregister(name: str) -> None:
    """Remove ``name`` from the registry (an ``UnknownDistributorError`` if it is not there)."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    del _REGISTRY[name]


def names() -> list[str]:
    """Registered names, in registration order."""
    return list(_REGISTRY)


def describe(name: str) -> str:
    """The one-line description of a registered name (and, for a spec, its options)."""
    base, options = parse_spec(name)
    description = _REGISTRY[base].description
    return f"{description} [options: {', '.join(f'{k}={v!r}' for k, v in options.items())}]" if options else description


def solves(name: str) -> str | None:
    """The label of the problem ``name`` solves exactly, as registered (None if none was given, and for a spec:
    its options may change the problem)."""
    base, options = parse_spec(name)
    return None if options else _REGISTRY[base].solves


def registration(name: str) -> tuple[Factory, dict[str, Any]]:
    """The factory and bound options of a registered name or spec (what :func:`get` builds it from)."""
    base, options = parse_spec(name)
    entry = _REGISTRY[base]
    return entry.factory, {**entry.defaults, **options}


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


def _register_tension_methods() -> None:
    """The cable-robot field's tension distributors (:mod:`distributors.tension`, :mod:`distributors.centres`)."""
    from distributors.centres import AnalyticCentre, Barycentre, PNorm
    from distributors.tension import ClosedForm, ImprovedClosedForm, Puncture

    register(
        "cable-closed-form",
        ClosedForm,
        description="Pott 2009: tau = tau_m + Gamma (Gamma'Gamma)^-1 (w - Gamma' tau_m); fails where it leaves the bounds",
    )
    register(
        "cable-improved-closed-form",
        ImprovedClosedForm,
        description="Pott 2014: fix the worst cable at its bound and re-solve until all are in; fails when the redundancy runs out",
    )
    register(
        "cable-puncture",
        Puncture,
        description="from the min-norm tensions along the null-space part of the bounds' middle, to where they enter the bounds",
    )
    register(
        "cable-barycentre",
        Barycentre,
        description="the centroid of the feasible tensions for r - d <= 2 (Gouttefarde et al. 2015): continuous",
    )
    register(
        "analytic-centre",
        AnalyticCentre,
        description="the analytic centre of the feasible tensions (log barrier, batched Newton): continuous",
    )
    register("p-norm", PNorm, p=10.0, description="min |tau|_p within the bounds (option p, default 10): a smooth min-max")


_register_builtins()
_register_tension_methods()


def _register_cone_methods() -> None:
    """Methods that keep contact forces inside friction cones (:mod:`distributors.socp`, :mod:`distributors.pyramid`)."""
    from distributors.pyramid import PyramidMinMax, PyramidQP
    from distributors.socp import ConeSOCP, CvxpyConeSOCP

    register(
        "socp",
        ConeSOCP,
        solves="SOCP",
        description="min-norm tau within the limits and the exact friction cones (Clarabel, per instance; certified INFEASIBLE)",
    )
    register("socp-cvxpy", CvxpyConeSOCP, solves="SOCP", description="the socp problem through cvxpy (cp.SOC), per instance")
    register(
        "qp-cones",
        PyramidQP,
        description="min-norm tau in the limits and inscribed friction pyramids (facets = 4; solver: any qpsolvers backend)",
    )
    register(
        "min-max-cones", PyramidMinMax, description="least peak |tau| within the limits and inscribed friction pyramids (HiGHS LP)"
    )


_register_cone_methods()

"""What a distributor declares about itself, as data: what it needs, what it guarantees, its tolerances and its cost.

The conformance suite (:func:`distributors.contract.check_distributor`) picks its checks from these declarations,
the benchmark chooses skips, lower bounds and figure members from them, and ``distributors.json`` records them. Every
default claims nothing: a method that declares no guarantee is checked for none, and is never taken for a bound.

Each group is a small frozen dataclass; :class:`Capabilities` holds one of each plus two descriptive fields. The
fields of the groups read as flat attributes too (``capabilities.honours_limits``), and the constructor takes them
flat (``Capabilities(family="baseline", honours_limits=True)``), as before the grouping.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal


@dataclass(frozen=True)
class Needs:
    """What a method needs of its problems.

    Attributes
    ----------
    needs_bounds : bool
        The method is defined by finite lower and upper limits on every actuator (a cable's [t_min, t_max]);
        instances without them are ``INVALID`` with a message that names the actuator.
    needs_ordered_batch : bool
        The answer for an instance depends on the instances before it along the last batch axis (a trajectory), so a
        batched call is not the same as per-instance calls.
    max_redundancy : int or None
        The largest degree of redundancy r − d the method handles (the barycentre needs r − d ≤ 2); a larger problem
        raises :class:`~distributors.core.errors.InvalidProblemError`. None: any.
    needs_transitions : bool
        The method is meant for contacts that are made or broken (it reads
        :attr:`~distributors.geometry.cones.FrictionCones.activation`, or smooths across switches): a benchmark runs
        it where contacts change.
    """

    needs_bounds: bool = False
    needs_ordered_batch: bool = False
    max_redundancy: int | None = None
    needs_transitions: bool = False


@dataclass(frozen=True)
class Guarantees:
    """What a method promises about its answers; every promise is checked by the conformance suite.

    Attributes
    ----------
    balances_wrench : bool
        Returned τ of ``OK`` instances satisfies Γᵀτ = w (eq. 7) within ``equilibrium_rtol`` (an answer that does not
        is ``FAILED``). False for deliberately wrong formulas kept for comparison (eq. 15 as printed): their answers
        beyond the tolerance are ``UNBALANCED``, with τ kept, never ``OK``.
    honours_limits : bool
        Returned τ of ``OK`` instances lies within [lower, upper]; instances that cannot are ``INFEASIBLE``.
    honours_cones : bool
        Given friction cones (``distribute(..., cones=)``), the returned τ of ``OK`` instances keeps every contact
        force inside its exact cone (re-checked by ``distribute``); instances that cannot are ``INFEASIBLE``. Methods
        without it ignore the cones, and the benchmark counts how far their answers leave them.
    deterministic : bool
        Repeated calls on the same input give bitwise identical τ.
    unique_solution : bool
        τ is the unique answer of its problem. False for an LP whose optimal face may hold many τ: a batched call may
        then return another optimal τ than per-instance calls, and ``info['objective']`` is what agrees.
    complete : bool
        The method answers every feasible instance. False for heuristics that may miss a feasible τ (the cable
        closed forms): they return ``FAILED`` there, with a message saying that the problem is feasible where a
        re-checked τ within the bounds proves it (else that feasibility is not decided).
    solves_rank_deficient : bool
        Where rank Γ = k < d but w lies in the range of Γᵀ (a frictionless grasp under gravity alone, parallel
        cables), the method solves the equivalent full-rank problem in k equations (``distribute`` reduces it).
    lower_bound_of : {'peak', 'norm2'} or None
        Its per-instance ‖τ‖∞ ('peak') or ‖τ‖₂ ('norm2') is the least that any τ balancing the same w (within the same
        limits, for 'peak') can have: a benchmark reports every other method's gap to it.
    """

    balances_wrench: bool = False
    honours_limits: bool = False
    honours_cones: bool = False
    deterministic: bool = False
    unique_solution: bool = False
    complete: bool = False
    solves_rank_deficient: bool = False
    lower_bound_of: Literal["peak", "norm2"] | None = None


@dataclass(frozen=True)
class Tolerances:
    """The tolerances a method's ``OK`` answers meet on well-conditioned problems.

    Attributes
    ----------
    equilibrium_rtol : float
        On :attr:`Distribution.relative_residual <distributors.core.distribution.Distribution.relative_residual>`.
    limit_atol : float
        On the limit violation, relative to max(|that limit|, ‖τ‖∞ of the instance)
        (:func:`~distributors.checks.verification.bound_scales`).
    """

    equilibrium_rtol: float = 1e-9
    limit_atol: float = 1e-9


@dataclass(frozen=True)
class Performance:
    """How a method's time grows, which decides what a benchmark runs it on.

    Attributes
    ----------
    cost : {'batch', 'per-instance', 'slow'}
        'batch' (vectorised or compiled over the whole batch, about a µs per instance or less), 'per-instance' (one
        fast solver call per instance, tens of µs), 'slow' (a generic solver path, 0.2–1 ms per instance, which a
        benchmark leaves out of large cases).
    closed_form : bool
        Computed by a fixed formula, vectorised over the batch (no solver).
    """

    cost: Literal["batch", "per-instance", "slow"] = "per-instance"
    closed_form: bool = False


GROUPS: dict[str, type] = {"needs": Needs, "guarantees": Guarantees, "tolerances": Tolerances, "performance": Performance}
"""The groups of :class:`Capabilities`, by field name."""

FLAT_FIELDS: dict[str, str] = {item.name: group for group, kind in GROUPS.items() for item in dataclasses.fields(kind)}
"""Each flat capability name → the group that holds it."""


@dataclass(frozen=True, init=False)
class Capabilities:
    """What a distributor declares: its needs, guarantees, tolerances and cost, and what it is.

    Parameters
    ----------
    needs, guarantees, tolerances, performance : optional
        The groups (:class:`Needs`, :class:`Guarantees`, :class:`Tolerances`, :class:`Performance`); each defaults to
        its own defaults, which claim nothing.
    family : str
        What kind of method it is: 'weighted average' (eqs. 14, 15), 'single set' (one primary set at a time, eq. 9),
        'baseline' (min-norm, the QP, min-max), 'trajectory' (coupled along a path), 'tension distribution',
        'friction cones' or 'other'.
    paper_equation : str or None
        The equation of Kumar & Gardner (1990) implemented, if any.
    **flat
        Any field of a group by its own name (``honours_limits=True``, ``cost="batch"``), applied over the groups.
    """

    needs: Needs = field(default_factory=Needs)
    guarantees: Guarantees = field(default_factory=Guarantees)
    tolerances: Tolerances = field(default_factory=Tolerances)
    performance: Performance = field(default_factory=Performance)
    family: str = "other"
    paper_equation: str | None = None

    def __init__(
        self,
        needs: Needs | None = None,
        guarantees: Guarantees | None = None,
        tolerances: Tolerances | None = None,
        performance: Performance | None = None,
        family: str = "other",
        paper_equation: str | None = None,
        **flat: Any,
    ) -> None:
        unknown = sorted(set(flat) - set(FLAT_FIELDS))
        if unknown:
            known = ", ".join(sorted([*GROUPS, "family", "paper_equation", *FLAT_FIELDS]))
            raise TypeError(f"Capabilities got unknown fields {unknown}; it takes {known}")
        given = {"needs": needs, "guarantees": guarantees, "tolerances": tolerances, "performance": performance}
        for group, kind in GROUPS.items():
            value = given[group] if given[group] is not None else kind()
            if not isinstance(value, kind):
                raise TypeError(f"Capabilities {group} must be a {kind.__name__}; got {value!r}")
            changes = {name: flat[name] for name in flat if FLAT_FIELDS[name] == group}
            object.__setattr__(self, group, dataclasses.replace(value, **changes) if changes else value)
        object.__setattr__(self, "family", family)
        object.__setattr__(self, "paper_equation", paper_equation)

    def __getattr__(self, name: str) -> Any:
        """A group's field by its flat name: ``capabilities.honours_limits`` is ``capabilities.guarantees.honours_limits``."""
        group = FLAT_FIELDS.get(name)
        if group is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return getattr(object.__getattribute__(self, group), name)

    def flat(self) -> dict[str, Any]:
        """Every capability by its flat name, with ``family`` and ``paper_equation``: the record ``distributors.json``
        keeps for each distributor."""
        record: dict[str, Any] = {}
        for group in GROUPS:
            record.update(dataclasses.asdict(getattr(self, group)))
        record["family"], record["paper_equation"] = self.family, self.paper_equation
        return record

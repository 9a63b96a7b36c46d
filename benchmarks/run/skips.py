"""Which distributors a case leaves out, and why: rules over declared capabilities, as data.

A rule looks at a distributor's :class:`~distributors.Capabilities` and a
case, and gives the reason it does not apply (or None). A case's own
``skip`` table comes first. No rule names a distributor.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

import distributors
from benchmarks.suite.cases import Case
from distributors import Capabilities

SLOW_INSTANCE_LIMIT = 20_000
"""Above this many instances (points × loads) a case leaves out the distributors whose cost is 'slow'."""


@dataclass(frozen=True)
class SkipRule:
    """A reason a distributor does not apply to a case, decided from its capabilities.

    ``reason(capabilities, case, alternatives)`` returns the reason, or None
    where the rule does not apply; ``alternatives`` are the other
    registrations in the run that solve the same problem (see
    :func:`distributors.register`'s ``solves``) and run on this case.
    """

    name: str
    reason: Callable[[Capabilities, Case, Sequence[str], str | None], str | None]


def _unordered(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    if capabilities.needs_ordered_batch and case.layout != "path":
        return "needs an ordered trajectory; the points of a grid are not one"
    return None


def _too_slow(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    instances = case.count * len(case.loads)
    if capabilities.cost != "slow" or instances <= SLOW_INSTANCE_LIMIT:
        return None
    reason = (
        f"a per-instance generic solver path (0.2–1 ms per instance): {instances:,} instances would take minutes; "
        "it runs on every path"
    )
    if alternatives:
        names = ", ".join(alternatives[:-1]) + (" and " if len(alternatives) > 1 else "") + alternatives[-1]
        reason += f", and the same {problem or 'problem'} runs here through {names}"
    return reason


def _unbounded(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    if not capabilities.needs_bounds:
        return None
    bounded = all(limit is not None and bool(np.isfinite(limit).all()) for limit in (case.lower, case.upper))
    return None if bounded else "needs finite lower and upper limits on every actuator; the case does not give them"


def _too_redundant(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    most, mechanism = capabilities.max_redundancy, case.mechanism
    if most is None or mechanism.n_actuators - mechanism.task_dim <= most:
        return None
    return f"handles r − d ≤ {most}; this case has r = {mechanism.n_actuators}, d = {mechanism.task_dim}"


def _no_contacts(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    if not capabilities.honours_cones or case.mechanism.has_contacts:
        return None
    return (
        "keeps contact forces inside friction cones, and this case has no point contacts: without cones it is the "
        "limits QP (or LP) that qp and min-max solve"
    )


def _no_transitions(capabilities: Capabilities, case: Case, alternatives: Sequence[str], problem: str | None) -> str | None:
    if not capabilities.needs_transitions or getattr(case, "schedule", None) is not None:
        return None
    return "a remedy for contacts that are made or broken; this case's contacts do not change (it would be socp)"


SKIP_RULES: tuple[SkipRule, ...] = (
    SkipRule("an ordered trajectory on a grid", _unordered),
    SkipRule("a method defined by bounds on a case without them", _unbounded),
    SkipRule("more redundancy than the method handles", _too_redundant),
    SkipRule("a slow per-instance path on a large case", _too_slow),
    SkipRule("a friction-cone method on a case without contacts", _no_contacts),
    SkipRule("a transition remedy on a case whose contacts do not change", _no_transitions),
)
"""The rules, in the order they are asked."""


Known = dict[str, "Capabilities | None"]
"""Capabilities by distributor name (None for one that cannot be built), so that each is built once per run."""


def known_capabilities(names: Sequence[str]) -> Known:
    """The capabilities of ``names``, built once (None where a distributor cannot be built: it fails when it runs)."""
    known: Known = {}
    for name in names:
        try:
            known[name] = distributors.capabilities(name)
        except Exception:  # noqa: BLE001 - an unbuildable distributor is reported when it runs
            known[name] = None
    return known


def _own_reason(case: Case, name: str, known: Known) -> tuple[str | None, Capabilities | None]:
    """The case's own reason, or the first rule's without alternatives; and the capabilities (None if unbuildable)."""
    if name in case.skip:
        return case.skip[name], None
    if name not in known:
        known.update(known_capabilities([name]))
    capabilities = known[name]
    if capabilities is None:
        return None, None
    for rule in SKIP_RULES:
        reason = rule.reason(capabilities, case, (), None)
        if reason is not None:
            return reason, capabilities
    return None, capabilities


def skip_reason(case: Case, name: str, run_names: Sequence[str] = (), known: Known | None = None) -> str | None:
    """Why ``name`` does not apply to ``case`` (None if it does).

    ``run_names`` are the distributors of the run; ``known`` their
    capabilities (:func:`known_capabilities`), built here where missing.
    """
    known = {} if known is None else known
    reason, capabilities = _own_reason(case, name, known)
    if reason is None or capabilities is None:
        return reason
    problem = _solves(name)
    alternatives = [
        other
        for other in run_names
        if other != name and problem is not None and _solves(other) == problem and _own_reason(case, other, known)[0] is None
    ]
    for rule in SKIP_RULES:
        found = rule.reason(capabilities, case, alternatives, problem)
        if found is not None:
            return found
    return reason


def _solves(name: str) -> str | None:
    return distributors.solves(name) if name in distributors.names() else None

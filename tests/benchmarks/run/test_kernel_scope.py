"""A run compiles, before its workers fork, the kernels of its cases' shapes and no prepared call's."""

from __future__ import annotations

from benchmarks.run.runner import kernel_scope
from benchmarks.suite.cases import get_case
from distributors.kernels.warmup import Scope


def test_a_run_asks_for_its_cases_shapes():
    scope = kernel_scope([get_case("paper-vertical"), get_case("platform-3rrr-path"), get_case("cable-robot-path")])
    assert scope == Scope(frozenset({(4, 2), (6, 3)}), prepared_calls=False)


def test_a_mechanism_that_does_not_say_its_sizes_gets_every_kernel():
    from types import SimpleNamespace

    from distributors.kernels.warmup import EVERYTHING

    unsized = SimpleNamespace(mechanism=SimpleNamespace(name="no sizes declared"))  # all that kernel_scope reads
    assert kernel_scope([get_case("paper-vertical"), unsized]) == EVERYTHING

"""Pyramids with enough facets solve the TriFinger path wherever the exact cones do (issue 36's check), and a 4-facet
answer that fails says what would solve it."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.run.prepare import prepare_case
from benchmarks.suite.cases import get_case


@pytest.fixture(scope="module")
def trifinger_path():
    prepared = prepare_case(get_case("trifinger-cube-path").every(3))
    case, kinematics = prepared.case, prepared.kinematics
    problems = []
    for load in range(len(case.loads)):
        wrench = case.wrench(load, kinematics=kinematics)
        problems.append((kinematics.gamma, wrench, case.lower, case.upper, prepared.cones_for(load)))
    return problems


def _statuses(name, problems, **options):
    method = distributors.get(name, **options)
    results = [method.distribute(gamma, wrench, lower, upper, cones=cones) for gamma, wrench, lower, upper, cones in problems]
    return np.concatenate([r.status.ravel() for r in results]), np.concatenate([r.messages.ravel() for r in results])


def test_eight_facets_solve_wherever_the_exact_cones_do(trifinger_path):
    exact, _ = _statuses("socp", trifinger_path)
    solvable = exact == distributors.Status.OK
    assert solvable.sum() > 100
    for name in ("qp-cones", "min-max-cones"):
        eight, _ = _statuses(name, trifinger_path, facets=8)
        assert (eight[solvable] == distributors.Status.OK).all(), name


def test_four_facets_miss_some_and_name_the_remedy(trifinger_path):
    exact, _ = _statuses("socp", trifinger_path)
    four, messages = _statuses("qp-cones", trifinger_path)
    missed = (exact == distributors.Status.OK) & (four != distributors.Status.OK)
    assert missed.any()  # the 4-facet pyramid is conservative here: the facet count matters
    assert all("facets=8" in text and "socp" in text for text in messages[missed])

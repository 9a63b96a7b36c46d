"""Feasibility with the friction cones: where the zonotope (bounds only) says a load can be balanced, the exact cones
may forbid it. The verdicts of the analysis column are checked against an SOCP written here in cvxpy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from benchmarks.run.prepare import analysis_frame, prepare_case
from benchmarks.suite.cases import get_case

TIGHT = 0.216
"""A torque limit (N·m) at which the bounds alone still balance the cube's weight on most of the grid, but the bounds
with the cones do not everywhere (the issue's TriFinger example: point 100, peak 0.032 without cones, 0.241 with)."""


def _cvxpy_feasible(gamma, wrench, bound, cones, n) -> bool:
    import cvxpy as cp

    tau = cp.Variable(gamma.shape[1])
    constraints = [gamma[n].T @ tau == wrench[n], cp.abs(tau) <= bound]
    first, second = cones.tangents()
    offsets = cones.offset_rows(n)
    for k in range(cones.count):
        force = cones.force_maps[n, k] @ tau + offsets[k]
        normal = cones.normals[n, k] @ force
        tangential = cp.hstack([first[n, k] @ force, second[n, k] @ force])
        constraints += [normal >= cones.min_normal[k], cp.SOC(cones.friction[k] * normal, tangential)]
    problem = cp.Problem(cp.Minimize(0), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status in ("optimal", "infeasible"), problem.status
    return problem.status == "optimal"


@pytest.fixture(scope="module")
def tight_trifinger():
    case = get_case("trifinger-cube-grid")
    case = dataclasses.replace(
        case, lower=np.full(9, -TIGHT), upper=np.full(9, TIGHT), loads=case.loads[:1], load_labels=case.load_labels[:1]
    )
    prepared = prepare_case(case)
    return prepared, analysis_frame(prepared)


def test_the_cones_forbid_loads_that_the_bounds_alone_allow(tight_trifinger):
    prepared, frame = tight_trifinger
    zonotope, friction = frame["wrench_feasible_loads"].to_numpy(), frame["friction_feasible_loads"].to_numpy()
    assert (friction <= zonotope).all()  # the cones only take away
    assert (friction < zonotope).any() and (friction == 1).any()  # both verdicts occur


def test_each_verdict_is_an_independent_socps(tight_trifinger):
    prepared, frame = tight_trifinger
    case, kinematics = prepared.case, prepared.kinematics
    cones = prepared.cones_for(0)
    wrench = np.broadcast_to(case.wrench(0, kinematics=kinematics), (case.count, kinematics.gamma.shape[-1]))
    friction = frame["friction_feasible_loads"].to_numpy()
    forbidden = np.flatnonzero(friction == 0)
    allowed = np.flatnonzero(friction == 1)
    rng = np.random.default_rng(0)
    for n in np.concatenate([rng.choice(forbidden, min(6, forbidden.size), replace=False), rng.choice(allowed, 6, replace=False)]):
        assert _cvxpy_feasible(kinematics.gamma, wrench, TIGHT, cones, n) == bool(friction[n]), n

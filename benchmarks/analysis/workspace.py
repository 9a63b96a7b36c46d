"""Workspace of a bounded case: where the loads can be balanced, by how much, and where every wrench can be resisted.

For every point of a case whose actuators all have finite bounds (a cable
robot's [t_min, t_max]), from Γ alone and independent of any distributor
(:mod:`distributors.geometry.zonotope`):

- ``capacity_margin``: the smallest, over the case's loads, signed distance
  from the load to the boundary of the available-wrench zonotope (positive:
  the load and every wrench within that distance of it can be balanced);
- ``wrench_feasible_loads``: how many of the loads can be balanced within the
  bounds (wrench feasibility; all of them where ``capacity_margin`` ≥ 0);
- ``wrench_closure``: positive tensions resist every wrench direction (the
  rows of Γ positively span R^d), whatever the bounds.

The zonotope knows the bounds only. On a case with friction cones
(:func:`friction_feasibility`), ``friction_feasible_loads`` counts the loads
that the bounds and the exact cones together can balance: an SOCP feasibility
test per point and load (Clarabel through ``socp``; infeasible only with a
re-checked Farkas certificate), which the report uses in place of the zonotope.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import distributors
from benchmarks.mechanisms import Kinematics
from benchmarks.suite.cases import Case
from distributors.core.problem import Array
from distributors.geometry.cones import FrictionCones
from distributors.geometry.zonotope import MAX_NORMALS, capacity_margin, facet_normals, normal_count, wrench_closure

CHUNK = 4096
"""Points per batch of the facet enumeration (its temporaries grow with C(r, d − 1) per point)."""


def is_bounded(case: Case) -> bool:
    """Whether every actuator of the case has finite lower and upper limits."""
    return all(limit is not None and bool(np.isfinite(limit).all()) for limit in (case.lower, case.upper))


def workspace_columns(case: Case, kinematics: Kinematics) -> dict[str, Array]:
    """The per-point workspace columns of a bounded case (none for an unbounded one, or too many facets to enumerate)."""
    n_actuators, task_dim = case.mechanism.n_actuators, kinematics.gamma.shape[-1]
    if not is_bounded(case) or task_dim < 2 or normal_count(n_actuators, task_dim) > MAX_NORMALS:
        return {}
    margins = np.full((case.count, len(case.loads)), np.nan)
    closure = np.zeros(case.count, dtype=bool)
    valid = np.flatnonzero(kinematics.valid)
    for start in range(0, valid.size, CHUNK):
        index = valid[start : start + CHUNK]
        gamma = kinematics.gamma[index]
        lower = np.broadcast_to(case.lower, (index.size, n_actuators))
        upper = np.broadcast_to(case.upper, (index.size, n_actuators))
        rows, space = kinematics.rows(index), case.mechanism.task_dim
        tasks = [np.broadcast_to(case.task_wrench(k), (case.count, space))[index] for k in range(len(case.loads))]
        wrenches = np.stack(
            [np.broadcast_to(rows.supplied(task), (index.size, task_dim)) for task in tasks],
            1,
        )
        normals = facet_normals(gamma)  # the costly part, shared by the margins and the closure test
        margins[index] = capacity_margin(gamma, wrenches, lower, upper, normals=normals)
        closure[index] = wrench_closure(gamma, normals=normals)
    with np.errstate(invalid="ignore"):
        feasible = np.where(np.isnan(margins), 0, margins >= 0).sum(axis=1)
    worst = np.where(np.isnan(margins).all(axis=1), np.nan, np.nanmin(np.where(np.isnan(margins), np.inf, margins), axis=1))
    return {"capacity_margin": worst, "wrench_feasible_loads": feasible, "wrench_closure": closure}


FEASIBILITY_METHOD = "socp"
"""The exact-cone SOCP whose verdicts decide :func:`friction_feasibility` (OK: feasible; INFEASIBLE: certified not)."""


def friction_feasibility(case: Case, kinematics: Kinematics, cones_for: Callable[[int], FrictionCones | None]) -> dict[str, Array]:
    """``friction_feasible_loads`` per point of a bounded case with friction cones: how many of its loads the limits
    and the exact cones together can balance (NaN at a point where the solver gave no verdict for some load, and where
    the point is not reachable). None for a case without cones or without finite bounds on every actuator."""
    if not is_bounded(case) or cones_for(0) is None:
        return {}
    solver = distributors.get(FEASIBILITY_METHOD)
    count = np.zeros(case.count)
    undecided = ~kinematics.valid.copy()
    valid = np.flatnonzero(kinematics.valid)
    rows = kinematics.rows(valid)
    for load in range(len(case.loads)):
        wrench = np.broadcast_to(case.wrench(load, kinematics=kinematics), (case.count, kinematics.gamma.shape[-1]))[valid]
        shape = (case.count, case.mechanism.n_actuators)
        lower, upper = (np.broadcast_to(bound, shape)[valid] for bound in (case.lower, case.upper))
        result = solver.distribute(rows.gamma, wrench, lower, upper, cones=cones_for(load).subset(valid))
        count[valid] += result.status == distributors.Status.OK
        undecided[valid] |= (result.status != distributors.Status.OK) & (result.status != distributors.Status.INFEASIBLE)
    return {"friction_feasible_loads": np.where(undecided, np.nan, count)}

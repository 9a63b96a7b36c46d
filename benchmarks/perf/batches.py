"""Batched calls along the shipped trajectories beside a plain loop of the fastest raw solver (``bench perf``).

A study or a sweep hands ``distribute`` many instances at once. Here the points of a shipped path are repeated until
there are ``count`` instances, and each method's ``distribute`` on the whole batch is timed in rounds with plain
Python loops of the raw solvers over the same instances, the loops' data made outside the timing:

- the limits QP (``qp-daqp``, and ``qp``, whose backend is quadprog): ``daqp.solve`` per instance, and one warm
  ``daqp.Model`` updated in place (the faster of the two is the baseline);
- the minimum-peak LP (``min-max``): one warm HiGHS model of the same LP, its coefficients and bounds set per
  instance (:func:`~benchmarks.perf.latency.warm_highs`), and one warm daqp model of it with a zero Hessian
  (:func:`~benchmarks.perf.trajectories.daqp_peak_model`).

The rows give the per-instance median over the rounds and the ratio to the fastest loop (target ≤ 1.5): what the
batch path adds (unit scaling, the time limit's clock, the batched re-checks of equilibrium, limits and KKT) to the
solver's own work.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

import distributors
from benchmarks.perf.latency import warm_highs
from benchmarks.perf.timing import measurement_row, time_interleaved
from benchmarks.perf.trajectories import Trajectory, daqp_peak_model, load_trajectory

GROUP = "batch along a trajectory"
"""The ``group`` of these rows in ``perf.csv``."""

BATCHES = {"trifinger-cube-path": ("qp-daqp", "qp"), "dual-ur5-box-path": ("qp-daqp", "min-max")}
"""The paths and the batched methods timed on each."""

LP_METHODS = ("min-max",)
"""The batched methods held to the LP's raw loop; the others are held to the limits QP's."""

TARGET = "<= 1.5"


def _daqp_loops(path: Trajectory, order: np.ndarray) -> dict[str, Callable[[], Any]]:
    """``daqp.solve`` per instance, and one warm ``daqp.Model`` updated in place, over the instances of ``order``."""
    import daqp

    n_actuators, task_dim = path.gammas[0].shape
    low = np.maximum(np.broadcast_to(path.lower if path.lower is not None else -np.inf, (n_actuators,)), -1e30)
    high = np.minimum(np.broadcast_to(path.upper if path.upper is not None else np.inf, (n_actuators,)), 1e30)
    rows = [np.ascontiguousarray(gamma.T) for gamma in path.gammas]
    uppers = [np.r_[high, wrench] for wrench in path.wrenches]
    lowers = [np.r_[low, wrench] for wrench in path.wrenches]
    cost, linear = np.eye(n_actuators), np.zeros(n_actuators)
    sense = np.zeros(n_actuators + task_dim, dtype=np.intc)
    sense[n_actuators:] = 5  # equalities
    points = order.tolist()

    def fresh() -> None:
        for point in points:
            daqp.solve(cost, linear, rows[point], uppers[point], lowers[point], sense)

    model = daqp.Model()
    model.setup(cost, linear, rows[0], uppers[0], lowers[0], sense)

    def warm() -> None:
        for point in points:
            model.update(A=rows[point], bupper=uppers[point], blower=lowers[point])
            model.solve()

    return {"daqp.solve in a loop": fresh, "a warm daqp model in a loop": warm}


def _highs_loop(path: Trajectory, order: np.ndarray) -> dict[str, Callable[[], Any]]:
    """One warm HiGHS model and one warm daqp model of the minimum-peak LP over the instances of ``order`` (symmetric
    limits only)."""
    if path.upper is None or path.lower is None or not np.array_equal(np.asarray(path.lower), -np.asarray(path.upper)):
        return {}
    _, solve, _ = warm_highs(path.gammas, path.wrenches, np.asarray(path.upper, dtype=float))
    daqp_solve = daqp_peak_model(path)
    points = order.tolist()

    def loop() -> None:
        for point in points:
            solve(point)

    def daqp_loop() -> None:
        for point in points:
            daqp_solve(point)

    return {"a warm HiGHS model in a loop": loop, "a warm daqp LP model in a loop": daqp_loop}


def batch_rows(count: int = 20_000, *, rounds: int = 7, log: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """The rows of every (path, method) of :data:`BATCHES`: ``count`` instances (the path's points repeated in order),
    each method's ``distribute`` beside the raw loops, ``rounds`` interleaved rounds."""
    rows: list[dict[str, Any]] = []
    for case, names in BATCHES.items():
        if log is not None:
            log(f"batches: {case}, {', '.join(names)}: {count:,} instances beside the raw loops, {rounds} rounds")
        rows.extend(_case_rows(load_trajectory(case), names, count, rounds))
    return rows


def _case_rows(path: Trajectory, names: tuple[str, ...], count: int, rounds: int) -> list[dict[str, Any]]:
    order = np.resize(np.arange(len(path.gammas)), count)
    gamma = np.stack([path.gammas[point] for point in order])
    wrench = np.stack([path.wrenches[point] for point in order])
    qp_loops = _daqp_loops(path, order) if any(name not in LP_METHODS for name in names) else {}
    lp_loops = _highs_loop(path, order) if any(name in LP_METHODS for name in names) else {}
    loops = qp_loops | lp_loops
    runs = dict(loops)
    for name in names:
        method = distributors.get(name)
        runs[name] = lambda method=method: method.distribute(gamma, wrench, path.lower, path.upper)
    timings = time_interleaved(runs, count, rounds=rounds)
    case = path.case
    note = f"{case}: its {len(path.gammas)} points repeated to {count:,} instances; {rounds} rounds, interleaved"
    rows = [measurement_row(GROUP, f"{label} on {case}", path.shape, count, timings[label], note=note) for label in loops]
    for name in names:
        own = lp_loops if name in LP_METHODS else qp_loops
        if not own:  # no raw loop for this path (an LP with limits that are not symmetric)
            continue
        fastest = min(own, key=lambda label: timings[label].median)
        baseline = timings[fastest].median * 1e9
        rows.append(measurement_row(GROUP, f"{name} on {case}", path.shape, count, timings[name], fastest, baseline, TARGET, note))
    return rows

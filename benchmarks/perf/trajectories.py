"""Latency along the shipped trajectories: prepared calls beside the raw solver, call by call (``bench perf``).

A controller calls the distributor once per cycle on the next point of its
path: Γ, w and (with contacts) the friction cones change at every call. Here
each shipped path case (TriFinger's cube, Solo12's stance, two UR5 arms, the
Allegro hand) is travelled there and back until ``calls`` calls are made; at
every call the method's prepared call (``prepare`` once, then
``call(gamma, wrench, cones)``) and the fastest raw solver on the *same*
problem are timed alone, interleaved call by call in an order that alternates
(:func:`~benchmarks.perf.latency.time_calls`), so that a load spike on this
shared machine lands on both. The raw solvers get their data ready-made, outside
the timing:

- ``socp``: Clarabel called directly with the method's settings, a fresh solver
  per call (the conic data of :func:`~distributors.methods.contact.socp.conic_data`
  as CSC), and one kept solver updated in place (``solver.update``);
- ``qp-cones``: a warm ``daqp.Model`` updated in place with Γᵀ and the
  inscribed pyramids (:func:`~distributors.geometry.cones.pyramid_rows`) as rows;
- ``min-max-cones``: a warm HiGHS model of the minimum-peak LP with the pyramids as rows, its changed
  coefficients set per call;
- ``qp``, ``qp-daqp`` (the limits only): a warm ``daqp.Model`` with Γᵀ;
- ``min-max``: a warm HiGHS model (as :func:`~benchmarks.perf.latency.direct_baselines`);
- ``cable-closed-form``: its closed form in numpy on one instance (τ_m + Γ(ΓᵀΓ)⁻¹(w − Γᵀτ_m));
- ``cable-barycentre``, ``analytic-centre``: the method's compiled core (its polygon centroid, its Newton
  centring) on a one-instance problem made in advance;
- ``mu``: the compiled enumeration of the primary sets (:func:`distributors.kernels.mu_average_sets`) alone, without
  the limit form of the nearly singular sets and the checks.

Each pair gives rows of the median, p99 and maximum (``ns_p99``, ``ns_max``),
its ratio to the raw solver (target ≤ 2), the tail (p99 / median ≤ 3, max /
median ≤ 10, along the path), the set-up (``prepare`` and the first call) apart,
and the same calls with the garbage collector off (what a control loop does;
it tells how much of the tail is the collector's). ``FrictionCones`` of one
instance built by a caller cost their own row. The calls' times along the
path go to ``latency_path.csv``, drawn in the report.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

import distributors
from benchmarks.perf.latency import statistics, time_calls, warm_highs
from benchmarks.perf.timing import Timing, measurement_row

GROUP = "trajectory latency"
"""The ``group`` of these rows in ``perf.csv``."""

TRAJECTORIES = {
    "trifinger-cube-path": ("socp", "qp-cones", "min-max-cones", "qp-daqp", "qp", "mu"),
    "solo12-stance-path": ("socp", "qp-cones", "min-max-cones", "qp-daqp", "mu"),
    "allegro-grasp-path": ("socp", "qp-cones"),
    "dual-ur5-box-path": ("qp-daqp", "qp", "min-max"),
    "paper-horizontal-limits": ("qp-daqp", "qp"),
    "ipanema2-path": ("qp-daqp", "cable-closed-form", "cable-barycentre", "analytic-centre"),
    "solo12-crawl-path": ("socp", "socp-normal-ramp", "socp-weight-ramp", "qp-cones", "min-max-cones"),
    "dual-ur5-release-path": ("qp-daqp", "min-max"),
    "allegro-regrasp-path": ("socp", "socp-normal-ramp", "socp-weight-ramp", "qp-cones"),
}
"""The shipped paths and the methods timed on each: those with a raw solver to be held to. The paper's limits case
and IPAnema 2's path hold infeasible instances (loads out of the limits' reach), proven on the fast path. The crawl,
the release and the hand's regrasp make and break contacts along the path: their calls are also split into those in
a transition window and those away from one (a warm solver's active set changes at a switch), and the remedies, which
have no raw solver of their own, are timed alone (their prepared calls run on socp's kept solver)."""

RATIO_TARGET, P99_TARGET, MAX_TARGET = "<= 2", "<= 3", "<= 10"


@dataclass
class Trajectory:
    """One case's path as a controller meets it: per point Γ (r, d), w (d,), the cones of that point (or None), the
    limits, in path order."""

    case: str
    gammas: list[np.ndarray]
    wrenches: list[np.ndarray]
    cones: list[Any]
    lower: np.ndarray | None
    upper: np.ndarray | None
    in_transition: np.ndarray | None = None
    """Per point, whether it lies in a contact transition (a case with a contact schedule; None without one)."""

    @property
    def shape(self) -> str:
        return "({}, {})".format(*self.gammas[0].shape)


def load_trajectory(name: str) -> Trajectory:
    """The reachable points of case ``name`` in path order, with its first load and its cones at each point."""
    from benchmarks.run.prepare import prepare_case
    from benchmarks.suite.cases import get_case

    case = get_case(name)
    prepared = prepare_case(case)
    kinematics = prepared.kinematics
    valid = np.flatnonzero(kinematics.valid)
    task_dim = kinematics.gamma.shape[-1]
    wrench = np.broadcast_to(case.wrench(0, kinematics=kinematics), (case.count, task_dim))
    cones = prepared.cones_for(0)
    lower, upper = (None if bound is None else np.asarray(bound, dtype=float) for bound in (case.lower, case.upper))
    if any(bound is not None and bound.ndim > 1 for bound in (lower, upper)):
        raise ValueError(f"{name}: limits that change along the path are not a trajectory latency case")
    return Trajectory(
        name,
        [np.ascontiguousarray(kinematics.gamma[n]) for n in valid],
        [np.ascontiguousarray(wrench[n]) for n in valid],
        [None if cones is None else cones.subset(np.array([n])) for n in valid],
        lower,
        upper,
        None if case.schedule is None else case.schedule.in_transition(case.parameter)[valid],
    )


def there_and_back(points: int, calls: int) -> np.ndarray:
    """The point index of each call: 0 … n−1 … 0 … until ``calls`` calls, as a path travelled back and forth."""
    cycle = np.r_[np.arange(points), np.arange(points - 2, 0, -1)] if points > 1 else np.zeros(1, dtype=int)
    return np.resize(cycle, calls)


def raw_solvers(name: str, path: Trajectory) -> list[tuple[str, Callable[[int], Any]]]:
    """(label, call(point)) of the raw solvers ``name`` is held to on ``path``, their data made here, once."""
    method = distributors.get(name)
    family = type(method).__name__
    if family == "ConeSOCP":
        return _clarabel(path)
    if family == "PyramidQP":
        facets = getattr(method, "facets", 4)
        return [
            ("daqp, a warm model with the pyramids", _daqp(path, facets)),
            ("daqp, a warm model, its pyramid rows made at each call", _daqp(path, facets, rows_per_call=True)),
        ]
    if family == "QuadraticProgram":
        return [("daqp, a warm model", _daqp(path, None))]
    if family == "WeightedAverage" and getattr(method, "weighting", "") == "mu":
        from distributors import kernels
        from distributors.geometry.primary_sets import primary_sets
        from distributors.methods.paper.weighted_average import kernel_floor

        n_actuators, task_dim = path.gammas[0].shape
        sets = np.ascontiguousarray(primary_sets(n_actuators, task_dim), dtype=np.int64)
        rows = [(gamma[None], wrench[None]) for gamma, wrench in zip(path.gammas, path.wrenches)]
        floor, power, set_rcond = kernel_floor(task_dim), method.power, method.set_rcond
        return [
            (
                "the compiled enumeration of the sets",
                lambda point: kernels.mu_average_sets(*rows[point], sets, power, set_rcond, floor),
            )
        ]
    if family in ("Barycentre", "AnalyticCentre"):
        from distributors.core.problem import prepare_problem
        from distributors.methods.tension.centres import analytic_centres, barycentres

        low, high = _bounds(path)
        problems = [
            prepare_problem(gamma[None], wrench[None], low[None], high[None]) for gamma, wrench in zip(path.gammas, path.wrenches)
        ]
        if family == "Barycentre":
            core = lambda point: barycentres(problems[point].gamma, problems[point].wrench, low[None], high[None])  # noqa: E731
        else:
            core = lambda point: analytic_centres(problems[point])  # noqa: E731
        return [("its compiled core on a ready-made problem", core)]
    if family == "ClosedForm":
        from distributors.methods.tension.closed_forms import closed_form

        low, high = _bounds(path)
        reference = (0.5 * (low + high))[None]
        rows = [(gamma[None], wrench[None]) for gamma, wrench in zip(path.gammas, path.wrenches)]
        return [("the closed form in numpy (one d × d solve)", lambda point: closed_form(*rows[point], reference))]
    if family == "PyramidMinMax":
        return [("HiGHS, a warm model with the pyramids", _highs_pyramids(path, getattr(method, "facets", 4)))]
    if family == "MinimumPeak":
        low, high = _bounds(path)
        if not np.array_equal(low, -high):  # the raw model takes symmetric limits
            return []
        _, solve, _ = warm_highs(path.gammas, path.wrenches, high)
        return [("HiGHS, a warm model", lambda point: solve(point)), ("daqp, a warm LP model", daqp_peak_model(path))]
    return []


def daqp_peak_model(path: Trajectory) -> Callable[[int], Any]:
    """min t s.t. Γᵀτ = w, −t ≤ τᵢ ≤ t and the limits as one warm daqp model with a zero Hessian (daqp's LP), its
    data made here: per call the constraint matrix and bounds, a solve (``min-max``'s prepared call adds the unit
    scale, the polished vertex, its dual bound and the checks)."""
    import daqp

    n_actuators, task_dim = path.gammas[0].shape
    low, high = _bounds(path)
    variables = n_actuators + 1
    peak_rows = np.vstack([np.c_[np.eye(n_actuators), -np.ones(n_actuators)], np.c_[np.eye(n_actuators), np.ones(n_actuators)]])
    infinity = np.full(n_actuators, 1e30)
    data = []
    for gamma, wrench in zip(path.gammas, path.wrenches):
        matrix = np.ascontiguousarray(np.vstack([np.c_[gamma.T, np.zeros(task_dim)], peak_rows]))
        upper = np.r_[np.minimum(high, 1e30), 1e30, wrench, np.zeros(n_actuators), infinity]
        lower = np.r_[np.maximum(low, -1e30), 0.0, wrench, -infinity, np.zeros(n_actuators)]
        data.append((matrix, upper, lower))
    sense = np.zeros(variables + task_dim + 2 * n_actuators, dtype=np.intc)
    sense[variables : variables + task_dim] = 5
    cost = np.r_[np.zeros(n_actuators), 1.0]
    model = daqp.Model()
    model.setup(np.zeros((variables, variables)), cost, *data[0], sense)

    def solve(point: int) -> Any:
        matrix, upper, lower = data[point]
        model.update(A=matrix, bupper=upper, blower=lower)
        return model.solve()

    return solve


def _bounds(path: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    n_actuators = path.gammas[0].shape[0]
    low = np.full(n_actuators, -np.inf) if path.lower is None else np.broadcast_to(path.lower, (n_actuators,))
    high = np.full(n_actuators, np.inf) if path.upper is None else np.broadcast_to(path.upper, (n_actuators,))
    return np.asarray(low, dtype=float), np.asarray(high, dtype=float)


def _clarabel(path: Trajectory) -> list[tuple[str, Callable[[int], Any]]]:
    from distributors.methods.contact.socp import (
        clarabel_cones,
        clarabel_module,
        clarabel_settings,
        conic_data,
        dense_to_csc,
        identity_csc,
    )

    clarabel = clarabel_module()
    n_actuators = path.gammas[0].shape[0]
    low, high = _bounds(path)
    data = []
    for gamma, wrench, cones in zip(path.gammas, path.wrenches, path.cones):
        matrix, right, kinds = conic_data(gamma[None], wrench[None], low[None], high[None], cones, 0)
        data.append((matrix, dense_to_csc(matrix), right, clarabel_cones(kinds)))
    settings, cost, linear = clarabel_settings(), identity_csc(n_actuators), np.zeros(n_actuators)

    def fresh(point: int) -> Any:
        _, matrix, right, cones = data[point]
        return clarabel.DefaultSolver(cost, linear, matrix, right, cones, settings).solve()

    if len({entry[0].shape for entry in data}) > 1:  # rows that come and go along the path (a largest normal force
        return [("Clarabel directly, a fresh solver", fresh)]  # on some points only): no one solver to update in place
    kept_settings = clarabel_settings()
    kept_settings.presolve_enable, kept_settings.input_sparse_dropzeros = False, False
    pattern = np.any([entry[0] != 0.0 for entry in data], axis=0)  # one pattern for the whole path
    transposed = pattern.T
    values = [entry[0].T[transposed] for entry in data]
    columns, rows = np.nonzero(transposed)
    pointers = np.concatenate(([0], np.cumsum(np.bincount(columns, minlength=n_actuators))))
    from scipy import sparse

    first = sparse.csc_matrix((values[0], rows, pointers), shape=pattern.shape)
    kept = clarabel.DefaultSolver(cost, linear, first, data[0][2], data[0][3], kept_settings)

    def updated(point: int) -> Any:
        kept.update(A=values[point], b=data[point][2])
        return kept.solve()

    return [("Clarabel directly, a fresh solver", fresh), ("Clarabel directly, one solver updated in place", updated)]


def _daqp(path: Trajectory, facets: int | None, *, rows_per_call: bool = False) -> Callable[[int], Any]:
    """A warm daqp model of the limits QP (with ``facets``: and the pyramids as rows), its data made here; with
    ``rows_per_call`` the pyramid rows are made from the cones inside each call (numpy ``pyramid_rows``), as a
    controller whose contacts move must."""
    import daqp

    from distributors.geometry.cones import pyramid_rows

    n_actuators, task_dim = path.gammas[0].shape
    low, high = _bounds(path)
    data = []
    for gamma, wrench, cones in zip(path.gammas, path.wrenches, path.cones):
        rows, upper, lower = [gamma.T], [wrench], [wrench]
        if facets is not None and cones is not None:
            pyramid, right = pyramid_rows(cones, facets)
            rows.append(pyramid[0])
            upper.append(right[0])
            lower.append(np.full(right.shape[1], -1e30))
        data.append((
            np.ascontiguousarray(np.vstack(rows)),
            np.minimum(np.r_[high, np.concatenate(upper)], 1e30),
            np.maximum(np.r_[low, np.concatenate(lower)], -1e30),
        ))  # fmt: skip
    general = data[0][0].shape[0]
    sense = np.zeros(n_actuators + general, dtype=np.intc)
    sense[n_actuators : n_actuators + task_dim] = 5
    model = daqp.Model()
    model.setup(np.eye(n_actuators), np.zeros(n_actuators), data[0][0], data[0][1], data[0][2], sense)

    def solve(point: int) -> Any:
        matrix, upper, lower = data[point]
        if rows_per_call:
            pyramid, right = pyramid_rows(path.cones[point], facets)
            matrix = np.vstack([path.gammas[point].T, pyramid[0]])
            upper = np.minimum(np.r_[high, path.wrenches[point], right[0]], 1e30)
        model.update(A=matrix, bupper=upper, blower=lower)
        return model.solve()

    return solve


def _highs_pyramids(path: Trajectory, facets: int) -> Callable[[int], Any]:
    """min t s.t. Γᵀτ = w, ±τᵢ ≤ t, the limits and G τ ≤ h (the pyramids) in one warm HiGHS model
    (:func:`~distributors.methods.contact.pyramid.pyramid_peak_model`): per call the coefficients that changed, the
    row bounds, a run (what ``min-max-cones`` does, on data made here)."""
    import highspy

    from distributors.geometry.cones import pyramid_rows
    from distributors.methods.contact.pyramid import pyramid_peak_model, set_changed_coefficients

    n_actuators, task_dim = path.gammas[0].shape
    low, high = _bounds(path)
    infinity = highspy.kHighsInf
    data = []
    for gamma, wrench, cones in zip(path.gammas, path.wrenches, path.cones):
        pyramid, right = pyramid_rows(cones, facets)
        data.append((np.vstack([gamma.T, pyramid[0]]), np.r_[wrench, np.full(right.shape[1], -infinity)], np.r_[wrench, right[0]]))
    count = data[0][0].shape[0] - task_dim
    highs = pyramid_peak_model(n_actuators, task_dim, count)
    actuators = np.arange(n_actuators, dtype=np.int32)
    rows = np.r_[np.arange(task_dim), task_dim + 2 * n_actuators + np.arange(count)].astype(np.int32)
    highs.changeColsBounds(
        n_actuators, actuators, np.where(np.isfinite(low), low, -infinity), np.where(np.isfinite(high), high, infinity)
    )
    current = np.ones_like(data[0][0])

    def solve(point: int) -> Any:
        matrix, row_low, row_high = data[point]
        set_changed_coefficients(highs, rows, current, matrix)
        highs.changeRowsBounds(rows.size, rows, row_low, row_high)
        highs.run()
        return highs.getSolution().col_value

    return solve


def _tail_rows(label: str, shape: str, calls: int, samples: np.ndarray, note: str) -> list[dict[str, Any]]:
    timing, p99, most = statistics(samples)
    median = timing.median * 1e9
    rows = []
    for what, value, target in (("p99", p99, P99_TARGET), ("slowest call", most, MAX_TARGET)):
        once = Timing(value * 1e-9, value * 1e-9, value * 1e-9)
        rows.append(measurement_row(GROUP, f"{label}: {what} / median", shape, calls, once, "its median", median, target, note))
    return rows


def trajectory_rows(
    calls: int = 10_000,
    *,
    cases: dict[str, tuple[str, ...]] | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of every (case, method) of ``cases`` (default :data:`TRAJECTORIES`), and the per-call times along the
    path (case, method, call, point, ns) of the prepared calls and their first raw solver."""
    rows: list[dict[str, Any]] = []
    along: list[dict[str, Any]] = []
    for case, names in (TRAJECTORIES if cases is None else cases).items():
        path = load_trajectory(case)
        for name in names:
            order = there_and_back(len(path.gammas), calls)
            if log is not None:
                log(f"trajectory latency: {case}, {name}: {len(order):,} calls beside the raw solver")
            method_rows, samples = _pair_rows(case, name, path, order)
            rows.extend(method_rows)
            along.extend({"case": case, "method": label, "call": k, "point": int(order[k]), "ns": float(ns)}
                         for label, series in samples.items() for k, ns in enumerate(series))  # fmt: skip
        rows.append(_cone_building_row(path))
    return rows, along


def _pair_rows(case: str, name: str, path: Trajectory, order: np.ndarray) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """The rows of one method on one path, and its per-call samples (and those of its first raw solver)."""
    method = distributors.get(name)
    n_actuators, task_dim = path.gammas[0].shape
    with_cones = path.cones[0] is not None and method.capabilities.honours_cones
    started = time.perf_counter()
    call = method.prepare(n_actuators, task_dim, path.lower, path.upper)
    first = call(path.gammas[0], path.wrenches[0], path.cones[0] if with_cones else None)
    setup = time.perf_counter() - started
    gammas, wrenches, cones = path.gammas, path.wrenches, path.cones if with_cones else [None] * len(path.gammas)

    def prepared(k: int) -> Any:
        point = order[k]
        return call(gammas[point], wrenches[point], cones[point])

    answers = [prepared(k) for k in range(0, len(order), max(1, len(order) // 200))]
    point_status = np.array([int(call(gammas[n], wrenches[n], cones[n]).status) for n in range(len(gammas))])
    infeasible = point_status[order] == int(distributors.Status.INFEASIBLE)
    fast = np.mean([answer.answered_by == distributors.prepared.call.FAST for answer in answers])
    ok = np.mean([answer.ok for answer in answers])
    note = f"{case}: {len(path.gammas)} points there and back; fast path {fast:.0%}, OK {ok:.0%} of a sample"
    shape, count = path.shape, len(order)
    label = f"{name} on {case}"
    rows = [measurement_row(GROUP, f"{label}: set-up (prepare, first call)", shape, 1, Timing(setup, setup, setup),
                            note=f"first call {first.answered_by}, {first.status.name}")]  # fmt: skip
    raws = raw_solvers(name, path)
    samples: dict[str, np.ndarray] = {}
    for raw_label, raw in raws:
        paired = time_calls({label: prepared, raw_label: lambda k, raw=raw: raw(order[k])}, count)
        own, raw_timing = statistics(paired[label])[0], statistics(paired[raw_label])[0]
        row = measurement_row(GROUP, label, shape, count, own, raw_label, raw_timing.median * 1e9, RATIO_TARGET, note)
        rows.append(_tail(row, paired[label]))
        rows.append(_tail(measurement_row(GROUP, f"{raw_label} on {case}", shape, count, raw_timing, note=note), paired[raw_label]))
        if infeasible.any():  # the instances proven infeasible, against the raw solver's own verdict on them
            alone, raw_alone = paired[label][infeasible], paired[raw_label][infeasible]
            subset = f"{infeasible.sum()} calls on infeasible instances (proven by a checked certificate)"
            own_bad, raw_bad = statistics(alone)[0], statistics(raw_alone)[0]
            row = measurement_row(GROUP, f"{label}, infeasible instances", shape, int(infeasible.sum()), own_bad, raw_label,
                                  raw_bad.median * 1e9, RATIO_TARGET, subset)  # fmt: skip
            rows.append(_tail(row, alone))
        rows.extend(_transition_rows(label, shape, path, order, paired[label], raw_label, paired[raw_label]))
        if not samples:
            samples = {label: paired[label], f"{raw_label}, beside {name}": paired[raw_label]}
    if not raws:
        alone = time_calls({label: prepared}, count)[label]
        rows.append(_tail(measurement_row(GROUP, label, shape, count, statistics(alone)[0], note=note), alone))
        rows.extend(_transition_rows(label, shape, path, order, alone))
        samples = {label: alone}
    rows.extend(_tail_rows(label, shape, count, samples[label], note))
    quiet = _without_collector(prepared, count)
    timing = statistics(quiet)[0]
    rows.append(_tail(measurement_row(GROUP, f"{label}, garbage collector off", shape, count, timing, note=note), quiet))
    rows.extend(_tail_rows(f"{label}, garbage collector off", shape, count, quiet, note))
    return rows, samples


def _transition_rows(
    label: str,
    shape: str,
    path: Trajectory,
    order: np.ndarray,
    own: np.ndarray,
    raw_label: str = "",
    raw: np.ndarray | None = None,
) -> list[dict[str, Any]]:
    """On a path whose contacts change: the calls in a transition window and those away from every one, each with its
    median, p99 and maximum (and its ratio to the raw solver on the same calls, where there is one)."""
    if path.in_transition is None or not path.in_transition.any():
        return []
    inside = path.in_transition[order]
    rows = []
    for where, chosen in (("in transition windows", inside), ("away from transitions", ~inside)):
        if not chosen.any():
            continue
        note = f"{int(chosen.sum())} of {len(order)} calls {where} ({path.case}'s contact schedule)"
        timing = statistics(own[chosen])[0]
        baseline = statistics(raw[chosen])[0].median * 1e9 if raw is not None else np.nan
        row = measurement_row(
            GROUP, f"{label}, calls {where}", shape, int(chosen.sum()), timing, raw_label, baseline,
            RATIO_TARGET if raw is not None else "", note,
        )  # fmt: skip
        rows.append(_tail(row, own[chosen]))
    return rows


def _tail(row: dict[str, Any], samples: np.ndarray) -> dict[str, Any]:
    _, p99, most = statistics(samples)
    row.update(ns_p99=p99, ns_max=most)
    return row


def _without_collector(prepared: Callable[[int], Any], count: int) -> np.ndarray:
    """The same calls timed with ``gc`` frozen and off, as a control loop runs (re-enabled after)."""
    enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        return time_calls({"calls": prepared}, count)["calls"]
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()


def _cone_building_row(path: Trajectory) -> dict[str, Any]:
    """What a caller pays to make one instance's ``FrictionCones`` (the checks and copies of its constructor)."""
    from distributors.geometry.cones import FrictionCones

    cones = path.cones[0]
    if cones is None:
        return measurement_row(GROUP, f"FrictionCones of one instance ({path.case})", path.shape, 0, Timing(np.nan, np.nan, np.nan))
    arrays = (cones.force_maps, cones.normals, cones.friction, cones.min_normal, cones.offsets)
    samples = time_calls({"build": lambda k: FrictionCones(*arrays)}, 2000)["build"]
    timing = statistics(samples)[0]
    note = "made by the caller at each cycle, outside the timed calls above"
    return _tail(
        measurement_row(GROUP, f"FrictionCones of one instance ({path.case})", path.shape, 2000, timing, note=note), samples
    )

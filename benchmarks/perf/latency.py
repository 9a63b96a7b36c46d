"""Per-call latency of the single-instance path (``Distributor.prepare``), as a controller sees it.

Every registered distributor is prepared for one (r, d) and one limit, then
called once per instance on consecutive points of a smooth path of Γ and w
(what a controller at 1 kHz sees) and, for the methods with a fast path, on
the same points shuffled (no warm start to gain). Each call is timed alone
(``time.perf_counter_ns``); the rows give the median, quartiles, 99th
percentile and maximum over the calls.

Where a target compares the call with a direct backend call (daqp, quadprog,
the d = 2 minimum-peak kernel, a warm HiGHS model), the two are timed
**call by call interleaved**, in an order that alternates, on the same
instance: a load spike on this shared machine lands on both. Which baseline
and target a method gets is read from the method itself (its class and
backend), never from its registered name.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

import distributors
from benchmarks.perf.timing import Timing, measurement_row
from distributors.kernels.baselines.min_peak import min_peak_limits_d2_kernel
from distributors.methods.baselines.min_max import MinimumPeak, peak_model
from distributors.methods.baselines.min_norm import MinimumNorm
from distributors.methods.baselines.qp import QuadraticProgram

LATENCY_SHAPES = ((4, 2), (9, 6), (12, 6))
"""The (r, d) of the latency rows: the paper's dual arm, and two spatial sizes (a rigid grasp, three point contacts)."""

CLOSED_FORM_BUDGET_NS = 5000.0
"""The closed forms' target: one call within 5 µs."""

WARM_UP_CALLS = 200
"""Calls made before the timed ones (compiled code loaded, caches warm); not counted."""

PATH_SPREAD = 0.02
"""How far the path moves from its first Γ towards a second random one: small enough that one limit stays feasible and
active along all of it."""


def latency_problems(rng: np.random.Generator, calls: int, n_actuators: int, task_dim: int) -> tuple[list, list, float]:
    """``calls`` consecutive points of a smooth path (Γ_k (r, d), w_k (d,)), there and back, and a limit between the
    largest least-possible peak on it and the smallest minimum-norm peak: feasible everywhere and active for the QP."""
    while True:
        start, end = rng.normal(size=(2, n_actuators, task_dim))
        if max(np.linalg.cond(start), np.linalg.cond(end)) < 20:
            break
    wrench = rng.normal(size=task_dim)
    phase = np.abs(((np.arange(calls) / 500.0) % 2.0) - 1.0)  # 0 → 1 → 0 in 1000 calls: a path travelled back and forth
    gammas = start[None] + PATH_SPREAD * phase[:, None, None] * (end - start)[None]
    wrenches = wrench[None] * (1.0 + 0.1 * np.sin(np.arange(calls) / 80.0))[:, None]
    sample = np.linspace(0, calls - 1, min(calls, 60)).astype(int)
    least = distributors.get(_peak_method()).distribute(gammas[sample], wrenches[sample]).info["peak"]
    norm_peak = np.abs(MinimumNorm().distribute(gammas[sample], wrenches[sample]).torques).max(axis=1)
    limit = 0.5 * (float(np.max(least)) + float(np.min(norm_peak)))
    if not np.max(least) < np.min(norm_peak):
        limit = 1.05 * float(np.max(least))
    return [np.ascontiguousarray(g) for g in gammas], [np.ascontiguousarray(w) for w in wrenches], limit


def _peak_method() -> str:
    """The registered lower bound on the peak (by capability)."""
    return next(name for name in distributors.names() if distributors.capabilities(name).lower_bound_of == "peak")


def time_calls(functions: dict[str, Callable[[int], Any]], count: int) -> dict[str, np.ndarray]:
    """Each function called on instances 0 … count − 1, every call timed alone (ns), the functions interleaved call by
    call in an order that rotates with k."""
    names = list(functions)
    samples = {name: np.empty(count) for name in names}
    clock = time.perf_counter_ns
    for k in range(min(WARM_UP_CALLS, count)):
        for name in names:
            functions[name](k)
    for k in range(count):
        shift = k % len(names)
        for name in names[shift:] + names[:shift]:
            function = functions[name]
            started = clock()
            function(k)
            samples[name][k] = clock() - started
    return samples


def statistics(samples: np.ndarray) -> tuple[Timing, float, float]:
    """Median and quartiles (as a :class:`Timing`, in s), the 99th percentile and the maximum (ns)."""
    q1, median, q3, p99 = np.percentile(samples, [25, 50, 75, 99])
    return Timing(median * 1e-9, q1 * 1e-9, q3 * 1e-9), float(p99), float(np.max(samples))


def direct_baselines(method: distributors.Distributor, gammas: list, wrenches: list, limit: float) -> list[tuple]:
    """(label, call(k), target) of each direct backend call a method is held to (none for most)."""
    task_dim = gammas[0].shape[1]
    if isinstance(method, QuadraticProgram) and method.prepared_backend is not None:
        return [_direct_qp(method.prepared_backend, gammas, wrenches, limit)]
    if isinstance(method, MinimumPeak) and method.method == "highspy":
        if task_dim == 2 and method.dual_d2:  # its own kernel, and the LP solver it replaces
            return [_direct_peak_kernel(gammas, wrenches, limit), warm_highs(gammas, wrenches, limit)]
        return [warm_highs(gammas, wrenches, limit)]
    return []


def _direct_qp(backend: str, gammas: list, wrenches: list, limit: float):
    n_actuators, task_dim = gammas[0].shape
    cost, linear = np.eye(n_actuators), np.zeros(n_actuators)
    if backend == "daqp":
        import daqp

        sense = np.r_[np.zeros(n_actuators), np.full(task_dim, 5)].astype(np.intc)
        data = [
            (
                cost,
                linear,
                np.ascontiguousarray(g.T),
                np.r_[np.full(n_actuators, limit), w],
                np.r_[np.full(n_actuators, -limit), w],
                sense,
            )
            for g, w in zip(gammas, wrenches)
        ]
        return "daqp.solve directly", lambda k: daqp.solve(*data[k]), "<= 2"
    import quadprog

    block = np.hstack((np.eye(n_actuators), -np.eye(n_actuators)))
    data = [
        (cost, linear, np.hstack((g, block)), np.r_[w, np.full(2 * n_actuators, -limit)], task_dim)
        for g, w in zip(gammas, wrenches)
    ]
    return "quadprog.solve_qp directly", lambda k: quadprog.solve_qp(*data[k]), "<= 2"


def _direct_peak_kernel(gammas: list, wrenches: list, limit: float):
    n_actuators = gammas[0].shape[0]
    rows = [(g[None], w[None]) for g, w in zip(gammas, wrenches)]
    lower, upper = np.full((1, n_actuators), -limit), np.full((1, n_actuators), limit)
    out, bound, settled = np.empty((1, n_actuators)), np.empty(1), np.empty(1, dtype=bool)
    kernel = min_peak_limits_d2_kernel
    return "the d = 2 peak kernel directly", lambda k: kernel(*rows[k], lower, upper, out, bound, settled), "<= 2"


def warm_highs(gammas: list, wrenches: list, limit: float | np.ndarray):
    """A warm HiGHS model of the minimum-peak LP with the limits ±``limit`` (one, or one per actuator), Γ and w set
    per call in place: (label, solve(k), target)."""
    n_actuators, task_dim = gammas[0].shape
    highs = peak_model(n_actuators, task_dim)
    columns, rows = np.arange(n_actuators, dtype=np.int32), np.arange(task_dim, dtype=np.int32)
    bound = np.broadcast_to(np.asarray(limit, dtype=np.float64), (n_actuators,))
    highs.changeColsBounds(n_actuators, columns, -bound, bound.copy())

    def solve(k: int) -> Any:
        gamma, wrench = gammas[k], wrenches[k]
        for column in range(task_dim):
            for actuator in range(n_actuators):
                highs.changeCoeff(column, actuator, gamma[actuator, column])
        highs.changeRowsBounds(task_dim, rows, wrench, wrench)
        highs.run()
        return highs.getSolution().col_value

    return "a warm HiGHS model directly", solve, "<= 2"


def latency_rows(
    calls: int = 10_000,
    *,
    budget_seconds: float | None = None,
    names: list[str] | None = None,
    shapes: tuple[tuple[int, int], ...] = LATENCY_SHAPES,
    seed: int = 20261215,
    log: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """The latency rows of every registered distributor (or ``names``) at each of ``shapes`` (see the module docstring).

    Every method makes ``calls`` calls (10⁴ by default: the median, p99 and maximum of issue 16), unless
    ``budget_seconds`` caps the seconds one method may take at one size; ``log`` hears each method's expected time.
    """

    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    for shape in shapes:
        gammas, wrenches, limit = latency_problems(rng, calls, *shape)
        for name in distributors.names() if names is None else names:
            capabilities = distributors.capabilities(name)
            most = capabilities.max_redundancy
            if most is not None and shape[0] - shape[1] > most:
                continue
            rows.extend(_method_rows(name, gammas, wrenches, limit, calls, budget_seconds, measurement_row, log))
    return rows


def _method_rows(
    name: str,
    gammas: list,
    wrenches: list,
    limit: float,
    calls: int,
    budget: float | None,
    make_row: Callable[..., dict[str, Any]],
    log: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """The rows of one method at one shape: along the path, and (with a fast path) shuffled."""
    method = distributors.get(name)
    shape = "({}, {})".format(*gammas[0].shape)
    call = method.prepare(*gammas[0].shape, -limit, limit)
    for k in range(3):  # the first calls compile and load: not what a call costs
        call(gammas[k], wrenches[k])
    started = time.perf_counter()
    for k in range(3, 23):
        call(gammas[k % len(gammas)], wrenches[k % len(gammas)])
    each = (time.perf_counter() - started) / 20
    count = calls if budget is None else int(min(calls, max(100, budget / max(each, 1e-9))))
    directs = direct_baselines(method, gammas, wrenches, limit)
    if log is not None:  # timed beside each direct call (both count), or alone; then shuffled if it has a fast path
        passes = (2 * len(directs) if directs else 1) + (1 if call.has_fast_path else 0)
        log(f"latency: {name} {shape}: {count:,} calls, about {passes * count * each:.0f} s")
    prepared: Callable[[int], Any] = lambda k: call(gammas[k], wrenches[k])  # noqa: E731
    # each direct call is interleaved with the prepared call on its own: a slow third function between them would
    # disturb the caches of both
    paired = [time_calls({name: prepared, label: function}, count) for label, function, _ in directs]
    samples = paired[0] if paired else time_calls({name: prepared}, count)
    answers = [call(gammas[k], wrenches[k]) for k in range(0, count, max(1, count // 200))]
    fast = np.mean([answer.answered_by == distributors.prepared.call.FAST for answer in answers])
    ok = np.mean([answer.ok for answer in answers])
    note = f"one call per instance along a path, limits ±{limit:.3g}; fast path {fast:.0%}, OK {ok:.0%} of a sample"
    if count < calls:
        note += f"; {count} calls (about {each * 1e3:.2g} ms each) in the time budget"
    timing, p99, most = statistics(samples[name])
    rows = []
    for (label, _, target), pair in zip(directs, paired):
        direct_timing, direct_p99, direct_max = statistics(pair[label])
        own, own_p99, own_max = statistics(pair[name])
        row = make_row("latency", name, shape, count, own, label, direct_timing.median * 1e9, target, note)
        rows.append(_with_tail(row, own_p99, own_max))
        rows.append(_with_tail(make_row("latency", label, shape, count, direct_timing, note=note), direct_p99, direct_max))
    if not directs and method.capabilities.closed_form and not method.capabilities.needs_bounds:
        row = make_row("latency", name, shape, count, timing, "5 µs per call", CLOSED_FORM_BUDGET_NS, "<= 1", note)
        rows.append(_with_tail(row, p99, most))
    elif not directs:
        rows.append(_with_tail(make_row("latency", name, shape, count, timing, note=note), p99, most))
    if call.has_fast_path:
        order = np.random.default_rng(0).permutation(count)
        shuffled = time_calls({name: lambda k: call(gammas[order[k]], wrenches[order[k]])}, count)[name]
        timing, p99, most = statistics(shuffled)
        note = "the same instances in random order: no warm start to gain"
        rows.append(_with_tail(make_row("latency", f"{name}, shuffled", shape, count, timing, note=note), p99, most))
    return rows


def _with_tail(row: dict[str, Any], p99: float, most: float) -> dict[str, Any]:
    row.update(ns_p99=p99, ns_max=most)
    return row

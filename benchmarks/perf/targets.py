"""Speed, measured side by side in one run: every target is a ratio of two timings taken here.

``bench perf`` runs :func:`measure_all` and writes ``perf.csv`` (and a report)
into a run folder. Each row is one method at one size: the median time per
instance and its quartiles over repeated runs (warm-up excluded), the
baseline it is compared with, the ratio, the target and whether it is met.
Nothing here is asserted by the tests: the machine is shared and noisy.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

import distributors
from benchmarks.perf.any_d import any_d_rows
from benchmarks.perf.batches import batch_rows
from benchmarks.perf.latency import latency_rows
from benchmarks.perf.study import STUDY_GRID, study_rows
from benchmarks.perf.timing import Timing, stream_task_bytes, time_interleaved, time_per_instance
from benchmarks.perf.timing import measurement_row as perf_row
from benchmarks.perf.trajectories import trajectory_rows
from benchmarks.suite.cases import paper_vertical
from distributors.checks.verification import new_highs
from distributors.core.output_pool import paused
from distributors.methods.baselines.batched_qp import BatchedQuadraticProgram
from distributors.methods.baselines.min_max import MinimumPeak
from distributors.methods.baselines.qp import QuadraticProgram
from distributors.methods.baselines.qp_cvxpy import CvxpyQuadraticProgram
from distributors.methods.baselines.smooth_qp import SmoothQuadraticProgram
from run_format.columns import PERF

PERF_COLUMNS = PERF.names
"""Columns of ``perf.csv`` (:data:`run_format.columns.PERF`): ``ratio`` is ns_median / baseline_ns, ``target`` reads
e.g. '<= 5' or '>= 1000'; ``times_faster_than_cvxpy`` is the per-instance time of a fresh cvxpy problem (the limits
QP, (4, 2)) over the row's."""

CVXPY_BASELINE = "cvxpy, a fresh problem per instance"
"""The row whose time every (4, 2) row is also compared with."""

QUADPROG_DIRECT = "quadprog.solve_qp directly"

MEMORY_BOUND = "memory bound (read Γ, w; write τ)"
"""The baseline of the batched closed forms: a pass that moves exactly the task's bytes."""
"""The raw call the QP paths are compared with."""


def random_problems(rng: np.random.Generator, count: int, n_actuators: int, task_dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Γ (count, r, d) and w (count, d) with normal entries (full rank with probability one)."""
    return rng.normal(size=(count, n_actuators, task_dim)), rng.normal(size=(count, task_dim))


def closed_form_names() -> list[str]:
    """The registered closed forms (``capabilities.closed_form``) of unbounded problems, held to the memory-limit and
    per-instance-loop targets (the tension closed forms need bounds, and are measured in the cable cases' run times)."""
    return [
        name
        for name in distributors.names()
        if distributors.capabilities(name).closed_form and not distributors.capabilities(name).needs_bounds
    ]


def _closed_form_rows_for(
    name: str, gamma: np.ndarray, wrench: np.ndarray, batched: Timing, copy_ns: float, loop_sample: int, repeats: int
):
    """One closed form at (4, 2): batched (timed in rounds with the memory bound), and against per-instance calls."""
    size = gamma.shape[0]
    distributor = distributors.get(name)
    note = "distribute() end to end, compiled d = 2 kernel; timed in rounds interleaved with the memory bound"
    rows = [perf_row("closed form", name, "(4, 2)", size, batched, MEMORY_BOUND, copy_ns, "<= 5", note)]
    try:
        numpy_path = distributors.get(name, kernel="generic")
    except TypeError:  # a closed form without a numpy twin: no loop baseline
        numpy_path = None
    if numpy_path is not None:
        single = time_per_instance(
            lambda: [numpy_path.distribute(gamma[k], wrench[k]) for k in range(loop_sample)],
            loop_sample,
            repeats=max(1, repeats // 2),
        )
        loop_note = "the numpy implementation, one distribute() call per instance"
        loop = perf_row("closed form", f"{name} (per-instance numpy loop)", "(4, 2)", loop_sample, single, note=loop_note)
        rows.append(loop)
        rows.append(
            perf_row(
                "closed form",
                f"{name} speedup over the numpy loop",
                "(4, 2)",
                size,
                batched,
                f"{name} (per-instance numpy loop)",
                loop["ns_median"],
                "<= 0.001",
                "ratio = batched / loop; 1000× faster is a ratio of 0.001",
            )
        )
    calls = time_per_instance(
        lambda: [distributor.distribute(gamma[k], wrench[k]) for k in range(loop_sample)], loop_sample, repeats=max(1, repeats // 2)
    )
    call_note = "one distribute() call per instance on the compiled path: the fixed cost of a call"
    per_call = perf_row("closed form", f"{name} (per-instance calls, compiled)", "(4, 2)", loop_sample, calls, note=call_note)
    rows.append(per_call)
    rows.append(
        perf_row(
            "closed form",
            f"{name} speedup over compiled per-instance calls",
            "(4, 2)",
            size,
            batched,
            f"{name} (per-instance calls, compiled)",
            per_call["ns_median"],
            note="no target: what batching saves over calling the compiled path once per instance",
        )
    )
    return rows


FRESH_OUTPUTS = "mu, outputs on fresh memory (output pool paused)"


def _on_fresh_memory(distributor: distributors.Distributor, gamma: np.ndarray, wrench: np.ndarray) -> Any:
    with paused():
        return distributor.distribute(gamma, wrench)


def closed_form_rows(size: int, loop_sample: int, rng: np.random.Generator, repeats: int) -> list[dict[str, Any]]:
    """The closed forms at N = size, (4, 2): in rounds with a pass moving exactly their bytes, and against per-instance calls."""
    gamma, wrench = random_problems(rng, size, 4, 2)
    out = np.empty((size, 4))
    stream_task_bytes(gamma[:1], wrench[:1], out[:1])  # compile before timing
    runs: dict[str, Callable[[], Any]] = {MEMORY_BOUND: lambda: stream_task_bytes(gamma, wrench, out)}
    for name in closed_form_names():
        distributor = distributors.get(name)
        runs[name] = lambda distributor=distributor: distributor.distribute(gamma, wrench)
    runs[FRESH_OUTPUTS] = lambda: _on_fresh_memory(distributors.get("mu"), gamma, wrench)
    timings = time_interleaved(runs, size, rounds=max(repeats, 3))
    copy = timings[MEMORY_BOUND]
    note = "a compiled pass that reads Γ and w and writes τ: 80 + 32 = 112 bytes per instance, the task's own"
    rows = [perf_row("memory", MEMORY_BOUND, "(4, 2)", size, copy, note=note)]
    for name in closed_form_names():
        rows.extend(_closed_form_rows_for(name, gamma, wrench, timings[name], 1e9 * copy.median, loop_sample, repeats))
    pooled_note = "ratio = on fresh memory / with the output pool (distributors.core.output_pool), in the same rounds"
    fresh, pooled_ns = timings[FRESH_OUTPUTS], 1e9 * timings["mu"].median
    rows.append(perf_row("closed form", FRESH_OUTPUTS, "(4, 2)", size, fresh, "mu", pooled_ns, note=pooled_note))
    generic = distributors.get("mu", kernel="generic")
    slow = time_per_instance(lambda: generic.distribute(gamma[: size // 10], wrench[: size // 10]), size // 10, repeats=repeats)
    rows.append(perf_row("closed form", "mu (generic numpy path)", "(4, 2)", size // 10, slow, note="kernel='generic'"))
    return rows + any_d_rows(max(size // 50, 20), rng, repeats, perf_row)  # 20,000 instances × sets at the default size


def _raw_quadprog(gamma: np.ndarray, wrench: np.ndarray, limit: float) -> None:
    import quadprog

    n_actuators = gamma.shape[1]
    eye = np.eye(n_actuators)
    for k in range(gamma.shape[0]):
        constraints = np.hstack([gamma[k], eye, -eye])
        rhs = np.concatenate([wrench[k], -limit * np.ones(n_actuators), -limit * np.ones(n_actuators)])
        try:
            quadprog.solve_qp(eye, np.zeros(n_actuators), constraints, rhs, gamma.shape[2])
        except ValueError:
            pass


def _raw_highspy(gamma: np.ndarray, wrench: np.ndarray) -> None:
    import highspy

    count, n_actuators, task_dim = gamma.shape
    infinity = highspy.kHighsInf
    highs = new_highs()
    highs.setOptionValue("simplex_strategy", 1)
    highs.addVars(n_actuators + 1, np.r_[np.full(n_actuators, -infinity), 0.0], np.full(n_actuators + 1, infinity))
    highs.changeColCost(n_actuators, 1.0)
    for _ in range(task_dim):
        highs.addRow(0.0, 0.0, n_actuators, np.arange(n_actuators, dtype=np.int32), np.ones(n_actuators))
    for actuator in range(n_actuators):
        for sign in (1.0, -1.0):
            highs.addRow(-infinity, 0.0, 2, np.array([actuator, n_actuators], dtype=np.int32), np.array([sign, -1.0]))
    for k in range(count):
        for column in range(task_dim):
            for actuator in range(n_actuators):
                highs.changeCoeff(column, actuator, float(gamma[k, actuator, column]))
            highs.changeRowBounds(column, float(wrench[k, column]), float(wrench[k, column]))
        highs.run()
        highs.getSolution()


def _fresh_cvxpy(gamma: np.ndarray, wrench: np.ndarray, limit: float) -> None:
    import cvxpy as cp

    for k in range(gamma.shape[0]):
        torques = cp.Variable(gamma.shape[1])
        problem = cp.Problem(
            cp.Minimize(0.5 * cp.sum_squares(torques)), [gamma[k].T @ torques == wrench[k], torques <= limit, torques >= -limit]
        )
        problem.solve(solver="CLARABEL")


def qp_paths() -> list[str]:
    """The registered per-instance paths of the limits QP (``QuadraticProgram``, any backend)."""
    return [name for name in distributors.names() if isinstance(distributors.get(name), QuadraticProgram)]


def _qp_rows(gamma: np.ndarray, wrench: np.ndarray, limit: float, repeats: int) -> list[dict[str, Any]]:
    """Every per-instance QP path against ``quadprog.solve_qp`` called directly, on the same instances."""
    count = gamma.shape[0]
    paths = {name: distributors.get(name) for name in qp_paths()}
    runs: dict[str, Callable[[], Any]] = {QUADPROG_DIRECT: lambda: _raw_quadprog(gamma, wrench, limit)}
    for name, distributor in paths.items():
        runs[name] = lambda distributor=distributor: distributor.distribute(gamma, wrench, -limit, limit)
    timings = time_interleaved(runs, count, rounds=repeats)  # a load spike lands on every path's rounds alike
    raw = timings[QUADPROG_DIRECT]
    note = f"|τ| ≤ {limit}, a Python loop; every path timed in rounds with it"
    rows = [perf_row("QP", QUADPROG_DIRECT, "(4, 2)", count, raw, note=note)]
    for name, distributor in paths.items():
        target = "<= 1.5" if distributor.capabilities.cost != "slow" and distributor.solver == "quadprog" else ""
        note = "distribute(): scaling, solve, batched re-check (equilibrium, limits, KKT)"
        rows.append(perf_row("QP", name, "(4, 2)", count, timings[name], QUADPROG_DIRECT, 1e9 * raw.median, target, note))
    return rows


def _batched_rows(count: int, rng: np.random.Generator, limit: float, repeats: int, raw_ns: float) -> list[dict[str, Any]]:
    """The batched QP against per-instance quadprog calls with the same checks, through qpsolvers, and called directly."""
    gamma, wrench = random_problems(rng, count, 4, 2)
    wrench *= 0.3
    direct, through = QuadraticProgram("quadprog"), QuadraticProgram("quadprog", direct=False)
    each = time_per_instance(lambda: direct.distribute(gamma, wrench, -limit, limit), count, repeats=repeats)
    via = time_per_instance(lambda: through.distribute(gamma, wrench, -limit, limit), count, repeats=repeats)
    per_instance = "quadprog per instance, called directly, with the same checks"
    qpsolvers_path = "quadprog per instance through qpsolvers"
    rows = [perf_row("QP", per_instance, "(4, 2)", count, each), perf_row("QP", qpsolvers_path, "(4, 2)", count, via)]
    batched = BatchedQuadraticProgram()
    large = max(count * 10, 20000)
    gamma_large, wrench_large = random_problems(rng, large, 4, 2)
    wrench_large *= 0.3
    timing = time_per_instance(lambda: batched.distribute(gamma_large, wrench_large, -limit, limit), large, repeats=repeats)
    label = "qp-batched (the whole batch at once)"
    note = "against per-instance quadprog calls with the same checks; 10× faster is a ratio of 0.1"
    rows.append(perf_row("QP", label, "(4, 2)", large, timing, per_instance, 1e9 * each.median, "<= 0.1", note))
    rows.append(
        perf_row(
            "QP",
            "qp-batched against quadprog through qpsolvers",
            "(4, 2)",
            large,
            timing,
            qpsolvers_path,
            1e9 * via.median,
            "<= 0.1",
        )
    )
    rows.append(
        perf_row("QP", "qp-batched against quadprog called directly", "(4, 2)", large, timing, QUADPROG_DIRECT, raw_ns, "<= 0.1")
    )
    return rows


def _built_once_rows(gamma: np.ndarray, wrench: np.ndarray, limit: float, repeats: int) -> list[dict[str, Any]]:
    """A cvxpy problem built once and re-solved against a fresh one per instance; OSQP warm-started along a path."""
    count = gamma.shape[0]
    sample = max(count // 20, 20)
    built = CvxpyQuadraticProgram()
    once = time_per_instance(
        lambda: built.distribute(gamma[:sample], wrench[:sample], -limit, limit), sample, repeats=max(1, repeats // 2)
    )
    fresh = time_per_instance(lambda: _fresh_cvxpy(gamma[:sample], wrench[:sample], limit), sample, repeats=max(1, repeats // 2))
    rows = [perf_row("QP", CVXPY_BASELINE, "(4, 2)", sample, fresh)]
    note = "one DPP problem per (r, d, limit pattern)"
    rows.append(
        perf_row("QP", "qp-cvxpy (built once, re-solved)", "(4, 2)", sample, once, CVXPY_BASELINE, 1e9 * fresh.median, "<= 1", note)
    )
    case = paper_vertical(count)
    path_gamma, path_wrench = case.mechanism.gamma(case.points).gamma, case.wrench(0)
    osqp_each, smooth = QuadraticProgram("osqp"), SmoothQuadraticProgram(smoothing=0.0)
    each = time_per_instance(lambda: osqp_each.distribute(path_gamma, path_wrench), count, repeats=max(1, repeats // 2))
    warm = time_per_instance(lambda: smooth.distribute(path_gamma, path_wrench), count, repeats=max(1, repeats // 2))
    baseline = "qp-osqp along Fig. 4's path (set up per instance)"
    rows.append(perf_row("QP", baseline, "(4, 2)", count, each))
    label = "smooth-qp, λ = 0 (OSQP warm-started along the path)"
    note = "the same QP when λ = 0; one OSQP set-up, updated in place"
    rows.append(perf_row("QP", label, "(4, 2)", count, warm, baseline, 1e9 * each.median, "<= 1", note))
    return rows


def _lp_rows(gamma: np.ndarray, wrench: np.ndarray, limit: float, repeats: int) -> list[dict[str, Any]]:
    """The minimum-peak LP against a warm-started highspy model called directly."""
    count = gamma.shape[0]
    baseline = "highspy warm-started directly"
    through_highs, default = MinimumPeak(dual_d2=False), MinimumPeak()
    in_place = "min-max, dual_d2=False (HiGHS updated in place)"
    dual = "min-max (default: the d = 2 dual kernel, certified)"
    limited = f"min-max with |τ| ≤ {limit} (zonotope kernel, certified)"
    runs: dict[str, Callable[[], Any]] = {
        baseline: lambda: _raw_highspy(gamma, wrench),
        in_place: lambda: through_highs.distribute(gamma, wrench),
        dual: lambda: default.distribute(gamma, wrench),
        limited: lambda: default.distribute(gamma, wrench, -limit, limit),
    }
    timings = time_interleaved(runs, count, rounds=repeats)
    raw = timings[baseline]
    rows = [
        perf_row("LP", baseline, "(4, 2)", count, raw, note="one model, coefficients updated; the LP paths timed in rounds with it")
    ]
    note = "every instance through HiGHS, checked"
    rows.append(perf_row("LP", in_place, "(4, 2)", count, timings[in_place], baseline, 1e9 * raw.median, "<= 2", note))
    note = "HiGHS only for what the certificate refuses"
    rows.append(perf_row("LP", dual, "(4, 2)", count, timings[dual], baseline, 1e9 * raw.median, "<= 2", note))
    rows.append(perf_row("LP", limited, "(4, 2)", count, timings[limited]))
    return rows


def solver_rows(count: int, rng: np.random.Generator, repeats: int) -> list[dict[str, Any]]:
    """The QP and LP paths against the direct calls they wrap, on the same instances."""
    gamma, wrench = random_problems(rng, count, 4, 2)
    wrench *= 0.3
    limit = 0.6
    rows = _qp_rows(gamma, wrench, limit, repeats)
    raw_ns = rows[0]["ns_median"]
    rows += _batched_rows(count, rng, limit, repeats, raw_ns)
    rows += _built_once_rows(gamma, wrench, limit, repeats)
    return rows + _lp_rows(gamma, wrench, limit, repeats)


MEMORY_SCRIPT = """
import json, numpy as np, distributors
from distributors.core.chunking import distribute_in_chunks
size, chunk = {size}, {chunk}
rng = np.random.default_rng(0)
gamma = rng.normal(size=(size, 4, 2))
wrench = rng.normal(size=(size, 2))
result = distribute_in_chunks(distributors.get("mu"), gamma, wrench, chunk_size=chunk)
ok = int(result.ok.sum())
# VmHWM is this process's own peak (ru_maxrss would count the parent's pages from before exec)
peak = [int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmHWM")][0] / 1024
print(json.dumps({{"ok": ok, "peak_rss_mb": peak}}))
"""


def memory_row(size: int, chunk: int) -> dict[str, Any]:
    """Peak resident memory of a fresh process that pushes ``size`` instances through ``mu`` in chunks."""
    started = time.perf_counter()
    completed = subprocess.run(
        [sys.executable, "-c", MEMORY_SCRIPT.format(size=size, chunk=chunk)], capture_output=True, text=True, timeout=3600
    )
    seconds = time.perf_counter() - started
    if completed.returncode != 0:
        return perf_row(
            "memory",
            f"mu, {size:,} instances in chunks of {chunk:,}",
            "(4, 2)",
            size,
            Timing(np.nan, np.nan, np.nan),
            note=f"failed: {completed.stderr.strip()[-300:]}",
        )
    report = json.loads(completed.stdout.strip().splitlines()[-1])
    row = perf_row(
        "memory",
        f"mu, {size:,} instances in chunks of {chunk:,}",
        "(4, 2)",
        size,
        Timing(seconds / size, seconds / size, seconds / size),
        note=f"{report['ok']:,} OK; whole process incl. inputs",
    )
    row.update(baseline="peak RSS (MB)", baseline_ns=np.nan, ratio=report["peak_rss_mb"], target="<= 2048")
    row["meets"] = "yes" if report["peak_rss_mb"] <= 2048 else "no"
    return row


STARTUP_SCRIPT = """
import json, time
started = time.perf_counter()
import numpy as np, distributors
imported = time.perf_counter()
gamma, wrench = np.array([[1.0, 0.2], [0.1, 1.0], [0.7, 0.7], [-0.4, 0.9]]), np.array([0.3, 0.5])
seconds = {{"import": imported - started}}
for name in {names!r}:
    method = distributors.get(name)
    first = time.perf_counter()
    method.distribute(gamma, wrench, -1.0, 1.0)
    second = time.perf_counter()
    method.distribute(gamma, wrench, -1.0, 1.0)
    seconds[name] = (second - first, time.perf_counter() - second)
    call = method.prepare(4, 2, -1.0, 1.0)
    first = time.perf_counter()
    call(gamma, wrench)
    second = time.perf_counter()
    call(gamma, wrench)
    seconds[name + ", prepared"] = (second - first, time.perf_counter() - second)
print(json.dumps(seconds))
"""


def startup_methods() -> list[str]:
    """By capability: the first two closed forms, the fast per-instance QP paths and the peak's lower bound."""
    peak = [name for name in distributors.names() if distributors.capabilities(name).lower_bound_of == "peak"]
    fast_qp = [name for name in qp_paths() if distributors.capabilities(name).cost != "slow"]
    return list(dict.fromkeys(closed_form_names()[:2] + fast_qp + peak[:1]))


def startup_rows() -> list[dict[str, Any]]:
    """What a controller pays once, in a fresh interpreter: the import, and each first call beside the second."""
    completed = subprocess.run(
        [sys.executable, "-c", STARTUP_SCRIPT.format(names=startup_methods())], capture_output=True, text=True, timeout=600
    )
    if completed.returncode != 0:
        failed = Timing(np.nan, np.nan, np.nan)
        return [perf_row("start-up", "import and first calls", "(4, 2)", 1, failed, note=completed.stderr[-300:])]
    seconds = json.loads(completed.stdout.strip().splitlines()[-1])
    once = seconds.pop("import")
    rows = [perf_row("start-up", "import distributors", "", 1, Timing(once, once, once), note="in a fresh interpreter")]
    note = "one (4, 2) instance with limits, in a fresh interpreter; ratio = first / second call"
    for name, (first, second) in seconds.items():
        label, baseline = f"{name}, first call", f"{name}, second call"
        rows.append(perf_row("start-up", label, "(4, 2)", 1, Timing(first, first, first), baseline, 1e9 * second, "", note))
    return rows


def _trajectory_rows(calls: int, path_samples: list[dict[str, Any]] | None, log: Callable[[str], None] | None) -> list:
    rows, along = trajectory_rows(calls, log=log)
    if path_samples is not None:
        path_samples.extend(along)
    return rows


def measure_all(
    size: int = 1_000_000,
    *,
    solver_count: int = 2000,
    loop_sample: int = 2000,
    memory_size: int = 10_000_000,
    repeats: int = 5,
    latency_calls: int = 10_000,
    latency_budget: float | None = None,
    study_rounds: int = 3,
    study_grid: int = STUDY_GRID,
    trajectory_calls: int = 10_000,
    path_samples: list[dict[str, Any]] | None = None,
    log: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Every speed measurement of the suite, as one table (see :data:`PERF_COLUMNS`); ``latency_calls`` = 0 skips the
    per-call latency rows (:mod:`~benchmarks.perf.latency`),
    ``latency_budget`` (None: no cap) caps the seconds of one method at one size,
    ``study_rounds`` = 0 skips the Dask scaling rows (:mod:`benchmarks.perf.study`, ``study_grid`` points a side),
    ``trajectory_calls`` = 0 skips
    the prepared calls along the shipped trajectories (:mod:`benchmarks.perf.trajectories`), whose per-call times are
    appended to ``path_samples`` when it is given, and the batched calls along them (:mod:`benchmarks.perf.batches`,
    2 × ``trajectory_calls`` instances)."""
    rng = np.random.default_rng(20261215)
    rows: list[dict[str, Any]] = []
    for title, work in (
        ("closed forms", lambda: closed_form_rows(size, loop_sample, rng, repeats)),
        ("QP and LP paths", lambda: solver_rows(solver_count, rng, repeats)),
        ("memory", lambda: [memory_row(memory_size, 250_000)] if memory_size else []),
        ("start-up", startup_rows),
        ("latency", lambda: latency_rows(latency_calls, budget_seconds=latency_budget, log=log) if latency_calls else []),
        ("trajectory latency", lambda: _trajectory_rows(trajectory_calls, path_samples, log) if trajectory_calls else []),
        ("batches", lambda: batch_rows(2 * trajectory_calls, rounds=max(repeats, 7), log=log) if trajectory_calls else []),
        ("study scaling", lambda: study_rows(study_rounds, perf_row, grid=study_grid) if study_rounds else []),
    ):
        if log is not None:
            log(f"perf: {title}")
        rows.extend(work())
    table = pd.DataFrame(rows, columns=PERF_COLUMNS)
    fresh = table.loc[table["method"] == CVXPY_BASELINE, "ns_median"]
    if len(fresh):
        same_shape = table["shape"] == "(4, 2)"
        timed = same_shape & ~table["group"].isin(["memory", "start-up"]) & ~table["method"].str.contains("speedup")
        table.loc[timed, "times_faster_than_cvxpy"] = float(fresh.iloc[0]) / table.loc[timed, "ns_median"]
    return table

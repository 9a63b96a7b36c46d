"""Run cases × distributors × loads, and write the results of the run to one folder.

Failure is data: a distributor that cannot be built, or raises on one load,
gives rows with status ``FAILED`` and its message, and the run goes on. A
distributor that does not apply to a case (for example one that needs an
ordered trajectory, on a grid) is *skipped*: a summary row says why.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

import distributors
from benchmarks import metrics
from benchmarks.cases import Case
from benchmarks.claims import evaluate_claims
from benchmarks.manifest import build_manifest, now
from benchmarks.mechanisms import Kinematics, SingularityAnalysis, analyse_singularities, crossings
from benchmarks.mechanisms.singularities import Crossing
from benchmarks.run_folders import OutputError, check_name, create_run_folder
from distributors import Distribution, Status
from distributors.distribution import SolverReport
from distributors.kernels import compile_all
from distributors.primary_sets import basic_solutions, primary_sets
from distributors.problem import Array
from distributors.verification import limit_scale
from run_format import write_csv, write_json

REFERENCE_PEAK = "min-max"
"""The distributor whose per-point peak is the lower bound for the optimality gap."""

REFERENCE_NORM = "min-norm"
"""The distributor whose per-point ‖τ‖₂ is the lower bound for the norm gap."""

SKETCH_POSITIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Where along a path the report draws the mechanism (nearest solvable point)."""


@dataclass
class PreparedCase:
    """A case with its kinematics, singularity analysis and path crossings, computed once."""

    case: Case
    kinematics: Kinematics
    analysis: SingularityAnalysis
    crossings: list[Crossing]

    @property
    def crossing_s(self) -> Array:
        """The path parameter s of every crossing (empty for grids)."""
        if self.case.layout != "path" or self.case.parameter is None:
            return np.zeros(0)
        positions = np.array([crossing.position for crossing in self.crossings])
        return np.interp(positions, np.arange(self.case.count), self.case.parameter) if positions.size else positions


def prepare_case(case: Case) -> PreparedCase:
    """Γ, the singularity analysis and (for paths) the singularity crossings of ``case``."""
    kinematics = case.mechanism.gamma(case.points, ordered=case.follow_branch)
    analysis = analyse_singularities(case.mechanism, kinematics)
    found = crossings(case.mechanism, analysis) if case.layout == "path" else []
    return PreparedCase(case, kinematics, analysis, found)


def _set_tag(label: str) -> str:
    return label.replace(",", "-")


def coordinate_frame(case: Case) -> dict[str, Array]:
    """The per-point columns that locate a point: ``point``, ``s`` and the task coordinates."""
    columns: dict[str, Array] = {"point": np.arange(case.count)}
    columns["s"] = case.parameter if case.parameter is not None else np.full(case.count, np.nan)
    for index, name in enumerate(case.mechanism.coordinate_names):
        columns[name] = case.points[:, index]
    return columns


def analysis_frame(prepared: PreparedCase) -> pd.DataFrame:
    """Per point: the singularity indices of every primary set and chain, and the basic solutions u_S.

    u_S (eq. 9) is given for the case's first load, as columns
    ``u_<set>_tau<i>`` with i the actuator (the paper's u_ij,1 and u_ij,2).
    """
    case, analysis = prepared.case, prepared.analysis
    columns: dict[str, Any] = {"case": case.name, **coordinate_frame(case)}
    columns["kind"] = analysis.kind
    columns["nearest_static"] = analysis.nearest_static
    labels = np.array([_set_tag(label) for label in analysis.set_labels] + [""])
    columns["nearest_static_set"] = labels[analysis.nearest_static_set]
    columns["nearest_kinematic"] = analysis.nearest_kinematic
    columns["nearest_kinematic_chain"] = np.where(analysis.nearest_kinematic_chain >= 0, analysis.nearest_kinematic_chain + 1, 0)
    for index, label in enumerate(analysis.set_labels):
        tag = _set_tag(label)
        columns[f"det_{tag}"] = analysis.det[:, index]
        columns[f"cleared_det_{tag}"] = analysis.cleared_det[:, index]
        columns[f"mu_{tag}"] = analysis.mu[:, index]
        columns[f"rcond_{tag}"] = analysis.rcond[:, index]
        columns[f"static_distance_{tag}"] = analysis.static_distance[:, index]
    for chain in range(analysis.chain_rcond.shape[1]):
        columns[f"chain_det_{chain + 1}"] = analysis.chain_det[:, chain]
        columns[f"chain_rcond_{chain + 1}"] = analysis.chain_rcond[:, chain]
    gamma = prepared.kinematics.gamma
    n_actuators, task_dim = gamma.shape[-2:]
    with np.errstate(invalid="ignore", divide="ignore"):
        solutions = basic_solutions(np.nan_to_num(gamma), case.loads[0])
    solutions[~prepared.kinematics.valid] = np.nan
    for index, members in enumerate(primary_sets(n_actuators, task_dim)):
        tag = _set_tag(analysis.set_labels[index])
        for actuator in members:
            columns[f"u_{tag}_tau{actuator + 1}"] = solutions[:, index, actuator]
    return pd.DataFrame(columns)


def case_metadata(prepared: PreparedCase) -> dict[str, Any]:
    """What the report needs to describe and draw a case (written to ``cases/<case>.json``)."""
    case, kinematics = prepared.case, prepared.kinematics
    mechanism = case.mechanism
    sketches = []
    if case.layout == "path":
        solvable = np.flatnonzero(kinematics.valid)
        for position in SKETCH_POSITIONS:
            if solvable.size:
                index = int(solvable[np.argmin(np.abs(solvable - position * (case.count - 1)))])
                lines = mechanism.sketch(case.points[index], kinematics, index)
                sketches.append({"point": index, "lines": [line.tolist() for line in lines]})
    else:
        centre = np.flatnonzero(kinematics.valid)
        if centre.size:
            index = int(centre[centre.size // 2])
            sketches.append(
                {"point": index, "lines": [line.tolist() for line in mechanism.sketch(case.points[index], kinematics, index)]}
            )
    return {
        "name": case.name,
        "description": case.description,
        "mechanism": mechanism.describe(),
        "layout": case.layout,
        "figure": case.figure,
        "points": case.count,
        "coordinates": list(mechanism.coordinate_names),
        "actuators": mechanism.actuator_labels,
        "n_actuators": mechanism.n_actuators,
        "task_dim": mechanism.task_dim,
        "loads": case.loads.tolist(),
        "load_labels": list(case.load_labels),
        "lower": None if case.lower is None else case.lower.tolist(),
        "upper": None if case.upper is None else case.upper.tolist(),
        "primary_sets": [_set_tag(label) for label in prepared.analysis.set_labels],
        "singularity_names": {
            _set_tag(label): name for label, name in zip(prepared.analysis.set_labels, prepared.analysis.case_labels)
        },
        "grid_axes": None if case.grid_axes is None else [axis.tolist() for axis in case.grid_axes],
        "crossings": [
            {
                "s": float(s),
                "position": crossing.position,
                "set": _set_tag(crossing.set_label),
                "case": crossing.case,
                "kind": crossing.kind,
            }
            for crossing, s in zip(prepared.crossings, prepared.crossing_s)
        ],
        "sketches": sketches,
        "skip": dict(case.skip),
    }


@dataclass
class LoadOutcome:
    """One distributor on one load of a case: its distribution, or why there is none."""

    distribution: Distribution | None
    seconds: float
    message: str = ""


def _failed_distribution(count: int, n_actuators: int, message: str) -> Distribution:
    nan = np.full(count, np.nan)
    return Distribution(
        torques=np.full((count, n_actuators), np.nan),
        status=np.full(count, Status.FAILED, dtype=np.int8),
        residual=nan,
        relative_residual=nan.copy(),
        limit_violation=nan.copy(),
        messages=np.full(count, message, dtype=object),
    )


def distribute_case(prepared: PreparedCase, distributor: distributors.Distributor, load_index: int) -> LoadOutcome:
    """Run ``distributor`` on every point of the case for one load; an exception becomes FAILED rows."""
    case = prepared.case
    start = time.perf_counter()
    try:
        result = distributor.distribute(prepared.kinematics.gamma, case.loads[load_index], case.lower, case.upper)
    except Exception as error:  # noqa: BLE001 - failure is data: recorded, and the run goes on
        message = f"{type(error).__name__}: {error}"
        seconds = time.perf_counter() - start
        return LoadOutcome(_failed_distribution(case.count, case.mechanism.n_actuators, message), seconds, message)
    return LoadOutcome(result, time.perf_counter() - start)


def point_frame(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> pd.DataFrame:
    """The per-point rows of one distributor on one load (see the README for the columns).

    What does not depend on the distributor (distances to singularities, the
    kind of point) is in the case's analysis file, once, and ‖τ‖∞, ‖τ‖₂
    follow from the τ columns; only the distributor's own results are here.
    """
    case = prepared.case
    columns: dict[str, Any] = {
        "case": case.name,
        "distributor": name,
        "load": load_index,
        "load_label": case.load_labels[load_index],
    }
    columns.update(coordinate_frame(case))
    for actuator in range(result.torques.shape[1]):
        columns[f"tau_{actuator + 1}"] = result.torques[:, actuator]
    columns["status"] = np.array([member.name for member in Status])[result.status]
    columns["residual"] = result.residual
    columns["relative_residual"] = result.relative_residual
    columns["limit_violation"] = result.limit_violation
    claimed = None if result.solver is None else result.solver.claimed_solved
    columns["solver_claimed"] = np.full(case.count, "", dtype=object) if claimed is None else np.where(claimed, "yes", "no")
    columns["message"] = result.messages
    return pd.DataFrame(columns)


def _count_timeouts(messages: np.ndarray) -> int:
    """How many messages start with 'timeout' (only the distinct messages are looked at)."""
    filled = messages[messages != ""]
    if not filled.size:
        return 0
    distinct, counts = np.unique(filled.astype(str), return_counts=True)
    return int(counts[np.char.startswith(distinct, "timeout")].sum())


def summary_row(
    prepared: PreparedCase, name: str, load_index: int, outcome: LoadOutcome, references: dict[str, tuple[Array, Array]]
) -> dict[str, Any]:
    """One summary row: magnitude, correctness, smoothness, singularity and gap metrics, cost."""
    case, analysis = prepared.case, prepared.analysis
    result = outcome.distribution
    assert result is not None
    row: dict[str, Any] = {
        "case": case.name,
        "distributor": name,
        "load": load_index,
        "load_label": case.load_labels[load_index],
        "layout": case.layout,
        "points": case.count,
        "run_status": "failed" if outcome.message else "ran",
        "message": outcome.message,
    }
    row.update(result.status_counts())
    row["timeouts"] = _count_timeouts(result.messages)
    claimed = None if result.solver is None else result.solver.claimed_solved
    if claimed is None:
        row["claimed_solved"], row["correct_when_claimed"] = np.nan, np.nan
    else:
        claimed = np.asarray(claimed, dtype=bool)
        row["claimed_solved"] = int(claimed.sum())
        row["correct_when_claimed"] = float((claimed & result.ok).sum() / claimed.sum()) if claimed.any() else np.nan
    torques = np.where(result.ok[:, None], result.torques, np.nan)
    row.update(metrics.magnitude(torques))
    ok_residual = result.residual[result.ok]
    row["max_residual"] = float(ok_residual.max()) if ok_residual.size else np.nan
    ok_relative = result.relative_residual[result.ok]
    row["max_relative_residual"] = float(ok_relative.max()) if ok_relative.size else np.nan
    violation = result.limit_violation[result.ok]
    row["limit_violations"] = int(np.count_nonzero(violation > 1e-9 * limit_scale(case.lower, case.upper)))
    row["max_limit_violation"] = float(violation.max()) if violation.size else np.nan
    smooth = {"total_variation": np.nan, "max_jump": np.nan, "max_jump_s": np.nan, "roughness": np.nan, "discontinuities": np.nan}
    if case.layout == "path" and case.parameter is not None:
        smooth.update(metrics.smoothness(torques, case.parameter))
    row.update(smooth)
    peak, norm2 = metrics.point_norms(torques)
    if case.layout == "path" and case.parameter is not None and prepared.crossings:
        bands, away = metrics.band_peaks(peak, case.parameter, prepared.crossing_s)
        row["band_peak"], row["away_peak"] = metrics.nanmax_or_nan(bands), away
    else:
        row["band_peak"], row["away_peak"] = np.nan, np.nan
    row["static_growth_slope"] = metrics.growth_slope(peak, analysis.nearest_static)
    row["kinematic_growth_slope"] = metrics.growth_slope(peak, analysis.nearest_kinematic)
    row.update(gap_metrics(peak, norm2, references))
    row["seconds"] = outcome.seconds
    row["us_per_instance"] = 1e6 * outcome.seconds / max(case.count, 1)
    return row


def gap_metrics(peak: Array, norm2: Array, references: dict[str, tuple[Array, Array]]) -> dict[str, float]:
    """Per-point ratios to the references: worst and median ‖τ‖∞ over min-max's, worst ‖τ‖₂ over min-norm's."""
    peak_reference = references.get(REFERENCE_PEAK)
    norm_reference = references.get(REFERENCE_NORM)
    worst, median = metrics.ratio_summary(peak, peak_reference[0]) if peak_reference is not None else (np.nan, np.nan)
    norm_worst = metrics.ratio_summary(norm2, norm_reference[1])[0] if norm_reference is not None else np.nan
    return {"gap_peak_worst": worst, "gap_peak_median": median, "gap_norm_worst": norm_worst}


def crossing_rows(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> list[dict[str, Any]]:
    """Per singularity crossing of a path: the peak torque within its band, and away from every band."""
    case = prepared.case
    if case.layout != "path" or case.parameter is None or not prepared.crossings:
        return []
    peak, _ = metrics.point_norms(np.where(result.ok[:, None], result.torques, np.nan))
    bands, away = metrics.band_peaks(peak, case.parameter, prepared.crossing_s)
    return [
        {
            "case": case.name,
            "distributor": name,
            "load": load_index,
            "crossing": crossing.case,
            "set": _set_tag(crossing.set_label),
            "kind": crossing.kind,
            "s": float(s),
            "band_half_width": metrics.BAND_HALF_WIDTH,
            "band_peak": band,
            "away_peak": away,
        }
        for crossing, s, band in zip(prepared.crossings, prepared.crossing_s, bands)
    ]


def skip_reason(case: Case, name: str) -> str | None:
    """Why ``name`` does not apply to ``case`` (None if it does)."""
    if name in case.skip:
        return case.skip[name]
    try:
        capabilities = distributors.capabilities(name)
    except Exception:  # noqa: BLE001 - an unbuildable distributor is reported when it runs
        return None
    if getattr(capabilities, "needs_ordered_batch", False) and case.layout != "path":
        return "needs an ordered trajectory; this case is a grid"
    return None


@dataclass
class RunSummary:
    """What :func:`run` did: its folder and tables."""

    folder: Path
    summary: pd.DataFrame
    claims: pd.DataFrame
    manifest: dict[str, Any] = field(default_factory=dict)

    @property
    def ran_anything(self) -> bool:
        """Whether any case × distributor × load produced at least one instance with a status."""
        return bool(len(self.summary)) and bool((self.summary["run_status"] == "ran").any())


def _show_progress(progress: bool | None) -> bool:
    return sys.stderr.isatty() if progress is None else progress


def _skipped_rows(case: Case, name: str, reason: str) -> list[dict[str, Any]]:
    return [
        {
            "case": case.name,
            "distributor": name,
            "load": load_index,
            "load_label": label,
            "layout": case.layout,
            "points": case.count,
            "run_status": "skipped",
            "message": reason,
        }
        for load_index, label in enumerate(case.load_labels)
    ]


def points_path(folder: Path, case: str, name: str) -> Path:
    """The per-point file of one case × distributor."""
    return folder / "points" / case / f"{name}.csv.gz"


def done_marker(folder: Path, case: str, name: str) -> Path:
    """Written (atomically) after the per-point file: its presence means the case × distributor is finished."""
    return folder / "points" / case / f"{name}.done.json"


def compute_outcomes(prepared: PreparedCase, name: str) -> list[LoadOutcome]:
    """Run distributor ``name`` on every load of a prepared case (failures become FAILED outcomes)."""
    case = prepared.case
    try:
        distributor = distributors.get(name)
        build_error = ""
    except Exception as error:  # noqa: BLE001 - e.g. a solver that is not installed
        distributor, build_error = None, f"{type(error).__name__}: {error}"
    outcomes = []
    for load_index in range(len(case.loads)):
        if distributor is None:
            outcome = LoadOutcome(_failed_distribution(case.count, case.mechanism.n_actuators, build_error), 0.0, build_error)
        else:
            outcome = distribute_case(prepared, distributor, load_index)
        outcomes.append(outcome)
    return outcomes


def write_outcomes(folder: Path, prepared: PreparedCase, name: str, outcomes: list[LoadOutcome]) -> None:
    """The per-point file, then the marker that says it is complete (each written atomically)."""
    frames = []
    for load_index, outcome in enumerate(outcomes):
        assert outcome.distribution is not None
        frames.append(point_frame(prepared, name, load_index, outcome.distribution))
    write_csv(pd.concat(frames, ignore_index=True), points_path(folder, prepared.case.name, name))
    write_json(
        {"loads": [{"seconds": o.seconds, "message": o.message} for o in outcomes]}, done_marker(folder, prepared.case.name, name)
    )


def read_outcomes(folder: Path, prepared: PreparedCase, name: str) -> list[LoadOutcome]:
    """The outcomes of a finished case × distributor, rebuilt from its per-point file and marker.

    Floats are written at round-trip precision, so every metric computed from
    these equals the one computed when the run first made them.
    """
    case = prepared.case
    marker = json.loads(done_marker(folder, case.name, name).read_text(encoding="utf-8"))
    frame = pd.read_csv(points_path(folder, case.name, name), dtype={"message": object, "solver_claimed": object})
    for column in ("message", "solver_claimed"):  # an empty field reads back as NaN; it was ''
        frame[column] = frame[column].astype(object).where(frame[column].notna(), "")
    codes = {member.name: int(member) for member in Status}
    outcomes = []
    for load_index, record in enumerate(marker["loads"]):
        rows = frame[frame["load"] == load_index]
        if len(rows) != case.count:
            raise ValueError(
                f"{points_path(folder, case.name, name)}: load {load_index} has {len(rows)} rows, expected {case.count}"
            )
        claimed = rows["solver_claimed"].to_numpy()
        solver = None
        if not (claimed == "").all():
            solver = SolverReport.blank(len(rows))
            solver.claimed_solved[:] = claimed == "yes"
        distribution = Distribution(
            torques=rows[[f"tau_{i + 1}" for i in range(case.mechanism.n_actuators)]].to_numpy(dtype=np.float64, copy=True),
            status=rows["status"].map(codes).to_numpy(dtype=np.int8),
            residual=rows["residual"].to_numpy(dtype=np.float64, copy=True),
            relative_residual=rows["relative_residual"].to_numpy(dtype=np.float64, copy=True),
            limit_violation=rows["limit_violation"].to_numpy(dtype=np.float64, copy=True),
            messages=rows["message"].to_numpy(dtype=object),
            solver=solver,
        )
        outcomes.append(LoadOutcome(distribution, float(record["seconds"]), str(record["message"])))
    return outcomes


@dataclass
class PairResult:
    """What one case × distributor gives the tables: summary rows (gap columns still empty), crossing rows, norms.

    ``norms`` holds per load the per-point (‖τ‖∞, ‖τ‖₂) of the OK instances
    (NaN elsewhere), from which the gaps to the references are filled in.
    """

    rows: list[dict[str, Any]]
    crossings: list[dict[str, Any]]
    norms: list[tuple[Array, Array]]


def pair_result(prepared: PreparedCase, name: str, outcomes: list[LoadOutcome]) -> PairResult:
    """The summary rows, crossing rows and per-load norms of one case × distributor's outcomes."""
    rows, crossing, norms = [], [], []
    for load_index, outcome in enumerate(outcomes):
        distribution = outcome.distribution
        assert distribution is not None
        rows.append(summary_row(prepared, name, load_index, outcome, {}))
        crossing.extend(crossing_rows(prepared, name, load_index, distribution))
        norms.append(metrics.point_norms(np.where(distribution.ok[:, None], distribution.torques, np.nan)))
    return PairResult(rows, crossing, norms)


_PAIR_STATE: dict[str, Any] = {}
"""The run folder and prepared cases, set before workers fork (so that nothing large is pickled)."""


def run_pair(case_index: int, name: str, resume: bool) -> PairResult:
    """Compute (or, resuming a finished pair, read back) one case × distributor and write its files."""
    folder: Path = _PAIR_STATE["folder"]
    prepared: PreparedCase = _PAIR_STATE["prepared"][case_index]
    if resume and done_marker(folder, prepared.case.name, name).exists():
        return pair_result(prepared, name, read_outcomes(folder, prepared, name))
    outcomes = compute_outcomes(prepared, name)
    write_outcomes(folder, prepared, name, outcomes)
    return pair_result(prepared, name, outcomes)


def _dead_worker_pair(folder: Path, prepared: PreparedCase, name: str, error: BaseException) -> PairResult:
    """FAILED rows for a pair whose worker process died twice (written like any other pair)."""
    case = prepared.case
    message = f"the worker process running this pair died ({type(error).__name__}: {error})"
    outcomes = [
        LoadOutcome(_failed_distribution(case.count, case.mechanism.n_actuators, message), 0.0, message) for _ in case.loads
    ]
    write_outcomes(folder, prepared, name, outcomes)
    return pair_result(prepared, name, outcomes)


def _worker_count(jobs: int | None, pairs: int) -> int:
    if jobs is None:
        jobs = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a positive number of processes or None; got {jobs!r}")
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    return max(1, min(jobs, pairs))


def _run_pairs(
    folder: Path,
    prepared_cases: list[PreparedCase],
    pairs: list[tuple[int, str]],
    resume: bool,
    workers: int,
    meanwhile: Callable[[], None],
    finished: Callable[[tuple[int, str]], None],
) -> dict[tuple[int, str], PairResult]:
    """Every pair's result: in this process (one worker) or in forked worker processes, as they finish."""
    _PAIR_STATE.update(folder=folder, prepared=prepared_cases)
    results: dict[tuple[int, str], PairResult] = {}
    try:
        if workers == 1:
            meanwhile()
            for pair in pairs:
                results[pair] = run_pair(*pair, resume)
                finished(pair)
            return results
        compile_all()  # once here, not once per worker: the forked workers share the compiled kernels
        context = multiprocessing.get_context("fork")
        lost: list[tuple[int, str]] = []
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(run_pair, *pair, resume): pair for pair in pairs}  # workers fork here
            meanwhile()  # the parent writes the case files while they work
            try:
                for future in as_completed(futures):
                    pair = futures[future]
                    try:
                        results[pair] = future.result()
                    except BrokenProcessPool:
                        lost.append(pair)
                        continue
                    finished(pair)
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)
                raise
        for pair in sorted(lost, key=pairs.index):  # one worker each, so that a pair that kills it is found
            with ProcessPoolExecutor(max_workers=1, mp_context=context) as solo:
                try:
                    results[pair] = solo.submit(run_pair, *pair, resume).result()
                except BrokenProcessPool as error:
                    case_index, name = pair
                    results[pair] = _dead_worker_pair(folder, prepared_cases[case_index], name, error)
            finished(pair)
        return results
    finally:
        _PAIR_STATE.clear()


def run(
    cases: Sequence[Case],
    distributor_names: Sequence[str] | None = None,
    *,
    output_root: str | os.PathLike[str] = "results",
    run_id: str | None = None,
    resume: bool = False,
    progress: bool | None = None,
    command: list[str] | None = None,
    targets: list[str] | None = None,
    log: Callable[[str], None] | None = None,
    jobs: int | None = 1,
) -> RunSummary:
    """Run every distributor on every case and load, writing ``output_root/<run-id>/``.

    Each finished case × distributor is written at once (per-point file, then
    a marker), each file atomically, so an interrupted run loses at most the
    work in progress, and ``resume=True`` completes it: finished pairs are
    read back, the rest computed, and the tables come out as an uninterrupted
    run's (timings aside).

    Parameters
    ----------
    cases : sequence of Case
    distributor_names : sequence of str, optional
        Registered names (default: all of them).
    output_root : path
        Folder that receives the run folder.
    run_id : str, optional
        Name of the run folder (default: UTC time and a random suffix). It
        must not exist yet, unless ``resume``.
    resume : bool
        Complete the existing run ``run_id``: its manifest must list the same
        cases and distributors.
    progress : bool, optional
        Show a progress bar (default: only when stderr is a terminal).
    command : list of str, optional
        The command line to record in the manifest.
    targets : list of str, optional
        What the cases were made from (names, case files), recorded so that
        ``bench run --resume`` can make them again.
    log : callable, optional
        Receives one line per case before the work starts.
    jobs : int, optional
        Worker processes that run the case × distributor pairs side by side
        (None: one per available core). 1 (default) runs everything in this
        process. Workers are forked (POSIX), so distributors and cases
        registered at run time are there too; each worker writes the files
        of its pairs, and the tables are assembled here, in the same order
        and with the same values as with one process. A worker that dies
        (a crash inside a backend) costs only its pair: the pairs in flight
        are run again, one worker each, and a pair that kills its worker
        again gets ``FAILED`` rows that say so.

    Returns
    -------
    RunSummary
        The run folder, the summary and claims tables, and the manifest.

    Raises
    ------
    UnknownDistributorError
        A name that is not registered (before any work starts).
    OutputError
        The output folder cannot be created or written, or (resume) the run
        does not exist or does not match (before any work starts).
    """
    names = list(distributors.names() if distributor_names is None else distributor_names)
    unknown = [name for name in names if name not in distributors.names()]
    if unknown:
        raise distributors.UnknownDistributorError(
            f"unknown distributor(s) {unknown}; registered: {', '.join(distributors.names())}"
        )
    for case in cases:
        check_name(case.name, "case")
    for name in names:
        check_name(name, "distributor")
    duplicates = sorted({case.name for case in cases if [c.name for c in cases].count(case.name) > 1})
    if duplicates:
        raise ValueError(f"case names must be unique in a run; repeated: {duplicates}")
    if resume:
        if run_id is None:
            raise OutputError("resume needs the run id of the run to complete")
        folder = Path(output_root) / check_name(run_id, "run")
        manifest = read_manifest(folder)
        if manifest.get("cases") != [case.name for case in cases] or manifest.get("distributors") != names:
            raise OutputError(
                f"run {run_id!r} was started with cases {manifest.get('cases')} and distributors "
                f"{manifest.get('distributors')}; resume it with the same ones"
            )
        manifest.setdefault("resumed", []).append(now())
        manifest["status"] = "running"
    else:
        folder = create_run_folder(output_root, run_id)
        manifest = build_manifest(
            command=command,
            seed=None,
            run_id=folder.name,
            cases=[case.name for case in cases],
            distributors=names,
            targets=targets,
            status="running",
        )
    write_json(manifest, folder / "manifest.json")

    ordered = [n for n in (REFERENCE_NORM, REFERENCE_PEAK) if n in names] + [
        n for n in names if n not in (REFERENCE_NORM, REFERENCE_PEAK)
    ]
    summary_rows: list[dict[str, Any]] = []
    pairs: list[tuple[int, str]] = []
    for case_index, case in enumerate(cases):
        for name in ordered:
            reason = skip_reason(case, name)
            if reason is None:
                pairs.append((case_index, name))
            else:
                summary_rows.extend(_skipped_rows(case, name, reason))
    if log is not None:
        for case in cases:
            log(f"{case.name}: {case.count} points × {len(case.loads)} load(s) — {case.description}")
    prepared_cases = [prepare_case(case) for case in cases]
    workers = _worker_count(jobs, len(pairs))
    manifest["jobs"] = workers
    write_json(manifest, folder / "manifest.json")
    bar = tqdm(
        total=sum(len(cases[case_index].loads) for case_index, _ in pairs),
        unit="task",
        disable=not _show_progress(progress),
        dynamic_ncols=True,
    )

    def write_case_files() -> None:
        for prepared in prepared_cases:
            write_json(case_metadata(prepared), folder / "cases" / f"{prepared.case.name}.json")
            write_csv(analysis_frame(prepared), folder / "analysis" / f"{prepared.case.name}.csv.gz")

    def finished(pair: tuple[int, str]) -> None:
        bar.set_description(f"{cases[pair[0]].name} · {pair[1]}", refresh=False)
        bar.update(len(cases[pair[0]].loads))

    try:
        results = _run_pairs(folder, prepared_cases, pairs, resume, workers, write_case_files, finished)
    finally:
        bar.close()
    all_crossings: list[dict[str, Any]] = []
    for case_index, case in enumerate(cases):
        references: list[dict[str, tuple[Array, Array]]] = [{} for _ in case.loads]  # per load: (‖τ‖∞, ‖τ‖₂)
        for reference in (REFERENCE_PEAK, REFERENCE_NORM):
            if (case_index, reference) in results:
                for load_index, norms in enumerate(results[case_index, reference].norms):
                    references[load_index][reference] = norms
        for name in ordered:
            result = results.get((case_index, name))
            if result is None:
                continue
            for load_index, row in enumerate(result.rows):
                row.update(gap_metrics(*result.norms[load_index], references[load_index]))
                summary_rows.append(row)
            all_crossings.extend(result.crossings)

    summary = _ordered_summary(summary_rows, [case.name for case in cases], names)
    write_csv(summary, folder / "summary.csv")
    write_csv(pd.DataFrame(all_crossings, columns=CROSSING_COLUMNS), folder / "crossings.csv")
    claims = evaluate_claims(folder)
    write_csv(claims, folder / "claims.csv")
    manifest.update(finished=now(), status="complete")
    write_json(manifest, folder / "manifest.json")
    return RunSummary(folder=folder, summary=summary, claims=claims, manifest=manifest)


def read_manifest(folder: Path) -> dict[str, Any]:
    """The manifest of the run in ``folder`` (an OutputError if there is none)."""
    path = folder / "manifest.json"
    if not path.is_file():
        raise OutputError(f"no run at {str(folder)!r}: expected a folder with manifest.json")
    return json.loads(path.read_text(encoding="utf-8"))


SUMMARY_COLUMNS = [
    "case",
    "distributor",
    "load",
    "load_label",
    "layout",
    "points",
    "run_status",
    "message",
    *[status.name for status in Status],
    "timeouts",
    "claimed_solved",
    "correct_when_claimed",
    "peak_torque",
    "rms_torque",
    "mean_norm2",
    "max_norm2",
    "max_residual",
    "max_relative_residual",
    "limit_violations",
    "max_limit_violation",
    "total_variation",
    "max_jump",
    "max_jump_s",
    "roughness",
    "discontinuities",
    "band_peak",
    "away_peak",
    "static_growth_slope",
    "kinematic_growth_slope",
    "gap_peak_worst",
    "gap_peak_median",
    "gap_norm_worst",
    "seconds",
    "us_per_instance",
]
"""Columns of ``summary.csv``, in order (the README documents each)."""

CROSSING_COLUMNS = ["case", "distributor", "load", "crossing", "set", "kind", "s", "band_half_width", "band_peak", "away_peak"]
"""Columns of ``crossings.csv``."""


def _ordered_summary(rows: list[dict[str, Any]], case_names: list[str], names: list[str]) -> pd.DataFrame:
    """The rows in run order: case, then distributor as given, then load."""
    frame = pd.DataFrame(rows, columns=SUMMARY_COLUMNS)
    if frame.empty:
        return frame
    case_order = {case: index for index, case in enumerate(case_names)}
    name_order = {name: index for index, name in enumerate(names)}
    keyed = frame.assign(_case=frame["case"].map(case_order), _name=frame["distributor"].map(name_order))
    return keyed.sort_values(["_case", "_name", "load"], kind="stable").drop(columns=["_case", "_name"]).reset_index(drop=True)

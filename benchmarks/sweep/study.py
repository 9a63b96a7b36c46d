"""Design studies: the product of parameter axes, run as tasks in-process or on a Dask cluster.

A study file declares one base case (a ``[study]`` table in the case-file
format of :mod:`benchmarks.suite.case_files`), the distributors, and ``[study.axes]``:
each axis is a key of the case table and a list of values, e.g.
``"parameters.lengths" = [[1.0, 1.4, 1.5, 1.25], [1.0, 1.4, 1.8, 1.25]]`` or
``limit = [0, 1.2]`` (|τ| ≤ limit; 0 for none); an axis
``options.<distributor>.<option>`` sweeps an option of one of the study's
distributors instead (``"options.mu.power" = [1, 2, 3]``). Every combination of
the axes is a case; every case × distributor × chunk of points is a task.

A task is pure data in, arrays out: it rebuilds its case from the combined
table (nothing from the file is executed), computes Γ for its points and
runs the distributor, the same code whether it runs here or on a worker.
The process that submitted the tasks writes each result once, atomically, as
it arrives; a task whose result file exists is not run again (resume). When
a Dask worker dies, the scheduler runs its unfinished tasks elsewhere, and
only a result that arrives is written.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

import distributors
from benchmarks.analysis import metrics
from benchmarks.analysis.summary import LIMIT_RTOL
from benchmarks.mechanisms import analyse_singularities
from benchmarks.run.fingerprints import code_version, differences, digest, distributor_fingerprint, referenced_files
from benchmarks.run.folders import check_name
from benchmarks.run.prepare import MAX_SET_POINTS, check_analysis_sizes
from benchmarks.run.resume import close_run, open_run
from benchmarks.run.runner import canonical_name, has_limits, lower_bounds
from benchmarks.run.skips import skip_reason
from benchmarks.suite.case_files import CASE_KEYS, MAX_INSTANCES, CaseFileError, CaseFileReader, case_from_table, read_toml
from benchmarks.suite.cases import Case
from benchmarks.sweep.chunks import sized_chunk
from benchmarks.sweep.task_files import RESULT_FIELDS, KeptResults, read_task, unfinished, write_task
from distributors import Status
from distributors.checks.verification import relative_limit_violations
from run_format import write_csv, write_json
from run_format.columns import STUDY

STUDY_KEYS = (CASE_KEYS - {"skip"}) | {"distributors", "chunk", "axes"}
"""A study's keys: a case's (its cases are built by the same reader), less ``skip``, and the study's own."""


@dataclass(frozen=True)
class Combination:
    """One point of the study's product: its label, axis values and the case table they give."""

    label: str
    values: dict[str, Any]
    entry: dict[str, Any]
    distributors: tuple[str, ...] = ()
    """The distributors of this combination, with the options its ``options.<name>.<option>`` axes set."""


@dataclass(frozen=True)
class Study:
    """A parsed study file."""

    name: str
    description: str
    file: str
    distributors: list[str]
    chunk: int | None
    """Grid points per task; None for ``chunk = "auto"`` until :func:`sized_study` measures it."""
    axes: dict[str, list[Any]]
    combinations: list[Combination]

    def case(self, combination: Combination) -> Case:
        """The case of one combination (validated as a case file entry)."""
        return build_case(self.file, combination)

    @property
    def all_distributors(self) -> list[str]:
        """Every distributor of any combination (with the options its axes give), in order."""
        chosen = [name for combination in self.combinations for name in (combination.distributors or self.distributors)]
        return list(dict.fromkeys(chosen or self.distributors))


def build_case(file: str, combination: Combination, max_instances: int | None = None) -> Case:
    """The case of ``combination``, with errors that name the study file and the combination.

    Sizes are bounded (``max_instances``) when the study is loaded; a task rebuilding its case does not check them again.
    """
    return case_from_table(CaseFileReader(Path(file), max_instances), combination.entry, f"study combination {combination.label}")


def _with_options(reader: CaseFileReader, name: str, options: dict[str, Any]) -> str:
    """``name`` with ``options`` added to its spec (canonical), checked to build."""
    if not options:
        return name
    base, given = distributors.parse_spec(name)
    spec = distributors.spec_name(base, {**given, **options})
    if not distributors.known(spec):
        raise reader.fail("study.axes", f"options that {base!r} takes", options)
    return spec


class LimitValueError(ValueError):
    """A ``limit`` axis value that is not a finite number ≥ 0."""


def _apply(entry: dict[str, Any], key: str, value: Any) -> None:
    if key == "limit":
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0 or value == float("inf"):
            raise LimitValueError(value)
        entry.pop("lower", None)
        entry.pop("upper", None)
        if value:
            entry["lower"], entry["upper"] = -float(value), float(value)
        return
    target = entry
    parts = key.split(".")
    for part in parts[:-1]:
        target = target.setdefault(part, {})
        if not isinstance(target, dict):
            raise ValueError(part)
    target[parts[-1]] = value


MAX_COMBINATIONS = 10_000
"""Default bound on a study's combinations (the product of its axes' lengths)."""


def load_study(
    path: str | Path,
    *,
    max_instances: int | None = MAX_INSTANCES,
    max_combinations: int | None = MAX_COMBINATIONS,
    max_set_points: int | None = MAX_SET_POINTS,
) -> Study:
    """Parse a study file; every error names the file, the key and what was expected.

    ``max_instances`` bounds each combination's points × loads and
    ``max_combinations`` the product of the axes (None: no bound); both are
    checked before any combination is built. ``max_set_points`` bounds each
    combination's singularity analysis (C(r, d) × points, as ``bench run``
    does), checked before any task runs.
    """
    reader = CaseFileReader(Path(path), max_instances)
    try:
        return _study(reader, read_toml(reader), max_combinations, max_set_points)
    except RecursionError:  # a table nested thousands deep: bad input, not a crash
        raise reader.fail("(syntax)", "TOML nested less deeply (reading it ran out of stack)", None, has_value=False) from None


def _study(reader: CaseFileReader, data: dict[str, Any], max_combinations: int | None, max_set_points: int | None) -> Study:
    table = data.get("study")
    if not isinstance(table, dict):
        raise reader.fail("study", "a [study] table", table, has_value=table is not None)
    strays = [key for key in data if key != "study"]
    if strays:  # a case file rejects what it does not know; so does a study, rather than ignore it
        raise reader.fail(strays[0], "only the [study] table at the top level of a study file", strays[0])
    for key in table:
        if key not in STUDY_KEYS:
            raise reader.fail(f"study.{key}", f"one of the study keys {', '.join(sorted(STUDY_KEYS))}", key)
    name = _study_name(reader, table.get("name"))
    names = _study_distributors(reader, table.get("distributors", ["mu", "mu2", "min-norm", "min-max"]))
    chunk = table.get("chunk", "auto")
    if isinstance(chunk, str) and chunk != "auto":
        raise reader.fail("study.chunk", 'a number of points ≥ 1, or "auto" (sized from a timed probe)', chunk)
    chunk = None if chunk == "auto" else reader.integer(chunk, "study.chunk", 1)
    axes = _study_axes(reader, table.get("axes", {}), max_combinations)
    base = {key: value for key, value in table.items() if key not in ("distributors", "chunk", "axes", "name", "description")}
    keys = list(axes)
    combinations = [
        _combination(reader, name, names, base, index, dict(zip(keys, values)), max_set_points)
        for index, values in enumerate(itertools.product(*(axes[key] for key in keys)))
    ]
    description = table.get("description", "")
    return Study(name, str(description), str(reader.file), list(names), chunk, {key: axes[key] for key in keys}, combinations)


def _study_name(reader: CaseFileReader, name: Any) -> str:
    """``study.name``: a name that is safe as a folder."""
    if not isinstance(name, str):
        raise reader.fail("study.name", "a name of letters, digits and . _ + -", name, has_value=name is not None)
    try:
        check_name(name, "study")
    except ValueError:
        raise reader.fail("study.name", "a name of letters, digits and . _ + - (not starting with . _ + -)", name) from None
    return name


def _study_distributors(reader: CaseFileReader, names: Any) -> list[str]:
    """``study.distributors``: registered names, in their canonical spelling."""
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise reader.fail("study.distributors", "a non-empty list of distributor names", names)
    names = [canonical_name(n) for n in names]
    unknown = [n for n in names if not distributors.known(n)]
    if unknown:
        raise reader.fail("study.distributors", f"registered names ({', '.join(distributors.names())})", unknown)
    return names


def _study_axes(reader: CaseFileReader, axes: Any, max_combinations: int | None) -> dict[str, list]:
    """``study.axes``: non-empty lists of values whose product is within ``max_combinations``."""
    if not isinstance(axes, dict):
        raise reader.fail("study.axes", "a table of axis = [values]", axes)
    for key, values in axes.items():
        if not isinstance(values, list) or not values:
            raise reader.fail(f"study.axes.{key}", "a non-empty list of values", values)
    count = math.prod(len(values) for values in axes.values())
    if max_combinations is not None and count > max_combinations:
        expected = f"at most {max_combinations:,} combinations; the axes give {count:,}. Raise the bound with --max-combinations N"
        raise reader.fail("study.axes", expected, None, has_value=False)
    return axes


def _combination(
    reader: CaseFileReader,
    name: str,
    names: list[str],
    base: dict,
    index: int,
    values: dict[str, Any],
    max_set_points: int | None = MAX_SET_POINTS,
) -> Combination:
    """The case table of one combination of axis values, checked by building its case (and bounding its singularity
    analysis by ``max_set_points``, as ``bench run`` does)."""
    entry = copy.deepcopy(base)
    label = f"{name}-{index:04d}"
    entry["name"] = label
    entry["description"] = ", ".join(f"{key} = {json.dumps(value)}" for key, value in values.items()) or name
    options: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        if key.startswith("options."):  # an option of a distributor, not a key of the case
            _, _, rest = key.partition(".")
            target, _, option = rest.partition(".")
            if target not in names or not option.isidentifier():
                raise reader.fail(f"study.axes.{key}", f"options.<distributor>.<option> for one of {names}", key)
            options.setdefault(target, {})[option] = copy.deepcopy(value)
            continue
        try:
            _apply(entry, key, copy.deepcopy(value))
        except LimitValueError:
            raise reader.fail(f"study.axes.{key}", "finite numbers ≥ 0 (|τ| ≤ limit; 0 for none)", value) from None
        except ValueError:
            raise reader.fail(f"study.axes.{key}", "a key into a table of the case", key) from None
    chosen = tuple(_with_options(reader, method, options.get(method, {})) for method in names)
    combination = Combination(label, dict(values), entry, chosen)
    case = build_case(str(reader.file), combination, reader.max_instances)  # every combination checked before anything runs
    try:
        check_analysis_sizes([case], max_set_points)
    except ValueError as error:
        raise reader.fail(f"study.axes ({label})", "a singularity analysis within the bound", str(error)) from None
    return combination


@dataclass(frozen=True)
class Task:
    """One distributor on one chunk of one combination's points."""

    combination: Combination
    distributor: str
    start: int
    stop: int
    chunk_index: int
    fingerprint: str = ""
    """What the task's numbers depend on: code version, combination table, distributor registration, chunk."""

    @property
    def key(self) -> str:
        """combination/distributor/chunk: unique within a study."""
        return f"{self.combination.label}/{self.distributor}/{self.chunk_index:05d}"


def sized_study(study: Study, log: Callable[[str], None] | None = None) -> Study:
    """``study`` with its chunk size: the file's, or for ``chunk = "auto"`` one sized so that a task (a chunk with all
    its distributors) is about :data:`~benchmarks.sweep.chunks.TARGET_SECONDS` of work, timed on the first grid
    combination in this process (:func:`~benchmarks.sweep.chunks.sized_chunk`); a study of paths only needs none."""
    if study.chunk is not None:
        return study
    grids = [combination for combination in study.combinations if study.case(combination).layout != "path"]
    if not grids:
        return replace(study, chunk=1)  # every combination is a path, one task each
    first = grids[0]
    case = study.case(first)
    chosen = list(first.distributors or study.distributors)
    names = [name for name in chosen if skip_reason(case, name, chosen) is None]
    chunk, per_point = sized_chunk(case.count, lambda points: run_chunk(study.file, first, names, 0, points))
    if log is not None:
        log(f"chunk: {chunk:,} points a task (auto: {1e6 * per_point:.0f} µs a point for its {len(names)} distributors)")
    return replace(study, chunk=chunk)


def plan_tasks(study: Study) -> list[Task]:
    """Every task of the study: combinations × distributors × chunks (a path is one chunk: its branches follow)."""
    if study.chunk is None:
        raise ValueError(f"study {study.name!r}: chunk = 'auto' is sized (sized_study) before the tasks are planned")
    tasks = []
    base = Path(study.file).parent
    for combination in study.combinations:
        case = study.case(combination)
        files = referenced_files(combination.entry, base)  # the URDFs and trajectories it reads, by content
        size = case.count if case.layout == "path" else study.chunk
        chosen = list(combination.distributors or study.distributors)
        for name in chosen:
            if skip_reason(case, name, chosen) is not None:  # as bench run skips it (a grid is no trajectory for smooth-qp)
                continue
            for chunk_index, start in enumerate(range(0, case.count, size)):
                stop = min(start + size, case.count)
                fingerprint = digest(code_version(), combination.entry, files, distributor_fingerprint(name), start, stop)
                tasks.append(Task(combination, name, start, stop, chunk_index, fingerprint))
    return tasks


def run_chunk(file: str, combination: Combination, names: list[str], start: int, stop: int) -> dict[str, dict[str, np.ndarray]]:
    """Compute the tasks of one chunk of points for each distributor of ``names``: per point and per load, peak,
    norm, status and singularity distances. Its arguments are plain data, so it runs the same in this process and on
    any Dask worker.

    The case, Γ of the chunk's points and their singularity analysis are built
    once and shared by the distributors: the same numbers as one task each.
    """
    case = _kept_case(file, combination)
    points = case.points[start:stop]
    kinematics = case.kinematics(points)
    analysis = analyse_singularities(case.mechanism, kinematics)
    return {name: _task_arrays(case, points, kinematics, analysis, name) for name in names}


KEPT_CASES = 2
"""Cases a process keeps built (the latest): the jobs of one combination follow each other, here and on a worker."""

_kept: dict[str, Case] = {}


def _kept_case(file: str, combination: Combination) -> Case:
    """The case of ``combination``, built once per process (a worker builds each combination's case, its mechanism and
    its points, once for all its jobs) and kept for the next job; the same case :func:`build_case` gives."""
    key = digest(file, combination.entry)
    case = _kept.pop(key, None)
    if case is None:
        case = build_case(file, combination)
    _kept[key] = case
    while len(_kept) > KEPT_CASES:
        _kept.pop(next(iter(_kept)))
    return case


def _task_arrays(case: Case, points: np.ndarray, kinematics: Any, analysis: Any, distributor: str) -> dict[str, np.ndarray]:
    method = distributors.get(distributor)
    peaks, norms, violations, statuses = [], [], [], []
    shape = (points.shape[0], case.mechanism.n_actuators)
    lower = None if case.lower is None else np.broadcast_to(case.lower, shape)
    upper = None if case.upper is None else np.broadcast_to(case.upper, shape)
    for load_index in range(len(case.loads)):
        try:
            result = method.distribute(kinematics.gamma, case.wrench(load_index, points, kinematics), case.lower, case.upper)
            torques = np.where(result.ok[:, None], result.torques, np.nan)
            status = result.status
        except Exception:  # noqa: BLE001 - failure is data
            torques = np.full(shape, np.nan)
            status = np.full(points.shape[0], Status.FAILED, dtype=np.int8)
        peak, norm2 = metrics.point_norms(torques)
        peaks.append(peak)
        norms.append(norm2)
        violations.append(np.where(status == Status.OK, relative_limit_violations(np.nan_to_num(torques), lower, upper), np.nan))
        statuses.append(status)
    return {
        "peak": np.stack(peaks),
        "norm2": np.stack(norms),
        "violation": np.stack(violations),
        "status": np.stack(statuses).astype(np.int8),
        "static_distance": analysis.nearest_static,
        "kinematic_distance": analysis.nearest_kinematic,
    }


def execute(
    tasks: Iterable[Task],
    file: str,
    folder: Path,
    *,
    client: Any = None,
    progress: Callable[[int], None] | None = None,
    kept: KeptResults | None = None,
    pending: list[Task] | None = None,
) -> int:
    """Run the tasks whose results are missing (``pending``, if the caller has found them with :func:`unfinished`), in
    this process or on a Dask client; return how many ran.

    The pending tasks of one combination and chunk run as one job (:func:`run_chunk`), which builds the case, Γ and
    the singularity analysis once for all their distributors; each task's result is still written on its own.
    With ``kept``, the arrays written are also kept there (:class:`~benchmarks.sweep.task_files.KeptResults`), so that
    :func:`summarise` need not read them back.
    """

    def write(task: Task, result: dict[str, np.ndarray]) -> None:
        arrays = write_task(folder, task, result)
        if kept is not None:
            kept.add(task.key, arrays)

    pending = unfinished(tasks, folder, kept) if pending is None else pending
    by_chunk: dict[tuple[str, int, int], list[Task]] = {}
    for task in pending:  # one job per combination and chunk, in the order of their first task
        by_chunk.setdefault((task.combination.label, task.start, task.stop), []).append(task)
    groups = list(by_chunk.values())
    if client is None:
        for group in groups:
            first = group[0]
            results = run_chunk(file, first.combination, [task.distributor for task in group], first.start, first.stop)
            for task in group:
                write(task, results[task.distributor])
            if progress is not None:
                progress(len(group))
        return len(pending)
    from distributed import as_completed

    futures = {}
    for group in groups:
        first = group[0]
        names = [task.distributor for task in group]
        key = f"chunk-{first.combination.label}-{first.chunk_index:05d}-{digest(*names)[:8]}"
        futures[
            client.submit(run_chunk, file, first.combination, names, first.start, first.stop, key=key, pure=False, retries=3)
        ] = group
    for future, results in as_completed(list(futures), with_results=True):
        for task in futures[future]:
            write(task, results[task.distributor])  # the one write of this task
        if progress is not None:
            progress(len(futures[future]))
    return len(pending)


STUDY_COLUMNS = [name for name in STUDY.names if name != "<axis>"]
"""Columns of ``study.csv`` besides one per axis, which follow ``distributor`` (:data:`run_format.columns.STUDY`)."""


def summarise(study: Study, tasks: list[Task], folder: Path, kept: KeptResults | None = None) -> pd.DataFrame:
    """One row per combination × distributor, from the task files (or the arrays just written, ``kept``)."""
    kept = kept or KeptResults()
    by_pair: dict[tuple[str, str], list[Task]] = {}
    for task in tasks:
        by_pair.setdefault((task.combination.label, task.distributor), []).append(task)

    def gather(label: str, name: str) -> dict[str, np.ndarray] | None:
        if (label, name) not in by_pair:
            return None
        ordered = sorted(by_pair[(label, name)], key=lambda t: t.start)
        parts = [kept.get(task.key) or read_task(folder, task) for task in ordered]
        return {field: np.concatenate([part[field] for part in parts], axis=-1) for field in RESULT_FIELDS}

    rows = []
    for combination in study.combinations:
        chosen = list(combination.distributors or study.distributors)
        built = study.case(combination)
        peak_bound = lower_bounds(chosen, has_limits(built), built.mechanism.has_contacts).get("peak")
        reference = gather(combination.label, peak_bound) if peak_bound is not None else None
        for name in chosen:
            data = gather(combination.label, name)
            if data is None:  # skipped: a row that says why, with no numbers
                row = {"combination": combination.label, "distributor": name, "points": built.count}
                row.update({key: json.dumps(value) for key, value in combination.values.items()})
                row["skipped"] = skip_reason(built, name, chosen) or "not run"
                rows.append(row)
                continue
            status, peak = data["status"], data["peak"]
            ok = status == Status.OK
            margin = np.fmin(data["static_distance"], data["kinematic_distance"])
            row: dict[str, Any] = {"combination": combination.label, "distributor": name, "points": int(peak.shape[-1])}
            row.update({key: json.dumps(value) for key, value in combination.values.items()})
            for member in Status:
                row[member.name] = int(np.count_nonzero(status == member))
            row["peak_torque"] = float(np.nanmax(peak)) if np.isfinite(peak).any() else np.nan
            usable = ok.any(axis=0) & np.isfinite(margin)
            row["worst_singularity_margin"] = float(margin[usable].min()) if usable.any() else np.nan
            row["infeasible_fraction"] = float(np.count_nonzero(status == Status.INFEASIBLE) / status.size)
            outside = int(np.count_nonzero(data["violation"] > LIMIT_RTOL))  # NaN (not OK) is never outside
            row["limit_violations"] = outside
            row["limit_violation_fraction"] = outside / np.count_nonzero(ok) if ok.any() else np.nan
            row["gap_peak_worst"] = row["gap_peak_median"] = np.nan
            if reference is not None:
                row["gap_peak_worst"], row["gap_peak_median"] = metrics.ratio_summary(peak, reference["peak"])
            row["skipped"] = ""
            rows.append(row)
    axis_columns = list(study.axes)
    return pd.DataFrame(rows, columns=STUDY_COLUMNS[:2] + axis_columns + STUDY_COLUMNS[2:])


def run_study(
    study: Study,
    *,
    output_root: str | Path = "results",
    run_id: str | None = None,
    resume: bool = False,
    client: Any = None,
    command: list[str] | None = None,
    log: Callable[[str], None] | None = None,
    progress: bool | None = None,
) -> Path:
    """Run every task of ``study`` (missing ones only, when resuming) and write ``study.csv``; return the run folder.

    ``progress`` shows a bar of the tasks on stderr (default: only when stderr is a terminal); a resumed study's bar
    starts at the tasks already done.
    """
    if resume and run_id is None:
        raise CaseFileError(study.file, "(resume)", "the run id of the study to complete", None, has_value=False)
    paths, manifest = open_run(
        output_root,
        run_id,
        resume=resume,
        expected={"kind": "sweep"},
        command=command,
        study=study.name,
        study_file=study.file,
        axes=study.axes,
        distributors=study.distributors,
        scheduler=None if client is None else str(getattr(client, "scheduler", client)),
    )
    folder = paths.folder
    if study.chunk is None and resume and manifest.get("chunk"):
        study = replace(study, chunk=int(manifest["chunk"]))  # the size this run planned its tasks with
    study = sized_study(study, log)
    manifest["chunk"] = study.chunk
    write_json(manifest, paths.manifest)  # an interrupted run resumes with the same chunks
    tasks = plan_tasks(study)
    inputs = {
        "code": code_version(),
        "combinations": {
            combination.label: digest(combination.entry, referenced_files(combination.entry, Path(study.file).parent))
            for combination in study.combinations
        },
        "distributors": {name: distributor_fingerprint(name) for name in study.all_distributors},
    }
    if resume:
        for change in differences(manifest.get("inputs"), inputs):
            print(f"resume: {change} changed since run {folder.name!r} began; the tasks it affects are recomputed", file=sys.stderr)
    manifest.update(study=study.name, study_file=study.file, axes=study.axes, distributors=study.distributors, inputs=inputs)
    if log is not None:
        log(f"{study.name}: {len(study.combinations)} combinations × {len(study.distributors)} distributors = {len(tasks)} tasks")
    show = sys.stderr.isatty() if progress is None else progress
    kept = KeptResults()
    pending = unfinished(tasks, folder, kept)  # each finished task's file read (and checked) once, and kept
    done = len(tasks) - len(pending)
    with tqdm(total=len(tasks), initial=done, desc=study.name, unit="task", disable=not show, file=sys.stderr) as bar:
        ran = execute(tasks, study.file, folder, client=client, progress=bar.update, kept=kept, pending=pending)
    summary = summarise(study, tasks, folder, kept)
    write_csv(summary, paths.study)
    close_run(paths, manifest, tasks=len(tasks), tasks_run=ran)
    return folder

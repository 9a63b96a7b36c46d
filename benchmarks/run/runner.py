"""Run cases × distributors × loads, and write the results of the run to one folder.

Failure is data: a distributor that cannot be built, or raises on one load,
gives rows with status ``FAILED`` and its message, and the run goes on. A
distributor that does not apply to a case (for example one that needs an
ordered trajectory, on a grid) is *skipped*: a summary row says why
(:mod:`benchmarks.run.skips`).

The run is assembled from its parts: :mod:`benchmarks.run.prepare` (Γ and the
singularity analysis of each case), :mod:`benchmarks.run.pool` (the pairs, on
forked workers), :mod:`benchmarks.run.point_files` (the per-point files),
:mod:`benchmarks.analysis.summary` (the summary rows and their metrics) and
:mod:`benchmarks.run.resume` (the manifest, new or resumed).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

import distributors
from benchmarks.analysis.singular_points import evaluate_at_singularities
from benchmarks.analysis.summary import LoadResult, fill_gaps, ordered_summary, skipped_rows, summary_row, summary_schema
from benchmarks.analysis.variants import with_variants
from benchmarks.run.fingerprints import differences, pair_fingerprint, run_inputs
from benchmarks.run.folders import check_name
from benchmarks.run.point_files import (
    DamagedPairError,
    LoadOutcome,
    PairResult,
    crossing_rows,
    failed_distribution,
    read_outcomes,
    write_outcomes,
)
from benchmarks.run.pool import Pair, run_pairs
from benchmarks.run.prepare import PreparedCase, prepare_cases, write_case_files
from benchmarks.run.resume import close_run, open_run, read_manifest
from benchmarks.run.skips import known_capabilities, skip_reason
from benchmarks.suite.cases import Case
from benchmarks.suite.claims import evaluate_claims
from distributors.checks.residuals import limit_violations
from distributors.core.problem import Array
from distributors.kernels.warmup import EVERYTHING, Scope
from run_format import RunPaths, worker_count, write_csv, write_json
from run_format.columns import CROSSINGS, SUMMARY

__all__ = ["CROSSING_COLUMNS", "SUMMARY_COLUMNS", "RunSummary", "read_manifest", "run"]

SUMMARY_COLUMNS = SUMMARY.names
"""The built-in columns of ``summary.csv``, in order (:data:`run_format.columns.SUMMARY`)."""

CROSSING_COLUMNS = CROSSINGS.names
"""Columns of ``crossings.csv`` (:data:`run_format.columns.CROSSINGS`)."""

PATH_FIGURE_FAMILIES = ("weighted average", "baseline", "single set")
"""The families (:attr:`distributors.Capabilities.family`) whose torques the report draws along each path, in this order."""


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


def distribute_case(prepared: PreparedCase, distributor: distributors.Distributor, load_index: int) -> LoadOutcome:
    """Run ``distributor`` on every point of the case for one load; an exception becomes FAILED rows."""
    case = prepared.case
    start = time.perf_counter()
    try:
        result = distributor.distribute(
            prepared.kinematics.gamma,
            case.wrench(load_index, kinematics=prepared.kinematics),
            case.lower,
            case.upper,
            cones=prepared.cones_for(load_index),
        )
    except Exception as error:  # noqa: BLE001 - failure is data: recorded, and the run goes on
        message = f"{type(error).__name__}: {error}"
        seconds = time.perf_counter() - start
        return LoadOutcome(failed_distribution(case.count, case.mechanism.n_actuators, message), seconds, message)
    evaluate_at_singularities(
        prepared.kinematics,
        case.mechanism,
        distributor,
        result,
        case.wrench(load_index, kinematics=prepared.kinematics),
        case.lower,
        case.upper,
    )
    with_lifted_torques(prepared, result)
    seconds = time.perf_counter() - start
    explain_invalid(prepared, result)
    return LoadOutcome(result, seconds)


def with_lifted_torques(prepared: PreparedCase, result: distributors.Distribution) -> None:
    """Write the schedule's lifted chains' torques (their own g(q), :mod:`benchmarks.suite.schedules`) into every
    answer, in place, and their limits into its limit violation: those rows of Γ are zero, so no distributor chooses
    them, and equilibrium and the cones do not change."""
    lifted = prepared.lifted_torques()
    if lifted is None:
        return
    where, torques = lifted
    answered = np.isfinite(result.torques).all(axis=1)
    rows = answered[:, None] & where
    result.torques[rows] = torques[rows]
    case = prepared.case
    if case.has_limits:
        result.limit_violation[answered] = limit_violations(result.torques[answered], case.lower, case.upper)


def explain_invalid(prepared: PreparedCase, result: distributors.Distribution) -> None:
    """Say why an INVALID point is invalid where the kinematics know: unreachable, or at a kinematic singularity."""
    kinematics = prepared.kinematics
    invalid = np.asarray(result.status) == distributors.Status.INVALID
    unreachable = invalid & ~kinematics.reachable
    singular = invalid & kinematics.reachable & kinematics.kinematic_singular
    result.messages[unreachable] = "unreachable: a chain cannot reach this point"
    result.messages[singular] = "kinematic singularity: a chain's Jacobian is singular here, so Γ is unbounded"


def compute_outcomes(prepared: PreparedCase, name: str) -> list[LoadOutcome]:
    """Run distributor ``name`` on every load of a prepared case (failures become FAILED outcomes)."""
    case = prepared.case
    try:
        distributor = distributors.get(name)
    except Exception as error:  # noqa: BLE001 - e.g. a solver that is not installed
        message = f"{type(error).__name__}: {error}"
        return [LoadOutcome(failed_distribution(case.count, case.mechanism.n_actuators, message), 0.0, message) for _ in case.loads]
    setup = _warm_up(prepared, distributor)
    outcomes = [distribute_case(prepared, distributor, load_index) for load_index in range(len(case.loads))]
    latency = prepared_latency(prepared, distributor)
    for outcome in outcomes:
        outcome.setup_seconds, outcome.prepared_us = setup, latency
    return outcomes


PREPARED_POINTS = 25
"""The prepared-call latency of a pair is the median over this many of the case's points (evenly spread), load 0."""


def prepared_latency(prepared: PreparedCase, distributor: distributors.Distributor) -> float:
    """The median µs of one prepared call (``prepare`` once, then ``call(Γ, w, cones)`` per point) over
    :data:`PREPARED_POINTS` of the case's reachable points, the first call untimed. The cones of each point go to
    its call, as a control loop passes them; where the limits change from point to point, each point is prepared
    again, inside the timing, as a control loop must. NaN where the method cannot be prepared here (the batch call
    reports why)."""
    case, kinematics = prepared.case, prepared.kinematics
    valid = np.flatnonzero(kinematics.valid)
    if valid.size == 0:
        return float("nan")
    chosen = valid[np.unique(np.linspace(0, valid.size - 1, min(PREPARED_POINTS + 1, valid.size)).round().astype(int))]
    n_actuators, task_dim = kinematics.gamma.shape[-2:]
    wrench = np.broadcast_to(case.wrench(0, kinematics=kinematics), (case.count, task_dim))
    bounds = [None if bound is None else np.broadcast_to(bound, (case.count, n_actuators)) for bound in (case.lower, case.upper)]
    cones = prepared.cones_for(0)
    point_cones = {n: None if cones is None else cones.subset(np.array([n])) for n in chosen}  # the caller's, made before
    per_point = any(bound is not None and np.ndim(raw) == 2 for bound, raw in zip(bounds, (case.lower, case.upper)))
    samples = []
    try:
        call = None if per_point else distributor.prepare(n_actuators, task_dim, case.lower, case.upper)
        for n in chosen:
            gamma, load = np.ascontiguousarray(kinematics.gamma[n]), np.ascontiguousarray(wrench[n])
            start = time.perf_counter_ns()
            if per_point:
                lower, upper = (None if bound is None else bound[n] for bound in bounds)
                distributor.prepare(n_actuators, task_dim, lower, upper)(gamma, load, point_cones[n])
            else:
                call(gamma, load, point_cones[n])
            samples.append(time.perf_counter_ns() - start)
    except Exception:  # noqa: BLE001 - e.g. a method without a prepared form for these sizes
        return float("nan")
    timed = samples[1:] if len(samples) > 1 else samples
    return float(np.median(timed)) / 1e3


WARM_UP_POINTS = 2
"""The warm-up call of a pair runs on this many of the case's first points."""


def _warm_up(prepared: PreparedCase, distributor: distributors.Distributor) -> float:
    """One untimed call on the case's first :data:`WARM_UP_POINTS` points, so that the timed calls measure steady-state
    solves, not a method's one-time set-up (caches, compilation, a solver's first import); its wall time, reported
    apart (``setup_seconds``). A warm-up that raises is ignored: the timed call reports the error."""
    case, kinematics = prepared.case, prepared.kinematics
    rows = np.arange(min(WARM_UP_POINTS, case.count))
    start = time.perf_counter()
    try:
        part = kinematics.rows(rows)
        wrench = np.broadcast_to(case.wrench(0, kinematics=kinematics), (case.count, kinematics.gamma.shape[-1]))[rows]
        cones = prepared.cones_for(0)
        lower, upper = (
            None if bound is None else np.broadcast_to(bound, (case.count, bound.shape[-1]))[rows]
            for bound in (case.lower, case.upper)
        )
        distributor.distribute(part.gamma, wrench, lower, upper, cones=None if cones is None else cones.subset(rows))
    except Exception:  # noqa: BLE001 - the timed call meets the same error and records it
        pass
    return time.perf_counter() - start


def pair_result(prepared: PreparedCase, name: str, outcomes: list[LoadOutcome]) -> PairResult:
    """The summary rows (gaps still to fill), crossing rows and per-load norms of one case × distributor."""
    rows, crossing, norms = [], [], []
    for load_index, outcome in enumerate(outcomes):
        result = LoadResult(prepared, name, load_index, outcome)
        rows.append(summary_row(result))
        crossing.extend(crossing_rows(prepared, name, load_index, result.distribution))
        norms.append(result.norms)
    return PairResult(rows, crossing, norms)


def run_pair(paths: RunPaths, prepared: PreparedCase, name: str, resume: bool) -> PairResult:
    """Compute (or, resuming a finished pair made from the same inputs, read back) one case × distributor and write its files.

    A pair whose files are damaged, or whose inputs changed since it was
    written (:mod:`benchmarks.run.fingerprints`), is recomputed, and a line on
    stderr says which file and why.
    """
    fingerprint = pair_fingerprint(prepared.fingerprint, name)
    if resume and paths.done_marker(prepared.case.name, name).exists():
        try:
            return pair_result(prepared, name, read_outcomes(paths, prepared, name, fingerprint))
        except DamagedPairError as error:
            print(f"resume: recomputing {prepared.case.name} × {name}: {error}", file=sys.stderr)
    outcomes = compute_outcomes(prepared, name)
    write_outcomes(paths, prepared, name, outcomes, fingerprint)
    return pair_result(prepared, name, outcomes)


def dead_worker_pair(paths: RunPaths, prepared: PreparedCase, name: str, error: BaseException) -> PairResult:
    """FAILED rows for a pair whose worker process died twice (written like any other pair; a resume tries it again)."""
    case = prepared.case
    message = f"the worker process running this pair died ({type(error).__name__}: {error})"
    outcomes = [LoadOutcome(failed_distribution(case.count, case.mechanism.n_actuators, message), 0.0, message) for _ in case.loads]
    write_outcomes(paths, prepared, name, outcomes, pair_fingerprint(prepared.fingerprint, name), retry=True)
    return pair_result(prepared, name, outcomes)


def lower_bounds(names: Sequence[str], limited: bool = False, cones: bool = False) -> dict[str, str]:
    """Per kind of lower bound ('peak', 'norm2'), the first distributor of the run that declares it is that bound.

    A bound keeps the constraints of the methods it bounds: on a case with limits (``limited``) only a bound that
    honours them counts (``min-norm`` is the 2-norm bound without limits, ``qp`` with them), and on a case with
    friction cones (``cones``) only one that honours the exact cones (``socp`` for the 2-norm, ``min-max-socp`` for
    the peak; never ``min-max``, which ignores the cones: without a cone-honouring bound in the run, the gaps of such
    a case are empty).
    """
    bounds: dict[str, str] = {}
    for name in names:
        capabilities = _capabilities(name)
        kind = capabilities.get("lower_bound_of")
        if kind is None or kind in bounds or (limited and not capabilities.get("honours_limits")):
            continue
        if cones and not capabilities.get("honours_cones"):
            continue
        bounds[kind] = name
    return bounds


def has_limits(case: Case) -> bool:
    """Whether any actuator of ``case`` has a finite limit."""
    return any(bound is not None and bool(np.isfinite(bound).any()) for bound in (case.lower, case.upper))


def _capabilities(name: str) -> dict[str, Any]:
    try:
        return distributors.capabilities(name).flat()
    except Exception:  # noqa: BLE001 - an unbuildable distributor is reported when it runs
        return {}


def distributor_records(names: Sequence[str]) -> dict[str, Any]:
    """``distributors.json``: per distributor its description, problem and capabilities, and the per-path figure's members.

    The figure draws, in :data:`PATH_FIGURE_FAMILIES` order, the distributors
    that balance the load and are the first of the run to solve their problem;
    a run of at most :data:`SMALL_MULTIPLES` draws every one that balances it.
    """
    records, drawn, problems = {}, [], set()
    for name in names:
        capabilities = _capabilities(name)
        problem = distributors.solves(name)
        records[name] = {"description": distributors.describe(name), "solves": problem, "capabilities": capabilities}
        first = problem is None or problem not in problems
        problems.add(problem)
        if first and capabilities.get("balances_wrench") and capabilities.get("family") in PATH_FIGURE_FAMILIES:
            drawn.append(name)
    figure = sorted(drawn, key=lambda name: PATH_FIGURE_FAMILIES.index(records[name]["capabilities"]["family"]))
    if len(names) <= SMALL_MULTIPLES:  # a chosen few: every one that balances the load gets its panel
        figure = [name for name in names if records[name]["capabilities"].get("balances_wrench")]
    return {"distributors": records, "path_figure": figure}


SMALL_MULTIPLES = 12
"""A run of at most this many distributors draws each that balances the load in the along-path figure (small
multiples); a larger run draws the first of each problem in the families of :data:`PATH_FIGURE_FAMILIES`."""


def pair_order(names: Sequence[str]) -> list[str]:
    """The distributors in the order their pairs run (and their crossing rows are written): the lower bounds first."""
    kinds = (lower_bounds(names), lower_bounds(names, limited=True), lower_bounds(names, limited=True, cones=True))
    bounds = list(dict.fromkeys(name for found in kinds for name in found.values()))
    return bounds + [name for name in names if name not in bounds]


@dataclass
class Plan:
    """What a run will do: its pairs (the lower bounds first), and per case what it skips and why."""

    pairs: list[Pair]
    skipped_rows: list[dict[str, Any]]
    skipped: list[dict[str, str]]


def plan(cases: Sequence[Case], names: list[str], case_only: dict[str, list[str]] | None = None) -> Plan:
    """The pairs to run and the rows of the pairs that are skipped (:func:`benchmarks.run.skips.skip_reason`).

    ``case_only`` maps the distributors that only some cases ask for (:attr:`Case.distributors`) to those cases; the
    other cases skip them.
    """
    ordered = pair_order(names)
    known = known_capabilities(names)
    case_only = case_only or {}
    result = Plan([], [], [{} for _ in cases])
    for case_index, case in enumerate(cases):
        for name in ordered:
            if name in case_only and case.name not in case_only[name]:
                reason: str | None = f"asked for only by the case file of {', '.join(case_only[name])}"
            else:
                reason = skip_reason(case, name, names, known)
            if reason is None:
                result.pairs.append((case_index, name))
            else:
                result.skipped_rows.extend(skipped_rows(case, name, reason))
                result.skipped[case_index][name] = reason
    return result


def _tables(
    cases: Sequence[Case], names: list[str], results: dict[Pair, PairResult]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The summary rows (gaps filled in against each load's lower bounds) and crossing rows, case by case."""
    rows: list[dict[str, Any]] = []
    crossing: list[dict[str, Any]] = []
    for case_index, case in enumerate(cases):
        bounds = lower_bounds(names, has_limits(case), case.mechanism.has_contacts)
        references: list[dict[str, tuple[Array, Array]]] = [{} for _ in case.loads]
        for kind, name in bounds.items():
            if (case_index, name) in results:
                for load_index, norms in enumerate(results[case_index, name].norms):
                    references[load_index][kind] = norms
        for name in pair_order(names):
            result = results.get((case_index, name))
            if result is not None:
                fill_gaps(result.rows, result.norms, references)
                rows.extend(result.rows)
                crossing.extend(result.crossings)
    return rows, crossing


def canonical_name(name: str) -> str:
    """A distributor name as results write it: a registered name, or a spec with its options sorted (``qp(solver=piqp)``)."""
    try:
        return distributors.spec_name(*distributors.parse_spec(name))
    except distributors.UnknownDistributorError:
        return name  # reported as unknown by the caller


def case_requests(cases: Sequence[Case], names: Sequence[str]) -> dict[str, list[str]]:
    """The distributors that cases ask for (:attr:`Case.distributors`) beyond ``names``, each with the cases that ask."""
    requests: dict[str, list[str]] = {}
    for case in cases:
        for spec in case.distributors:
            if canonical_name(spec) not in names:
                requests.setdefault(canonical_name(spec), []).append(case.name)
    return requests


def _validated_names(cases: Sequence[Case], distributor_names: Sequence[str] | None) -> list[str]:
    names = [canonical_name(name) for name in (distributors.names() if distributor_names is None else distributor_names)]
    unknown = [name for name in names if not distributors.known(name)]
    if unknown:
        raise distributors.UnknownDistributorError(
            f"unknown distributor(s) {unknown}; registered: {', '.join(distributors.names())}"
        )
    for case in cases:
        check_name(case.name, "case")
    for name in names:
        check_name(name, "distributor")
    case_names = [case.name for case in cases]
    duplicates = sorted({name for name in case_names if case_names.count(name) > 1})
    if duplicates:
        raise ValueError(f"case names must be unique in a run; repeated: {duplicates}")
    return names


def _run_names(cases: Sequence[Case], distributor_names: Sequence[str] | None) -> tuple[list[str], list[str], dict[str, list[str]]]:
    """The distributors asked for, those with the cases' own (:attr:`Case.distributors`), and which cases ask for the latter."""
    asked = _validated_names(cases, distributor_names)
    case_only = case_requests(cases, asked)  # already checked to build when the case file was read
    return asked, asked + list(case_only), case_only


def kernel_scope(cases: Sequence[Case]) -> Scope:
    """The compiled kernels a run of ``cases`` needs: their shapes (r, d), and no prepared call's; every kernel
    (:data:`~distributors.kernels.warmup.EVERYTHING`) when a mechanism of a user's own does not say its sizes."""
    shapes = [(getattr(case.mechanism, "n_actuators", None), getattr(case.mechanism, "task_dim", None)) for case in cases]
    if any(not isinstance(size, int) for shape in shapes for size in shape):
        return EVERYTHING
    return Scope(frozenset(shapes), prepared_calls=False)


def _warn_if_unsolvable(prepared: PreparedCase) -> PreparedCase:
    """``prepared``, after a line on stderr if no point of it can be solved (a path out of reach, cable anchors out of order)."""
    kinematics = prepared.kinematics
    if not kinematics.valid.any():
        reason = "no point is reachable" if not kinematics.reachable.any() else "every point is at a kinematic singularity"
        print(f"warning: case {prepared.case.name!r}: {reason}; every instance will be INVALID", file=sys.stderr)
    return prepared


def _write_claims(paths: RunPaths, variants: bool, log: Callable[[str], None] | None, jobs: int) -> pd.DataFrame:
    """``claims.csv``: the paper's claims measured on the run, and (``variants``) on 16 variants of it, on ``jobs`` workers."""
    claims = evaluate_claims(paths.folder)
    if variants and (claims["holds"] != "not measured").any():
        claims = with_variants(paths, claims, run, log, jobs)
    write_csv(claims, paths.claims)
    return claims


def _changed_inputs(manifest: dict[str, Any], prepared_cases: list[PreparedCase], names: list[str], resume: bool) -> dict[str, Any]:
    """The run's ``inputs`` record; resuming, a line on stderr for each input that changed since the run began."""
    inputs = run_inputs({prepared.case.name: prepared.fingerprint for prepared in prepared_cases}, names)
    if resume:
        for change in differences(manifest.get("inputs"), inputs):
            print(f"resume: {change} changed since the run began; the pairs it affects are recomputed", file=sys.stderr)
    return inputs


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
    variants: bool = False,
) -> RunSummary:
    """Run every distributor on every case and load, writing ``output_root/<run-id>/``.

    Each finished case × distributor is written at once, atomically, so an
    interrupted run loses at most the work in progress, and ``resume=True``
    completes it: the tables come out as an uninterrupted run's (timings aside).

    Parameters
    ----------
    cases : sequence of Case
    distributor_names : sequence of str, optional
        Registered names or specs such as ``qp(solver=piqp)`` (default: every registered name).
    output_root : path
        Folder that receives the run folder.
    run_id : str, optional
        Name of the run folder (default: UTC time and a random suffix); new unless ``resume``.
    resume : bool
        Complete the existing run ``run_id`` (same cases and distributors).
    progress : bool, optional
        Show a progress bar (default: only when stderr is a terminal).
    command, targets : list of str, optional
        The command line, and what the cases were made from (names, case
        files, so that ``bench run --resume`` can make them again), for the manifest.
    log : callable, optional
        Receives one line per case before the work starts.
    jobs : int, optional
        Worker processes for the case × distributor pairs (None: one per
        core; 1, the default: this process). Workers are forked, so what is
        registered at run time is there too; the tables come out as with one
        process. A worker that dies costs only its pair (see :mod:`benchmarks.run.pool`).
    variants : bool
        Measure the paper's claims again on 16 nearby variants too (:mod:`benchmarks.analysis.variants`).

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
    asked, names, case_only = _run_names(cases, distributor_names)
    expected = {"kind": "run", "cases": [case.name for case in cases], "distributors": asked}
    paths, manifest = open_run(output_root, run_id, resume=resume, expected=expected, command=command, targets=targets)
    work = plan(cases, names, case_only)
    for case in cases if log is not None else ():
        log(f"{case.name}: {case.count} points × {len(case.loads)} load(s) — {case.description}")
    workers = worker_count(jobs, len(work.pairs))
    scope = kernel_scope(cases)
    prepared_cases = [_warn_if_unsolvable(prepared) for prepared in prepare_cases(cases, workers, scope)]
    manifest["inputs"] = _changed_inputs(manifest, prepared_cases, names, resume)
    manifest["jobs"] = workers
    write_json(manifest, paths.manifest)
    results = _run_with_progress(paths, cases, prepared_cases, work, resume, workers, progress, names, scope)
    rows, crossing = _tables(cases, names, results)
    schema = summary_schema()
    summary = ordered_summary(work.skipped_rows + rows, [case.name for case in cases], names, schema)
    write_csv(summary, paths.summary)
    write_json(schema.to_list(), paths.summary_columns)
    write_csv(pd.DataFrame(crossing, columns=CROSSING_COLUMNS), paths.crossings)
    claims = _write_claims(paths, variants, log, worker_count(jobs))
    close_run(paths, manifest)
    return RunSummary(folder=paths.folder, summary=summary, claims=claims, manifest=manifest)


def _run_with_progress(
    paths: RunPaths,
    cases: Sequence[Case],
    prepared_cases: list[PreparedCase],
    work: Plan,
    resume: bool,
    workers: int,
    progress: bool | None,
    names: list[str],
    scope: Scope,
) -> dict[Pair, PairResult]:
    """The pairs on the pool, with a progress bar; the case files and ``distributors.json`` written meanwhile."""
    bar = tqdm(
        total=sum(len(cases[case_index].loads) for case_index, _ in work.pairs),
        unit="task",
        disable=not (sys.stderr.isatty() if progress is None else progress),
        dynamic_ncols=True,
    )

    def meanwhile() -> None:
        write_case_files(paths, prepared_cases, work.skipped)
        write_json(distributor_records(names), paths.distributors)

    def finished(pair: Pair) -> None:
        bar.set_description(f"{cases[pair[0]].name} · {pair[1]}", refresh=False)
        bar.update(len(cases[pair[0]].loads))

    try:
        return run_pairs(
            paths,
            prepared_cases,
            work.pairs,
            work=run_pair,
            dead=dead_worker_pair,
            resume=resume,
            workers=workers,
            meanwhile=meanwhile,
            finished=finished,
            scope=scope,
        )
    finally:
        bar.close()

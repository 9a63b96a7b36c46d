"""The rows of ``summary.csv``: one per case × distributor × load, each column computed by a registered metric.

A summary metric is a function of one distributor's result on one load of a
case (a :class:`LoadResult`) that returns values for the columns it
declares (:class:`run_format.Column` records). The built-in metrics give the
columns of :data:`run_format.columns.SUMMARY`, in that order; a metric
registered with :func:`register_metric` adds its columns after them, in
``summary.csv`` and in the report's tables::

    from run_format import Column
    from benchmarks.analysis.summary import register_metric

    register_metric("median peak", lambda result: {"median_peak": float(np.nanmedian(result.peak))},
                    [Column("median_peak", "float", "median over points of ‖τ‖∞", "median |τ|", "max", "lower")])

The gaps to the run's lower bounds (``gap_*``) need every distributor's
result on the same load, so they are filled in once all pairs are done
(:func:`fill_gaps`), from the per-point norms.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.analysis import metrics
from benchmarks.analysis.continuity import continuity_columns, features
from benchmarks.analysis.transitions import transition_metrics
from benchmarks.run.point_files import LoadOutcome
from benchmarks.run.prepare import PreparedCase
from benchmarks.suite.cases import Case
from distributors import Distribution, Status
from distributors.checks.verification import relative_limit_violations
from distributors.core.problem import Array
from distributors.geometry.cones import CONE_RTOL, cone_scale, force_parts, friction_margins
from run_format import Column, Schema
from run_format.columns import SUMMARY, TRANSITION_COLUMNS

IDENTITY = ("case", "distributor", "load", "load_label", "layout", "points", "run_status", "message")
"""The columns that say what ran; every row has them, skipped rows only them."""

GAP_COLUMNS = ("gap_peak_worst", "gap_peak_median", "gap_norm_worst")
"""The columns filled in by :func:`fill_gaps` once every pair of a case is done."""


@dataclass(frozen=True)
class LoadResult:
    """One distributor's result on one load of a case, as a metric sees it."""

    prepared: PreparedCase
    distributor: str
    load_index: int
    outcome: LoadOutcome

    @property
    def distribution(self) -> Distribution:
        """The distribution (FAILED rows where the distributor raised)."""
        assert self.outcome.distribution is not None
        return self.outcome.distribution

    @cached_property
    def torques(self) -> Array:
        """τ (N, r) of the OK instances, NaN rows elsewhere."""
        return np.where(self.distribution.ok[:, None], self.distribution.torques, np.nan)

    @property
    def answered_torques(self) -> Array:
        """τ (N, r) of the instances that carry one (OK, and UNBALANCED: the shape of a formula kept for comparison),
        NaN rows elsewhere: what the smoothness and continuity columns describe."""
        return np.where(self.distribution.answered[:, None], self.distribution.torques, np.nan)

    @cached_property
    def norms(self) -> tuple[Array, Array]:
        """Per point, ‖τ‖∞ and ‖τ‖₂ of the OK instances (NaN elsewhere)."""
        return metrics.point_norms(self.torques)

    @property
    def peak(self) -> Array:
        """Per point ‖τ‖∞ (NaN where not OK)."""
        return self.norms[0]

    @property
    def on_path(self) -> bool:
        """Whether the case is an ordered path with a parameter s."""
        case = self.prepared.case
        return case.layout == "path" and case.parameter is not None


MetricFunction = Callable[[LoadResult], Mapping[str, Any]]


@dataclass(frozen=True)
class SummaryMetric:
    """A registered metric: its name, the columns it fills, and the function that computes them."""

    name: str
    compute: MetricFunction
    columns: tuple[Column, ...]


_METRICS: dict[str, SummaryMetric] = {}
_BUILT_IN: set[str] = set()


def register_metric(name: str, compute: MetricFunction, columns: Sequence[Column], *, replace: bool = False) -> None:
    """Add a summary metric: ``compute(result)`` returns a value for each of ``columns`` (by name).

    Raises
    ------
    ValueError
        The name is taken (unless ``replace``), or a column name is already
        another metric's or a built-in column's.
    """
    if not name or not isinstance(name, str):
        raise ValueError(f"a metric name must be a non-empty string; got {name!r}")
    if name in _METRICS and not replace:
        raise ValueError(f"a metric named {name!r} is already registered; pass replace=True to overwrite it")
    if not callable(compute):
        raise TypeError(f"compute of metric {name!r} must be callable; got {compute!r}")
    columns = tuple(columns)
    if not columns or not all(isinstance(column, Column) for column in columns):
        raise ValueError(f"metric {name!r} must declare its columns as run_format.Column records")
    taken = {column.name for key, metric in _METRICS.items() if key != name for column in metric.columns} | set(IDENTITY)
    clash = sorted(column.name for column in columns if column.name in taken or column.name in GAP_COLUMNS)
    if clash:
        raise ValueError(f"metric {name!r} declares columns that already exist: {clash}")
    _METRICS[name] = SummaryMetric(name, compute, columns)


def unregister_metric(name: str) -> None:
    """Remove a metric added with :func:`register_metric` (built-in metrics stay)."""
    if name in _BUILT_IN:
        raise ValueError(f"{name!r} is a built-in metric")
    if name not in _METRICS:
        raise KeyError(f"no metric named {name!r}; registered: {', '.join(_METRICS)}")
    del _METRICS[name]


def metric_names() -> list[str]:
    """The registered metrics, built-in ones first."""
    return list(_METRICS)


def summary_schema() -> Schema:
    """The columns of ``summary.csv`` with the metrics registered now: the built-in ones, then the added ones."""
    extra = [column for name, metric in _METRICS.items() if name not in _BUILT_IN for column in metric.columns]
    return SUMMARY.extended(extra)


def identity(case: Case, name: str, load_index: int, run_status: str, message: str) -> dict[str, Any]:
    """The columns that say what ran."""
    return {
        "case": case.name,
        "distributor": name,
        "load": load_index,
        "load_label": case.load_labels[load_index],
        "layout": case.layout,
        "points": case.count,
        "run_status": run_status,
        "message": message,
    }


def summary_row(result: LoadResult) -> dict[str, Any]:
    """One summary row: the identity columns, then every registered metric (the gaps are left to :func:`fill_gaps`).

    A metric that raises leaves its columns empty and says so in ``message``;
    the row, and the run, go on.
    """
    outcome = result.outcome
    run_status = "failed" if outcome.message else "ran"
    row = identity(result.prepared.case, result.distributor, result.load_index, run_status, outcome.message)
    for metric in _METRICS.values():
        try:
            values = dict(metric.compute(result))
        except Exception as error:  # noqa: BLE001 - a metric's failure is data, not the end of the run
            values = {}
            note = f"metric {metric.name!r} failed: {type(error).__name__}: {error}"
            row["message"] = f"{row['message']}; {note}" if row["message"] else note
        for column in metric.columns:
            row[column.name] = values.get(column.name, np.nan)
    return row


def skipped_rows(case: Case, name: str, reason: str) -> list[dict[str, Any]]:
    """The rows of a distributor that does not apply to a case: what ran, and why not."""
    return [identity(case, name, load_index, "skipped", reason) for load_index in range(len(case.loads))]


References = Mapping[str, tuple[Array, Array]]
"""Per lower-bound kind ('peak', 'norm2'), the per-point (‖τ‖∞, ‖τ‖₂) of the distributor that is that bound."""


def gap_metrics(peak: Array, norm2: Array, references: References) -> dict[str, float]:
    """Per-point ratios to the run's lower bounds: worst and median ‖τ‖∞ over the peak bound's, worst ‖τ‖₂ over the norm's."""
    peak_reference, norm_reference = references.get("peak"), references.get("norm2")
    worst, median = metrics.ratio_summary(peak, peak_reference[0]) if peak_reference is not None else (np.nan, np.nan)
    norm_worst = metrics.ratio_summary(norm2, norm_reference[1])[0] if norm_reference is not None else np.nan
    return {"gap_peak_worst": worst, "gap_peak_median": median, "gap_norm_worst": norm_worst}


def fill_gaps(rows: list[dict[str, Any]], norms: list[tuple[Array, Array]], references: list[References]) -> None:
    """Set the gap columns of one pair's rows (one per load) from its norms and each load's references."""
    for row, (peak, norm2), load_references in zip(rows, norms, references):
        row.update(gap_metrics(peak, norm2, load_references))


def ordered_summary(rows: list[dict[str, Any]], case_names: list[str], names: list[str], schema: Schema) -> pd.DataFrame:
    """The rows in run order (case, then distributor as given, then load), in the columns of ``schema``."""
    frame = pd.DataFrame(rows, columns=schema.names)
    if frame.empty:
        return frame
    case_order = {case: index for index, case in enumerate(case_names)}
    name_order = {name: index for index, name in enumerate(names)}
    keyed = frame.assign(_case=frame["case"].map(case_order), _name=frame["distributor"].map(name_order))
    return keyed.sort_values(["_case", "_name", "load"], kind="stable").drop(columns=["_case", "_name"]).reset_index(drop=True)


def _count_timeouts(messages: np.ndarray) -> int:
    """How many messages start with 'timeout' (only the distinct messages are looked at)."""
    filled = messages[messages != ""]
    if not filled.size:
        return 0
    distinct, counts = np.unique(filled.astype(str), return_counts=True)
    return int(counts[np.char.startswith(distinct, "timeout")].sum())


def _statuses(result: LoadResult) -> dict[str, Any]:
    distribution = result.distribution
    row: dict[str, Any] = dict(distribution.status_counts())
    row["timeouts"] = _count_timeouts(distribution.messages)
    claimed = None if distribution.solver is None else distribution.solver.claimed_solved
    if claimed is None:
        row["claimed_solved"], row["correct_when_claimed"] = np.nan, np.nan
    else:
        claimed = np.asarray(claimed, dtype=bool)
        row["claimed_solved"] = int(claimed.sum())
        row["correct_when_claimed"] = float((claimed & distribution.ok).sum() / claimed.sum()) if claimed.any() else np.nan
    return row


LIMIT_RTOL = 1e-8
"""A point is within a limit when τ exceeds it by at most 1e-8·max(|limit|, ‖τ‖∞) (the library's rule,
:func:`distributors.checks.verification.bound_scales`): the loosest ``limit_atol`` any built-in method declares, so that
no method's honest answer counts as a violation."""


def _correctness(result: LoadResult) -> dict[str, Any]:
    distribution, case = result.distribution, result.prepared.case
    ok = distribution.ok
    residual, relative, violation = distribution.residual[ok], distribution.relative_residual[ok], distribution.limit_violation[ok]
    lower = None if case.lower is None else np.broadcast_to(case.lower, distribution.torques[ok].shape)
    upper = None if case.upper is None else np.broadcast_to(case.upper, distribution.torques[ok].shape)
    outside = int(np.count_nonzero(relative_limit_violations(distribution.torques[ok], lower, upper) > LIMIT_RTOL))
    slipping, worst_cone, margin = 0, np.nan, np.nan
    all_cones = result.prepared.cones_for(result.load_index)
    if distribution.cone_violation is not None and all_cones is not None:
        cones = all_cones.subset(np.flatnonzero(ok))
        scale = np.maximum(cone_scale(cones, distribution.torques[ok]), 1e-300)
        slipping = int(np.count_nonzero(~(distribution.cone_violation[ok] <= CONE_RTOL * scale)))
        worst_cone = float(np.nanmax(distribution.cone_violation[ok])) if ok.any() else np.nan
        margin = float(friction_margins(cones, distribution.torques[ok]).min()) if ok.any() else np.nan
    return {
        "max_residual": float(residual.max()) if residual.size else np.nan,
        "max_relative_residual": float(relative.max()) if relative.size else np.nan,
        "limit_violations": outside,
        "limit_violation_fraction": outside / residual.size if residual.size else np.nan,
        "max_limit_violation": float(violation.max()) if violation.size else np.nan,
        "cone_violations": slipping,
        "max_cone_violation": worst_cone,
        "min_friction_margin": margin,
        "within_limits_all": outside == 0 and slipping == 0,
    }


def _smoothness(result: LoadResult) -> dict[str, Any]:
    smooth = {"total_variation": np.nan, "max_jump": np.nan, "max_jump_s": np.nan, "roughness": np.nan, "discontinuities": np.nan}
    if result.on_path:
        smooth.update(metrics.smoothness(result.answered_torques, result.prepared.case.parameter))
    return smooth


def _continuity(result: LoadResult) -> dict[str, Any]:
    if not result.on_path:
        return {"jumps": np.nan, "jumps_at": "", "kinks": np.nan, "kinks_at": ""}
    return continuity_columns(features(result.prepared, result.distributor, result.load_index, result.answered_torques))


def _bands(result: LoadResult) -> dict[str, Any]:
    prepared = result.prepared
    if result.on_path and prepared.crossings:
        bands, away = metrics.band_peaks(result.peak, prepared.case.parameter, prepared.crossing_s)
        return {"band_peak": metrics.nanmax_or_nan(bands), "away_peak": away}
    return {"band_peak": np.nan, "away_peak": np.nan}


def _growth(result: LoadResult) -> dict[str, Any]:
    analysis = result.prepared.analysis
    return {
        "static_growth_slope": metrics.growth_slope(result.peak, analysis.nearest_static),
        "kinematic_growth_slope": metrics.growth_slope(result.peak, analysis.nearest_kinematic),
    }


def _transitions(result: LoadResult) -> dict[str, Any]:
    """The transition metrics (:mod:`benchmarks.analysis.transitions`) of a path whose contacts follow a schedule."""
    case = result.prepared.case
    if case.schedule is None or not result.on_path:
        return dict.fromkeys(TRANSITION_COLUMNS, np.nan)
    distribution = result.distribution
    torques = result.answered_torques
    cones = result.prepared.cones_for(result.load_index)
    answered = np.isfinite(torques).all(axis=1)[:, None]
    normal = None if cones is None else np.where(answered, force_parts(cones, np.nan_to_num(torques))[0], np.nan)
    return transition_metrics(
        torques, normal, case.parameter, case.schedule.in_transition(case.parameter), [at for _, at, _ in case.schedule.switches()],
        distribution.ok, distribution.relative_residual, distribution.limit_violation, distribution.cone_violation,
        case.schedule.window,
    )  # fmt: skip


def _not_yet(result: LoadResult) -> dict[str, Any]:
    return {}  # filled in by fill_gaps once every pair is done


def _cost(result: LoadResult) -> dict[str, Any]:
    seconds = result.outcome.seconds
    count = max(result.prepared.case.count, 1)
    outcome = result.outcome
    return {
        "seconds": seconds,
        "us_per_instance": 1e6 * seconds / count,
        "setup_seconds": outcome.setup_seconds,
        "prepared_us": outcome.prepared_us,
    }


def _register_builtins() -> None:
    groups: list[tuple[str, MetricFunction, tuple[str, ...]]] = [
        ("statuses", _statuses, (*[status.name for status in Status], "timeouts", "claimed_solved", "correct_when_claimed")),
        ("magnitude", lambda result: metrics.magnitude(result.torques), ("peak_torque", "rms_torque", "mean_norm2", "max_norm2")),
        (
            "correctness",
            _correctness,
            (
                "max_residual",
                "max_relative_residual",
                "limit_violations",
                "limit_violation_fraction",
                "max_limit_violation",
                "cone_violations",
                "max_cone_violation",
                "min_friction_margin",
                "within_limits_all",
            ),
        ),
        ("smoothness", _smoothness, ("total_variation", "max_jump", "max_jump_s", "roughness", "discontinuities")),
        ("continuity", _continuity, ("jumps", "jumps_at", "kinks", "kinks_at")),
        ("crossing bands", _bands, ("band_peak", "away_peak")),
        ("growth near singularities", _growth, ("static_growth_slope", "kinematic_growth_slope")),
        ("transitions", _transitions, TRANSITION_COLUMNS),
        ("gaps to the lower bounds", _not_yet, GAP_COLUMNS),
        ("cost", _cost, ("seconds", "us_per_instance", "setup_seconds", "prepared_us")),
    ]
    for name, compute, column_names in groups:
        _METRICS[name] = SummaryMetric(name, compute, tuple(SUMMARY[column] for column in column_names))
        _BUILT_IN.add(name)
    produced = list(IDENTITY) + [column.name for metric in _METRICS.values() for column in metric.columns]
    if produced != SUMMARY.names:
        raise RuntimeError(f"the built-in metrics give {produced}, not the columns of run_format.columns.SUMMARY")


_register_builtins()

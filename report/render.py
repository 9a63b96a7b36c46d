"""Render ``report.html`` from the files of a run folder (and nothing else).

The page is self-contained: styles, the table-sorting script and the
figures (PNG data URIs) are inline, so it opens without network. Every
string from the run (case names, descriptions, messages, values from user
case files) goes through jinja2's autoescaping.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import tempfile
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2
import numpy as np
import pandas as pd

from report import figures

LOWER_IS_BETTER = {
    "FAILED",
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
    "roughness",
    "discontinuities",
    "band_peak",
    "away_peak",
    "gap_peak_worst",
    "gap_peak_median",
    "gap_norm_worst",
    "us_per_instance",
}
HIGHER_IS_BETTER = {"OK"}

BALANCED = 1e-6
"""Rows whose largest relative residual exceeds this do not balance the load and are never marked best."""

AGGREGATE = {
    "OK": "sum",
    "SINGULAR": "sum",
    "INFEASIBLE": "sum",
    "INVALID": "sum",
    "FAILED": "sum",
    "timeouts": "sum",
    "peak_torque": "max",
    "rms_torque": "mean",
    "mean_norm2": "mean",
    "max_norm2": "max",
    "max_residual": "max",
    "max_relative_residual": "max",
    "limit_violations": "sum",
    "max_limit_violation": "max",
    "total_variation": "sum",
    "max_jump": "max",
    "roughness": "max",
    "discontinuities": "sum",
    "band_peak": "max",
    "away_peak": "max",
    "static_growth_slope": "mean",
    "kinematic_growth_slope": "mean",
    "gap_peak_worst": "max",
    "gap_peak_median": "mean",
    "gap_norm_worst": "max",
    "us_per_instance": "mean",
}
"""How a case's rows combine over its loads (and the column order of the report tables)."""

HEADINGS = {
    "distributor": "distributor",
    "run_status": "run",
    "OK": "OK",
    "SINGULAR": "singular",
    "INFEASIBLE": "infeasible",
    "INVALID": "invalid",
    "FAILED": "failed",
    "timeouts": "timeouts",
    "peak_torque": "peak |τ|",
    "rms_torque": "RMS τ",
    "mean_norm2": "mean ‖τ‖₂",
    "max_norm2": "max ‖τ‖₂",
    "max_residual": "max residual",
    "max_relative_residual": "max rel. residual",
    "limit_violations": "limit violations",
    "max_limit_violation": "max violation",
    "total_variation": "total variation",
    "max_jump": "max jump",
    "roughness": "roughness",
    "discontinuities": "jumps",
    "band_peak": "peak near crossings",
    "away_peak": "peak away",
    "static_growth_slope": "slope (static)",
    "kinematic_growth_slope": "slope (kinematic)",
    "gap_peak_worst": "peak / min-max (worst)",
    "gap_peak_median": "peak / min-max (median)",
    "gap_norm_worst": "‖τ‖₂ / min-norm (worst)",
    "us_per_instance": "µs / instance",
}

PATH_FIGURE_NAMES = ("mu", "mu2", "r", "min-norm", "qp", "min-max", "switch-mu", "switch-r", "master-slave")
"""Distributors drawn in the torque figures of the paper paths, when present (others: in the tables)."""


def format_value(value: Any) -> str:
    """A number in 4 significant digits (integers as they are), '–' for a missing value."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, bool | np.bool_):
        return str(value)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        if float(value).is_integer() and abs(value) < 1e15:
            return str(int(value))
        return f"{value:.4g}"
    return str(value)


@dataclass
class Cell:
    """A table cell: its text, the key it sorts by, and whether it is the best in its column."""

    text: str
    sort: str
    best: bool = False


@dataclass
class Table:
    """Headings and rows of cells, for the template."""

    headings: list[str]
    rows: list[list[Cell]]
    caption: str = ""


@dataclass
class Section:
    """One case of the report: its table, figures, notes and crossings."""

    name: str
    description: str
    mechanism: str
    figure: str
    table: Table
    images: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    crossings: Table | None = None
    curves: list[tuple[str, str, str]] = field(default_factory=list)


def _sort_key(value: Any) -> str:
    if isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool):
        return "" if math.isnan(float(value)) else repr(float(value))
    return str(value)


def case_table(rows: pd.DataFrame) -> Table:
    """One row per distributor (combined over loads), best value per column marked among rows that balance the load.

    A column is marked only where the eligible rows differ.
    """
    columns = [column for column in AGGREGATE if column in rows and rows[column].notna().any()]
    grouped = rows.groupby("distributor", sort=False)
    combined = grouped.agg({column: AGGREGATE[column] for column in columns}).reset_index()
    combined.insert(1, "run_status", grouped["run_status"].agg(lambda values: "/".join(sorted(set(values)))).to_numpy())
    eligible = combined["run_status"].str.contains("ran").to_numpy().copy()
    if "max_relative_residual" in combined:
        eligible &= ~(combined["max_relative_residual"].to_numpy(dtype=float) > BALANCED)
    best: dict[str, float] = {}
    for column in columns:
        values = combined[column].to_numpy(dtype=float)[eligible]
        values = values[np.isfinite(values)]
        # a column where every eligible row ties says nothing: nothing is marked
        if values.size > 1 and values.min() != values.max() and (column in LOWER_IS_BETTER or column in HIGHER_IS_BETTER):
            best[column] = values.min() if column in LOWER_IS_BETTER else values.max()
    shown = ["distributor", "run_status", *columns]
    table_rows = []
    for position, record in enumerate(combined.to_dict("records")):
        cells = []
        for column in shown:
            value = record[column]
            is_best = bool(
                column in best
                and eligible[position]
                and isinstance(value, float | int | np.floating | np.integer)
                and np.isfinite(value)
                and np.isclose(value, best[column], rtol=1e-9, atol=0)
            )
            cells.append(Cell(format_value(value), _sort_key(value), is_best))
        table_rows.append(cells)
    return Table([HEADINGS.get(column, column) for column in shown], table_rows)


def frame_table(frame: pd.DataFrame, columns: list[str], headings: list[str] | None = None) -> Table:
    """A plain sortable table of ``columns`` of ``frame``."""
    rows = [
        [Cell(format_value(record[column]), _sort_key(record[column])) for column in columns] for record in frame.to_dict("records")
    ]
    return Table(headings or columns, rows)


def reliability_table(summary: pd.DataFrame) -> Table | None:
    """Per solver-backed distributor over the whole run: success rate and "correct when it said solved".

    Success: OK, or INFEASIBLE (a proven verdict), over the instances that
    reached the solver (not INVALID or SINGULAR). "Said solved" counts the
    instances the backend returned as solved; "correct when it said solved"
    is the share of those that passed the re-check (equilibrium, limits, KKT).
    """
    if "claimed_solved" not in summary:
        return None
    rows = summary[(summary["run_status"] == "ran") & summary["claimed_solved"].notna()]
    if rows.empty:
        return None
    records = []
    for name, group in rows.groupby("distributor", sort=False):
        reached = int((group["points"] - group["INVALID"] - group["SINGULAR"]).sum())
        said = int(group["claimed_solved"].sum())
        correct = float((group["claimed_solved"] * group["correct_when_claimed"].fillna(0)).sum())
        records.append(
            {
                "distributor": name,
                "reached": reached,
                "OK": int(group["OK"].sum()),
                "INFEASIBLE": int(group["INFEASIBLE"].sum()),
                "FAILED": int(group["FAILED"].sum()),
                "timeouts": int(group["timeouts"].sum()),
                "success": (group["OK"].sum() + group["INFEASIBLE"].sum()) / reached if reached else np.nan,
                "said_solved": said,
                "correct_when_said": correct / said if said else np.nan,
            }
        )
    frame = pd.DataFrame(records)
    return frame_table(
        frame,
        list(frame.columns),
        [
            "distributor",
            "instances reaching the solver",
            "OK",
            "infeasible",
            "failed",
            "timeouts",
            "success rate",
            "said solved",
            "correct when it said solved",
        ],
    )


FIGURE_COLUMNS = ("load", "s", "status")
"""The per-point columns the figures use (with the tau_ columns): only these are parsed."""


@dataclass
class FigurePoints:
    """What the figures need of one case × distributor: the first load's rows, and the OK peaks of every load."""

    first_load: pd.DataFrame
    peaks: np.ndarray  # (loads, points); NaN where the instance is not OK


def read_figure_points(folder: Path, case: str, distributor: str, loads: int, torques: bool = True) -> FigurePoints | None:
    """The per-point file of one case × distributor, reduced to :class:`FigurePoints` (None if there is none).

    ``torques=False`` leaves out the τ columns (the grid figures draw peaks only).
    """
    path = folder / "points" / case / f"{distributor}.csv.gz"
    if not path.exists():
        return None
    frame = pd.read_csv(path, usecols=lambda column: column in FIGURE_COLUMNS or column.startswith("tau_"))
    tau = [column for column in frame.columns if column.startswith("tau_")]
    with np.errstate(invalid="ignore"):
        peak = np.abs(frame[tau].to_numpy(dtype=float)).max(axis=1)  # τ is empty (NaN) unless OK
    peak[frame["status"].to_numpy() != "OK"] = np.nan
    frame["peak"] = peak
    load = frame["load"].to_numpy()
    peaks = np.stack([peak[load == index] for index in range(loads)])
    first = frame[load == 0].reset_index(drop=True)
    return FigurePoints(first if torques else first.drop(columns=tau), peaks)


def read_analysis(folder: Path, case: str) -> pd.DataFrame:
    """``analysis/<case>.csv.gz``."""
    return pd.read_csv(folder / "analysis" / f"{case}.csv.gz")


FigureJob = tuple[Callable[..., str], tuple[Any, ...]]
"""A figure to draw: a function of :mod:`report.figures` and its arguments (it returns a data URI)."""


def _path_figures(meta: dict[str, Any], analysis: pd.DataFrame, points: dict[str, FigurePoints], section: Section) -> list:
    frames = {name: data.first_load for name, data in points.items()}
    jobs: list[tuple[str, FigureJob]] = [
        ("The path, and the mechanism drawn at five points along it", (figures.path_on_workspace, (meta, analysis)))
    ]
    if len(meta["primary_sets"]) <= 10:
        jobs.append(("Basic solutions u_S along the path", (figures.basic_solutions_along_path, (meta, analysis))))
        jobs.append(("Indices r_S and μ_S of every primary set along the path", (figures.indices_along_path, (meta, analysis))))
    else:
        section.notes.append(
            f"{len(meta['primary_sets'])} primary sets: their per-set curves are in analysis/{meta['name']}.csv.gz, not drawn."
        )
    drawn = {name: frames[name] for name in PATH_FIGURE_NAMES if name in frames} or frames
    if drawn:
        jobs.append(
            (f"Torques along s for {', '.join(drawn)} (load {meta['load_labels'][0]})", (figures.torques_along_path, (meta, drawn)))
        )
        jobs.append(
            (
                "Torque against distance to singularity",
                (figures.torque_versus_distance, (frames, f"{meta['name']}: peak |τ| against distance")),
            )
        )
    return jobs


def _grid_figures(meta: dict[str, Any], analysis: pd.DataFrame, points: dict[str, FigurePoints], section: Section) -> list:
    jobs: list[tuple[str, FigureJob]] = []
    first_load = {name: data.peaks[0] for name, data in points.items()}
    if first_load:
        title = f"{meta['name']}: peak |τ|, {meta['load_labels'][0]}"
        jobs.append(
            (
                f"Peak |τ| over the grid, load {meta['load_labels'][0]}",
                (figures.workspace_heatmaps, (meta, analysis, first_load, title)),
            )
        )
    if len(meta["loads"]) > 1 and points:
        worst = {}
        for name, data in points.items():
            with np.errstate(invalid="ignore"):
                worst[name] = np.where(
                    np.isnan(data.peaks).all(axis=0), np.nan, np.nanmax(np.where(np.isnan(data.peaks), -np.inf, data.peaks), axis=0)
                )
        title = f"{meta['name']}: worst peak |τ| over {len(meta['loads'])} loads"
        jobs.append(
            (f"Worst peak |τ| over the {len(meta['loads'])} loads", (figures.workspace_heatmaps, (meta, analysis, worst, title)))
        )
    if points:
        frames = {name: data.first_load for name, data in points.items()}
        title = f"{meta['name']}: peak |τ| against distance, {meta['load_labels'][0]}"
        jobs.append(("Torque against distance to singularity", (figures.torque_versus_distance, (frames, title))))
    section.curves = figures.singular_curves_legend(meta)
    section.notes.append(
        "Blank cells are points where the distributor has no answer: unreachable, at a kinematic singularity, or not OK."
    )
    return jobs


def _draw(function: Callable[..., str], arguments: tuple[Any, ...]) -> str:
    return function(*arguments)


class _InProcess:
    """The part of an executor's interface that the report uses, run at once in this process."""

    def submit(self, function: Callable[..., Any], *arguments: Any) -> Future:
        future: Future = Future()
        future.set_result(function(*arguments))
        return future

    def __enter__(self) -> _InProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


def _executor(jobs: int | None) -> Any:
    if jobs is None:
        jobs = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a positive number of processes or None; got {jobs!r}")
    if jobs == 1 or "fork" not in multiprocessing.get_all_start_methods():
        return _InProcess()
    figures.warm_up()  # fonts and the PNG writer set up once here, not once per forked worker
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"))


PERF_TEXT = ("group", "method", "shape", "baseline", "target", "meets", "note")


def speed_table(perf: pd.DataFrame) -> Table:
    """The rows of ``perf.csv``: ns per instance (median, quartiles), instances per second, baseline, ratio, target."""
    columns = [
        "group",
        "method",
        "shape",
        "instances",
        "ns_median",
        "ns_q1",
        "ns_q3",
        "per_second",
        "baseline",
        "ratio",
        "target",
        "meets",
        "times_faster_than_cvxpy",
        "note",
    ]
    headings = [
        "group",
        "method",
        "(r, d)",
        "instances",
        "ns / instance (median)",
        "q1",
        "q3",
        "instances / s",
        "baseline",
        "ratio",
        "target",
        "meets",
        "× faster than a fresh cvxpy problem",
        "note",
    ]
    kept = [(column, heading) for column, heading in zip(columns, headings) if column in perf]  # older perf.csv files
    columns, headings = [column for column, _ in kept], [heading for _, heading in kept]
    return frame_table(perf, columns, headings)


STUDY_METRICS = [
    ("peak_torque", "peak |τ|"),
    ("worst_singularity_margin", "worst singularity margin"),
    ("infeasible_fraction", "infeasible fraction"),
    ("gap_peak_worst", "peak / min-max (worst)"),
]


def study_section(folder: Path, manifest: dict[str, Any]) -> dict[str, Any] | None:
    """The table and the plots over the axes of a ``bench sweep`` run (None for other runs)."""
    path = folder / "study.csv"
    if not path.exists():
        return None
    axes = list(manifest.get("axes", {}))
    study = read_table(path, ("combination", "distributor", *axes))
    columns = [
        "combination",
        "distributor",
        *axes,
        "points",
        "OK",
        "INFEASIBLE",
        "FAILED",
        "peak_torque",
        "worst_singularity_margin",
        "infeasible_fraction",
        "gap_peak_worst",
        "gap_peak_median",
    ]
    metrics = [(column, title) for column, title in STUDY_METRICS if study[column].notna().any()]
    return {
        "name": manifest.get("study", ""),
        "table": frame_table(study, [c for c in columns if c in study]),
        "figure": figures.study_axes(study, axes, metrics) if axes and metrics else None,
    }


def read_table(path: Path, text_columns: tuple[str, ...]) -> pd.DataFrame:
    """A CSV of the run, with its text columns as strings ('' where the field is empty, never NaN)."""
    frame = pd.read_csv(path, dtype={column: object for column in text_columns})
    for column in text_columns:
        if column in frame:
            frame[column] = frame[column].astype(object).where(frame[column].notna(), "")
    return frame


def render_run(folder: str | os.PathLike[str], *, jobs: int | None = None) -> Path:
    """Write ``folder/report.html`` from the run's files and return its path.

    ``jobs`` worker processes (default: one per available core; 1: this
    process only) read the per-point files and draw the figures; the page is
    the same whatever their number.
    """
    folder = Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    if (folder / "summary.csv").exists():
        summary = read_table(folder / "summary.csv", ("message", "load_label"))
    else:  # a run of `bench perf` has no cases
        summary = pd.DataFrame(columns=["case", "distributor", "load_label", "run_status", "message", "FAILED", "points"])
    perf = read_table(folder / "perf.csv", PERF_TEXT) if (folder / "perf.csv").exists() else None
    study = study_section(folder, manifest)
    text = ("claim_id", "claim", "source", "case", "measure", "criterion", "holds", "note")
    claims = read_table(folder / "claims.csv", text) if (folder / "claims.csv").exists() else pd.DataFrame()
    crossing_table = pd.read_csv(folder / "crossings.csv") if (folder / "crossings.csv").exists() else pd.DataFrame()
    cases = []
    for case in dict.fromkeys(summary["case"]):
        meta_path = folder / "cases" / f"{case}.json"
        if meta_path.exists():
            cases.append((case, json.loads(meta_path.read_text(encoding="utf-8")), summary[summary["case"] == case]))
    sections = []
    with _executor(jobs) as pool:
        # the largest files first, so that the workers finish together
        reads = sorted(
            (
                (case, name, len(meta["loads"]), meta["layout"] == "path")
                for case, meta, rows in cases
                for name in dict.fromkeys(rows.loc[rows["run_status"] == "ran", "distributor"])
            ),
            key=lambda item: -int(summary.loc[summary["case"] == item[0], "points"].iloc[0]) * item[2],
        )
        loading = {
            (case, name): pool.submit(read_figure_points, folder, case, name, loads, path) for case, name, loads, path in reads
        }
        analyses = {case: pool.submit(read_analysis, folder, case) for case, _, _ in cases}
        drawing = []
        for case, meta, rows in cases:
            section = Section(
                name=case,
                description=meta["description"],
                mechanism=meta["mechanism"],
                figure=meta.get("figure", ""),
                table=case_table(rows),
            )
            if len(meta["loads"]) > 1:
                section.notes.append(
                    f"{len(meta['loads'])} loads: counts are summed, peaks and worst cases are over all loads, "
                    "means are over loads."
                )
            names = dict.fromkeys(rows.loc[rows["run_status"] == "ran", "distributor"])
            points = {name: loading[case, name].result() for name in names}
            points = {name: data for name, data in points.items() if data is not None}
            analysis = analyses[case].result()
            for data in points.values():  # the distances are the case's, in its analysis file
                data.first_load["static_distance"] = analysis["nearest_static"].to_numpy()
                data.first_load["kinematic_distance"] = analysis["nearest_kinematic"].to_numpy()
            if meta["layout"] == "path":
                jobs_here = _path_figures(meta, analysis, points, section)
                here = (
                    crossing_table[(crossing_table["case"] == case) & (crossing_table["load"] == 0)]
                    if not crossing_table.empty
                    else crossing_table
                )
                if not here.empty:
                    section.crossings = frame_table(here, ["distributor", "crossing", "set", "kind", "s", "band_peak", "away_peak"])
            else:
                jobs_here = _grid_figures(meta, analysis, points, section)
            drawing.append((section, [(caption, pool.submit(_draw, *job)) for caption, job in jobs_here]))
        for section, images in drawing:
            section.images = [(caption, future.result()) for caption, future in images]
            sections.append(section)
    failures = summary[summary["run_status"] != "ran"]
    instance_failures = summary[(summary["run_status"] == "ran") & (summary.get("FAILED", 0) > 0)]
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("report", "templates"),
        autoescape=jinja2.select_autoescape(default=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    page = environment.get_template("report.html.j2").render(
        manifest=manifest,
        sections=sections,
        claims=claims.to_dict("records") if not claims.empty else [],
        format_value=format_value,
        failures=frame_table(failures, ["case", "distributor", "load_label", "run_status", "message"])
        if not failures.empty
        else None,
        instance_failures=frame_table(instance_failures, ["case", "distributor", "load_label", "FAILED", "points"])
        if not instance_failures.empty
        else None,
        balanced=BALANCED,
        reliability=reliability_table(summary),
        speed=speed_table(perf) if perf is not None else None,
        study=study,
        speed_figure=figures.speed_bars(perf) if perf is not None and not perf.empty else None,
    )
    target = folder / "report.html"
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=".report.", suffix=".tmp")
    with os.fdopen(handle, "w", encoding="utf-8") as stream:
        stream.write(page)
    os.chmod(temporary, 0o644)
    os.replace(temporary, target)
    return target

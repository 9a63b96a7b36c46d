"""Render ``report.html`` from the files of a run folder (and nothing else).

The page is self-contained: styles, the table-sorting script and the
figures (PNG data URIs) are inline, so it opens without network. Every
string from the run (case names, descriptions, messages, values from user
case files) goes through jinja2's autoescaping.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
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


FIGURE_COLUMNS = ("load", "s", "status", "peak", "static_distance", "kinematic_distance")
"""The per-point columns the figures use (with the tau_ columns): only these are parsed."""


def _read_points(folder: Path, case: str, distributor: str) -> pd.DataFrame | None:
    path = folder / "points" / case / f"{distributor}.csv.gz"
    if not path.exists():
        return None
    return pd.read_csv(path, usecols=lambda column: column in FIGURE_COLUMNS or column.startswith("tau_"))


def _path_section(folder: Path, meta: dict[str, Any], rows: pd.DataFrame, section: Section) -> None:
    analysis = pd.read_csv(folder / "analysis" / f"{meta['name']}.csv.gz")
    ran = [name for name in dict.fromkeys(rows.loc[rows["run_status"] == "ran", "distributor"])]
    frames = {}
    for name in ran:
        frame = _read_points(folder, meta["name"], name)
        if frame is not None:
            frames[name] = frame[frame["load"] == 0].reset_index(drop=True)
    section.images.append(("The path, and the mechanism drawn at five points along it", figures.path_on_workspace(meta, analysis)))
    if len(meta["primary_sets"]) <= 10:
        section.images.append(("Basic solutions u_S along the path", figures.basic_solutions_along_path(meta, analysis)))
        section.images.append(
            ("Indices r_S and μ_S of every primary set along the path", figures.indices_along_path(meta, analysis))
        )
    else:
        section.notes.append(
            f"{len(meta['primary_sets'])} primary sets: their per-set curves are in analysis/{meta['name']}.csv.gz, not drawn."
        )
    drawn = {name: frames[name] for name in PATH_FIGURE_NAMES if name in frames} or frames
    if drawn:
        section.images.append(
            (f"Torques along s for {', '.join(drawn)} (load {meta['load_labels'][0]})", figures.torques_along_path(meta, drawn))
        )
        section.images.append(
            (
                "Torque against distance to singularity",
                figures.torque_versus_distance(frames, f"{meta['name']}: peak |τ| against distance"),
            )
        )


def _grid_section(folder: Path, meta: dict[str, Any], rows: pd.DataFrame, section: Section) -> None:
    analysis = pd.read_csv(folder / "analysis" / f"{meta['name']}.csv.gz")
    ran = [name for name in dict.fromkeys(rows.loc[rows["run_status"] == "ran", "distributor"])]
    first_load: dict[str, np.ndarray] = {}
    worst: dict[str, np.ndarray] = {}
    frames: dict[str, pd.DataFrame] = {}
    for name in ran:
        frame = _read_points(folder, meta["name"], name)
        if frame is None:
            continue
        peak = frame["peak"].to_numpy(dtype=float, copy=True)
        peak[frame["status"].to_numpy() != "OK"] = np.nan
        loads = frame["load"].to_numpy()
        first_load[name] = peak[loads == 0]
        frames[name] = frame[loads == 0].reset_index(drop=True)
        if len(meta["loads"]) > 1:
            stacked = np.stack([peak[loads == load] for load in range(len(meta["loads"]))])
            with np.errstate(invalid="ignore"):
                worst[name] = np.where(
                    np.isnan(stacked).all(axis=0), np.nan, np.nanmax(np.where(np.isnan(stacked), -np.inf, stacked), axis=0)
                )
    if first_load:
        section.images.append(
            (
                f"Peak |τ| over the grid, load {meta['load_labels'][0]}",
                figures.workspace_heatmaps(meta, analysis, first_load, f"{meta['name']}: peak |τ|, {meta['load_labels'][0]}"),
            )
        )
    if worst:
        section.images.append(
            (
                f"Worst peak |τ| over the {len(meta['loads'])} loads",
                figures.workspace_heatmaps(
                    meta, analysis, worst, f"{meta['name']}: worst peak |τ| over {len(meta['loads'])} loads"
                ),
            )
        )
    if frames:
        section.images.append(
            (
                "Torque against distance to singularity",
                figures.torque_versus_distance(frames, f"{meta['name']}: peak |τ| against distance, {meta['load_labels'][0]}"),
            )
        )
    section.curves = figures.singular_curves_legend(meta)
    section.notes.append(
        "Blank cells are points where the distributor has no answer: unreachable, at a kinematic singularity, or not OK."
    )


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
        "note",
    ]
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


def render_run(folder: str | os.PathLike[str]) -> Path:
    """Write ``folder/report.html`` from the run's files and return its path."""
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
    sections = []
    for case in dict.fromkeys(summary["case"]):
        meta_path = folder / "cases" / f"{case}.json"
        if not meta_path.exists():
            continue
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        rows = summary[summary["case"] == case]
        section = Section(
            name=case,
            description=meta["description"],
            mechanism=meta["mechanism"],
            figure=meta.get("figure", ""),
            table=case_table(rows),
        )
        if len(meta["loads"]) > 1:
            section.notes.append(
                f"{len(meta['loads'])} loads: counts are summed, peaks and worst cases are over all loads, means are over loads."
            )
        if meta["layout"] == "path":
            _path_section(folder, meta, rows, section)
            here = (
                crossing_table[(crossing_table["case"] == case) & (crossing_table["load"] == 0)]
                if not crossing_table.empty
                else crossing_table
            )
            if not here.empty:
                section.crossings = frame_table(here, ["distributor", "crossing", "set", "kind", "s", "band_peak", "away_peak"])
        else:
            _grid_section(folder, meta, rows, section)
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

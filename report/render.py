"""Render ``report.html`` from the files of a run folder (and nothing else).

The page opens without network: styles and the table-sorting script are
inline, and the figures are PNG files in ``report_figures/`` beside it
(:func:`figures_beside`), so that the page itself stays small and opens
quickly (one page of data URIs was 16.8 MB). Every
string from the run (case names, descriptions, messages, values from user
case files) goes through jinja2's autoescaping. Paths, columns and headings
come from :mod:`run_format`, the leaf package the run was written with.
"""

from __future__ import annotations

import base64
import hashlib
import multiprocessing
import os
import re
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jinja2
import numpy as np
import pandas as pd

from report import figures, speed_figures
from report.answer_table import answer_table
from report.configuration_figures import singular_configurations_figure
from report.crossings import crossing_table
from report.heat_maps import workspace_heatmaps
from report.spatial_figures import contact_count, contact_forces_along_path, path_in_space, sketched_in_space
from report.tables import (
    BALANCED,
    PERF_TEXT,
    Section,
    Table,
    case_table,
    format_value,
    frame_table,
    is_true,
    reliability_table,
    speed_table,
)
from report.transitions import has_schedule, transition_series, transition_table, transitions_along_path
from report.workspace_figures import has_workspace, served_fractions, workspace_maps
from run_format import RunPaths, Schema, read_columns, read_table, worker_count
from run_format.columns import CROSSINGS, LATENCY_PATH, STUDY, SUMMARY
from run_format.files import read_json, write_text

__all__ = ["render_run"]

FIGURE_COLUMNS = ("load", "s", "status")
FIGURE_PREFIXES = ("tau_", "normal_force_", "friction_margin_")
CONE_SERIES = ("socp", "qp-cones", "min-max-cones")
"""Drawn in the contact-force figure beside the torque figure's distributors: the methods that keep to the cones."""
"""The per-point columns the figures use (with the tau_ columns): only these are parsed."""


@dataclass
class FigurePoints:
    """What the figures need of one case × distributor: the first load's rows, and the OK peaks of every load."""

    first_load: pd.DataFrame
    peaks: np.ndarray  # (loads, points); NaN where the instance is not OK


def check_content(path: Path, marker: Path) -> None:
    """A ValueError where a per-point file's bytes are not those its done-marker vouches for (an edited τ or status):
    the report draws only what the run wrote. A marker without a checksum (an older run) is taken as it is."""
    if not marker.exists():
        return
    record = read_json(marker)
    recorded = record.get("sha256") if isinstance(record, dict) else None
    if isinstance(recorded, str) and hashlib.sha256(path.read_bytes()).hexdigest() != recorded:
        raise ValueError(f"{path}: its content is not what the run wrote (its SHA-256 differs from {marker.name}'s)")


def read_figure_points(folder: Path, case: str, distributor: str, loads: int, torques: bool = True) -> FigurePoints | None:
    """The per-point file of one case × distributor, reduced to :class:`FigurePoints` (None if there is none).

    ``torques=False`` leaves out the τ columns (the grid figures draw peaks only).
    """
    paths = RunPaths(folder)
    path = paths.points(case, distributor)
    if not path.exists():
        return None
    check_content(path, paths.done_marker(case, distributor))
    frame = read_columns(
        path, lambda column: column in FIGURE_COLUMNS or column.startswith(FIGURE_PREFIXES), text=("status",), integer=("load",)
    )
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
    return pd.read_csv(RunPaths(folder).analysis(case))


TENSION_FAMILY = "tension distribution"
"""The capability family of the cable robots' methods (``distributors.json``)."""

MOST_TENSION_PANELS = 8

FigureJob = tuple[Callable[..., str], tuple[Any, ...]]
"""A figure to draw: a function of :mod:`report.figures` and its arguments (it returns a data URI)."""


def _path_figures(
    meta: dict[str, Any],
    analysis: pd.DataFrame,
    points: dict[str, FigurePoints],
    section: Section,
    drawn_names: list[str],
    thresholds: tuple[float, ...] = (),
) -> list:
    frames = {name: data.first_load for name, data in points.items()}
    letters, figure = meta.get("subfigures") or {}, meta.get("figure", "")

    def paper(key: str) -> str:
        return f" (the paper's {figure}({letters[key]}))" if key in letters else ""

    drawing = path_in_space if sketched_in_space(meta) else figures.path_on_workspace
    jobs: list[tuple[str, FigureJob]] = [
        ("The path, and the mechanism drawn at five points along it" + paper("path"), (drawing, (meta, analysis)))
    ]
    if len(meta["primary_sets"]) <= 10:
        jobs.append(
            (
                "Basic solutions u_S along the path" + paper("basic solutions"),
                (figures.basic_solutions_along_path, (meta, analysis)),
            )
        )
        indices = (figures.indices_along_path, (meta, analysis, thresholds))
        jobs.append(("Indices r_S and μ_S of every primary set along the path" + paper("indices"), indices))
        if meta.get("ellipsoids"):
            ellipses = (figures.force_ellipsoids_along_path, (meta, analysis))
            jobs.append(("Force ellipses of eq. (11) of every primary set along the path", ellipses))
    else:
        section.notes.append(
            f"{len(meta['primary_sets'])} primary sets: their per-set curves are in analysis/{meta['name']}.csv.gz, not drawn."
        )
    drawn = {name: frames[name] for name in drawn_names if name in frames} or frames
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
    if contact_count(frames):
        contacts = {name: frames[name] for name in [*drawn, *CONE_SERIES] if name in frames}
        caption = f"Normal force and friction margin of each contact along s, {', '.join(contacts)} (load {meta['load_labels'][0]})"
        jobs.append((caption, (contact_forces_along_path, (meta, contacts))))
    return jobs


def _grid_figures(
    meta: dict[str, Any], analysis: pd.DataFrame, points: dict[str, FigurePoints], section: Section, paths: list | None = None
) -> list:
    jobs: list[tuple[str, FigureJob]] = []
    first_load = {name: data.peaks[0] for name, data in points.items()}
    if first_load:
        title = f"{meta['name']}: peak |τ|, {meta['load_labels'][0]}"
        jobs.append(
            (
                f"Peak |τ| over the grid, load {meta['load_labels'][0]}",
                (workspace_heatmaps, (meta, analysis, first_load, title, paths or ())),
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
            (
                f"Worst peak |τ| over the {len(meta['loads'])} loads",
                (workspace_heatmaps, (meta, analysis, worst, title, paths or ())),
            )
        )
    if has_workspace(analysis):
        jobs.append(("Workspace: feasibility, capacity margin, closure", (workspace_maps, (meta, analysis))))
        honest = {name: data.peaks for name, data in points.items() if name.split("\n")[0] not in section.leaving}
        section.notes.append(served_fractions(analysis, honest, len(meta["loads"]), section.leaving))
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
    jobs = worker_count(jobs)
    if jobs == 1:
        return _InProcess()
    figures.warm_up()  # fonts and the PNG writer set up once here, not once per forked worker
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"))


STUDY_METRICS = [(column.name, column.title) for column in STUDY if column.better is not None]
"""The columns of ``study.csv`` plotted against each axis: those that declare which way is better."""


def study_section(folder: Path, manifest: dict[str, Any]) -> dict[str, Any] | None:
    """The table and the plots over the axes of a ``bench sweep`` run (None for other runs)."""
    path = RunPaths(folder).study
    if not path.exists():
        return None
    axes = list(manifest.get("axes", {}))
    study = read_table(path, ("combination", "distributor", *axes))
    shown = [name for name in STUDY.names if name not in ("<axis>", "SINGULAR", "INVALID")]
    columns = shown[:2] + axes + shown[2:]
    metrics = [(column, title) for column, title in STUDY_METRICS if study[column].notna().any()]
    return {
        "name": manifest.get("study", ""),
        "table": frame_table(study, [c for c in columns if c in study]),
        "figure": figures.study_axes(study, axes, metrics) if axes and metrics else None,
    }


CLAIM_TEXT = ("claim_id", "claim", "source", "case", "measure", "criterion", "holds", "note", "holds_in_variants")
"""The text columns of ``claims.csv``."""


@dataclass
class RunFiles:
    """The tables and metadata of a run folder that the report reads, loaded once."""

    folder: Path
    manifest: dict[str, Any]
    summary: pd.DataFrame
    schema: Schema
    path_figure: list[str]
    remedies: list[str]
    tension: list[str]
    """The tension-distribution methods of the run (cable robots), drawn in a panel figure of their own on a path."""
    perf: pd.DataFrame | None
    latency_path: pd.DataFrame | None
    claims: pd.DataFrame
    crossings: pd.DataFrame
    cases: list[tuple[str, dict[str, Any], pd.DataFrame]]

    @classmethod
    def read(cls, folder: Path) -> RunFiles:
        """Everything but the per-point and analysis files (those are read by the workers)."""
        paths = RunPaths(folder)
        manifest = read_json(paths.manifest)
        schema = Schema.from_list(read_json(paths.summary_columns)) if paths.summary_columns.exists() else SUMMARY
        if paths.summary.exists():
            summary = read_table(paths.summary, schema.text_columns)
        else:  # a run of `bench perf` has no cases
            summary = pd.DataFrame(columns=["case", "distributor", "load_label", "run_status", "message", "FAILED", "points"])
        # a run written before distributors.json: every distributor that ran is drawn
        records = read_json(paths.distributors) if paths.distributors.exists() else {}
        path_figure = records.get("path_figure", [])
        capabilities = {name: record.get("capabilities") or {} for name, record in records.get("distributors", {}).items()}
        # the methods that act on contact transitions, drawn in a scheduled case's transition figure
        remedies = [name for name, declared in capabilities.items() if declared.get("needs_transitions")]
        tension = [name for name, declared in capabilities.items() if declared.get("family") == TENSION_FAMILY]
        cases = []
        for case in dict.fromkeys(summary["case"]):
            if paths.case_metadata(case).exists():
                cases.append((case, read_json(paths.case_metadata(case)), summary[summary["case"] == case]))
        return cls(
            folder=folder,
            manifest=manifest,
            summary=summary,
            schema=schema,
            path_figure=path_figure,
            remedies=remedies,
            tension=tension,
            perf=read_table(paths.perf, PERF_TEXT) if paths.perf.exists() else None,
            latency_path=read_table(paths.latency_path, LATENCY_PATH.text_columns) if paths.latency_path.exists() else None,
            claims=read_table(paths.claims, CLAIM_TEXT) if paths.claims.exists() else pd.DataFrame(),
            crossings=read_table(paths.crossings, CROSSINGS.text_columns) if paths.crossings.exists() else pd.DataFrame(),
            cases=cases,
        )


def _ran(rows: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(rows.loc[rows["run_status"] == "ran", "distributor"]))


def _marked_outside_limits(points: dict[str, FigurePoints], rows: pd.DataFrame) -> dict[str, FigurePoints]:
    """``points`` with the name of each distributor that leaves the limits extended by how often it does."""
    if "limit_violation_fraction" not in rows:
        return points
    outside = rows.groupby("distributor", sort=False)["limit_violation_fraction"].max()
    marked = {}
    for name, data in points.items():
        fraction = outside.get(name, np.nan)
        marked[f"{name}\n(outside the limits at {100 * fraction:.3g} % of points)" if fraction > 0 else name] = data
    return marked


def _r_thresholds(claims: pd.DataFrame, case: str) -> tuple[float, ...]:
    """The thresholds on r_ij that the run's claims hold this case's path to (criterion '≥ x'), to draw as lines."""
    if claims.empty:
        return ()
    here = claims[(claims["case"] == case) & claims["measure"].str.contains("r_ij") & claims["criterion"].str.startswith("≥")]
    values = []
    for criterion in here["criterion"]:
        try:
            values.append(float(criterion.lstrip("≥ ").split()[0]))
        except (ValueError, IndexError):
            continue
    return tuple(values)


def _case_section(files: RunFiles, case: str, meta: dict[str, Any], rows: pd.DataFrame, points: dict, analysis: pd.DataFrame):
    """A case's section (its table, notes and crossings) and the figures it needs drawn."""
    section = Section(
        name=case,
        description=meta["description"],
        mechanism=meta["mechanism"],
        figure=meta.get("figure", ""),
        table=case_table(rows, files.schema),
        answer=answer_table(rows),
    )
    if meta.get("characteristic_length"):
        section.notes.append(
            f"Characteristic length L = {meta['characteristic_length']:.4g} m: the rotational coordinates are taken in "
            "units of length (twists (v, Lω), wrenches (f, m/L)), so r_S, the methods weighted by it and the capacity "
            "margin do not change with the unit of length."
        )
    if meta.get("duration"):
        dynamic = " with the object's inertial load along it" if meta.get("dynamics") else ""
        section.notes.append(f"A timed path of {meta['duration']:.3g} s{dynamic}; the per-point files carry t.")
    if len(meta["loads"]) > 1:
        section.notes.append(
            f"{len(meta['loads'])} loads: counts are summed, peaks and worst cases are over all loads, means are over loads."
        )
    if "within_limits_all" in rows:
        ran = rows[rows["run_status"] == "ran"]
        kept = ran["within_limits_all"].map(is_true)
        leaving = list(dict.fromkeys(ran.loc[~kept.to_numpy(dtype=bool), "distributor"]))
        if "max_relative_residual" in ran:  # an answer that does not balance the load serves nothing either
            unbalanced = ran["max_relative_residual"].to_numpy(dtype=float) > BALANCED
            leaving += [name for name in dict.fromkeys(ran.loc[unbalanced, "distributor"]) if name not in leaving]
        section.leaving = leaving
        if leaving:
            section.notes.append(
                f"{', '.join(leaving)} leave the limits or do not balance the load at some points: they solve another "
                "problem, so they are never marked best, serve no share, and the gaps are to bounds that keep to the limits."
            )
    for data in points.values():  # the distances are the case's, in its analysis file
        data.first_load["static_distance"] = analysis["nearest_static"].to_numpy()
        data.first_load["kinematic_distance"] = analysis["nearest_kinematic"].to_numpy()
    if meta["layout"] != "path":
        paths = [
            (name, other["ends"])
            for name, other, _ in files.cases
            if other["layout"] == "path" and other["mechanism"] == meta["mechanism"] and "ends" in other
        ]
        return section, _grid_figures(meta, analysis, _marked_outside_limits(points, rows), section, paths)
    crossings = files.crossings
    here = crossings[(crossings["case"] == case) & (crossings["load"] == 0)] if not crossings.empty else crossings
    section.crossings = crossing_table(meta, here)
    jobs = _path_figures(meta, analysis, points, section, files.path_figure, _r_thresholds(files.claims, case))
    cables = {name: points[name].first_load for name in files.tension if name in points}
    if cables:  # the cable methods, whose regimes and continuity are what a cable path shows
        caption = f"Tensions along s for the tension-distribution methods, {', '.join(cables)} (load {meta['load_labels'][0]})"
        jobs.append((caption, (figures.torques_along_path, (meta, dict(list(cables.items())[:MOST_TENSION_PANELS])))))
    if has_schedule(meta, analysis):
        section.transitions = transition_table(rows, files.schema)
        drawn = {name: points[name].first_load for name in transition_series(list(points), files.remedies)}
        if drawn:
            caption = (
                f"Contacts made and broken ({meta['schedule'].get('describe', '')}): the schedule, and ‖τ‖∞ and each "
                f"contact's normal force along s for {', '.join(drawn)}, transition windows shaded"
            )
            jobs.append((caption, (transitions_along_path, (meta, analysis, drawn))))
    return section, jobs


def _sections(files: RunFiles, jobs: int | None) -> list[Section]:
    """Every case's section with its figures, the files read and the figures drawn on ``jobs`` workers."""
    summary, sections = files.summary, []
    with _executor(jobs) as pool:
        # the largest files first, so that the workers finish together
        reads = sorted(
            ((case, name, len(meta["loads"]), meta["layout"] == "path") for case, meta, rows in files.cases for name in _ran(rows)),
            key=lambda item: -int(summary.loc[summary["case"] == item[0], "points"].iloc[0]) * item[2],
        )
        loading = {
            (case, name): pool.submit(read_figure_points, files.folder, case, name, loads, path)
            for case, name, loads, path in reads
        }
        analyses = {case: pool.submit(read_analysis, files.folder, case) for case, _, _ in files.cases}
        drawing, fig2_drawn = [], False
        for case, meta, rows in files.cases:
            points = {name: loading[case, name].result() for name in _ran(rows)}
            points = {name: data for name, data in points.items() if data is not None}
            section, jobs_here = _case_section(files, case, meta, rows, points, analyses[case].result())
            if meta.get("singular_configurations") and not fig2_drawn:  # once per report: the first grid of the dual arm
                fig2_drawn = True
                title = f"{meta['name']}: the singular configurations of Table I on our geometry"
                caption = "The dual arm in each singular configuration A–F of Table I (the paper's Fig. 2), found on our geometry"
                jobs_here.insert(0, (caption, (singular_configurations_figure, (meta["singular_configurations"], title))))
            drawing.append((section, [(caption, pool.submit(_draw, *job)) for caption, job in jobs_here]))
        for section, images in drawing:
            section.images = [(caption, future.result()) for caption, future in images]
            sections.append(section)
    return sections


def _page(files: RunFiles, sections: list[Section]) -> str:
    """The HTML of the report."""
    summary, perf, claims = files.summary, files.perf, files.claims
    failures = summary[summary["run_status"] != "ran"]
    instance_failures = summary[(summary["run_status"] == "ran") & (summary.get("FAILED", 0) > 0)]
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("report", "templates"),
        autoescape=jinja2.select_autoescape(default=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    failure_table: Table | None = None
    if not failures.empty:
        failure_table = frame_table(failures, ["case", "distributor", "load_label", "run_status", "message"])
    instance_table: Table | None = None
    if not instance_failures.empty:
        instance_table = frame_table(instance_failures, ["case", "distributor", "load_label", "FAILED", "points"])
    return environment.get_template("report.html.j2").render(
        manifest=files.manifest,
        sections=sections,
        # a run of user cases alone measures none of the paper's claims: no table of 'not measured' rows
        claims=claims.to_dict("records") if not claims.empty and (claims["holds"] != "not measured").any() else [],
        format_value=format_value,
        failures=failure_table,
        instance_failures=instance_table,
        balanced=BALANCED,
        reliability=reliability_table(summary),
        speed=speed_table(perf) if perf is not None else None,
        study=study_section(files.folder, files.manifest),
        speed_figure=speed_figures.speed_bars(perf) if perf is not None and not perf.empty else None,
        latency_figure=speed_figures.latency_panels(perf) if perf is not None and not perf.empty else None,
        trajectory_figure=speed_figures.trajectory_latency(files.latency_path) if files.latency_path is not None else None,
    )


def render_run(folder: str | os.PathLike[str], *, jobs: int | None = None) -> Path:
    """Write ``folder/report.html`` from the run's files and return its path.

    ``jobs`` worker processes (default: one per available core; 1: this
    process only) read the per-point files and draw the figures; the page is
    the same whatever their number.
    """
    files = RunFiles.read(Path(folder))
    page = _page(files, _sections(files, jobs))
    paths = RunPaths(files.folder)
    write_text(figures_beside(page, paths.report_figures), paths.report)
    return paths.report


FIGURE_URI = re.compile(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"')


def figures_beside(page: str, folder: Path) -> str:
    """The page with each inline PNG written to ``folder`` (emptied first: no figure of an earlier rendering stays)
    as ``figure-<k>.png`` and its ``src`` pointing there, relative to the page."""
    if folder.exists():
        for old in folder.glob("figure-*.png"):
            old.unlink()
    folder.mkdir(parents=True, exist_ok=True)
    count = 0

    def written(match: re.Match[str]) -> str:
        nonlocal count
        count += 1
        name = f"figure-{count:03d}.png"
        (folder / name).write_bytes(base64.b64decode(match.group(1)))
        return f'src="{folder.name}/{name}"'

    return FIGURE_URI.sub(written, page)

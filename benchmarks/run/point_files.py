"""The per-point files of a run, written and read back by the same code, and the crossing rows.

``points/<case>/<distributor>.csv.gz`` holds, per point and load, τ, the
status, the residuals, whether the backend claimed a solution and the
message (the columns of :data:`run_format.columns.POINTS`). :func:`write_outcomes`
writes it and then a done-marker with the wall times; :func:`read_outcomes`
rebuilds the same outcomes from both, so that a resumed run computes the same
tables as an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow

from benchmarks.analysis import metrics
from benchmarks.run.prepare import PreparedCase, coordinate_frame, set_tag
from distributors import Distribution, SolverReport, Status
from distributors.core.distribution import STATUS_NAMES
from distributors.core.problem import Array
from distributors.geometry.cones import force_parts
from run_format import RunPaths, read_table, write_csv, write_json
from run_format.files import read_json

STATUS_CODES = {member.name: int(member) for member in Status}


@dataclass
class LoadOutcome:
    """One distributor on one load of a case: its distribution, the wall time, and why it failed ('' if it ran)."""

    distribution: Distribution | None
    seconds: float
    message: str = ""
    setup_seconds: float = float("nan")
    """The pair's one-time cost before its timed calls (:func:`benchmarks.run.runner.compute_outcomes`' warm-up call:
    set-up, caches, compilation), kept apart from ``seconds``."""
    prepared_us: float = float("nan")
    """The median µs of one prepared call (:func:`benchmarks.run.runner.prepared_latency`)."""


def failed_distribution(count: int, n_actuators: int, message: str) -> Distribution:
    """Every instance FAILED with ``message`` (a distributor that could not be built, or raised)."""
    nan = np.full(count, np.nan)
    return Distribution(
        torques=np.full((count, n_actuators), np.nan),
        status=np.full(count, Status.FAILED, dtype=np.int8),
        residual=nan,
        relative_residual=nan.copy(),
        limit_violation=nan.copy(),
        messages=np.full(count, message, dtype=object),
    )


def tau_columns(n_actuators: int) -> list[str]:
    """``tau_1`` … ``tau_r``."""
    return [f"tau_{actuator + 1}" for actuator in range(n_actuators)]


def point_columns(case: Any, n_actuators: int, contacts: int = 0) -> list[str]:
    """The columns of a per-point file, in order (:data:`run_format.columns.POINTS`, with the coordinates, τ and the
    ``contacts`` point contacts' columns spelled out)."""
    head = ["case", "distributor", "load", "load_label", *coordinate_frame(case)]
    tail = ["status", "residual", "relative_residual", "limit_violation", "cone_violation"]
    per_contact = [f"{kind}_{k + 1}" for k in range(contacts) for kind in ("normal_force", "friction_margin")]
    statics = [*gravity_columns(n_actuators), *wrench_columns(6)] if getattr(case.mechanism, "chain_weight", False) else []
    return [*head, *tau_columns(n_actuators), *tail, *per_contact, *statics, "solver_claimed", "message"]


def gravity_columns(n_actuators: int) -> list[str]:
    """``g_1`` … ``g_r``: the gravity torques of the chains' own links at each point."""
    return [f"g_{actuator + 1}" for actuator in range(n_actuators)]


def wrench_columns(task_dim: int) -> list[str]:
    """``w_1`` … ``w_d``: the task wrench the chains must supply (the load and the object's weight)."""
    return [f"w_{axis + 1}" for axis in range(task_dim)]


def statics_columns(prepared: PreparedCase, load_index: int) -> dict[str, Array]:
    """For chains with weight: g(q) of every actuator and the load's task wrench w at every point, so that a reader
    checks τ − g = Jᵀ f and Σ f = w (plus a leg's own weight) from the file alone; none for weightless chains."""
    gravity = prepared.kinematics.gravity_torques
    if gravity is None:
        return {}
    columns = {name: gravity[:, k] for k, name in enumerate(gravity_columns(gravity.shape[1]))}
    wrench = np.broadcast_to(prepared.case.task_wrench(load_index), (prepared.case.count, 6))
    columns.update({name: wrench[:, k] for k, name in enumerate(wrench_columns(6))})
    return columns


def point_table(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> pyarrow.Table:
    """The per-point rows of one distributor on one load (the columns of :data:`run_format.columns.POINTS`), as an
    Arrow table built from the arrays (the CSV writer's own input: no DataFrame on the way, whose string columns
    cost more to build than the file to write).

    What does not depend on the distributor (distances to singularities, the
    kind of point) is in the case's analysis file, once, and ‖τ‖∞, ‖τ‖₂
    follow from the τ columns; only the distributor's own results are here.
    """
    case = prepared.case
    count = case.count

    def text(value: str) -> pyarrow.Array:
        return pyarrow.repeat(pyarrow.scalar(value, pyarrow.string()), count)

    columns: dict[str, Any] = {"case": text(case.name), "distributor": text(name)}
    columns["load"] = pyarrow.repeat(pyarrow.scalar(load_index, pyarrow.int64()), count)
    columns["load_label"] = text(case.load_labels[load_index])
    columns.update(coordinate_frame(case))
    for actuator, column in enumerate(tau_columns(result.torques.shape[1])):
        columns[column] = result.torques[:, actuator]
    columns["status"] = STATUS_NAMES[result.status]
    columns["residual"] = result.residual
    columns["relative_residual"] = result.relative_residual
    columns["limit_violation"] = result.limit_violation
    columns["cone_violation"] = np.full(count, np.nan) if result.cone_violation is None else result.cone_violation
    columns.update(contact_columns(prepared, result, load_index))
    columns.update(statics_columns(prepared, load_index))
    claimed = None if result.solver is None else result.solver.claimed_solved
    columns["solver_claimed"] = text("") if claimed is None else np.where(claimed, "yes", "no")
    columns["message"] = result.messages
    return pyarrow.table({key: _arrow_column(value) for key, value in columns.items()})


def _arrow_column(values: Any) -> pyarrow.Array:
    """One column: floats with NaN as null (an empty field, as pandas writes it), text as strings."""
    if isinstance(values, pyarrow.Array):
        return values
    values = np.asarray(values)
    if values.dtype.kind == "f":
        return pyarrow.array(values, from_pandas=True)
    if values.dtype.kind in "OU":
        return pyarrow.array(values.astype(object), type=pyarrow.string())
    return pyarrow.array(values)


def contact_columns(prepared: PreparedCase, result: Distribution, load_index: int = 0) -> dict[str, Array]:
    """Per point contact k (1-based): its normal force ``normal_force_<k>`` and friction margin ``friction_margin_<k>``
    (μ f_n − ‖f_t‖: negative where the contact would slip), from the answer's τ; none for a case without cones."""
    cones = prepared.cones_for(load_index)
    if cones is None:
        return {}
    torques = np.where(result.answered[:, None], result.torques, np.nan)
    normal, tangential = force_parts(cones, np.nan_to_num(torques))
    margin = cones.friction * normal - tangential
    answered = np.isfinite(torques).all(axis=1)
    columns: dict[str, Array] = {}
    for contact in range(cones.count):
        columns[f"normal_force_{contact + 1}"] = np.where(answered, normal[:, contact], np.nan)
        columns[f"friction_margin_{contact + 1}"] = np.where(answered, margin[:, contact], np.nan)
    return columns


def distribution_of(rows: pd.DataFrame, n_actuators: int) -> Distribution:
    """The :class:`Distribution` of one load's rows of a per-point file (what :func:`point_table` wrote)."""
    claimed = rows["solver_claimed"].to_numpy()
    solver = None
    if not (claimed == "").all():
        solver = SolverReport.blank(len(rows))
        solver.claimed_solved[:] = claimed == "yes"
    return Distribution(
        torques=rows[tau_columns(n_actuators)].to_numpy(dtype=np.float64, copy=True),
        status=rows["status"].map(STATUS_CODES).to_numpy(dtype=np.int8),
        residual=rows["residual"].to_numpy(dtype=np.float64, copy=True),
        relative_residual=rows["relative_residual"].to_numpy(dtype=np.float64, copy=True),
        limit_violation=rows["limit_violation"].to_numpy(dtype=np.float64, copy=True),
        messages=rows["message"].to_numpy(dtype=object),
        solver=solver,
        cone_violation=_cone_column(rows),
    )


def _cone_column(rows: pd.DataFrame) -> Array | None:
    """The cone violations of a per-point file's rows; None where the case has no cones (the column is empty)."""
    if "cone_violation" not in rows:
        return None
    values = rows["cone_violation"].to_numpy(dtype=np.float64, copy=True)
    answered = rows["status"].to_numpy() == "OK"
    return None if np.isnan(values[answered]).all() and answered.any() else values


class DamagedPairError(Exception):
    """A finished case × distributor cannot be reused on resume: which file, and why (it is recomputed)."""

    def __init__(self, path: object, reason: str) -> None:
        super().__init__(f"{path}: {reason}")
        self.path = path
        self.reason = reason


def write_outcomes(
    paths: RunPaths, prepared: PreparedCase, name: str, outcomes: list[LoadOutcome], fingerprint: str = "", *, retry: bool = False
) -> None:
    """The per-point file, then the marker that says it is complete (each written atomically).

    The marker records ``fingerprint`` (:func:`benchmarks.run.fingerprints.pair_fingerprint`),
    the row count, and ``retry`` (the pair's worker died: a resume computes it again).
    """
    tables = []
    for load_index, outcome in enumerate(outcomes):
        assert outcome.distribution is not None
        tables.append(point_table(prepared, name, load_index, outcome.distribution))
    case = prepared.case.name
    table = pyarrow.concat_tables(tables)
    write_csv(table, paths.points(case, name))
    content = file_digest(paths.points(case, name))
    marker = {"inputs": fingerprint, "rows": table.num_rows, "retry": retry, "sha256": content}
    marker["loads"] = [
        {"seconds": o.seconds, "message": o.message, "setup_seconds": o.setup_seconds, "prepared_us": o.prepared_us}
        for o in outcomes
    ]
    write_json(marker, paths.done_marker(case, name))


def _read_marker(paths: RunPaths, prepared: PreparedCase, name: str, fingerprint: str | None) -> dict[str, Any]:
    """The done-marker of a pair, checked: well-formed, one record per load, and made from the same inputs."""
    path = paths.done_marker(prepared.case.name, name)
    try:
        marker = read_json(path)
    except (OSError, ValueError) as error:
        raise DamagedPairError(path, f"the done-marker cannot be read ({type(error).__name__}: {error})") from None
    loads = marker.get("loads") if isinstance(marker, dict) else None
    if not isinstance(loads, list) or len(loads) != len(prepared.case.loads):
        raise DamagedPairError(path, f"the done-marker must list {len(prepared.case.loads)} load record(s)")
    for record in loads:
        seconds = record.get("seconds") if isinstance(record, dict) else None
        if not isinstance(seconds, int | float) or not isinstance(record.get("message"), str):
            raise DamagedPairError(path, f"a load record of the done-marker is malformed: {record!r}")
    if marker.get("retry"):
        raise DamagedPairError(path, "its worker died, so it is tried again")
    if fingerprint is not None and marker.get("inputs") != fingerprint:
        raise DamagedPairError(path, "it was computed from other inputs (the case, the distributor or the code changed)")
    return marker


def file_digest(path: Path) -> str:
    """The SHA-256 (hex) of a file's bytes: the content a done-marker vouches for."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _read_points(paths: RunPaths, prepared: PreparedCase, name: str, content: Any = None) -> pd.DataFrame:
    """The per-point file of a pair, checked: the bytes the done-marker vouches for (``content``, its SHA-256: an
    edited τ or status is damage), readable, the expected columns, names, loads and statuses."""
    case = prepared.case
    path = paths.points(case.name, name)
    try:
        found = file_digest(path)
    except OSError as error:
        raise DamagedPairError(path, f"the per-point file cannot be read ({type(error).__name__}: {error})") from None
    if content is None or found != content:
        why = "it has no content checksum (an older run)" if content is None else "its content is not what the run wrote"
        raise DamagedPairError(path, f"{why}: its SHA-256 differs from the done-marker's")
    try:
        frame = read_table(path, ("message", "solver_claimed", "case", "distributor", "load_label", "status"))
    except (OSError, EOFError, ValueError, zlib.error) as error:
        raise DamagedPairError(path, f"the per-point file cannot be read ({type(error).__name__}: {error})") from None
    expected = point_columns(case, case.mechanism.n_actuators, 0 if prepared.cones_for(0) is None else prepared.cones_for(0).count)
    if list(frame.columns) != expected:
        raise DamagedPairError(path, f"its columns are {list(frame.columns)}, expected {expected}")
    rows = case.count * len(case.loads)
    if len(frame) != rows:
        raise DamagedPairError(path, f"it has {len(frame)} rows, expected {rows} ({case.count} points × {len(case.loads)} loads)")
    if not ((frame["case"] == case.name) & (frame["distributor"] == name)).all():
        raise DamagedPairError(path, f"it holds rows of another case or distributor than {case.name} × {name}")
    loads = pd.to_numeric(frame["load"], errors="coerce").to_numpy()
    if not np.array_equal(np.sort(loads), np.repeat(np.arange(len(case.loads)), case.count)):
        raise DamagedPairError(path, f"its load column does not hold {case.count} rows for each of {len(case.loads)} loads")
    unknown = sorted(set(frame["status"]) - set(STATUS_CODES))
    if unknown:
        raise DamagedPairError(path, f"unknown status value(s) {unknown}")
    for column in [*tau_columns(case.mechanism.n_actuators), "residual", "relative_residual", "limit_violation"]:
        if not pd.api.types.is_numeric_dtype(frame[column]):
            raise DamagedPairError(path, f"column {column!r} is not numeric")
    return frame


def read_outcomes(paths: RunPaths, prepared: PreparedCase, name: str, fingerprint: str | None = None) -> list[LoadOutcome]:
    """The outcomes of a finished case × distributor, rebuilt from its per-point file and marker.

    Floats are written at round-trip precision, so every metric computed from
    these equals the one computed when the run first made them.

    Raises
    ------
    DamagedPairError
        A file is unreadable, truncated or malformed, its worker died, or
        (given ``fingerprint``) it was computed from other inputs.
    """
    case = prepared.case
    marker = _read_marker(paths, prepared, name, fingerprint)
    frame = _read_points(paths, prepared, name, marker.get("sha256"))
    outcomes = []
    for load_index, record in enumerate(marker["loads"]):
        rows = frame[frame["load"] == load_index]
        distribution = distribution_of(rows, case.mechanism.n_actuators)
        setup, latency = (record.get(key) for key in ("setup_seconds", "prepared_us"))
        setup = float(setup) if isinstance(setup, int | float) else float("nan")
        latency = float(latency) if isinstance(latency, int | float) else float("nan")
        outcomes.append(LoadOutcome(distribution, float(record["seconds"]), str(record["message"]), setup, latency))
    return outcomes


MAX_CROSSING_ROWS = 20
"""The most singularity crossings of a path for which the crossing table gives band peaks."""


def crossing_rows(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> list[dict[str, Any]]:
    """Per singularity crossing of a path: the peak torque within its band, and away from every band.

    A path with more than :data:`MAX_CROSSING_ROWS` crossings gets none: its bands (±0.02 in s each) cover most of the
    path, so "within the band" and "away" no longer differ (a spatial case's 84–924 primary sets cross zero hundreds of
    times along a path; the case's metadata still lists every crossing).
    """
    case = prepared.case
    if case.layout != "path" or case.parameter is None or not prepared.crossings or len(prepared.crossings) > MAX_CROSSING_ROWS:
        return []
    peak, _ = metrics.point_norms(np.where(result.ok[:, None], result.torques, np.nan))
    bands, away = metrics.band_peaks(peak, case.parameter, prepared.crossing_s)
    return [
        {
            "case": case.name,
            "distributor": name,
            "load": load_index,
            "crossing": crossing.case,
            "set": set_tag(crossing.set_label),
            "kind": crossing.kind,
            "s": float(s),
            "band_half_width": metrics.BAND_HALF_WIDTH,
            "band_peak": band,
            "away_peak": away,
        }
        for crossing, s, band in zip(prepared.crossings, prepared.crossing_s, bands)
    ]


@dataclass
class PairResult:
    """What one case × distributor gives the tables: summary rows (gaps still to fill), crossing rows, norms.

    ``norms`` holds per load the per-point (‖τ‖∞, ‖τ‖₂) of the OK instances
    (NaN elsewhere), from which the gaps to the lower bounds are filled in.
    """

    rows: list[dict[str, Any]]
    crossings: list[dict[str, Any]]
    norms: list[tuple[Array, Array]]

"""Every column of every table a run writes: name, dtype, how loads combine, which direction is better, heading.

A :class:`Schema` is an ordered tuple of :class:`Column` records. The writers
(``benchmarks``) build their tables in schema order, the report takes its
headings, aggregations and "best" directions from the same records, and the
documentation's column tables (``docs/results-format.md``) are generated from them (:func:`markdown_table`;
a test checks that the page agrees).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

DType = Literal["text", "int", "float", "bool"]
Aggregation = Literal["sum", "max", "min", "mean", "all"]
Better = Literal["lower", "higher"]

STATUSES = ("OK", "SINGULAR", "INFEASIBLE", "INVALID", "FAILED", "UNBALANCED")
"""The per-instance statuses, in the order of their codes (``distributors.Status``)."""

STUDY_STATUS_ORDER = ("OK", "INFEASIBLE", "SINGULAR", "INVALID", "FAILED", "UNBALANCED")
"""The order of the status counts in ``study.csv``."""


@dataclass(frozen=True)
class Column:
    """One column of a run's table.

    Attributes
    ----------
    name : str
        The column's name in the CSV file.
    dtype : {'text', 'int', 'float', 'bool'}
        What its values are; text columns read back as '' where empty.
    description : str
        One line for the documentation.
    heading : str
        The report's heading ('' for the name itself).
    aggregation : {'sum', 'max', 'min', 'mean', 'all'} or None
        How a case's rows combine over its loads in the report's tables
        (None: the column is not in those tables).
    better : {'lower', 'higher'} or None
        Which direction the report marks as best (None: no mark).
    key : bool
        Shown in the report's tables at first; the others are behind a toggle, so that a table fits the window.
    """

    name: str
    dtype: DType
    description: str
    heading: str = ""
    aggregation: Aggregation | None = None
    better: Better | None = None
    key: bool = False

    @property
    def title(self) -> str:
        """The heading, or the name where there is none."""
        return self.heading or self.name

    def to_dict(self) -> dict[str, Any]:
        """The record as JSON-ready data."""
        return asdict(self)


@dataclass(frozen=True)
class Schema:
    """An ordered set of columns, looked up by name."""

    columns: tuple[Column, ...]
    _index: dict[str, Column] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = [column.name for column in self.columns]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ValueError(f"a schema names each column once; repeated: {repeated}")
        object.__setattr__(self, "_index", {column.name: column for column in self.columns})

    def __iter__(self) -> Iterator[Column]:
        return iter(self.columns)

    def __len__(self) -> int:
        return len(self.columns)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> Column:
        return self._index[name]

    @property
    def names(self) -> list[str]:
        """The column names, in order."""
        return [column.name for column in self.columns]

    @property
    def text_columns(self) -> tuple[str, ...]:
        """The names of the text columns."""
        return tuple(column.name for column in self.columns if column.dtype == "text")

    def extended(self, extra: Iterable[Column]) -> Schema:
        """This schema with ``extra`` columns appended (a ValueError if a name is taken)."""
        return Schema(self.columns + tuple(extra))

    def to_list(self) -> list[dict[str, Any]]:
        """The columns as JSON-ready records (what ``summary_columns.json`` holds)."""
        return [column.to_dict() for column in self.columns]

    @classmethod
    def from_list(cls, records: Iterable[dict[str, Any]]) -> Schema:
        """The schema of :meth:`to_list` records."""
        return cls(tuple(Column(**record) for record in records))


def _text(name: str, description: str, heading: str = "") -> Column:
    return Column(name, "text", description, heading)


def _lower(name: str, dtype: DType, description: str, heading: str, aggregation: Aggregation) -> Column:
    return Column(name, dtype, description, heading, aggregation, "lower")


SUMMARY = Schema(
    (
        _text("case", "the case"),
        _text("distributor", "the registered name of the distributor", "distributor"),
        Column("load", "int", "index of the load in the case"),
        _text("load_label", "the load, e.g. w=(1, 2)"),
        _text("layout", "path or grid"),
        Column("points", "int", "points of the case"),
        _text("run_status", "ran / failed (the distributor could not be built or raised) / skipped", "run"),
        _text("message", "why the pair failed or was skipped ('' when it ran)"),
        Column("OK", "int", "instances with status OK", "OK", "sum", "higher"),
        Column("SINGULAR", "int", "instances with rank Γ < d or a singular primary set", "singular", "sum"),
        Column("INFEASIBLE", "int", "instances whose limits cannot balance the load (proven)", "infeasible", "sum"),
        Column("INVALID", "int", "instances with a non-finite number in Γ, w or the limits", "invalid", "sum"),
        _lower("FAILED", "int", "instances where a solver failed or an answer failed the re-check", "failed", "sum"),
        Column(
            "UNBALANCED",
            "int",
            "instances whose τ does not balance the load (a formula kept for comparison, eq. 15 as printed): in no ranking",
            "unbalanced",
            "sum",
        ),
        Column("timeouts", "int", "FAILED instances stopped by the per-instance time limit", "timeouts", "sum"),
        Column(
            "claimed_solved", "float", "solver-backed methods: instances the backend returned as solved (empty for closed forms)"
        ),
        Column("correct_when_claimed", "float", "the share of those that passed the re-check (empty for closed forms)"),
        _lower("peak_torque", "float", "max over points of ‖τ‖∞", "peak |τ|", "max"),
        _lower("rms_torque", "float", "root mean square of all τᵢ", "RMS τ", "mean"),
        _lower("mean_norm2", "float", "mean of ‖τ‖₂", "mean ‖τ‖₂", "mean"),
        _lower("max_norm2", "float", "max of ‖τ‖₂", "max ‖τ‖₂", "max"),
        _lower("max_residual", "float", "largest equilibrium residual ‖Γᵀτ − w‖∞", "max residual", "max"),
        _lower(
            "max_relative_residual",
            "float",
            "largest relative residual, over ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|",
            "max rel. residual",
            "max",
        ),
        _lower(
            "limit_violations",
            "int",
            "OK points outside a limit by more than 1e-8·max(1, |that limit|)",
            "limit violations",
            "sum",
        ),
        _lower("limit_violation_fraction", "float", "those points over the OK points (0 without limits)", "share outside", "max"),
        _lower("max_limit_violation", "float", "the largest limit violation", "max violation", "max"),
        _lower(
            "cone_violations",
            "int",
            "OK points whose answer leaves a friction cone by more than 1e-6 of its contact forces (0 without cones)",
            "cone violations",
            "sum",
        ),
        _lower(
            "max_cone_violation", "float", "the largest cone violation (a force; empty without cones)", "max cone violation", "max"
        ),
        Column(
            "min_friction_margin",
            "float",
            "the least μ f_n − ‖f_t‖ over contacts and OK points (a force; negative: a contact slips; empty without cones)",
            "min friction margin",
            "min",
            "higher",
        ),
        Column(
            "within_limits_all",
            "bool",
            "every OK point within the limits and friction cones, to those tolerances (true without any); only such rows rank best",
            "within limits",
            "all",
        ),
        _lower(
            "total_variation",
            "float",
            "paths: Σ‖τ_{k+1} − τ_k‖₁ between consecutive solved points (an unsolved point is bridged)",
            "total variation",
            "sum",
        ),
        _lower("max_jump", "float", "paths: largest ‖τ_{k+1} − τ_k‖∞", "max jump", "max"),
        Column("max_jump_s", "float", "paths: the s midway through that step"),
        _lower(
            "roughness",
            "float",
            "paths: RMS of ‖Δ²τ‖₂/h² over consecutive solved triples, an estimate of ‖d²τ/ds²‖",
            "roughness",
            "max",
        ),
        _lower(
            "discontinuities",
            "int",
            "paths: steps more than 10× the median of the 4 steps on each side and above 1e-6·peak (candidate jumps)",
            "jump candidates",
            "sum",
        ),
        _lower(
            "jumps",
            "int",
            "paths: breaks in value (C⁰) confirmed by refinement: the step keeps its size when a window around it is "
            "sampled 8× finer (a steep smooth change shrinks)",
            "jumps",
            "sum",
        ),
        _text("jumps_at", "paths: where, in s ('; '-separated)"),
        _lower(
            "kinks",
            "int",
            "paths: breaks in slope (C¹) confirmed by refinement: the change of slope keeps its size 8× finer (a curve's "
            "shrinks); points at a jump are the jump's",
            "kinks",
            "sum",
        ),
        _text("kinks_at", "paths: where, in s ('; '-separated)"),
        _lower("band_peak", "float", "paths: peak |τ| within ±0.02 in s of any singularity crossing", "peak near crossings", "max"),
        _lower("away_peak", "float", "paths: peak |τ| away from every crossing", "peak away", "max"),
        Column(
            "static_growth_slope",
            "float",
            "slope of log ‖τ‖∞ against log distance over the points nearer than 0.1 to a static singularity (and "
            "farther than 1e-10, below which the distance is rounding): −1 is a 1/distance blow-up, 0 bounded",
            "slope (static)",
            "mean",
        ),
        Column(
            "kinematic_growth_slope",
            "float",
            "the same near a kinematic singularity: > 0 is a singularity exploited",
            "slope (kinematic)",
            "mean",
        ),
        _lower(
            "step_in_windows",
            "float",
            "contact schedules: largest ‖τ_{k+1} − τ_k‖∞ over steps in a transition window (or across an instant switch)",
            "step in transitions",
            "max",
        ),
        _lower("step_away", "float", "contact schedules: the same over the steps away from every transition", "step away", "max"),
        _lower(
            "force_step_in_windows",
            "float",
            "contact schedules: largest change of a contact's normal force over a step in a transition (N)",
            "force step in transitions",
            "max",
        ),
        _lower("force_step_away", "float", "contact schedules: the same away from every transition (N)", "force step away", "max"),
        _lower(
            "lipschitz_ratio",
            "float",
            "contact schedules: max ‖Δτ‖∞ / Δs over the path, over the peak torque (an instant switch grows it as Δs shrinks)",
            "Lipschitz / peak",
            "max",
        ),
        _lower(
            "settling_length",
            "float",
            "contact schedules: longest s after a switch (within 0.25) to the last step above twice step_away",
            "settling (s)",
            "max",
        ),
        _lower(
            "window_max_residual",
            "float",
            "contact schedules: largest relative equilibrium residual of an OK answer in a transition",
            "residual in transitions",
            "max",
        ),
        _lower(
            "window_limit_violation",
            "float",
            "contact schedules: largest limit violation of an OK answer in a transition",
            "limit violation in transitions",
            "max",
        ),
        _lower(
            "window_cone_violation",
            "float",
            "contact schedules: largest cone violation (N) of an OK answer in a transition",
            "cone violation in transitions",
            "max",
        ),
        _lower(
            "window_failed", "int", "contact schedules: points in a transition without an OK answer", "not OK in transitions", "sum"
        ),
        _lower(
            "gap_peak_worst",
            "float",
            "‖τ‖∞ over the run's lower bound on peak torque within the case's limits (`min-max`), worst over points",
            "peak / min-max (worst)",
            "max",
        ),
        _lower("gap_peak_median", "float", "the same, median over points", "peak / min-max (median)", "mean"),
        _lower(
            "gap_norm_worst",
            "float",
            "‖τ‖₂ over the run's lower bound on ‖τ‖₂ within the case's limits (`min-norm`; `qp` with limits), worst over points",
            "‖τ‖₂ / bound (worst)",
            "max",
        ),
        Column("seconds", "float", "wall time of the distribute call (after the pair's warm-up call)"),
        _lower(
            "us_per_instance",
            "float",
            "wall time per instance, µs: steady state, the one-time set-up apart",
            "µs / instance",
            "mean",
        ),
        Column(
            "setup_seconds",
            "float",
            "the pair's one-time cost: an untimed warm-up call on its first 2 points (set-up, caches, compilation)",
        ),
        _lower(
            "prepared_us",
            "float",
            "median µs of one prepared call (prepare once, call(Γ, w, cones) per point with that point's cones; prepared "
            "again per point where the limits change), over 25 of the case's points, load 0",
            "µs / prepared call",
            "mean",
        ),
    )
)
"""Columns of ``summary.csv``: one row per case × distributor × load; torque statistics use the OK points only."""

TRANSITION_COLUMNS = (
    "step_in_windows", "step_away", "force_step_in_windows", "force_step_away", "lipschitz_ratio", "settling_length",
    "window_max_residual", "window_limit_violation", "window_cone_violation", "window_failed",
)  # fmt: skip
"""The summary's columns of a path whose contacts follow a schedule (its transition metrics), in schema order."""

SUMMARY_KEY_COLUMNS = (
    "OK", "FAILED", "peak_torque", "rms_torque", "max_relative_residual", "limit_violation_fraction", "within_limits_all",
    "jumps", "kinks", "gap_peak_worst", "gap_norm_worst", "us_per_instance",
)  # fmt: skip
"""The summary columns the report shows at first (the rest are behind its 'all columns' toggle)."""

SUMMARY = Schema(tuple(replace(column, key=column.name in SUMMARY_KEY_COLUMNS) for column in SUMMARY))

POINTS = Schema(
    (
        _text("case", "the case"),
        _text("distributor", "the distributor"),
        Column("load", "int", "index of the load"),
        _text("load_label", "the load"),
        Column("point", "int", "index of the point in the case"),
        Column("s", "float", "path parameter (empty on grids)"),
        Column("t", "float", "time (s) along a timed path (timed paths only)"),
        Column("<coordinates>", "float", "the task coordinates: x, y, and phi for a platform"),
        Column("tau_<i>", "float", "τᵢ for actuator i = 1 … r (empty unless the status is OK)"),
        _text("status", "OK, SINGULAR, INFEASIBLE, INVALID, FAILED or UNBALANCED (τ kept; it does not balance the load)"),
        Column("residual", "float", "‖Γᵀτ − w‖∞, recomputed from the data"),
        Column("relative_residual", "float", "residual over ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|"),
        Column("limit_violation", "float", "largest amount outside the limits (0 inside)"),
        Column(
            "cone_violation",
            "float",
            "largest amount (a force) by which a contact force leaves its friction cone (empty without cones)",
        ),
        Column("normal_force_<k>", "float", "point contact k's normal force n·f (cases with friction cones only)"),
        Column("friction_margin_<k>", "float", "μ n·f − ‖f_t‖ of contact k: negative where it would slip (cases with cones only)"),
        Column(
            "g_<i>",
            "float",
            "the gravity torque of actuator i's chain links at the point: the part of τᵢ that holds the robot itself up "
            "(chains with weight only)",
        ),
        Column(
            "w_<j>",
            "float",
            "the task wrench the chains supply at the point, component j of (force, moment about the reference): the "
            "load and the object's weight (chains with weight only; a leg's own weight comes on top, through its foot)",
        ),
        _text("solver_claimed", "yes / no: whether the backend returned the instance as solved (empty for closed forms)"),
        _text("message", "why there is no answer, or the solver's message"),
    )
)
"""Columns of ``points/<case>/<distributor>.csv.gz``; ``<coordinates>`` and ``tau_<i>`` stand for several."""

CROSSINGS = Schema(
    (
        _text("case", "the case (a path)"),
        _text("distributor", "the distributor"),
        Column("load", "int", "index of the load"),
        _text("crossing", "the Table I letter of the singularity crossed"),
        _text("set", "the primary set, e.g. 1-3"),
        _text("kind", "static or kinematic"),
        Column("s", "float", "where along the path"),
        Column("band_half_width", "float", "half-width of the band around the crossing, in s (0.02)"),
        Column("band_peak", "float", "peak |τ| within the band"),
        Column("away_peak", "float", "peak |τ| outside every band"),
    )
)
"""Columns of ``crossings.csv``: per path, distributor, load and singularity crossing."""

PERF = Schema(
    (
        _text(
            "group",
            "what is measured: closed forms (d = 2, d ≥ 3), compute bound, QP, LP, memory, start-up, latency, trajectory latency",
            "group",
        ),
        _text("method", "the distributor or direct call", "method"),
        _text("shape", "(r, d) of the instances", "(r, d)"),
        Column("instances", "int", "instances per timed run", "instances"),
        Column("ns_median", "float", "median time per instance over the repeats, ns", "ns / instance (median)"),
        Column("ns_q1", "float", "its first quartile", "q1"),
        Column("ns_q3", "float", "its third quartile", "q3"),
        Column("ns_p99", "float", "latency rows: the 99th percentile over the calls, ns", "p99"),
        Column("ns_max", "float", "latency rows: the slowest call, ns", "max"),
        Column("per_second", "float", "instances per second", "instances / s"),
        _text("baseline", "the row this one is compared with", "baseline"),
        Column("baseline_ns", "float", "the baseline's median, ns"),
        Column("ratio", "float", "ns_median / baseline_ns", "ratio"),
        _text("target", "the target the ratio is held to, e.g. '<= 5' or '>= 1000'", "target"),
        _text("meets", "yes / no", "meets"),
        Column(
            "gflop_per_s",
            "float",
            "d ≥ 3 closed forms and their numpy baselines: the baseline's arithmetic (flops counted) per second; the "
            "compute-bound row: a large matrix product's",
            "GFLOP/s",
        ),
        Column(
            "times_faster_than_cvxpy",
            "float",
            "(4, 2) rows: the per-instance time of a fresh cvxpy problem (the limits QP) over this row's",
            "× faster than a fresh cvxpy problem",
        ),
        _text("note", "how it was measured", "note"),
    )
)
"""Columns of ``perf.csv`` (``bench perf``)."""

STUDY = Schema(
    (
        _text("combination", "the combination of axis values, e.g. arm-lengths-0003"),
        _text("distributor", "the distributor"),
        _text("<axis>", "one column per axis: its value in this combination, as JSON"),
        Column("points", "int", "points of the combination's case"),
        *(Column(status, "int", f"instances with status {status}, over points × loads") for status in STUDY_STATUS_ORDER),
        Column("peak_torque", "float", "max over points and loads of ‖τ‖∞", "peak |τ|", better="lower"),
        Column(
            "worst_singularity_margin",
            "float",
            "the smallest scale-free distance to a static or kinematic singularity among the points with an answer",
            "worst singularity margin",
            better="higher",
        ),
        Column("infeasible_fraction", "float", "INFEASIBLE instances over all", "infeasible fraction", better="lower"),
        Column(
            "limit_violations", "int", "OK instances outside a limit by more than 1e-8·max(|that limit|, ‖τ‖∞)", "limit violations"
        ),
        Column(
            "limit_violation_fraction",
            "float",
            "those instances over the OK ones (0 without limits)",
            "share outside limits",
            better="lower",
        ),
        Column(
            "gap_peak_worst", "float", "‖τ‖∞ over the lower bound on peak torque, worst", "peak / min-max (worst)", better="lower"
        ),
        Column("gap_peak_median", "float", "the same, median", "peak / min-max (median)"),
        _text("skipped", "why the distributor does not apply to this combination's case, as bench run skips it ('' where it ran)"),
    )
)
"""Columns of ``study.csv`` (``bench sweep``); ``<axis>`` stands for one column per axis."""

LATENCY_PATH = Schema(
    (
        _text("case", "the path case"),
        _text("method", "the prepared call (method on case) or the raw solver timed beside it"),
        Column("call", "int", "the call's number, 0 … calls − 1"),
        Column("point", "int", "the path point of the call (the path travelled there and back)"),
        Column("ns", "float", "the call's time, ns"),
    )
)
"""Columns of ``latency_path.csv`` (``bench perf``): every timed call along the shipped trajectories."""

SCHEMAS = {
    "summary": SUMMARY,
    "points": POINTS,
    "crossings": CROSSINGS,
    "perf": PERF,
    "latency_path": LATENCY_PATH,
    "study": STUDY,
}
"""Every schema by the name the documentation's generated tables use."""


def markdown_table(schema: Schema) -> str:
    """The documentation's table of a schema: column, type, meaning, and (where declared) how loads combine and what is better."""
    with_report = any(column.aggregation or column.better for column in schema)
    header = "| column | type | meaning |" + (" over loads | better |" if with_report else "")
    rule = "| --- | --- | --- |" + (" --- | --- |" if with_report else "")
    lines = [header, rule]
    for column in schema:
        meaning = column.description.replace("|", "\\|")  # a bar would end the cell
        line = f"| `{column.name}` | {column.dtype} | {meaning} |"
        if with_report:
            line += f" {column.aggregation or ''} | {column.better or ''} |"
        lines.append(line)
    return "\n".join(lines)

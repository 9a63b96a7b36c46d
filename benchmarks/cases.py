"""Benchmark cases: a mechanism, task points (a path or a grid), loads and optional limits.

Sign convention: a load's wrench ``w`` is what the actuators must *supply*
(Γᵀτ = w, eq. 7), i.e. minus the load applied to the object. The paper's
load −i − 2j is therefore w = (1, 2).

Built-in cases are registered by name (:func:`register_case`); each is built
lazily, on first use, by a factory with no arguments. User cases come from
TOML files (:mod:`benchmarks.case_files`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms import CableRobot4, DualArm2R, Mechanism, PlanarPlatform3RRR
from distributors.problem import Array

PAPER_WRENCH = (1.0, 2.0)
"""w for the paper's load −i − 2j (Figs. 3 and 4)."""

PAPER_TORQUE_LIMIT = 1.0
"""τ_max of the limits variants of the paper paths, |τᵢ| ≤ τ_max.

Chosen from the per-point min-max peaks of our geometry: on the horizontal
path they range over [0.39, 1.01] and on the vertical one over [0.73, 1.28],
while the min-norm peaks reach 1.07 and 1.38. With τ_max = 1 the limits are
active (min-norm exceeds them, min-max does not) at some points and the
problem is infeasible (min-max exceeds them) at others, on both paths; a test
checks this.
"""


@dataclass(frozen=True)
class Case:
    """One benchmark case.

    Attributes
    ----------
    name : str
        Identifier used by the CLI and the CSV files.
    description : str
        One line for ``bench list`` and the report.
    mechanism : Mechanism
    points : Array, shape (N, d)
        Task points, in path order for a path and in C order (y slowest) for a grid.
    layout : {'path', 'grid'}
    loads : Array, shape (L, d)
        Wrenches w the actuators must supply (minus the applied loads).
    load_labels : tuple of str
        One label per load, e.g. 'w=(1, 2)' or 'ring 45°'.
    lower, upper : Array, shape (r,), optional
        Torque limits (±inf where there is none).
    parameter : Array, shape (N,), optional
        The path parameter s ∈ [0, 1] (paths only).
    grid_axes : tuple of Array, optional
        (x values, y values) of a grid; points[k] = (x[k % nx], y[k // nx], *fixed).
    follow_branch : bool
        Paths: let the elbow branches follow by continuity (see
        :meth:`HybridMechanism.gamma`). Grids never follow.
    figure : str
        The paper figure the case reproduces ('' for none).
    skip : dict
        Distributor name → why it does not apply to this case.
    weight : bool
        Add the mechanism's own weight wrench at each point
        (:meth:`Mechanism.weight_wrench`, which depends on the pose) to every
        load: ``loads`` then holds the disturbances on top of it.
    distributors : tuple of str
        Distributors this case asks for beyond the run's, with their options
        (``"qp(solver=daqp)"``, ``"mu(power=3)"``); they run on this case only.
    """

    name: str
    description: str
    mechanism: Mechanism
    points: Array
    layout: str
    loads: Array
    load_labels: tuple[str, ...]
    lower: Array | None = None
    upper: Array | None = None
    parameter: Array | None = None
    grid_axes: tuple[Array, Array] | None = None
    follow_branch: bool = False
    figure: str = ""
    skip: dict[str, str] = field(default_factory=dict)
    weight: bool = False
    distributors: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        task_dim, n_actuators = self.mechanism.task_dim, self.mechanism.n_actuators
        if self.layout not in ("path", "grid"):
            raise ValueError(f"case {self.name!r}: layout must be 'path' or 'grid'; got {self.layout!r}")
        if self.points.ndim != 2 or self.points.shape[1] != task_dim or self.points.shape[0] < 1:
            raise ValueError(f"case {self.name!r}: points must have shape (N, {task_dim}); got {self.points.shape}")
        if self.loads.ndim != 2 or self.loads.shape[1] != task_dim or self.loads.shape[0] < 1:
            raise ValueError(f"case {self.name!r}: loads must have shape (L, {task_dim}); got {self.loads.shape}")
        if not np.isfinite(self.loads).all():
            raise ValueError(f"case {self.name!r}: loads must be finite; got {self.loads.tolist()}")
        if len(self.load_labels) != self.loads.shape[0]:
            raise ValueError(f"case {self.name!r}: {self.loads.shape[0]} loads but {len(self.load_labels)} labels")
        for side, limit in (("lower", self.lower), ("upper", self.upper)):
            if limit is not None and limit.shape != (n_actuators,):
                raise ValueError(f"case {self.name!r}: {side} limits must have shape ({n_actuators},); got {limit.shape}")
        if self.lower is not None and self.upper is not None and np.any(self.lower > self.upper):
            raise ValueError(f"case {self.name!r}: lower limits {self.lower.tolist()} exceed upper {self.upper.tolist()}")
        if self.layout == "grid" and self.grid_axes is None:
            raise ValueError(f"case {self.name!r}: a grid needs grid_axes")
        if self.grid_axes is not None and self.grid_axes[0].size * self.grid_axes[1].size != self.points.shape[0]:
            raise ValueError(
                f"case {self.name!r}: grid axes of sizes {[a.size for a in self.grid_axes]} "
                f"do not match {self.points.shape[0]} points"
            )

    def wrench(self, load_index: int, points: Array | None = None) -> Array:
        """The wrench of load ``load_index`` at ``points`` (default: the case's), shape (N, d) with the weight, else (d,)."""
        load = self.loads[load_index]
        if not self.weight:
            return load
        return load[None, :] + self.mechanism.weight_wrench(self.points if points is None else points)

    @property
    def count(self) -> int:
        """Number of task points N."""
        return int(self.points.shape[0])

    @property
    def has_limits(self) -> bool:
        """Whether any finite torque limit is set."""
        return any(limit is not None and np.isfinite(limit).any() for limit in (self.lower, self.upper))


def line_path(start: Sequence[float], end: Sequence[float], count: int) -> tuple[Array, Array]:
    """Points evenly spaced from ``start`` to ``end`` and their parameter s ∈ [0, 1]."""
    if count < 2:
        raise ValueError(f"a path needs at least 2 points; got {count}")
    s = np.linspace(0.0, 1.0, count)
    start_array, end_array = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    return start_array + s[:, None] * (end_array - start_array), s


def grid_points(
    x_range: tuple[float, float, int], y_range: tuple[float, float, int], fixed: Sequence[float] = ()
) -> tuple[Array, tuple[Array, Array]]:
    """A regular grid over x and y (C order, y slowest), with further coordinates held at ``fixed``."""
    x = np.linspace(*x_range[:2], int(x_range[2]))
    y = np.linspace(*y_range[:2], int(y_range[2]))
    xx, yy = np.meshgrid(x, y)
    columns = [xx.ravel(), yy.ravel()] + [np.full(xx.size, float(value)) for value in fixed]
    return np.stack(columns, axis=1), (x, y)


def load_ring(count: int, magnitude: float = 1.0) -> tuple[Array, tuple[str, ...]]:
    """``count`` planar loads of equal magnitude in evenly spaced directions."""
    if count < 1:
        raise ValueError(f"a load ring needs at least 1 direction; got {count}")
    angles = np.arange(count) * 360.0 / count
    loads = magnitude * np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], axis=1)
    loads[np.abs(loads) < 1e-15] = 0.0
    return loads, tuple(f"ring {angle:g}°" for angle in angles)


def wrench_label(wrench: Sequence[float]) -> str:
    """'w=(1, 2)' style label of a wrench."""
    return "w=(" + ", ".join(f"{value:g}" for value in wrench) + ")"


def reachable_box(
    mechanism: Mechanism,
    search: tuple[float, float, float, float],
    *,
    resolution: int = 241,
    margin: float = 0.02,
    fixed: Sequence[float] = (),
) -> tuple[float, float, float, float]:
    """The bounding box (x0, x1, y0, y1) of the points every chain reaches, found on a search grid.

    The box is widened by ``margin`` times its size so that the workspace
    boundary lies inside the grid.
    """
    points, _ = grid_points((search[0], search[1], resolution), (search[2], search[3], resolution), fixed)
    reachable = mechanism.gamma(points).reachable
    if not reachable.any():
        raise ValueError(f"no point of the search box {search} is reachable by {mechanism.describe()}")
    inside = points[reachable]
    low, high = inside[:, :2].min(axis=0), inside[:, :2].max(axis=0)
    pad = margin * (high - low)
    return float(low[0] - pad[0]), float(high[0] + pad[0]), float(low[1] - pad[1]), float(high[1] + pad[1])


def symmetric_limits(n_actuators: int, torque_max: float) -> tuple[Array, Array]:
    """Limits |τᵢ| ≤ τ_max on every actuator."""
    return np.full(n_actuators, -float(torque_max)), np.full(n_actuators, float(torque_max))


PAPER_SUBFIGURES = {
    "Fig. 3": {"path": "a", "basic solutions": "b, c", "indices": "d", "r": "e", "mu": "f"},
    "Fig. 4": {"path": "a", "basic solutions": "b", "indices": "c", "mu": "d", "mu2": "f"},
}
"""Which panel of the paper's Figs. 3 and 4 each figure of ours redraws (the text calls μ² on path 2 'Fig. 4(f)')."""


def _paper_path(name: str, direction: str, *, count: int, limited: bool) -> Case:
    mechanism = DualArm2R.paper()
    if direction == "horizontal":
        points, s = line_path((-0.5, 0.1), (0.5, 0.1), count)
        figure, follow = "Fig. 3", True
        where = "x from −0.5 to 0.5 at y = 0.1 (Fig. 3); the elbow branches follow through case A at x = 0"
    else:
        points, s = line_path((0.5, -0.5), (0.5, 1.5), count)
        figure, follow = "Fig. 4", False
        where = "x = 0.5, y from −0.5 to 1.5 (Fig. 4), crossing cases C, D and B"
    lower = upper = None
    description = f"dual arm, {where}, w = (1, 2)"
    if limited:
        lower, upper = symmetric_limits(mechanism.n_actuators, PAPER_TORQUE_LIMIT)
        description += f", |τᵢ| ≤ {PAPER_TORQUE_LIMIT:g} (active at some points, infeasible at others)"
        figure = ""
    return Case(
        name=name,
        description=description,
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([PAPER_WRENCH]),
        load_labels=(wrench_label(PAPER_WRENCH),),
        lower=lower,
        upper=upper,
        parameter=s,
        follow_branch=follow,
        figure=figure,
    )


def paper_horizontal(count: int = 1001) -> Case:
    """The horizontal path of Fig. 3."""
    return _paper_path("paper-horizontal", "horizontal", count=count, limited=False)


def paper_vertical(count: int = 1001) -> Case:
    """The vertical path of Fig. 4."""
    return _paper_path("paper-vertical", "vertical", count=count, limited=False)


def paper_horizontal_limits(count: int = 1001) -> Case:
    """Fig. 3's path with |τᵢ| ≤ PAPER_TORQUE_LIMIT."""
    return _paper_path("paper-horizontal-limits", "horizontal", count=count, limited=True)


def paper_vertical_limits(count: int = 1001) -> Case:
    """Fig. 4's path with |τᵢ| ≤ PAPER_TORQUE_LIMIT."""
    return _paper_path("paper-vertical-limits", "vertical", count=count, limited=True)


def _paper_workspace(name: str, *, resolution: int, ring: int | None) -> Case:
    mechanism = DualArm2R.paper()
    box = reachable_box(mechanism, (-3.0, 4.0, -4.0, 3.0))
    points, axes = grid_points((box[0], box[1], resolution), (box[2], box[3], resolution))
    if ring is None:
        loads, labels = np.array([PAPER_WRENCH]), (wrench_label(PAPER_WRENCH),)
        what = "w = (1, 2)"
    else:
        loads, labels = load_ring(ring)
        what = f"a ring of {ring} unit loads"
    return Case(
        name=name,
        description=f"dual arm, {resolution} × {resolution} grid over the box both arms reach, {what}",
        mechanism=mechanism,
        points=points,
        layout="grid",
        loads=loads,
        load_labels=labels,
        grid_axes=axes,
    )


def paper_workspace(resolution: int = 200) -> Case:
    """The dual arm's workspace grid with the paper's load."""
    return _paper_workspace("paper-workspace", resolution=resolution, ring=None)


def paper_workspace_ring(resolution: int = 100, directions: int = 8) -> Case:
    """The dual arm's workspace grid with unit loads in ``directions`` directions.

    100 × 100 rather than the 200 × 200 of ``paper-workspace``: the case asks
    how the worst load direction varies over the workspace, which this grid
    resolves, while eight loads on the finer grid made up about half the run
    time and the output of the whole suite.
    """
    return _paper_workspace("paper-workspace-ring", resolution=resolution, ring=directions)


def platform_path(count: int = 501) -> Case:
    """The 3-RRR platform translating and turning through its home pose."""
    mechanism = PlanarPlatform3RRR.default()
    line, s = line_path((-0.2, -0.1), (0.2, 0.1), count)
    points = np.column_stack([line, 0.3 * np.sin(np.pi * s)])
    wrench = (1.0, 2.0, 0.1)
    return Case(
        name="platform-3rrr-path",
        description="3-RRR platform (r = 6, d = 3) from (−0.2, −0.1) to (0.2, 0.1) turning by up to 0.3 rad, w = (1, 2, 0.1)",
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([wrench]),
        load_labels=(wrench_label(wrench),),
        parameter=s,
        follow_branch=True,
    )


def cable_grid(resolution: int = 101) -> Case:
    """The cable robot over its frame, holding a unit weight and a ring of loads, with tension bounds."""
    mechanism = CableRobot4.default()
    span = 0.98 * float(np.abs(mechanism.anchors).max())
    points, axes = grid_points((-span, span, resolution), (-span, span, resolution))
    ring, ring_labels = load_ring(8)
    loads = np.vstack([[0.0, 1.0], ring])
    lower = np.full(mechanism.n_actuators, mechanism.min_tension)
    upper = np.full(mechanism.n_actuators, mechanism.max_tension)
    return Case(
        name="cable-robot-grid",
        description=f"4-cable point robot, {resolution} × {resolution} grid over the frame, tensions in "
        f"[{mechanism.min_tension:g}, {mechanism.max_tension:g}], a unit weight and 8 unit loads",
        mechanism=mechanism,
        points=points,
        layout="grid",
        loads=loads,
        load_labels=(wrench_label((0, 1)),) + ring_labels,
        lower=lower,
        upper=upper,
        grid_axes=axes,
    )


def cable_path(count: int = 501) -> Case:
    """The cable robot on a diagonal across its frame, holding a unit weight, with tension bounds."""
    mechanism = CableRobot4.default()
    points, s = line_path((-0.45, -0.4), (0.45, 0.4), count)
    return Case(
        name="cable-robot-path",
        description=f"4-cable point robot from (−0.45, −0.4) to (0.45, 0.4), w = (0, 1), tensions in "
        f"[{mechanism.min_tension:g}, {mechanism.max_tension:g}]",
        mechanism=mechanism,
        points=points,
        layout="path",
        loads=np.array([[0.0, 1.0]]),
        load_labels=(wrench_label((0, 1)),),
        lower=np.full(4, mechanism.min_tension),
        upper=np.full(4, mechanism.max_tension),
        parameter=s,
    )


@dataclass(frozen=True)
class CaseEntry:
    """A registered case: a factory with no arguments and one line about it."""

    factory: Callable[[], Case]
    description: str


_CASES: dict[str, CaseEntry] = {}


def register_case(name: str, factory: Callable[[], Case], description: str, *, replace: bool = False) -> None:
    """Register a case factory under ``name`` (what ``bench run NAME`` and ``--all`` use)."""
    if not name or not isinstance(name, str):
        raise ValueError(f"a case name must be a non-empty string; got {name!r}")
    if name in _CASES and not replace:
        raise ValueError(f"a case named {name!r} is already registered; pass replace=True to overwrite it")
    _CASES[name] = CaseEntry(factory, description)


def unregister_case(name: str) -> None:
    """Remove a registered case."""
    if name not in _CASES:
        raise KeyError(f"no case named {name!r}; registered: {', '.join(case_names())}")
    del _CASES[name]


def case_names() -> list[str]:
    """Registered case names, in registration order."""
    return list(_CASES)


def describe_case(name: str) -> str:
    """The one-line description of a registered case."""
    return _CASES[name].description


class UnknownCaseError(KeyError):
    """A case name that is not registered; the message lists the valid ones."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name

    def __str__(self) -> str:
        return f"unknown case {self.name!r}; registered cases: {', '.join(case_names())}"


def get_case(name: str) -> Case:
    """Build the registered case ``name``."""
    if name not in _CASES:
        raise UnknownCaseError(name)
    case = _CASES[name].factory()
    if case.name != name:
        raise ValueError(f"the factory registered as {name!r} built a case named {case.name!r}")
    return case


def _register_builtins() -> None:
    builtin: list[tuple[str, Callable[[], Case], str]] = [
        ("paper-horizontal", paper_horizontal, "Fig. 3: dual arm, horizontal path through case A, w = (1, 2)"),
        ("paper-vertical", paper_vertical, "Fig. 4: dual arm, vertical path through cases C, D, B, w = (1, 2)"),
        ("paper-horizontal-limits", paper_horizontal_limits, "Fig. 3's path with |τ| ≤ 1: limits active and infeasible in places"),
        ("paper-vertical-limits", paper_vertical_limits, "Fig. 4's path with |τ| ≤ 1: limits active and infeasible in places"),
        ("paper-workspace", paper_workspace, "dual arm, 200 × 200 workspace grid, w = (1, 2)"),
        ("paper-workspace-ring", paper_workspace_ring, "dual arm, 100 × 100 workspace grid, 8 unit loads around the circle"),
        ("platform-3rrr-path", platform_path, "3-RRR platform (r = 6, d = 3) on a turning path"),
        ("cable-robot-path", cable_path, "4-cable robot on a diagonal, tension bounds"),
        ("cable-robot-grid", cable_grid, "4-cable robot over its frame, tension bounds, 9 loads"),
    ]
    from benchmarks.cable_cases import CABLE_CASES  # they build on this module's helpers
    from benchmarks.spatial_cases import SPATIAL_CASES

    for name, factory, description in builtin + list(CABLE_CASES) + list(SPATIAL_CASES):
        register_case(name, factory, description)


_register_builtins()


def as_limit(value: npt.ArrayLike | None, n_actuators: int, side: str) -> Array | None:
    """A scalar or per-actuator limit as an array (r,), with a clear error otherwise."""
    if value is None:
        return None
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0:
        return np.full(n_actuators, float(array))
    if array.shape != (n_actuators,):
        raise ValueError(f"{side} limits must be a number or {n_actuators} numbers; got {np.asarray(value).tolist()}")
    return array

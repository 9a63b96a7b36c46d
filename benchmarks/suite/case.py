"""A benchmark case: a mechanism, task points (a path or a grid), loads and optional limits, and the helpers that make them.

Sign convention: a load's wrench ``w`` is what the actuators must *supply*
(Γᵀτ = w, eq. 7), i.e. minus the load applied to the object. The paper's
load −i − 2j is therefore w = (1, 2).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms import Kinematics, Mechanism
from benchmarks.suite.schedules import ContactSchedule
from distributors.core.types import Array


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
    time : Array, shape (N,), optional
        The time (s) of each point of a timed path (:mod:`benchmarks.suite.trajectories`); the per-point files carry it.
    inertial : Array, shape (N, d), optional
        The object's inertial wrench along a timed path (:func:`benchmarks.mechanisms.rigid_body.inertial_wrench`):
        with ``dynamics = true``, added to every load beside the weight, so that the loads are m(a − g) and
        Iα + ω × Iω with the disturbances on top.
    grid_coordinates : tuple of int
        The two task coordinates a grid varies (default x and y); the others are fixed.
    characteristic_length : float, optional
        The length (m) that puts the rotational task coordinates in units of length (:meth:`Kinematics.nondimensional`),
        so that the unit of length changes no answer; default the mechanism's documented one
        (:attr:`Mechanism.characteristic_length`).
    schedule : ContactSchedule, optional
        Paths of a chain mechanism: which chain is in contact where, and how contacts are made and broken
        (:mod:`benchmarks.suite.schedules`); Γ, the weight term, the cones and the lifted chains' torques follow it.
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
    time: Array | None = None
    inertial: Array | None = None
    grid_coordinates: tuple[int, int] = (0, 1)
    characteristic_length: float | None = None
    schedule: ContactSchedule | None = None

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
        self._check_timing()
        self._check_actuators()
        self._check_schedule()
        if self.layout == "grid" and self.grid_axes is None:
            raise ValueError(f"case {self.name!r}: a grid needs grid_axes")
        if self.grid_axes is not None and self.grid_axes[0].size * self.grid_axes[1].size != self.points.shape[0]:
            raise ValueError(
                f"case {self.name!r}: grid axes of sizes {[a.size for a in self.grid_axes]} "
                f"do not match {self.points.shape[0]} points"
            )

    @property
    def length(self) -> float | None:
        """The characteristic length this case's statics use (its own, else the mechanism's); None: no scaling."""
        if not self.mechanism.rotational_coordinates:
            return None
        return self.characteristic_length if self.characteristic_length is not None else self.mechanism.characteristic_length

    def kinematics(self, points: Array | None = None, *, parameter: Array | None = None, **options) -> Kinematics:
        """Γ at ``points`` (default the case's; ``ordered`` as :attr:`follow_branch`), in the units of
        :meth:`Kinematics.nondimensional` with :attr:`length`: what the distributors get (with :meth:`wrench`). With a
        :attr:`schedule`, the lifted chains leave the closed chain at each point's path parameter (``parameter``, the
        case's own by default)."""
        options.setdefault("ordered", self.follow_branch)
        kinematics = self.mechanism.gamma(self.points if points is None else points, **options)
        if self.schedule is not None:
            widths = getattr(self.mechanism, "chain_widths", None)
            kinematics = self.schedule.kinematics(kinematics, self.chain_actuators, self._parameter_at(points, parameter), widths)
        length = self.length
        return kinematics if length is None else kinematics.nondimensional(self.mechanism.rotational_coordinates, length)

    @property
    def chain_actuators(self) -> list[int]:
        """The actuated joints of each chain, in order (a mechanism of chains)."""
        return [len(chain.actuated) for chain in getattr(self.mechanism, "chains", ())]

    def _parameter_at(self, points: Array | None, parameter: Array | None) -> Array:
        if points is None or parameter is not None:
            return self.parameter if parameter is None else parameter
        raise ValueError(f"case {self.name!r}: its contacts follow a schedule in s: give the points' path parameter")

    def scheduled_cones(self, cones, parameter: Array | None = None):
        """``cones`` (of the case's points, or of points at ``parameter``) with the schedule's lifted contacts and
        activations; as they are without a schedule."""
        if self.schedule is None or cones is None:
            return cones
        contact_chains = [number for number, chain in enumerate(self.mechanism.chains) if chain.contact != "rigid"]
        return self.schedule.cones(cones, contact_chains, self.parameter if parameter is None else parameter)

    def _check_schedule(self) -> None:
        """A schedule belongs to a path of chains, one entry per chain."""
        if self.schedule is None:
            return
        chains = getattr(self.mechanism, "chains", None)
        if self.layout != "path" or self.parameter is None or chains is None:
            raise ValueError(f"case {self.name!r}: a contact schedule needs a path (with its parameter s) of a mechanism of chains")
        if self.schedule.chain_count != len(chains):
            raise ValueError(
                f"case {self.name!r}: the schedule gives {self.schedule.chain_count} chains; the mechanism has {len(chains)}"
            )
        narrow = [chain.name for chain, width in zip(chains, getattr(self.mechanism, "chain_widths", ())) if width < 6]
        if narrow:
            raise ValueError(
                f"case {self.name!r}: chains {narrow} have fewer than 6 joints (a 2-joint leg, a soft fingertip): their "
                "structure carries wrenches and lifting one would change d along the path; contacts that change are "
                "modelled for chains of 6 joints or more"
            )

    def _check_timing(self) -> None:
        """A timed path's times and inertial wrenches: one per point, times increasing."""
        if self.time is not None and (self.time.shape != (self.points.shape[0],) or not (np.diff(self.time) > 0).all()):
            raise ValueError(f"case {self.name!r}: time must be {self.points.shape[0]} increasing numbers; got {self.time.shape}")
        if self.inertial is not None and self.inertial.shape != self.points.shape:
            raise ValueError(f"case {self.name!r}: inertial must have shape {self.points.shape}; got {self.inertial.shape}")

    def _check_actuators(self) -> None:
        """r ≥ d where the chains fix Γ's d (:func:`~benchmarks.mechanisms.urdf.statics.task_dimension`): one finger
        (3 actuated joints) cannot hold a cube in space, and the distributors would refuse every point of the run."""
        from benchmarks.mechanisms.urdf.statics import task_dimension

        widths = getattr(self.mechanism, "chain_widths", None)
        columns = None if widths is None else task_dimension(widths)
        if columns is not None and self.mechanism.n_actuators < columns:
            raise ValueError(
                f"case {self.name!r}: the chains actuate {self.mechanism.n_actuators} joints in all; holding the object "
                f"needs at least {columns} (r ≥ d): add chains or actuated joints"
            )

    def task_wrench(self, load_index: int, points: Array | None = None, parameter: Array | None = None) -> Array:
        """The wrench w the chains must supply at ``points`` (default: the case's) for load ``load_index``: the load, with
        :attr:`weight` the object's weight, and with :attr:`inertial` its inertial wrench (shape (N, d) with either,
        else (d,)). At points between the case's (a refined path), the inertial wrench is interpolated linearly in the
        path parameter ``parameter``, as the poses are."""
        wrench = self.loads[load_index]
        if self.weight:
            wrench = wrench[None, :] + self.mechanism.weight_wrench(self.points if points is None else points)
        if self.inertial is not None:
            wrench = wrench + self._inertial_at(points, parameter)
        return wrench

    def _inertial_at(self, points: Array | None, parameter: Array | None) -> Array:
        if points is None or (points.shape == self.points.shape and np.array_equal(points, self.points)):
            return self.inertial
        if parameter is None or self.parameter is None:
            raise ValueError(f"case {self.name!r}: a timed load between the case's points needs their path parameter s")
        return np.column_stack([np.interp(parameter, self.parameter, column) for column in self.inertial.T])

    def wrench(
        self, load_index: int, points: Array | None = None, kinematics: Kinematics | None = None, parameter: Array | None = None
    ) -> Array:
        """The right-hand side of Γᵀτ = ŵ that the distributors get for load ``load_index`` at ``points``.

        It is :meth:`task_wrench`, and where the mechanism's chains have weight or are not square
        (:attr:`Mechanism.adds_to_wrench`), that moved through ``kinematics`` (Γ's at the same points,
        :meth:`Kinematics.supplied`), which such a mechanism needs.
        """
        wrench = self.task_wrench(load_index, points, parameter)
        if kinematics is not None and kinematics.adds_to_wrench:
            return kinematics.supplied(wrench)
        if kinematics is None and (self.mechanism.adds_to_wrench or self.length is not None):
            raise ValueError(
                f"case {self.name!r}: {self.mechanism.name}'s Γᵀτ = ŵ takes the kinematics of the same points (the "
                "chains' own weight or self-motions, or the characteristic length's units): pass them (Case.kinematics)"
            )
        return wrench

    def every(self, step: int) -> Case:
        """The case at every ``step``-th point of its path (its times and inertial wrenches with them): a shorter run of
        the same problem."""
        if self.layout != "path":
            raise ValueError(f"case {self.name!r}: only a path can be thinned; it is a {self.layout}")
        rows = slice(None, None, int(step))
        thinned = {"points": self.points[rows], "parameter": None if self.parameter is None else self.parameter[rows]}
        thinned["time"] = None if self.time is None else self.time[rows]
        thinned["inertial"] = None if self.inertial is None else self.inertial[rows]
        return replace(self, **thinned)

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
    x_range: tuple[float, float, int],
    y_range: tuple[float, float, int],
    fixed: Sequence[float] = (),
    coordinates: tuple[int, int] = (0, 1),
) -> tuple[Array, tuple[Array, Array]]:
    """A regular grid over two task coordinates (default x and y; C order, the second slowest), the others held at
    ``fixed`` in their order."""
    x = np.linspace(*x_range[:2], int(x_range[2]))
    y = np.linspace(*y_range[:2], int(y_range[2]))
    xx, yy = np.meshgrid(x, y)
    task_dim = 2 + len(fixed)
    if len(set(coordinates)) != 2 or not all(0 <= axis < task_dim for axis in coordinates):
        raise ValueError(f"a grid varies two different coordinates of {task_dim}; got {coordinates}")
    others = iter(float(value) for value in fixed)
    columns = []
    for axis in range(task_dim):
        if axis in coordinates:
            columns.append(xx.ravel() if axis == coordinates[0] else yy.ravel())
        else:
            columns.append(np.full(xx.size, next(others)))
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

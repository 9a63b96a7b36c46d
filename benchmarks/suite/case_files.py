"""User cases from TOML files (``bench run my_cases.toml``).

A file holds one or more ``[[case]]`` tables::

    [[case]]
    name = "long-arms"                    # letters, digits, . _ + -
    description = "the paper's path with a longer arm 2"
    mechanism = "dual-arm-2r"             # dual-arm-2r | platform-3rrr | cable-robot | cable-platform | urdf-chains
    parameters = { lengths = [1.0, 1.4, 1.8, 1.25] }   # the mechanism's constructor arguments
    path = { start = [-0.5, 0.1], end = [0.5, 0.1], points = 1001, follow_branch = true }
    # or a timed path: path = { waypoints = [[...], [...], [...]], durations = [1.0, 2.0], time_step = 0.01 }
    #   (quintic, rest to rest), path = { start = [...], end = [...], duration = 1.0 }, or path = { csv = "traj.csv" }
    # or: grid = { x = [-1.0, 1.0, 101], y = [-1.0, 1.0, 101], fixed = [] }   (any two coordinates: yaw = [...], …)
    # dynamics = true                     # a timed path: add the object's inertial wrench along it
    # characteristic_length = 0.3         # the length that puts angles in units of length (default: the mechanism's)
    loads = [[1.0, 2.0]]                  # or: load_ring = 8 (unit loads)
    lower = -1.5                          # optional: a number or one per actuator
    upper = 1.5
    # weight = true                       # cable-platform: add the platform's weight at each pose to every load
    # distributors = ["qp(solver=daqp)", "mu(power=3)"]   # run these too, on this case only, with their options

Every error names the file, the key and what was expected. Nothing in a
file is executed; names become file names only after :func:`check_name`.
"""

from __future__ import annotations

import inspect
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import distributors
from benchmarks.mechanisms import Mechanism, mechanism_types
from benchmarks.mechanisms.spatial import UrdfMechanism
from benchmarks.robots import ROBOTS
from benchmarks.run.folders import SAFE_NAME
from benchmarks.suite.cases import Case, as_limit, case_names, grid_points, line_path, load_ring, wrench_label
from benchmarks.suite.schedules import ContactSchedule, gait
from benchmarks.suite.trajectories import Trajectory, csv_trajectory, waypoint_trajectory

MECHANISM_TYPES: dict[str, type[Mechanism]] = mechanism_types()
"""Mechanism types a case file may name, and the class each one builds: every mechanism module's class that sets its
``case_file_type`` (:func:`benchmarks.mechanisms.mechanism_types`), and those :func:`register_mechanism_type` adds."""

MAX_INSTANCES = 4_000_000
"""Default bound on a case's points × loads (each instance costs about a kB across Γ, τ, the checks and the files)."""

CASE_KEYS = {
    "name",
    "description",
    "mechanism",
    "parameters",
    "path",
    "grid",
    "loads",
    "load_ring",
    "lower",
    "upper",
    "skip",
    "weight",
    "distributors",
    "dynamics",
    "characteristic_length",
    "contacts",
}


class CaseFileError(ValueError):
    """A case file that cannot be read, or a value in it that is not what was expected."""

    def __init__(self, file: str | Path, key: str, expected: str, got: Any = None, *, has_value: bool = True) -> None:
        self.file, self.key, self.expected = str(file), key, expected
        detail = f"; got {got!r}" if has_value else ""
        super().__init__(f"{self.file}: {key}: expected {expected}{detail}")


def register_mechanism_type(name: str, mechanism_class: type[Mechanism], *, replace: bool = False) -> None:
    """Let case files build ``mechanism_class`` under ``mechanism = "name"``."""
    if name in MECHANISM_TYPES and not replace:
        raise ValueError(f"a mechanism type named {name!r} is already registered; pass replace=True to overwrite it")
    MECHANISM_TYPES[name] = mechanism_class


class CaseFileReader:
    """Reads the values of one TOML file, each checked against what its key expects; a mistake is a
    :class:`CaseFileError` that names the file, the key, what was expected and what was found."""

    def __init__(self, file: Path, max_instances: int | None = MAX_INSTANCES) -> None:
        self.file = file
        self.max_instances = max_instances

    def within_bound(self, key: str, what: str, instances: int) -> None:
        """Refuse, before anything is allocated, a case larger than :attr:`max_instances` (None: no bound)."""
        if self.max_instances is not None and instances > self.max_instances:
            raise self.fail(
                key,
                f"at most {self.max_instances:,} instances (points × loads) per case; {what} = {instances:,}. "
                "Raise the bound with --max-instances N (about 1 kB of memory per instance), or split the case",
                None,
                has_value=False,
            )

    def fail(self, key: str, expected: str, got: Any = None, *, has_value: bool = True) -> CaseFileError:
        return CaseFileError(self.file, key, expected, got, has_value=has_value)

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(key, "a finite number", value)
        return float(value)

    def integer(self, value: Any, key: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(key, f"an integer ≥ {minimum}", value)
        return value

    def vector(self, value: Any, key: str, length: int | None = None) -> list[float]:
        if not isinstance(value, list) or (length is not None and len(value) != length) or not value:
            raise self.fail(key, f"a list of {length} numbers" if length else "a non-empty list of numbers", value)
        return [self.number(item, f"{key}[{index}]") for index, item in enumerate(value)]

    def table(self, value: Any, key: str) -> Mapping[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, "a table", value)
        return value


def _as_constructor_value(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_as_constructor_value(item) for item in value)
    return value


def _with_urdf_beside(file: Path, chain: Any) -> Any:
    """A chain table whose relative ``urdf`` path is taken from the case file's folder (shipped model names stay)."""
    if not isinstance(chain, Mapping) or not isinstance(chain.get("urdf"), str) or chain["urdf"] in ROBOTS:
        return chain
    path = Path(chain["urdf"])
    return {**chain, "urdf": str(path if path.is_absolute() else file.parent / path)}


def _mechanism(reader: CaseFileReader, entry: Mapping[str, Any], key: str) -> Mechanism:
    kind = entry.get("mechanism")
    if kind not in MECHANISM_TYPES:
        raise reader.fail(
            f"{key}.mechanism", f"one of {', '.join(repr(name) for name in MECHANISM_TYPES)}", kind, has_value=kind is not None
        )
    mechanism_class = MECHANISM_TYPES[kind]
    parameters = reader.table(entry.get("parameters", {}), f"{key}.parameters")
    allowed = [name for name in inspect.signature(mechanism_class.__init__).parameters if name not in ("self", "name")]
    for name in parameters:
        if name not in allowed:
            raise reader.fail(f"{key}.parameters.{name}", f"a parameter of {kind}: one of {', '.join(allowed)}", name)
    values = {name: _as_constructor_value(value) for name, value in parameters.items()}
    if mechanism_class is UrdfMechanism:  # a URDF path is relative to the case file
        values["chains"] = [_with_urdf_beside(reader.file, chain) for chain in values.get("chains", ())]
    try:
        return mechanism_class(**values)
    except (TypeError, ValueError) as error:
        raise reader.fail(f"{key}.parameters", f"valid {kind} parameters ({error})", dict(parameters)) from error


@dataclass
class _Placement:
    """Where a case's points come from: the layout, the points, s, the grid's axes, branch following, and for a timed
    path its trajectory (:mod:`benchmarks.suite.trajectories`)."""

    layout: str
    points: np.ndarray
    parameter: np.ndarray | None = None
    grid_axes: tuple | None = None
    follow: bool = False
    trajectory: Trajectory | None = None
    grid_coordinates: tuple[int, int] = (0, 1)


PATH_KEYS = {"start", "end", "points", "follow_branch", "duration", "waypoints", "durations", "time_step", "csv"}


def _points(reader: CaseFileReader, entry: dict[str, Any], key: str, mechanism: Mechanism) -> _Placement:
    """The case's points from its ``path`` or ``grid`` table."""
    task_dim = mechanism.task_dim
    if ("path" in entry) == ("grid" in entry):
        raise reader.fail(key, "exactly one of 'path' and 'grid'", sorted(k for k in ("path", "grid") if k in entry))
    if "path" in entry:
        path = reader.table(entry["path"], f"{key}.path")
        for name in path:
            if name not in PATH_KEYS:
                raise reader.fail(f"{key}.path.{name}", f"one of the path keys {', '.join(sorted(PATH_KEYS))}", name)
        follow = path.get("follow_branch", True)
        if not isinstance(follow, bool):
            raise reader.fail(f"{key}.path.follow_branch", "true or false", follow)
        trajectory = _timed_path(reader, path, f"{key}.path", mechanism)
        if trajectory is not None:
            reader.within_bound(f"{key}.path", "points", len(trajectory.poses))
            return _Placement("path", trajectory.poses, trajectory.parameter, None, follow, trajectory)
        start = reader.vector(path.get("start"), f"{key}.path.start", task_dim)
        end = reader.vector(path.get("end"), f"{key}.path.end", task_dim)
        count = reader.integer(path.get("points", 201), f"{key}.path.points", 2)
        reader.within_bound(f"{key}.path.points", "points", count)
        points, parameter = line_path(start, end, count)
        return _Placement("path", points, parameter, None, follow)
    return _grid(reader, reader.table(entry["grid"], f"{key}.grid"), f"{key}.grid", mechanism)


def _timed_path(reader: CaseFileReader, path: dict[str, Any], key: str, mechanism: Mechanism) -> Trajectory | None:
    """A timed path: ``waypoints`` with ``durations``, ``start``/``end`` with a ``duration`` (quintic, rest to rest,
    sampled every ``time_step``, default 0.01 s as CASPR's), or a ``csv`` file beside the case file; None for an
    untimed straight line."""
    task_dim = mechanism.task_dim
    if "csv" in path:
        name = path["csv"]
        if not isinstance(name, str):
            raise reader.fail(f"{key}.csv", "the name of a CSV file beside the case file", name)
        try:
            return csv_trajectory((reader.file.parent / name).resolve(), mechanism.coordinate_names)
        except ValueError as error:
            raise reader.fail(f"{key}.csv", f"a CSV trajectory ({error})", name) from None
    if "waypoints" not in path and "duration" not in path:
        return None
    step = reader.number(path.get("time_step", 0.01), f"{key}.time_step")
    if "waypoints" in path:
        waypoints = path["waypoints"]
        if not isinstance(waypoints, list) or len(waypoints) < 2:
            raise reader.fail(f"{key}.waypoints", f"a list of at least 2 poses of {task_dim} numbers", waypoints)
        poses = [reader.vector(pose, f"{key}.waypoints[{index}]", task_dim) for index, pose in enumerate(waypoints)]
        durations = path.get("durations")
        if not isinstance(durations, list) or len(durations) != len(poses) - 1:
            raise reader.fail(f"{key}.durations", f"{len(poses) - 1} durations (s), one per segment", durations)
        durations = [reader.number(value, f"{key}.durations[{index}]") for index, value in enumerate(durations)]
    else:
        poses = [reader.vector(path.get(side), f"{key}.{side}", task_dim) for side in ("start", "end")]
        durations = [reader.number(path.get("duration"), f"{key}.duration")]
    try:
        return waypoint_trajectory(poses, durations, step)
    except ValueError as error:
        raise reader.fail(key, f"a timed path ({error})", None, has_value=False) from None


def _grid(reader: CaseFileReader, grid: dict[str, Any], key: str, mechanism: Mechanism) -> _Placement:
    """A grid over any two task coordinates (``x = [start, stop, count]``, ``yaw = [...]``), the others ``fixed``."""
    task_dim, names = mechanism.task_dim, mechanism.coordinate_names
    varied = [name for name in grid if name != "fixed"]
    unknown = [name for name in varied if name not in names]
    if not unknown and len(varied) < 2:  # one axis given: the other of x and y is the one missing
        missing = next(name for name in names[:2] + names if name not in varied)
        raise reader.fail(f"{key}.{missing}", "[start, stop, count]", None, has_value=False)
    if unknown or len(varied) != 2:
        raise reader.fail(key, f"two of the coordinates {', '.join(names)} (and 'fixed' for the others)", sorted(grid))
    coordinates = tuple(sorted(names.index(name) for name in varied))
    axes = []
    for axis in coordinates:
        values = grid[names[axis]]
        if not isinstance(values, list) or len(values) != 3:
            raise reader.fail(f"{key}.{names[axis]}", "[start, stop, count]", values)
        low, high = reader.number(values[0], f"{key}.{names[axis]}[0]"), reader.number(values[1], f"{key}.{names[axis]}[1]")
        axes.append((low, high, reader.integer(values[2], f"{key}.{names[axis]}[2]", 1)))
    reader.within_bound(key, f"{axes[0][2]:,} × {axes[1][2]:,} points", axes[0][2] * axes[1][2])
    fixed = reader.vector(grid.get("fixed"), f"{key}.fixed", task_dim - 2) if task_dim > 2 else []
    points, grid_axes = grid_points(axes[0], axes[1], fixed, coordinates)
    return _Placement("grid", points, None, grid_axes, False, None, coordinates)


def _loads(reader: CaseFileReader, entry: dict[str, Any], key: str, task_dim: int):
    """The case's loads (L, d) and their labels, from ``loads`` or ``load_ring``."""
    if ("loads" in entry) == ("load_ring" in entry):
        raise reader.fail(key, "exactly one of 'loads' and 'load_ring'", sorted(k for k in ("loads", "load_ring") if k in entry))
    if "loads" in entry:
        loads_value = entry["loads"]
        if not isinstance(loads_value, list) or not loads_value:
            raise reader.fail(f"{key}.loads", f"a list of loads, each a list of {task_dim} numbers", loads_value)
        loads = np.array([reader.vector(load, f"{key}.loads[{index}]", task_dim) for index, load in enumerate(loads_value)])
        return loads, tuple(wrench_label(load) for load in loads)
    if task_dim != 2:
        raise reader.fail(f"{key}.load_ring", "'loads' instead: a ring of loads is planar (d = 2)", entry["load_ring"])
    count = reader.integer(entry["load_ring"], f"{key}.load_ring", 1)
    reader.within_bound(f"{key}.load_ring", "loads", count)
    return load_ring(count)


def _limit(reader: CaseFileReader, value: Any, key: str, n_actuators: int, side: str):
    """One side of the limits: None, a number for every actuator, or a list of r numbers."""
    if value is None:
        return None
    if isinstance(value, list):
        reader.vector(value, key, n_actuators)
    elif isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
        raise reader.fail(key, f"a number or a list of {n_actuators} numbers", value)
    return as_limit(value, n_actuators, side)


def _requested_distributors(reader: CaseFileReader, value: Any, key: str) -> tuple[str, ...]:
    """A case's own distributors: names or specs with options, each canonical (options sorted) and checked to build."""
    expected = 'a list of distributor names or specs with options, such as ["qp(solver=daqp)", "mu(power=3)"]'
    if not isinstance(value, list) or not all(isinstance(item, str) for item in value):
        raise reader.fail(key, expected, value)
    requested = []
    for item in value:
        try:
            spec = distributors.spec_name(*distributors.parse_spec(item))
        except (distributors.DistributorError, ValueError) as error:
            raise reader.fail(key, f"{expected} ({error})", item) from None
        if not distributors.known(spec):
            raise reader.fail(key, f"options that {distributors.parse_spec(spec)[0]!r} takes", item)
        requested.append(spec)
    return tuple(dict.fromkeys(requested))


def _case_limits(reader: CaseFileReader, entry: Any, key: str, mechanism: Mechanism) -> dict[str, np.ndarray | None]:
    """The case's ``lower`` and ``upper``; each side it does not give is the mechanism's own where it has one (a cable
    robot's tension bounds), so that giving a floor alone keeps the robot's max_tension."""
    limits = {side: _limit(reader, entry.get(side), f"{key}.{side}", mechanism.n_actuators, side) for side in ("lower", "upper")}
    own = mechanism.default_limits()
    for side, bound in zip(("lower", "upper"), own if own is not None else ()):
        if side not in entry:
            limits[side] = np.asarray(bound, dtype=float)
    return limits


def case_from_table(reader: CaseFileReader, entry: Any, key: str) -> Case:
    """The :class:`~benchmarks.suite.case.Case` of one ``[[case]]`` table (``key`` names it in errors), checked whole."""
    entry = reader.table(entry, key)
    for name in entry:
        if name not in CASE_KEYS:
            raise reader.fail(f"{key}.{name}", f"one of the case keys {', '.join(sorted(CASE_KEYS))}", name)
    name = entry.get("name")
    if not isinstance(name, str) or not SAFE_NAME.match(name):
        raise reader.fail(
            f"{key}.name", "a name of letters, digits and . _ + - (not starting with . _ + -)", name, has_value=name is not None
        )
    description = entry.get("description", f"user case from {reader.file.name}")
    if not isinstance(description, str):
        raise reader.fail(f"{key}.description", "a string", description)
    mechanism = _mechanism(reader, entry, key)
    task_dim = mechanism.task_dim

    placement = _points(reader, entry, key, mechanism)
    loads, labels = _loads(reader, entry, key, task_dim)
    reader.within_bound(key, f"{len(placement.points):,} points × {len(loads):,} loads", len(placement.points) * len(loads))
    limits = _case_limits(reader, entry, key, mechanism)
    skip = reader.table(entry.get("skip", {}), f"{key}.skip")
    for distributor, reason in skip.items():
        if distributor not in distributors.names():
            expected = f"a registered distributor ({', '.join(distributors.names())})"
            raise reader.fail(f"{key}.skip.{distributor}", expected, distributor)
        if not isinstance(reason, str):
            raise reader.fail(f"{key}.skip.{distributor}", "a reason (a string)", reason)
    weight = entry.get("weight", False)
    if not isinstance(weight, bool):
        raise reader.fail(f"{key}.weight", "true or false", weight)
    if weight and type(mechanism).weight_wrench is Mechanism.weight_wrench:
        raise reader.fail(f"{key}.weight", f"false: {entry.get('mechanism')} has no modelled mass", weight)
    requested = _requested_distributors(reader, entry.get("distributors", []), f"{key}.distributors")
    inertial = _dynamics(reader, entry, key, mechanism, placement)
    length = _length(reader, entry, key)
    schedule = _schedule(reader, entry, key)
    timed = placement.trajectory
    try:
        return Case(
            name=name,
            description=description,
            mechanism=mechanism,
            points=placement.points,
            layout=placement.layout,
            loads=loads,
            load_labels=labels,
            lower=limits["lower"],
            upper=limits["upper"],
            parameter=placement.parameter,
            grid_axes=placement.grid_axes,
            follow_branch=placement.follow,
            skip=dict(skip),
            weight=weight,
            distributors=requested,
            time=None if timed is None else timed.time,
            inertial=inertial,
            grid_coordinates=placement.grid_coordinates,
            characteristic_length=length,
            schedule=schedule,
        )
    except ValueError as error:
        raise reader.fail(key, f"a consistent case ({error})", None, has_value=False) from error


def _schedule(reader: CaseFileReader, entry: dict[str, Any], key: str) -> ContactSchedule | None:
    """``[case.contacts]``: ``lifted`` (per chain, a list of [s0, s1] intervals) or ``gait`` (a table of ``chains``,
    ``cycles``, ``duty`` and ``phases``), and ``window`` (default 0: instant switches); None without the table."""
    if "contacts" not in entry:
        return None
    where = f"{key}.contacts"
    table = reader.table(entry["contacts"], where)
    unknown = sorted(set(table) - {"lifted", "gait", "window"})
    if unknown or ("lifted" in table) == ("gait" in table):
        raise reader.fail(where, "exactly one of 'lifted' and 'gait', and optionally 'window'", sorted(table))
    window = reader.number(table.get("window", 0.0), f"{where}.window")
    try:
        if "lifted" in table:
            lifted = table["lifted"]
            if not isinstance(lifted, list):
                raise reader.fail(f"{where}.lifted", "a list per chain of [s0, s1] intervals", lifted)
            return ContactSchedule(tuple(tuple(tuple(interval) for interval in chain) for chain in lifted), window)
        pattern = reader.table(table["gait"], f"{where}.gait")
        chains = reader.integer(pattern.get("chains"), f"{where}.gait.chains", 1)
        phases = reader.vector(pattern.get("phases"), f"{where}.gait.phases", chains)
        cycles = reader.number(pattern.get("cycles", 1.0), f"{where}.gait.cycles")
        return gait(chains, cycles, reader.number(pattern.get("duty"), f"{where}.gait.duty"), phases, window)
    except (TypeError, ValueError) as error:
        if isinstance(error, CaseFileError):
            raise
        raise reader.fail(where, f"a valid contact schedule ({error})", None, has_value=False) from error


def _length(reader: CaseFileReader, entry: dict[str, Any], key: str) -> float | None:
    """The case's ``characteristic_length``, a length > 0 (None: the mechanism's)."""
    length = entry.get("characteristic_length")
    if length is not None and (isinstance(length, bool) or not isinstance(length, int | float) or not length > 0):
        raise reader.fail(f"{key}.characteristic_length", "a length > 0 (in the case's unit of length)", length)
    return None if length is None else float(length)


def _dynamics(reader: CaseFileReader, entry: dict[str, Any], key: str, mechanism: Mechanism, placement: _Placement):
    """The inertial wrench along a timed path with ``dynamics = true`` (None without)."""
    dynamics = entry.get("dynamics", False)
    if not isinstance(dynamics, bool):
        raise reader.fail(f"{key}.dynamics", "true or false", dynamics)
    if not dynamics:
        return None
    timed = placement.trajectory
    if timed is None:
        raise reader.fail(f"{key}.dynamics", "false, or a timed path (waypoints and durations, a duration, or a csv)", True)
    try:
        return mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations)
    except ValueError as error:
        raise reader.fail(f"{key}.dynamics", f"false ({error})", True) from None


def load_case_file(path: str | Path, *, max_instances: int | None = MAX_INSTANCES) -> list[Case]:
    """Every case in the TOML file at ``path``.

    ``max_instances`` bounds each case's points × loads (None: no bound); a
    larger case is refused before its points are made.

    Raises
    ------
    CaseFileError
        The file cannot be read or parsed, or a value is missing or of the
        wrong type; the message names the file, the key and what was expected.
    """
    reader = CaseFileReader(Path(path), max_instances)
    try:
        return _cases(reader, read_toml(reader))
    except RecursionError:  # a table nested thousands deep: bad input, not a crash
        raise reader.fail("(syntax)", "TOML nested less deeply (reading it ran out of stack)", None, has_value=False) from None


def read_toml(reader: CaseFileReader) -> dict[str, Any]:
    """The TOML document of ``reader.file``; a CaseFileError for a file that cannot be read or parsed."""
    try:
        return tomllib.loads(reader.file.read_text(encoding="utf-8"))
    except OSError as error:
        raise reader.fail("(file)", "a readable file", error.strerror or str(error)) from error
    except UnicodeDecodeError as error:
        raise reader.fail("(file)", "UTF-8 text", str(error)) from error
    except tomllib.TOMLDecodeError as error:
        raise reader.fail("(syntax)", "valid TOML", str(error)) from error
    except RecursionError:
        raise reader.fail("(syntax)", "TOML nested less deeply (the parser ran out of stack)", None, has_value=False) from None


def _cases(reader: CaseFileReader, data: dict[str, Any]) -> list[Case]:
    entries = data.get("case")
    if isinstance(entries, dict):
        entries = [entries]
    if not isinstance(entries, list) or not entries:
        raise reader.fail("case", "one or more [[case]] tables", entries, has_value=entries is not None)
    unknown = sorted(set(data) - {"case"})
    if unknown:
        raise reader.fail(unknown[0], "only [[case]] tables at the top level", unknown[0])
    cases = [case_from_table(reader, entry, f"case[{index}]") for index, entry in enumerate(entries)]
    for index, case in enumerate(cases):
        if case.name in case_names():  # the paper's claims are measured on the built-in cases, by name
            raise reader.fail(f"case[{index}].name", "a name that is not a built-in case's (see bench list)", case.name)
    names = [case.name for case in cases]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise reader.fail("case.name", "a different name for each case", repeated)
    return cases

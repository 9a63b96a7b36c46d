"""Timed paths: waypoints joined by a stated time law, or a trajectory read from a CSV file.

A waypoint path stops at every waypoint and moves between two of them along the straight segment with the quintic
rest-to-rest law s(u) = 10u³ − 15u⁴ + 6u⁵, u = (t − t₀)/T, which has zero velocity and acceleration at both ends:
the law of CASPR's ``quintic_spline_trajectory`` between points whose ``q_dot`` and ``q_ddot`` are zero, as in every
trajectory file of the robots here. It is sampled every ``time_step`` seconds (CASPR's ``time_step``), each waypoint
once. A CSV trajectory gives ``t`` and the pose coordinates; its velocities and accelerations are second-order finite
differences in t (``numpy.gradient``), stated here because the file gives positions only.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from distributors.core.types import Array


@dataclass(frozen=True)
class Trajectory:
    """Poses with their times, velocities and accelerations (of the pose coordinates), and the path parameter s."""

    time: Array
    poses: Array
    velocities: Array
    accelerations: Array

    @property
    def parameter(self) -> Array:
        """s ∈ [0, 1]: the time over the duration."""
        span = self.time[-1] - self.time[0]
        return (self.time - self.time[0]) / span if span > 0 else np.zeros_like(self.time)


def quintic(u: Array) -> tuple[Array, Array, Array]:
    """s(u) = 10u³ − 15u⁴ + 6u⁵ and its first and second derivatives in u."""
    return 10 * u**3 - 15 * u**4 + 6 * u**5, 30 * u**2 - 60 * u**3 + 30 * u**4, 60 * u - 180 * u**2 + 120 * u**3


def waypoint_trajectory(waypoints, durations, time_step: float) -> Trajectory:
    """Rest-to-rest quintic segments through ``waypoints`` (K, d), segment k lasting ``durations[k]`` seconds, sampled
    every ``time_step`` seconds (a segment takes round(T / step) steps, so its end lands on a waypoint)."""
    waypoints = np.asarray(waypoints, dtype=np.float64)
    durations = np.asarray(durations, dtype=np.float64).reshape(-1)
    if waypoints.ndim != 2 or len(waypoints) < 2:
        raise ValueError(f"waypoints must be at least 2 poses; got shape {waypoints.shape}")
    if len(durations) != len(waypoints) - 1 or not (np.isfinite(durations).all() and (durations > 0).all()):
        raise ValueError(f"durations must be {len(waypoints) - 1} numbers > 0 (one per segment); got {durations.tolist()}")
    if not (np.isfinite(time_step) and time_step > 0):
        raise ValueError(f"time_step must be a number > 0; got {time_step!r}")
    times, poses, velocities, accelerations = [], [], [], []
    start_time = 0.0
    for number, duration in enumerate(durations):
        steps = max(1, int(round(duration / time_step)))
        u = np.linspace(0.0, 1.0, steps + 1)[(1 if number else 0) :]
        s, ds, dds = quintic(u)
        delta = waypoints[number + 1] - waypoints[number]
        times.append(start_time + u * duration)
        poses.append(waypoints[number] + s[:, None] * delta)
        velocities.append(ds[:, None] * delta / duration)
        accelerations.append(dds[:, None] * delta / duration**2)
        start_time += duration
    return Trajectory(*(np.concatenate(parts) for parts in (times, poses, velocities, accelerations)))


def csv_trajectory(path: str | Path, coordinates: tuple[str, ...]) -> Trajectory:
    """A trajectory from a CSV file with a header: ``t`` and every one of ``coordinates``; t strictly increasing."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as error:
        raise ValueError(f"trajectory: cannot read {str(path)!r} ({error.strerror or error})") from None
    needed = ("t", *coordinates)
    if not rows or any(name not in rows[0] for name in needed):
        found = list(rows[0]) if rows else []
        raise ValueError(f"trajectory {path.name}: needs columns {list(needed)}; got {found}")
    try:
        table = np.array([[float(row[name]) for name in needed] for row in rows])
    except (TypeError, ValueError) as error:
        raise ValueError(f"trajectory {path.name}: every value must be a number ({error})") from None
    if len(table) < 3 or not np.isfinite(table).all():
        raise ValueError(f"trajectory {path.name}: needs at least 3 rows of finite numbers; got {len(table)}")
    time = table[:, 0]
    if not (np.diff(time) > 0).all():
        raise ValueError(f"trajectory {path.name}: t must increase strictly from row to row")
    poses = table[:, 1:]
    velocities = np.gradient(poses, time, axis=0, edge_order=2)
    return Trajectory(time, poses, velocities, np.gradient(velocities, time, axis=0, edge_order=2))

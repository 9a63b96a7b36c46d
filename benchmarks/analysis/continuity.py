"""Jumps (C⁰ breaks) and kinks (C¹ breaks) along a path, each confirmed by sampling a window around it more finely.

A candidate is found on the case's own sampling (:func:`benchmarks.analysis.metrics.discontinuities`,
:func:`benchmarks.analysis.metrics.kinks`). Sampling alone cannot tell a jump from a
steep but smooth change, or a kink from a tight curve, so each candidate is
resampled: the path is refined :data:`REFINEMENT` times within
:data:`WINDOW` intervals on each side, Γ is computed there and the
distributor run again. A true jump keeps its size (the largest fine step is
still the coarse one); a smooth change shrinks with the spacing. Likewise a
kink keeps its change of slope, and a curve's shrinks. A candidate is
confirmed when its fine measure is at least :data:`KEEPS` of its coarse one.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any

import numpy as np

import distributors
from benchmarks.analysis import metrics
from benchmarks.mechanisms import Kinematics
from benchmarks.run.prepare import PreparedCase
from distributors.core.problem import Array

REFINEMENT = 8
"""Fine points per coarse interval in a window."""

WINDOW = 3
"""Coarse intervals on each side of a candidate that are resampled."""

KEEPS = 0.5
"""A candidate is confirmed when its fine measure is at least this share of its coarse one (a smooth feature gives
about 1/REFINEMENT)."""

MERGE = 2
"""Candidates closer than this many points are one feature (a kink seen at both ends of a bridged point)."""


@dataclass(frozen=True)
class Feature:
    """A candidate break of a path: 'jump' or 'kink', where (s), its coarse and fine measures, and the verdict."""

    kind: str
    s: float
    coarse: float
    fine: float
    confirmed: bool


def _clusters(indices: np.ndarray) -> list[list[int]]:
    groups: list[list[int]] = []
    for index in sorted(int(i) for i in indices):
        if groups and index - groups[-1][-1] <= MERGE:
            groups[-1].append(index)
        else:
            groups.append([index])
    return groups


def _fine_path(prepared: PreparedCase, start: int, stop: int) -> tuple[Array, Array]:
    """Points and s of the path refined between coarse points ``start`` and ``stop`` (linear between neighbours)."""
    case = prepared.case
    coarse = np.arange(start, stop + 1, dtype=float)
    fine = np.linspace(start, stop, (stop - start) * REFINEMENT + 1)
    points = np.column_stack([np.interp(fine, coarse, case.points[start : stop + 1, axis]) for axis in range(case.points.shape[1])])
    return points, np.interp(fine, coarse, case.parameter[start : stop + 1])


def _fine_window(prepared: PreparedCase, start: int, stop: int, load_index: int = 0) -> tuple[Array, Array, Kinematics, Any]:
    """The refined points, s, kinematics and friction cones of a window, from refined coarse intervals.

    Each coarse interval is refined once per prepared case, for every window, load and method that covers it:
    the windows of different methods and loads overlap (the same break seen by many), and the kinematics of the
    fine points (inverse kinematics, for the spatial mechanisms) cost more than the methods' answers. Intervals
    not refined yet are refined in contiguous runs, each on the branch (``elbows``) of the coarse path at its start.
    """
    missing = [interval for interval in range(start, stop) if interval not in prepared.windows]
    for first, last in _runs(missing):
        points, parameter = _fine_path(prepared, first, last + 1)
        kinematics = _fine_kinematics(prepared, first, points)
        for interval in range(first, last + 1):
            rows = slice((interval - first) * REFINEMENT, (interval - first + 1) * REFINEMENT + 1)
            prepared.windows[interval] = (points[rows], parameter[rows], kinematics.rows(rows))
    pieces = [prepared.windows[interval] for interval in range(start, stop)]
    # neighbouring intervals share an end point: every piece but the last gives its first REFINEMENT points
    own = [slice(0, REFINEMENT)] * (len(pieces) - 1) + [slice(0, REFINEMENT + 1)]
    points = np.concatenate([piece[0][rows] for piece, rows in zip(pieces, own)])
    parameter = np.concatenate([piece[1][rows] for piece, rows in zip(pieces, own)])
    kinematics = Kinematics.joined([piece[2].rows(rows) for piece, rows in zip(pieces, own)])
    mechanism = prepared.case.mechanism
    wrench = prepared.case.task_wrench(load_index, points, parameter) if mechanism.cones_depend_on_load else None
    return points, parameter, kinematics, mechanism.friction_cones(kinematics, points, wrench)


def _runs(indices: list[int]) -> list[tuple[int, int]]:
    """(first, last) of each run of consecutive integers in the sorted ``indices``."""
    runs: list[tuple[int, int]] = []
    for index in indices:
        if runs and index == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], index)
        else:
            runs.append((index, index))
    return runs


def _fine_kinematics(prepared: PreparedCase, first: int, points: Array) -> Kinematics:
    """The mechanism's kinematics at refined ``points`` that start at coarse point ``first``, on its branch there."""
    case = prepared.case
    options = {}
    elbow = prepared.kinematics.elbow
    if elbow.size and "elbows" in inspect.signature(case.mechanism.gamma).parameters:
        options["elbows"] = tuple(int(sign) for sign in elbow[first])  # the branch the coarse path is on here
    return case.kinematics(points, **options)


def _fine_torques(prepared: PreparedCase, distributor: distributors.Distributor, load_index: int, start: int, stop: int):
    case = prepared.case
    points, parameter, kinematics, cones = _fine_window(prepared, start, stop, load_index)
    result = distributor.distribute(
        kinematics.gamma, case.wrench(load_index, points, kinematics, parameter), case.lower, case.upper, cones=cones
    )
    return np.where(result.answered[:, None], result.torques, np.nan), parameter


def _measure(kind: str, torques: Array, parameter: Array) -> float:
    """The largest step (jump) or change of slope (kink) of a stretch of path; 0 where there is nothing to measure."""
    if kind == "jump":
        steps = metrics.path_steps(torques)
        return float(steps.size.max()) if steps.size.size else 0.0
    where, change = metrics.slope_changes(torques, parameter)
    steps = metrics.path_steps(torques)
    near_jump = set()
    for jump in metrics.discontinuities(torques).tolist():  # a jump's two ends are the jump's, not kinks
        near_jump.add(jump)
        near_jump.update(steps.end[steps.start == jump].tolist())
    kept = np.array([index not in near_jump for index in where.tolist()], dtype=bool)
    return float(change[kept].max()) if kept.any() else 0.0


def features(prepared: PreparedCase, name: str, load_index: int, torques: Array) -> list[Feature]:
    """The candidate jumps and kinks of ``name``'s torques on a path case, each with its verdict after refinement.

    A distributor whose answer depends on the points before it
    (``needs_ordered_batch``) cannot be restarted inside a window: its
    candidates are reported unrefined, as confirmed; so are those of a case whose contacts follow a schedule, where
    the jumps at the switches are what the case measures (:mod:`benchmarks.analysis.transitions`).
    """
    case = prepared.case
    if case.layout != "path" or case.parameter is None:
        return []
    parameter = case.parameter
    jumps = metrics.discontinuities(torques)
    coarse_steps = metrics.path_steps(torques)
    step_of = dict(zip(coarse_steps.start.tolist(), coarse_steps.size.tolist()))
    kink_at, changes = metrics.slope_changes(torques, parameter)
    change_of = dict(zip(kink_at.tolist(), changes.tolist()))
    candidates = [("jump", group, max(step_of[i] for i in group)) for group in _clusters(jumps)]
    candidates += [("kink", group, max(change_of[i] for i in group)) for group in _clusters(metrics.kinks(torques, parameter))]
    if not candidates:
        return []
    try:
        distributor = distributors.get(name)
        ordered = distributor.capabilities.needs_ordered_batch
    except Exception:  # noqa: BLE001 - a distributor that cannot be built again: its candidates stay unrefined
        distributor, ordered = None, True
    if ordered or distributor is None or case.schedule is not None:
        found = [Feature(kind, float(np.mean(parameter[group])), coarse, np.nan, True) for kind, group, coarse in candidates]
        return sorted(found, key=lambda feature: feature.s)
    windows = [(max(group[0] - WINDOW, 0), min(group[-1] + WINDOW + 1, case.count - 1)) for _, group, _ in candidates]
    fine_of = _solved_windows(prepared, distributor, load_index, windows)
    found = []
    for (kind, group, coarse), window in zip(candidates, windows):
        fine = _measure(kind, *fine_of[window])
        found.append(Feature(kind, float(np.mean(parameter[group])), coarse, fine, bool(fine >= KEEPS * coarse)))
    return sorted(found, key=lambda feature: feature.s)


def _solved_windows(
    prepared: PreparedCase, distributor: distributors.Distributor, load_index: int, windows: list[tuple[int, int]]
) -> dict[tuple[int, int], tuple[Array, Array]]:
    """The refined torques and s of each window (start, stop), the windows that overlap solved once as their union.

    The fine points of a window are those of any longer window around it (the
    same multiples of 1/REFINEMENT of a coarse interval), and a distributor
    that is not ``needs_ordered_batch`` answers each point alone; so each
    window is a slice of its union's solution, and neighbouring candidates
    (a jump and the kinks at its ends, the same break under several loads)
    cost one solve.
    """
    unions: list[list[int]] = []
    for start, stop in sorted(set(windows)):
        if unions and start <= unions[-1][1]:
            unions[-1][1] = max(unions[-1][1], stop)
        else:
            unions.append([start, stop])
    solved = {}
    for first, last in unions:
        torques, parameter = _fine_torques(prepared, distributor, load_index, first, last)
        for start, stop in windows:
            if first <= start and stop <= last:
                part = slice((start - first) * REFINEMENT, (stop - first) * REFINEMENT + 1)
                solved[start, stop] = torques[part], parameter[part]
    return solved


def continuity_columns(found: list[Feature]) -> dict[str, object]:
    """The summary columns: confirmed jumps and kinks, counted and placed (s to 3 decimals, ';'-separated)."""
    columns: dict[str, object] = {}
    for kind in ("jump", "kink"):
        confirmed = [feature for feature in found if feature.kind == kind and feature.confirmed]
        columns[f"{kind}s"] = len(confirmed)
        columns[f"{kind}s_at"] = "; ".join(f"{feature.s:.3f}" for feature in confirmed)
    return columns

"""Metrics of a distribution over a case's points: magnitude, smoothness, singularities, gaps.

All functions take plain arrays. Torques are (N, r) with NaN rows where an
instance has no solution; such rows are left out (and a path is bridged over
them, see :func:`path_steps`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.singularities import SINGULAR_THROUGHOUT
from distributors.core.problem import Array

JUMP_FACTOR = 10.0
"""A step counts as a discontinuity when it exceeds this many times the local step."""

JUMP_WINDOW = 4
"""Steps on each side of a step that define its local step (their median)."""

JUMP_FLOOR = 1e-6
"""Steps below this fraction of the peak torque are never discontinuities (round-off)."""

BAND_HALF_WIDTH = 0.02
"""Half-width, in path parameter s, of the band around a singularity crossing."""

NEAR_DISTANCE = 0.1
"""Scale-free distance below which a point counts as near a singularity for the growth fit."""


def point_norms(torques: Array) -> tuple[Array, Array]:
    """‖τ‖∞ and ‖τ‖₂ per point, shape (N,) each; NaN where τ is NaN."""
    finite = np.isfinite(torques).all(axis=-1)
    safe = np.where(finite[..., None], torques, 0.0)
    peak = np.where(finite, np.abs(safe).max(axis=-1, initial=0.0), np.nan)
    norm2 = np.where(finite, np.linalg.norm(safe, axis=-1), np.nan)
    return peak, norm2


def nanmax_or_nan(values: Array) -> float:
    """The largest finite value, NaN if there is none."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else float("nan")


def magnitude(torques: Array) -> dict[str, float]:
    """Peak |τ| (∞-norm over all points), RMS torque over all entries, and mean and max ‖τ‖₂.

    Parameters
    ----------
    torques : Array, shape (N, r)
    """
    peak, norm2 = point_norms(torques)
    finite = np.isfinite(peak)
    if not finite.any():
        return {"peak_torque": np.nan, "rms_torque": np.nan, "mean_norm2": np.nan, "max_norm2": np.nan}
    rows = torques[finite]
    return {
        "peak_torque": float(peak[finite].max()),
        "rms_torque": float(np.sqrt(np.mean(rows**2))),
        "mean_norm2": float(norm2[finite].mean()),
        "max_norm2": float(norm2[finite].max()),
    }


@dataclass(frozen=True)
class PathSteps:
    """Steps between consecutive solved points of a path.

    Attributes
    ----------
    start, end : ndarray of int
        Point indices of each step (end − start > 1 where unsolved points were bridged).
    size : Array
        ‖τ_end − τ_start‖∞ per step.
    per_interval : Array
        size / (end − start): the step per sampling interval.
    """

    start: npt.NDArray[np.intp]
    end: npt.NDArray[np.intp]
    size: Array
    per_interval: Array


def path_steps(torques: Array) -> PathSteps:
    """The steps of a path between consecutive points that have a solution."""
    solved = np.flatnonzero(np.isfinite(torques).all(axis=-1))
    start, end = solved[:-1], solved[1:]
    size = np.abs(torques[end] - torques[start]).max(axis=-1, initial=0.0) if start.size else np.zeros(0)
    return PathSteps(start, end, size, size / np.maximum(end - start, 1))


def discontinuities(
    torques: Array, *, factor: float = JUMP_FACTOR, window: int = JUMP_WINDOW, floor: float = JUMP_FLOOR
) -> npt.NDArray[np.intp]:
    """Steps that are jumps: far larger than the local step predicts.

    A step k (from solved point k to the next) is a jump when its size per
    sampling interval exceeds ``factor`` times the median of the ``window``
    steps on each side of it, and exceeds ``floor`` times the peak torque.
    A continuous curve sampled finely has neighbouring steps of about the
    same size, so its ratio stays near 1, however steep it is; a jump
    keeps its size as the sampling is refined while the local step shrinks.

    Returns
    -------
    ndarray of int
        Index (into the path) of the point before each jump.
    """
    steps = path_steps(torques)
    count = steps.size.size
    if count < 3:
        return np.zeros(0, dtype=np.intp)
    peak = float(np.abs(torques[np.isfinite(torques).all(axis=-1)]).max())
    per_interval = steps.per_interval
    local = neighbour_medians(per_interval, window)
    jumps = (per_interval > floor * peak) & (per_interval > factor * local)
    return steps.start[jumps].astype(np.intp)


def neighbour_medians(values: Array, window: int) -> Array:
    """For each k, the median of the up to 2·``window`` values around values[k], without it (as ``np.median`` gives it:
    NaN if one of them is NaN), for all k at once.

    NaN pads the ends and sorts last, so each row's median is that of its n
    real values, (s[(n−1)//2] + s[n//2]) / 2. Needs at least two values.
    """
    count = values.size
    padded = np.concatenate((np.full(window, np.nan), values, np.full(window, np.nan)))
    neighbours = np.delete(np.lib.stride_tricks.sliding_window_view(padded, 2 * window + 1), window, axis=1)
    index = np.arange(count)
    real = np.minimum(index, window) + np.minimum(count - 1 - index, window)
    has_nan = np.isnan(neighbours).sum(axis=1) > 2 * window - real  # a NaN among the real values, not only the pads
    ordered = np.sort(neighbours, axis=1)
    local = (ordered[index, (real - 1) // 2] + ordered[index, real // 2]) / 2
    local[has_nan] = np.nan
    return local


def slope_changes(torques: Array, parameter: Array) -> tuple[npt.NDArray[np.intp], Array]:
    """At each interior solved point, ‖slope after − slope before‖∞, the slopes taken between solved neighbours.

    Returns the point indices and the changes. A kink keeps its change of
    slope however finely the path is sampled; a smooth curve's shrinks in
    proportion to the spacing (it is about |τ''|·h).
    """
    solved = np.flatnonzero(np.isfinite(torques).all(axis=-1))
    if solved.size < 3:
        return np.zeros(0, dtype=np.intp), np.zeros(0)
    spacing = np.diff(parameter[solved])
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.diff(torques[solved], axis=0) / spacing[:, None]
    return solved[1:-1], np.abs(np.diff(slopes, axis=0)).max(axis=-1)


def kinks(
    torques: Array, parameter: Array, *, factor: float = JUMP_FACTOR, window: int = JUMP_WINDOW, floor: float = JUMP_FLOOR
) -> npt.NDArray[np.intp]:
    """Points where the slope changes far more than it does nearby: candidate kinks (C¹ breaks).

    The rule of :func:`discontinuities`, applied to :func:`slope_changes`:
    more than ``factor`` times the median of the ``window`` changes on each
    side, and more than ``floor`` × peak / (s range) (a change of slope
    that is not noise). Points next to a jump are left to the jump.
    """
    where, change = slope_changes(torques, parameter)
    if change.size < 3:
        return np.zeros(0, dtype=np.intp)
    finite = np.isfinite(torques).all(axis=-1)
    span = float(np.ptp(parameter[finite])) or 1.0
    threshold = floor * float(np.abs(torques[finite]).max()) / span
    jumps = set(discontinuities(torques).tolist())
    with np.errstate(invalid="ignore"):
        candidates = np.flatnonzero((change > threshold) & (change > factor * neighbour_medians(change, window)))
    found = []
    for k in candidates.tolist():
        point = int(where[k])
        before = int(where[k - 1]) if k else point - 1
        if not jumps & {point, before}:  # a jump from before to point, or from point onwards, is not a kink
            found.append(point)
    return np.asarray(found, dtype=np.intp)


def smoothness(torques: Array, parameter: Array) -> dict[str, float]:
    """Total variation, largest jump and where, second-difference roughness, discontinuity count.

    Parameters
    ----------
    torques : Array, shape (N, r)
        Along an ordered path.
    parameter : Array, shape (N,)
        The path parameter s (evenly spaced).

    Returns
    -------
    dict
        ``total_variation`` Σ‖Δτ‖₁ over solved neighbours; ``max_jump``, the
        largest ‖Δτ‖∞, and ``max_jump_s``, the s midway through it;
        ``roughness``, the RMS of ‖Δ²τ‖₂/h² over consecutive solved
        triples (h the spacing of s), an estimate of ‖d²τ/ds²‖;
        ``discontinuities`` from :func:`discontinuities`.
    """
    steps = path_steps(torques)
    result = {"total_variation": np.nan, "max_jump": np.nan, "max_jump_s": np.nan, "roughness": np.nan, "discontinuities": 0}
    if steps.size.size == 0:
        return result
    result["total_variation"] = float(np.abs(torques[steps.end] - torques[steps.start]).sum())
    largest = int(np.argmax(steps.size))
    result["max_jump"] = float(steps.size[largest])
    result["max_jump_s"] = float(0.5 * (parameter[steps.start[largest]] + parameter[steps.end[largest]]))
    finite = np.isfinite(torques).all(axis=-1)
    triple = finite[:-2] & finite[1:-1] & finite[2:]
    if triple.any() and parameter.size > 2:
        spacing = float(parameter[1] - parameter[0])
        second = (torques[2:] - 2 * torques[1:-1] + torques[:-2])[triple]
        result["roughness"] = float(np.sqrt(np.mean(np.sum(second**2, axis=-1))) / spacing**2)
    result["discontinuities"] = int(discontinuities(torques).size)
    return result


def band_peaks(peak: Array, parameter: Array, crossing_s: Array, half_width: float = BAND_HALF_WIDTH) -> tuple[Array, float]:
    """Peak |τ| within ±half_width (in s) of each crossing, and away from every crossing.

    Returns
    -------
    per_crossing : Array, shape (K,)
    away : float
        The peak over points outside every band (NaN if there are none).
    """
    crossing_s = np.asarray(crossing_s, dtype=np.float64)
    near_any = np.zeros(peak.shape, dtype=bool)
    per_crossing = np.full(crossing_s.shape, np.nan)
    for index, position in enumerate(crossing_s):
        near = np.abs(parameter - position) <= half_width
        near_any |= near
        per_crossing[index] = nanmax_or_nan(peak[near])
    return per_crossing, nanmax_or_nan(peak[~near_any])


ROUNDING_DISTANCE = SINGULAR_THROUGHOUT
"""A scale-free distance at or below this is a point on the singularity to rounding (the floor below which
:mod:`benchmarks.mechanisms.singularities` counts a set as singular): its logarithm is noise (1e-19 or 1e-16 from two
ways of computing the same σ_min), so the growth fit leaves it out, as it leaves out a distance of exactly 0."""


def growth_slope(
    peak: Array, distance: Array, below: float = NEAR_DISTANCE, minimum_points: int = 10, *, floor: float = ROUNDING_DISTANCE
) -> float:
    """Slope of log ‖τ‖∞ against log distance over the points nearer than ``below`` and farther than ``floor``.

    A slope of −1 means the torque grows like 1/distance as a singularity is
    approached; 0 means it stays bounded; positive means it falls (a
    kinematic singularity being exploited). NaN with fewer than
    ``minimum_points`` usable points. Points at or below ``floor``
    (:data:`ROUNDING_DISTANCE`) are on the singularity to rounding, where
    the logarithm of the distance is noise.
    """
    use = np.isfinite(peak) & np.isfinite(distance) & (distance > floor) & (distance < below) & (peak > 0)
    if np.count_nonzero(use) < minimum_points or np.ptp(np.log(distance[use])) == 0:
        return float("nan")
    slope, _ = np.polyfit(np.log(distance[use]), np.log(peak[use]), 1)
    return float(slope)


def ratio_summary(values: Array, reference: Array) -> tuple[float, float]:
    """Worst (largest) and median of values/reference over points where both are finite and reference > 0."""
    use = np.isfinite(values) & np.isfinite(reference) & (reference > 0)
    if not use.any():
        return float("nan"), float("nan")
    ratio = values[use] / reference[use]
    return float(ratio.max()), float(np.median(ratio))

"""What happens when contacts are made and broken: the transition metrics of a path whose contacts follow a schedule.

A step of the path joins two consecutive points that both carry an answer (an unanswered point is bridged, as in
:func:`benchmarks.analysis.metrics.path_steps`). It lies *in a transition* when either end lies in one
(:meth:`benchmarks.suite.schedules.ContactSchedule.in_transition`: within a window of a switch, or the step across an
instant switch); otherwise it is *away*. Per (case, method, load):

- ``step_in_windows``, ``step_away``: the largest ‖τ_{k+1} − τ_k‖∞ in transitions and away from them;
- ``force_step_in_windows``, ``force_step_away``: the same of the contacts' normal forces;
- ``lipschitz_ratio``: max ‖Δτ‖∞ / Δs over the path, over the peak torque: 1 is a change of the whole peak across
  the whole path, and an instant switch grows it with the sampling (Δs → 0);
- ``settling_length``: the longest s after a switch (within :data:`SETTLING_REACH`, and before the next switch's
  window) to the last step larger than twice ``step_away``: how far the answer keeps moving fast after a contact
  changes;
- ``window_max_residual``, ``window_limit_violation``, ``window_cone_violation``, ``window_failed``: the largest
  relative equilibrium residual, limit and cone violation at points in transitions, and how many there carry no OK
  answer.

Each is recomputed from the per-point files in the tests.
"""

from __future__ import annotations

import numpy as np

from distributors.core.types import Array

SETTLING_REACH = 0.25
"""How far in s after a switch the settling length looks."""


def _steps(values: Array) -> tuple[np.ndarray, np.ndarray, Array]:
    """(start, end, ‖Δ‖∞) of the steps between consecutive answered points (rows of ``values`` all finite)."""
    solved = np.flatnonzero(np.isfinite(values).all(axis=-1))
    start, end = solved[:-1], solved[1:]
    size = np.abs(values[end] - values[start]).max(axis=-1, initial=0.0) if start.size else np.zeros(0)
    return start, end, size


def _largest(values: Array) -> float:
    return float(values.max()) if values.size else np.nan


def transition_metrics(
    torques: Array,
    normal_forces: Array | None,
    parameter: Array,
    in_transition: np.ndarray,
    switches: list[float],
    ok: np.ndarray,
    relative_residual: Array,
    limit_violation: Array,
    cone_violation: Array | None,
    window: float = 0.0,
) -> dict[str, float]:
    """The columns of :data:`run_format.columns.TRANSITION_COLUMNS` for one answer along a path (module docstring).

    Parameters
    ----------
    torques : (N, r), NaN rows where there is no answer
    normal_forces : (N, K) or None (no contacts)
    parameter : (N,) the path parameter s
    in_transition : (N,) bool
    switches : the s of every switch
    ok : (N,) bool, the OK instances
    relative_residual, limit_violation, cone_violation : (N,) per instance (cones: None without)
    window : the schedule's transition window W (in s)
    """
    start, end, size = _steps(torques)
    windowed = in_transition[start] | in_transition[end] if start.size else np.zeros(0, dtype=bool)
    columns = {"step_in_windows": _largest(size[windowed]), "step_away": _largest(size[~windowed])}
    if normal_forces is not None:
        f_start, f_end, f_size = _steps(normal_forces)
        f_windowed = in_transition[f_start] | in_transition[f_end] if f_start.size else np.zeros(0, dtype=bool)
        columns.update(force_step_in_windows=_largest(f_size[f_windowed]), force_step_away=_largest(f_size[~f_windowed]))
    else:
        columns.update(force_step_in_windows=np.nan, force_step_away=np.nan)
    peak = np.nanmax(np.abs(torques)) if np.isfinite(torques).any() else np.nan
    spans = parameter[end] - parameter[start] if start.size else np.zeros(0)
    rates = size / np.where(spans > 0, spans, np.nan)
    columns["lipschitz_ratio"] = float(np.nanmax(rates) / peak) if rates.size and peak > 0 and np.isfinite(rates).any() else np.nan
    columns["settling_length"] = _settling(parameter, start, end, size, switches, columns["step_away"], window)
    inside = in_transition
    columns["window_max_residual"] = _largest(relative_residual[inside & ok])
    columns["window_limit_violation"] = _largest(np.nan_to_num(limit_violation[inside & ok]))
    columns["window_cone_violation"] = np.nan if cone_violation is None else _largest(np.nan_to_num(cone_violation[inside & ok]))
    columns["window_failed"] = int((inside & ~ok).sum())
    return columns


def _settling(
    parameter: Array, start: np.ndarray, end: np.ndarray, size: Array, switches: list[float], away: float, window: float
) -> float:
    """The longest s after a switch to the end of the last step larger than twice ``away`` (0: none is), looking no
    farther than :data:`SETTLING_REACH` and than the next switch's window (``window`` before it)."""
    if not np.isfinite(away) or not size.size:
        return np.nan
    longest = 0.0
    ordered = sorted(switches)
    for number, at in enumerate(ordered):
        later = [other for other in ordered[number + 1 :] if other > at]
        reach = min(at + SETTLING_REACH, later[0] - window if later else np.inf)
        near = (parameter[end] > at) & (parameter[start] < reach) & (size > 2 * away)
        if near.any():
            longest = max(longest, float(parameter[end][near].max() - at))
    return longest

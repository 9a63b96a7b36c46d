"""Metrics against closed forms: ramps, parabolas, steps, power laws."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.analysis import metrics


def test_norms_and_magnitude_by_hand():
    torques = np.array([[3.0, -4.0], [np.nan, 1.0], [1.0, 0.0]])
    peak, norm2 = metrics.point_norms(torques)
    np.testing.assert_array_equal(peak, [4.0, np.nan, 1.0])
    np.testing.assert_array_equal(norm2, [5.0, np.nan, 1.0])
    result = metrics.magnitude(torques)
    assert result["peak_torque"] == 4.0
    assert result["rms_torque"] == pytest.approx(np.sqrt((9 + 16 + 1) / 4))
    assert result["mean_norm2"] == 3.0 and result["max_norm2"] == 5.0
    assert np.isnan(metrics.magnitude(np.full((3, 2), np.nan))["peak_torque"])


def test_ramp_and_parabola():
    s = np.linspace(0, 1, 101)
    ramp = np.column_stack([2 * s, -s])
    result = metrics.smoothness(ramp, s)
    assert result["total_variation"] == pytest.approx(3.0)
    assert result["max_jump"] == pytest.approx(0.02)
    assert result["roughness"] == pytest.approx(0.0, abs=1e-9)
    assert result["discontinuities"] == 0
    parabola = np.column_stack([s**2, np.zeros_like(s)])
    assert metrics.smoothness(parabola, s)["roughness"] == pytest.approx(2.0, rel=1e-9)


@pytest.mark.parametrize("count", [101, 1001, 10001])
def test_a_step_is_one_discontinuity_at_any_resolution(count):
    s = np.linspace(0, 1, count)
    curve = np.column_stack([np.sin(3 * s) + (s > 0.4003), np.cos(2 * s)])
    jumps = metrics.discontinuities(curve)
    assert jumps.size == 1
    assert s[jumps[0]] <= 0.4003 < s[jumps[0] + 1]


@pytest.mark.parametrize("count", [101, 1001, 10001])
def test_continuous_curves_have_none_even_with_kinks_and_steep_parts(count):
    s = np.linspace(-1, 1, count)
    kink = np.column_stack([np.abs(s - 0.1), np.tanh(20 * s), np.sqrt(np.abs(s) + 1e-3)])
    assert metrics.discontinuities(kink).size == 0


def test_unsolved_points_are_bridged_not_hidden():
    s = np.linspace(0, 1, 201)
    curve = np.column_stack([s + (s > 0.5)])
    curve[99:103] = np.nan
    jumps = metrics.discontinuities(curve)
    assert jumps.size == 1 and jumps[0] == 98
    smooth = np.column_stack([s])
    smooth[99:103] = np.nan
    assert metrics.discontinuities(smooth).size == 0


def test_flat_curves_with_round_off_are_not_jumpy():
    s = np.linspace(0, 1, 501)
    flat = np.column_stack([np.ones_like(s) + 1e-15 * np.random.default_rng(0).normal(size=s.size)])
    assert metrics.discontinuities(flat).size == 0


def test_band_peaks_by_hand():
    s = np.linspace(0, 1, 11)
    peak = np.arange(11.0)
    bands, away = metrics.band_peaks(peak, s, np.array([0.2, 0.75]), half_width=0.105)
    np.testing.assert_array_equal(bands, [3.0, 8.0])
    assert away == 10.0


@pytest.mark.parametrize("exponent", [-1.0, 0.0, 0.5])
def test_growth_slope_recovers_a_power_law(exponent):
    distance = np.logspace(-6, -1.5, 50)
    assert metrics.growth_slope(3.0 * distance**exponent, distance) == pytest.approx(exponent, abs=1e-9)
    assert np.isnan(metrics.growth_slope(distance[:5], distance[:5]))


def test_growth_slope_leaves_out_distances_at_rounding():
    """Points at 1e-19…1e-16 (a singular set's σ_min is rounding there) have noise for a logarithm: the fit leaves
    them out, and recovers the power law of the others; with the floor at 0 they would pull the slope."""
    rng = np.random.default_rng(0)
    distance = np.r_[np.logspace(-6, -1.5, 40), 10.0 ** rng.uniform(-19, -16, 10)]
    peak = 3.0 * distance**-1.0
    peak[40:] = rng.uniform(1.0, 2.0, 10)  # bounded where the distance is noise
    assert metrics.growth_slope(peak, distance) == pytest.approx(-1.0, abs=1e-9)
    assert abs(metrics.growth_slope(peak, distance, floor=0.0) + 1.0) > 0.1


def test_ratio_summary():
    worst, median = metrics.ratio_summary(np.array([1.0, 3.0, 2.0, np.nan]), np.array([1.0, 1.0, 2.0, 1.0]))
    assert worst == 3.0 and median == 1.0


def _naive_jumps(torques, factor=metrics.JUMP_FACTOR, window=metrics.JUMP_WINDOW, floor=metrics.JUMP_FLOOR):
    """The rule of metrics.discontinuities, one step at a time with np.median."""
    steps = metrics.path_steps(torques)
    if steps.size.size < 3:
        return []
    peak = np.abs(torques[np.isfinite(torques).all(axis=-1)]).max()
    found = []
    for k, value in enumerate(steps.per_interval):
        local = np.median(np.concatenate([steps.per_interval[max(0, k - window) : k], steps.per_interval[k + 1 : k + 1 + window]]))
        if value > floor * peak and value > factor * local:
            found.append(int(steps.start[k]))
    return found


def _naive_kinks(torques, parameter, factor=metrics.JUMP_FACTOR, window=metrics.JUMP_WINDOW, floor=metrics.JUMP_FLOOR):
    """The rule of metrics.kinks, one point at a time with np.median."""
    where, change = metrics.slope_changes(torques, parameter)
    if change.size < 3:
        return []
    finite = np.isfinite(torques).all(axis=-1)
    threshold = floor * np.abs(torques[finite]).max() / (float(np.ptp(parameter[finite])) or 1.0)
    jumps, found = set(_naive_jumps(torques)), []
    for k in range(change.size):
        with np.errstate(invalid="ignore"):
            local = np.median(np.concatenate([change[max(0, k - window) : k], change[k + 1 : k + 1 + window]]))
            candidate = change[k] > threshold and change[k] > factor * local
        if candidate and not jumps & {int(where[k]), int(where[k - 1]) if k else int(where[k]) - 1}:
            found.append(int(where[k]))
    return found


def test_vectorised_jumps_and_kinks_follow_their_rules_point_by_point(rng):
    for trial in range(300):
        count = int(rng.integers(3, 80))
        s = np.sort(rng.uniform(0, 1, count))
        if trial % 5 == 0:
            s[count // 2] = s[count // 2 - 1]  # a repeated parameter: an infinite or undefined slope
        torques = np.cumsum(rng.normal(size=(count, 3)) * rng.uniform(0.01, 1.0), axis=0)
        torques[rng.random(count) < 0.05] += rng.normal(size=3) * 20  # spikes
        torques[rng.random(count) < 0.1] = np.nan  # unsolved points
        torques += np.abs(s - rng.uniform())[:, None] * rng.normal(size=3) * 5  # a kink
        np.testing.assert_array_equal(metrics.discontinuities(torques), _naive_jumps(torques))
        with np.errstate(divide="ignore", invalid="ignore"):
            np.testing.assert_array_equal(metrics.kinks(torques, s), _naive_kinks(torques, s))


def test_neighbour_medians_are_np_medians_with_infinities_and_nans(rng):
    for _ in range(200):
        values = rng.normal(size=int(rng.integers(2, 30)))
        values[rng.random(values.size) < 0.1] = np.inf
        values[rng.random(values.size) < 0.05] = np.nan
        window = int(rng.integers(1, 6))
        expected = [
            np.median(np.concatenate([values[max(0, k - window) : k], values[k + 1 : k + 1 + window]])) for k in range(values.size)
        ]
        np.testing.assert_array_equal(metrics.neighbour_medians(values, window), expected)

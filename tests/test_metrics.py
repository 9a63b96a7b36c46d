"""Metrics against closed forms: ramps, parabolas, steps, power laws."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import metrics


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


def test_ratio_summary():
    worst, median = metrics.ratio_summary(np.array([1.0, 3.0, 2.0, np.nan]), np.array([1.0, 1.0, 2.0, 1.0]))
    assert worst == 3.0 and median == 1.0

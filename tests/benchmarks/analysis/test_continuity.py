"""Jumps and kinks along a path, told from steep smooth changes and tight curves by refinement."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.analysis import continuity, metrics
from benchmarks.run.prepare import prepare_case
from benchmarks.suite.cases import get_case


def sampled(function, count):
    s = np.linspace(0.0, 1.0, count)
    return function(s)[:, None] * np.ones((1, 2)), s


SHAPES = {
    # name: (function of s, kind of candidate, a true break?)
    "step": (lambda s: np.where(s < 0.5003, 0.0, 1.0), "jump", True),
    "steep tanh": (lambda s: np.tanh((s - 0.5003) / 4e-4), "jump", False),  # width below the coarse spacing 1e-3
    "corner": (lambda s: np.abs(s - 0.5003), "kink", True),
    "tight hyperbola": (lambda s: np.sqrt((s - 0.5003) ** 2 + (4e-4) ** 2), "kink", False),
}


@pytest.mark.parametrize("shape", list(SHAPES))
def test_refinement_keeps_breaks_and_shrinks_smooth_changes(shape):
    function, kind, is_break = SHAPES[shape]
    coarse_torques, coarse_s = sampled(function, 1001)
    found = metrics.discontinuities(coarse_torques) if kind == "jump" else metrics.kinks(coarse_torques, coarse_s)
    assert found.size >= 1, "the coarse sampling must see a candidate"
    window = slice(int(found[0]) - 3, int(found[0]) + 4)
    coarse = continuity._measure(kind, coarse_torques[window], coarse_s[window])
    fine_s = np.linspace(coarse_s[window][0], coarse_s[window][-1], 6 * continuity.REFINEMENT + 1)
    fine_torques = function(fine_s)[:, None] * np.ones((1, 2))
    fine = continuity._measure(kind, fine_torques, fine_s)
    assert (fine >= continuity.KEEPS * coarse) == is_break, (shape, fine / coarse)


def refined(case_name: str, name: str):
    prepared = prepare_case(get_case(case_name))
    case = prepared.case
    result = distributors.get(name).distribute(prepared.kinematics.gamma, case.loads[0], case.lower, case.upper)
    torques = np.where(result.answered[:, None], result.torques, np.nan)  # eq. 15 as printed: UNBALANCED, τ kept
    found = continuity.features(prepared, name, 0, torques)
    crossing = dict(zip([c.case for c in prepared.crossings], prepared.crossing_s))
    return found, crossing


def places(found, kind):
    return [feature.s for feature in found if feature.kind == kind and feature.confirmed]


def test_mu_on_path_1_is_continuous_with_a_kink_at_a():
    found, crossing = refined("paper-horizontal", "mu")
    assert places(found, "jump") == []
    assert places(found, "kink") == [pytest.approx(crossing["A"], abs=2e-3)]


def test_mu_on_path_2_jumps_at_the_static_singularities_and_eq15_as_printed_kinks_there():
    found, crossing = refined("paper-vertical", "mu")
    expected = sorted(crossing[letter] for letter in ("C", "D", "B"))
    assert places(found, "jump") == [pytest.approx(s, abs=2e-3) for s in expected]
    printed, _ = refined("paper-vertical", "eq15-as-printed")
    assert places(printed, "jump") == []
    assert places(printed, "kink") == [pytest.approx(s, abs=2e-3) for s in expected]


def test_min_norm_is_smooth_on_both_paths():
    for case in ("paper-horizontal", "paper-vertical"):
        found, _ = refined(case, "min-norm")
        assert not [feature for feature in found if feature.confirmed]


def test_summary_columns_count_and_place_the_confirmed_breaks():
    columns = continuity.continuity_columns(
        [
            continuity.Feature("jump", 0.25, 1.0, 1.0, True),
            continuity.Feature("jump", 0.5, 1.0, 0.1, False),
            continuity.Feature("kink", 0.75, 1.0, 0.9, True),
        ]
    )
    assert columns == {"jumps": 1, "jumps_at": "0.250", "kinks": 1, "kinks_at": "0.750"}


@pytest.mark.parametrize(("case_name", "name"), [("paper-vertical", "mu"), ("solo12-stance-path", "min-max-cones")])
def test_overlapping_windows_solved_as_their_union_are_the_windows_solved_alone(case_name, name):
    prepared = prepare_case(get_case(case_name))
    distributor = distributors.get(name)
    windows = [(10, 17), (12, 19), (15, 18), (30, 37), (37, 44), (60, 67)]  # overlapping, nested, touching, alone
    together = continuity._solved_windows(prepared, distributor, 0, windows)
    assert set(together) == set(windows)
    for start, stop in windows:
        alone_torques, alone_s = continuity._fine_torques(prepare_case(get_case(case_name)), distributor, 0, start, stop)
        torques, s = together[start, stop]
        assert len(s) == (stop - start) * continuity.REFINEMENT + 1
        np.testing.assert_allclose(s, alone_s, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(np.isnan(torques), np.isnan(alone_torques))
        ok = np.isfinite(torques).all(axis=1)
        if distributor.capabilities.unique_solution:
            np.testing.assert_allclose(torques[ok], alone_torques[ok], rtol=1e-9, atol=1e-12)
        else:  # the least peak is unique, its τ need not be
            np.testing.assert_allclose(np.abs(torques[ok]).max(axis=1), np.abs(alone_torques[ok]).max(axis=1), rtol=1e-7)


def test_each_coarse_interval_is_refined_once_for_every_window_that_covers_it(monkeypatch):
    prepared = prepare_case(get_case("paper-vertical"))
    mechanism = prepared.case.mechanism
    asked: list[int] = []
    original = mechanism.gamma

    def counted(points, **options):
        asked.append(len(points))
        return original(points, **options)

    monkeypatch.setattr(mechanism, "gamma", counted)
    wide = continuity._fine_window(prepared, 10, 17)
    assert asked == [7 * continuity.REFINEMENT + 1]
    inner = continuity._fine_window(prepared, 12, 15)  # covered already: nothing computed
    assert asked == [7 * continuity.REFINEMENT + 1]
    rows = slice(2 * continuity.REFINEMENT, 5 * continuity.REFINEMENT + 1)
    np.testing.assert_array_equal(inner[0], wide[0][rows])
    np.testing.assert_array_equal(inner[1], wide[1][rows])
    np.testing.assert_array_equal(inner[2].gamma, wide[2].gamma[rows])
    np.testing.assert_array_equal(inner[2].angles, wide[2].angles[rows])
    continuity._fine_window(prepared, 15, 20)  # only the three intervals past 17 are new
    assert asked[1:] == [3 * continuity.REFINEMENT + 1]
    # a window's points are the path refined between its ends, as one call would give them
    points, parameter = continuity._fine_path(prepared, 10, 20)
    joined = continuity._fine_window(prepared, 10, 20)
    np.testing.assert_allclose(joined[0], points, rtol=0, atol=1e-15)
    np.testing.assert_allclose(joined[1], parameter, rtol=0, atol=1e-15)
    np.testing.assert_allclose(joined[2].gamma, original(points, ordered=prepared.case.follow_branch).gamma, rtol=1e-12, atol=1e-12)

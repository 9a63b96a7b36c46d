"""The rule of every limit check: τ may leave a bound by ``limit_atol`` · max(|bound|, ‖τ‖∞), unit-free.

The numbers are built here: τ is chosen, w = Γᵀτ makes it balance exactly, and the excess over the bound is set by
hand, so the verdict follows from the rule alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from distributors.checks.verification import check_answers, relative_limit_violations

ATOL = 1e-9


def _cable_instance(scale: float, excess: float):
    """Eight cables (r = 8, d = 6), tensions of about 100·scale, one sitting ``excess``·scale below a 1 mN·scale floor."""
    rng = np.random.default_rng(3)
    gamma = rng.normal(size=(1, 8, 6))
    torques = np.abs(rng.normal(100.0, 20.0, size=(1, 8))) * scale
    lower, upper = np.full((1, 8), 1e-3 * scale), np.full((1, 8), 1e3 * scale)
    torques[0, 2] = (1e-3 - excess) * scale
    wrench = np.einsum("nrd,nr->nd", gamma, torques)
    return gamma, wrench, lower, upper, torques


def _verdict(gamma, wrench, lower, upper, torques) -> str:
    returned = np.ones(1, dtype=bool)
    return str(check_answers(gamma, wrench, lower, upper, torques, returned, equilibrium_rtol=1e-9, limit_atol=ATOL)[0])


def test_a_nanonewton_under_a_millinewton_floor_beside_100_n_tensions_passes():
    """5 nN against ‖τ‖∞ ≈ 150 N is 3e-11 of the answer's size: rounding, not a violation (max(1, |bound|) said 5e-9)."""
    gamma, wrench, lower, upper, torques = _cable_instance(1.0, 5e-9)
    size = np.abs(torques).max()
    assert relative_limit_violations(torques, lower, upper)[0] == pytest.approx(5e-9 / size, rel=1e-6)
    assert _verdict(gamma, wrench, lower, upper, torques) == ""


def test_the_same_excess_fails_when_the_answer_is_as_small_as_the_bound():
    gamma, wrench, lower, upper, torques = _cable_instance(1.0, 5e-9)
    torques = torques / np.abs(torques).max() * 1e-3  # every tension at most 1 mN: the excess is now 5e-6 of the scale
    torques[0, 2] = 1e-3 - 5e-9
    wrench = np.einsum("nrd,nr->nd", gamma, torques)
    assert _verdict(gamma, wrench, lower, upper, torques).startswith("inaccurate: limit violation")


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 1.0, 1e3, 1e9])
def test_the_verdict_does_not_depend_on_the_unit(scale):
    """N, mN or MN: the same problem gets the same verdict (an absolute floor of 1 would pass small units' violations
    and fail large units' rounding)."""
    for excess, expected in ((5e-9, ""), (1e-4, "inaccurate")):
        gamma, wrench, lower, upper, torques = _cable_instance(scale, excess)
        assert _verdict(gamma, wrench, lower, upper, torques).startswith(expected), (scale, excess)


def test_a_huge_other_bound_does_not_loosen_a_small_one():
    """A violation of 1 on a lower limit of 1, beside an upper limit of 1e154, with |τ| ≈ 1: it fails."""
    gamma = np.eye(2)[None].repeat(1, axis=0)
    torques = np.array([[0.0, 1.0]])
    lower, upper = np.array([[1.0, -np.inf]]), np.array([[1e154, 1e154]])
    assert relative_limit_violations(torques, lower, upper)[0] == pytest.approx(1.0)
    wrench = np.einsum("nrd,nr->nd", gamma, torques)
    assert _verdict(gamma, wrench, lower, upper, torques).startswith("inaccurate: limit violation")

"""The compiled bound check of one instance's tensions is the numpy ``within_bounds``, case by case."""

from __future__ import annotations

import numpy as np

from distributors.kernels.tension.bounds import within_one
from distributors.methods.tension.closed_forms import BOUND_RTOL, within_bounds


def test_the_compiled_check_is_the_numpy_one(rng):
    """Random tensions around the bounds (inside, on them, just past them by less and more than the allowance, NaN),
    bounds of several sizes: the two answers agree on every instance."""
    lower, upper = np.array([0.0, 1.0, -5.0, 10.0]), np.array([200.0, 2.0, 5.0, 1e6])
    cases = [rng.uniform(lower - 1, np.minimum(upper, 50.0) + 1) for _ in range(300)]
    cases += [lower.copy(), upper.copy(), lower - 1e-12, lower - 1e-3, upper * (1 + 1e-12), upper + 1.0]
    nan = lower.copy()
    nan[2] = np.nan
    cases.append(nan)
    agreed = [bool(within_one(tau, lower, upper, BOUND_RTOL)) == bool(within_bounds(tau[None], lower[None], upper[None])[0])
              for tau in cases]  # fmt: skip
    assert all(agreed)
    assert within_one(lower - 1e-12, lower, upper, BOUND_RTOL) and not within_one(lower - 1e-3, lower, upper, BOUND_RTOL)
    assert not within_one(nan, lower, upper, BOUND_RTOL)

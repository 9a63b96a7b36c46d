"""Whether one instance's tensions lie within their bounds: the compiled twin of
:func:`distributors.methods.tension.closed_forms.within_bounds` for the prepared calls.

Each tension may leave a bound by ``rtol`` × max(|bound|, max_j |τ_j|) (NaN counting as 0 in that size); a NaN
tension is outside. The rule is the numpy reference's, which the tests hold this to.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.kernels.warmup import read_only, warm_up


@njit(cache=True, nogil=True)
def within_one(torques, lower, upper, rtol):
    """Every τ_i within [l_i, u_i] up to ``rtol`` · max(|bound|, max_j |τ_j|); False where any τ_i is NaN."""
    size = 0.0
    for i in range(torques.shape[0]):
        value = torques[i]
        if math.isnan(value):
            return False
        size = max(size, abs(value))
    for i in range(torques.shape[0]):
        value = torques[i]
        if value - lower[i] < -rtol * max(abs(lower[i]), size):
            return False
        if upper[i] - value < -rtol * max(abs(upper[i]), size):
            return False
    return True


@warm_up
def _warm_up() -> None:
    torques, bounds = np.ones(3), np.full(3, 2.0)
    for data in ((torques, -bounds, bounds), (torques, *read_only(-bounds, bounds)), read_only(torques, -bounds, bounds)):
        within_one(*data, 1e-9)

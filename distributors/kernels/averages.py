"""Compiled eq. (14) with ρ = μᵖ or r, and eq. (15) as printed, for d = 2: one fused pass per instance.

For the primary set S = {i, j}, ρ_S u_S = sign(det Γ_S)·|det Γ_S|^(p−1)·(numerator)
for ρ = μᵖ, so no division by a vanishing determinant ever happens (eqs. 14,
15); r_S = |det Γ_S|/σ_max² (eq. 10). See :mod:`distributors.kernels.d2_common`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from distributors.kernels.d2_common import (
    _INVALID,
    _OK,
    _RESCALE,
    _SINGULAR,
    SAFE_HIGH,
    SAFE_LOW,
    CompiledResult,
    _finish,
    _r_and_sigma,
    at_unit_scale,
    default_rcond,
    outputs,
    with_messages,
)
from distributors.kernels.warmup import kernel_cache, kernel_inputs, read_only, warm_up
from distributors.problem import Array, ForceProblem

MU_POWER, R_WEIGHTS, PRINTED_EQ15 = 0, 1, 2
"""The weightings of the average: ρ = μᵖ (eq. 14), ρ = r (eq. 14), and eq. (15) as printed (no sign of det Γ_S)."""

MU_ONE, MU_TWO, MU_ANY = 0, 1, 2
"""Exponent cases of ρ = μᵖ: p = 1 and p = 2 need no power function."""


def _make_average(actuators: int, method: int, exponent: int):  # noqa: C901 - one kernel per (r, method, exponent)
    """Eq. (14) with ρ = μᵖ (``MU_POWER``) or r (``R_WEIGHTS``), or eq. (15) as printed (``PRINTED_EQ15``), for r = ``actuators``.

    The three arguments are closure constants that numba freezes, so the
    compiled kernel has fixed loop bounds (unrolled: about twice as fast as
    with r known only at run time) and only its own branch; numba caches each
    (r, method, exponent) on disk under its own key. One loop over the pairs
    computes each det Γ_S once, for the weights and for det(ΓᵀΓ) of the rank
    test; a non-finite input makes ``probe`` NaN.
    """
    ACTUATORS, METHOD, EXPONENT = actuators, method, exponent  # noqa: N806 - constants of the compiled kernel

    def kernel(gamma, wrench, power, rcond, torques, status, residual, relative):
        count, n_actuators = gamma.shape[0], ACTUATORS
        accumulated = np.empty(n_actuators)
        for n in range(count):
            w0 = wrench[n, 0]
            w1 = wrench[n, 1]
            probe = w0 * 0.0 + w1 * 0.0
            g00 = 0.0
            g01 = 0.0
            g11 = 0.0
            size = 0.0
            for i in range(n_actuators):
                a0 = gamma[n, i, 0]
                a1 = gamma[n, i, 1]
                probe += a0 * 0.0 + a1 * 0.0
                size = max(size, abs(a0), abs(a1))
                g00 += a0 * a0
                g01 += a0 * a1
                g11 += a1 * a1
                accumulated[i] = 0.0
            total = 0.0
            gram_det = 0.0
            for i in range(n_actuators):
                a0 = gamma[n, i, 0]
                a1 = gamma[n, i, 1]
                for j in range(i + 1, n_actuators):
                    b0 = gamma[n, j, 0]
                    b1 = gamma[n, j, 1]
                    det = a0 * b1 - a1 * b0
                    gram_det += det * det
                    if METHOD == MU_POWER:
                        if EXPONENT == MU_ONE:
                            factor = np.float64(det > 0.0) - np.float64(det < 0.0)
                            total += abs(det)
                        elif EXPONENT == MU_TWO:
                            factor = det
                            total += det * det
                        else:
                            factor = math.copysign(abs(det) ** (power - 1.0), det) if det != 0.0 else 0.0
                            total += abs(det) ** power
                    elif METHOD == R_WEIGHTS:
                        weight, squared = _r_and_sigma(a0, a1, b0, b1, det)
                        factor = math.copysign(1.0 / squared, det) if squared > 0.0 and det != 0.0 else 0.0
                        total += weight
                    else:
                        factor = 1.0
                        total += abs(det)
                    accumulated[i] += factor * (w0 * b1 - w1 * b0)
                    accumulated[j] += factor * (a0 * w1 - a1 * w0)
            largest = 0.5 * (g00 + g11 + math.sqrt((g00 - g11) * (g00 - g11) + 4.0 * g01 * g01))
            if probe != 0.0:
                code = _INVALID
            elif size > 0.0 and not (SAFE_LOW < size < SAFE_HIGH):
                code = _RESCALE
            elif not (largest > 0.0 and gram_det > rcond * rcond * largest * largest):
                code = _SINGULAR
            else:
                code = _OK
                inverse = 1.0 / total
                for i in range(n_actuators):
                    torques[n, i] = accumulated[i] * inverse
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True)(kernel)


_AVERAGES: dict[tuple[int, int, int], Any] = {}


def _average_d2(gamma, wrench, method, power, rcond, torques, status, residual, relative):
    """Run the kernel of (r, method, exponent of ρ = μᵖ: 1, 2 or any p), compiling it on first use."""
    exponent = (MU_ONE if power == 1.0 else MU_TWO if power == 2.0 else MU_ANY) if method == MU_POWER else MU_ONE
    key = (gamma.shape[1], method, exponent)
    if key not in _AVERAGES:
        _AVERAGES[key] = _make_average(*key)
    _AVERAGES[key](gamma, wrench, power, rcond, torques, status, residual, relative)


def instance_kernel(n_actuators: int, weighting: int, *, power: float = 1.0, rcond: float | None = None):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)``: the kernel of :func:`average_d2` for one
    instance, its constants bound (the single-instance path, :mod:`distributors.single`)."""
    exponent = (MU_ONE if power == 1.0 else MU_TWO if power == 2.0 else MU_ANY) if weighting == MU_POWER else MU_ONE
    key = (n_actuators, weighting, exponent)
    if key not in _AVERAGES:
        _AVERAGES[key] = _make_average(*key)
    kernel, exponent_value, threshold = _AVERAGES[key], float(power), default_rcond(n_actuators, rcond)
    return lambda gamma, wrench, torques, status, residual, relative: kernel(
        gamma, wrench, exponent_value, threshold, torques, status, residual, relative
    )


def average_d2(gamma: Array, wrench: Array, weighting: int, *, power: float = 1.0, rcond: float | None = None):
    """τ, status and residuals of the d = 2 average (``weighting``: one of this module's codes) for a flat batch."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    torques, status, residual, relative = outputs(gamma)
    _average_d2(gamma, wrench, weighting, float(power), default_rcond(gamma.shape[1], rcond), torques, status, residual, relative)
    again = lambda scaled, load: average_d2(scaled, load, weighting, power=power, rcond=rcond)  # noqa: E731
    return at_unit_scale(gamma, wrench, (torques, status, residual, relative), again)


def compiled_average(problem: ForceProblem, weighting: int, *, power: float = 1.0, rcond: float | None = None) -> CompiledResult:
    """The compiled path of :class:`~distributors.weighted_average.WeightedAverage` and its eq. (15) forms (d = 2)."""
    return with_messages(problem, *average_d2(problem.gamma, problem.wrench, weighting, power=power, rcond=rcond))


@warm_up
def _compile_averages() -> None:
    three = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    four = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]]])
    wrench = np.array([[1.0, 2.0]])
    for example in (three, four):  # the kernels are specialised on r: the suite's r = 3 and 4
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            for weighting, power in ((MU_POWER, 1.0), (MU_POWER, 2.0), (MU_POWER, 3.0), (R_WEIGHTS, 1.0), (PRINTED_EQ15, 1.0)):
                average_d2(gamma, load, weighting, power=power)

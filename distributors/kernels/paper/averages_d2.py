"""Compiled eq. (14) with ρ = μᵖ or r, and eq. (15) as printed, for d = 2: one fused pass over blocks of instances.

For the primary set S = {i, j}, ρ_S u_S = sign(det Γ_S)·|det Γ_S|^(p−1)·(numerator)
for ρ = μᵖ, so no division by a vanishing determinant ever happens (eqs. 14,
15); r_S = |det Γ_S|/σ_max² (eq. 10). See :mod:`distributors.kernels.d2_blocks`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from distributors.core.problem import ForceProblem
from distributors.core.solve_output import CompiledOutput
from distributors.core.types import Array
from distributors.kernels.d2_blocks import (
    BLOCK,
    CODE_DEGENERATE,
    CODE_OK,
    CODE_RESCALE,
    LANE_INVERSE,
    LANE_SIZE,
    LANE_TOTAL,
    at_unit_scale,
    block_scratch,
    classify_block,
    default_rcond,
    open_block,
    outputs,
    pair_rows,
    r_and_sigma,
    residual_block,
    store_block,
    with_messages,
)
from distributors.kernels.warmup import EVERYTHING, Scope, d2_example, kernel_cache, kernel_inputs, read_only, warm_up

MU_POWER, R_WEIGHTS, PRINTED_EQ15 = 0, 1, 2
"""The weightings of the average: ρ = μᵖ (eq. 14), ρ = r (eq. 14), and eq. (15) as printed (no sign of det Γ_S)."""

MU_ONE, MU_TWO, MU_ANY = 0, 1, 2
"""Exponent cases of ρ = μᵖ: p = 1 and p = 2 need no power function."""

NORMAL_LOW = float(np.finfo(np.float64).tiny)
"""The smallest normal float: a sum of weights below it (or infinite) has left the float range."""


def _make_average(actuators: int, method: int, exponent: int, block_size: int = BLOCK):  # noqa: C901 - one kernel per (r, method, exponent)
    """Eq. (14) with ρ = μᵖ (``MU_POWER``) or r (``R_WEIGHTS``), or eq. (15) as printed (``PRINTED_EQ15``), for r = ``actuators``.

    The four arguments are closure constants that numba freezes, so the
    compiled kernel has fixed loop bounds and only its own branch; numba
    caches each (r, method, exponent, block size) on disk under its own key. One loop over
    the pairs computes each det Γ_S once, for the weights and for det(ΓᵀΓ) of
    the rank test. The instances go through in blocks (:data:`BLOCK`), each
    step a loop over the block's instances.

    With ρ = μᵖ for p other than 1 and 2, Σ μ_Sᵖ can leave the float range
    well inside the safe range of Γ (|det Γ_S|³ underflows for |Γ| ≈ 1e-58):
    such an instance is solved again at unit scale (RESCALE), and one that
    stays out of range there is DEGENERATE, which :func:`average_d2` hands to
    the generic path.
    """
    ACTUATORS, METHOD, EXPONENT, BLOCK_SIZE = actuators, method, exponent, block_size  # noqa: N806 - constants of the compiled kernel

    def kernel(gamma, wrench, power, rcond, torques, status, residual, relative):
        count, n_actuators = gamma.shape[0], ACTUATORS
        rows, load, block, lanes, codes, _ = block_scratch(ACTUATORS, BLOCK_SIZE)
        for start in range(0, count, BLOCK_SIZE):
            here = min(BLOCK_SIZE, count - start)
            open_block(gamma, wrench, start, here, rows, load, lanes, n_actuators)
            for i in range(n_actuators):
                for k in range(here):
                    block[i, k] = 0.0
            for i in range(n_actuators):
                for j in range(i + 1, n_actuators):
                    for k in range(here):
                        a0, a1, b0, b1, det = pair_rows(rows, lanes, i, j, k)
                        w0 = load[0, k]
                        w1 = load[1, k]
                        if METHOD == MU_POWER:
                            if EXPONENT == MU_ONE:
                                factor = np.float64(det > 0.0) - np.float64(det < 0.0)
                                lanes[LANE_TOTAL, k] += abs(det)
                            elif EXPONENT == MU_TWO:
                                factor = det
                                lanes[LANE_TOTAL, k] += det * det
                            else:
                                factor = math.copysign(abs(det) ** (power - 1.0), det) if det != 0.0 else 0.0
                                lanes[LANE_TOTAL, k] += abs(det) ** power
                        elif METHOD == R_WEIGHTS:
                            weight, squared = r_and_sigma(a0, a1, b0, b1, det)
                            factor = math.copysign(1.0 / squared, det) if squared > 0.0 and det != 0.0 else 0.0
                            lanes[LANE_TOTAL, k] += weight
                        else:
                            factor = 1.0
                            lanes[LANE_TOTAL, k] += abs(det)
                        block[i, k] += factor * (w0 * b1 - w1 * b0)
                        block[j, k] += factor * (a0 * w1 - a1 * w0)
            classify_block(here, rcond, lanes, codes)
            for k in range(here):
                total = lanes[LANE_TOTAL, k]
                code = codes[k]
                if METHOD == MU_POWER and EXPONENT == MU_ANY and code == CODE_OK and not (NORMAL_LOW <= total < np.inf):
                    code = CODE_DEGENERATE if 0.5 <= lanes[LANE_SIZE, k] < 1.0 else CODE_RESCALE  # Γ/s has max|Γ| in [0.5, 1)
                codes[k] = code
                lanes[LANE_INVERSE, k] = 1.0 / total
            for i in range(n_actuators):
                for k in range(here):
                    block[i, k] = block[i, k] * lanes[LANE_INVERSE, k]
            residual_block(rows, load, here, block, lanes, codes, n_actuators)
            store_block(torques, status, residual, relative, start, here, block, lanes, codes, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True, error_model="numpy")(kernel)


_AVERAGES: dict[tuple[int, int, int, int], Any] = {}
"""The kernel of each (r, method, exponent case, block size), made on first use."""


def _kernel(n_actuators: int, method: int, power: float, block_size: int = BLOCK):
    """The kernel of (r, method, exponent of ρ = μᵖ: 1, 2 or any p, block size), compiling it on first use."""
    exponent = (MU_ONE if power == 1.0 else MU_TWO if power == 2.0 else MU_ANY) if method == MU_POWER else MU_ONE
    key = (n_actuators, method, exponent, block_size)
    if key not in _AVERAGES:
        _AVERAGES[key] = _make_average(*key)
    return _AVERAGES[key]


def _average_d2(gamma, wrench, method, power, rcond, torques, status, residual, relative):
    """Run the kernel of (r, method, exponent of ρ = μᵖ), compiling it on first use."""
    _kernel(gamma.shape[1], method, power)(gamma, wrench, power, rcond, torques, status, residual, relative)


def instance_kernel(n_actuators: int, weighting: int, *, power: float = 1.0, rcond: float | None = None):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)``: the kernel of :func:`average_d2` for one
    instance, its constants bound, compiled for blocks of one (the single-instance path, :mod:`distributors.prepared.call`)."""
    kernel = _kernel(n_actuators, weighting, power, block_size=1)
    exponent_value, threshold = float(power), default_rcond(n_actuators, rcond)
    return lambda gamma, wrench, torques, status, residual, relative: kernel(
        gamma, wrench, exponent_value, threshold, torques, status, residual, relative
    )


def average_d2(gamma: Array, wrench: Array, weighting: int, *, power: float = 1.0, rcond: float | None = None):
    """τ, status and residuals of the d = 2 average (``weighting``: one of this module's codes) for a flat batch."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    torques, status, residual, relative = outputs(gamma)
    _average_d2(gamma, wrench, weighting, float(power), default_rcond(gamma.shape[1], rcond), torques, status, residual, relative)
    again = lambda scaled, load: average_d2(scaled, load, weighting, power=power, rcond=rcond)  # noqa: E731
    result = at_unit_scale(gamma, wrench, (torques, status, residual, relative), again)
    if (result[1] == CODE_DEGENERATE).any():  # an arithmetic error: distribute hands the batch to the generic path
        raise FloatingPointError(f"Σ μ_Sᵖ with p = {power} leaves the float range even at unit scale")
    return result


def compiled_average(problem: ForceProblem, weighting: int, *, power: float = 1.0, rcond: float | None = None) -> CompiledOutput:
    """The compiled path of :class:`~distributors.methods.paper.weighted_average.WeightedAverage` and its eq. (15) forms (d = 2)."""
    return with_messages(problem, *average_d2(problem.gamma, problem.wrench, weighting, power=power, rcond=rcond))


@warm_up
def _compile_averages(scope: Scope = EVERYTHING) -> None:
    wrench = np.array([[1.0, 2.0]])
    for n_actuators in scope.sizes(2, (3, 4)):  # the kernels are specialised on r: the suite's r = 3 and 4
        example = d2_example(n_actuators)
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            for weighting, power in ((MU_POWER, 1.0), (MU_POWER, 2.0), (MU_POWER, 3.0), (R_WEIGHTS, 1.0), (PRINTED_EQ15, 1.0)):
                average_d2(gamma, load, weighting, power=power)
        if scope.prepared_calls:
            for weighting, power in ((MU_POWER, 1.0), (MU_POWER, 2.0), (R_WEIGHTS, 1.0), (PRINTED_EQ15, 1.0)):
                instance_kernel(n_actuators, weighting, power=power)(example, wrench, *outputs(example))

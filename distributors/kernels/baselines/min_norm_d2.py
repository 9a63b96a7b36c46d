"""Compiled minimum-norm τ = Γ(ΓᵀΓ)⁻¹w for d = 2, with det(ΓᵀΓ) by Cauchy–Binet (see :mod:`distributors.kernels.d2_blocks`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from distributors.core.problem import ForceProblem
from distributors.core.solve_output import CompiledOutput
from distributors.core.types import Array
from distributors.kernels.d2_blocks import (
    BLOCK,
    FREE_ROW,
    LANE_G00,
    LANE_G01,
    LANE_G11,
    LANE_GRAM,
    at_unit_scale,
    block_scratch,
    classify_block,
    default_rcond,
    open_block,
    outputs,
    pair_rows,
    residual_block,
    store_block,
    with_messages,
)
from distributors.kernels.warmup import EVERYTHING, Scope, d2_example, kernel_cache, kernel_inputs, read_only, warm_up

_Y0, _Y1 = FREE_ROW, FREE_ROW + 1
"""Rows of a block's lanes: y = (ΓᵀΓ)⁻¹w, τ = Γy."""


def _make_min_norm(actuators: int, block_size: int = BLOCK):
    """The minimum-norm kernel, specialised on r (as in :mod:`distributors.kernels.paper.averages_d2`)."""
    ACTUATORS, BLOCK_SIZE = actuators, block_size  # noqa: N806 - constants of the compiled kernel

    def kernel(gamma, wrench, rcond, torques, status, residual, relative):
        """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet, in blocks of instances (:data:`BLOCK`)."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        rows, load, block, lanes, codes, _ = block_scratch(ACTUATORS, BLOCK_SIZE)
        for start in range(0, count, BLOCK_SIZE):
            here = min(BLOCK_SIZE, count - start)
            open_block(gamma, wrench, start, here, rows, load, lanes, n_actuators)
            for i in range(n_actuators):
                for j in range(i + 1, n_actuators):
                    for k in range(here):
                        pair_rows(rows, lanes, i, j, k)
            classify_block(here, rcond, lanes, codes)
            for k in range(here):
                gram_det = lanes[LANE_GRAM, k]
                lanes[_Y0, k] = (lanes[LANE_G11, k] * load[0, k] - lanes[LANE_G01, k] * load[1, k]) / gram_det
                lanes[_Y1, k] = (lanes[LANE_G00, k] * load[1, k] - lanes[LANE_G01, k] * load[0, k]) / gram_det
            for i in range(n_actuators):
                for k in range(here):
                    block[i, k] = rows[i, 0, k] * lanes[_Y0, k] + rows[i, 1, k] * lanes[_Y1, k]
            residual_block(rows, load, here, block, lanes, codes, n_actuators)
            store_block(torques, status, residual, relative, start, here, block, lanes, codes, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True, error_model="numpy")(kernel)


_MIN_NORMS: dict[tuple[int, int], Any] = {}
"""The kernel of each (r, block size), made on first use."""


def _kernel(n_actuators: int, block_size: int = BLOCK):
    if (n_actuators, block_size) not in _MIN_NORMS:
        _MIN_NORMS[n_actuators, block_size] = _make_min_norm(n_actuators, block_size)
    return _MIN_NORMS[n_actuators, block_size]


def _min_norm_d2(gamma, wrench, rcond, torques, status, residual, relative):
    """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet."""
    _kernel(gamma.shape[1])(gamma, wrench, rcond, torques, status, residual, relative)


def instance_kernel(n_actuators: int, *, rcond: float | None = None):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)`` of :func:`min_norm_d2`, its constants bound,
    compiled for blocks of one."""
    kernel, threshold = _kernel(n_actuators, block_size=1), default_rcond(n_actuators, rcond)
    return lambda gamma, wrench, torques, status, residual, relative: kernel(
        gamma, wrench, threshold, torques, status, residual, relative
    )


def min_norm_d2(gamma: Array, wrench: Array, *, rcond: float | None = None):
    """τ, status and residuals of the minimum-norm closed form for a flat d = 2 batch."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    torques, status, residual, relative = outputs(gamma)
    _min_norm_d2(gamma, wrench, default_rcond(gamma.shape[1], rcond), torques, status, residual, relative)
    again = lambda scaled, load: min_norm_d2(scaled, load, rcond=rcond)  # noqa: E731
    return at_unit_scale(gamma, wrench, (torques, status, residual, relative), again)


def compiled_min_norm(problem: ForceProblem, *, rcond: float | None = None) -> CompiledOutput:
    """The compiled path of :class:`~distributors.methods.baselines.min_norm.MinimumNorm` without weights (d = 2)."""
    return with_messages(problem, *min_norm_d2(problem.gamma, problem.wrench, rcond=rcond))


@warm_up
def _compile_min_norm(scope: Scope = EVERYTHING) -> None:
    wrench = np.array([[1.0, 2.0]])
    for n_actuators in scope.sizes(2, (3, 4)):
        example = d2_example(n_actuators)
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            min_norm_d2(gamma, load)
        if scope.prepared_calls:
            instance_kernel(n_actuators)(example, wrench, *outputs(example))

"""Compiled minimum-norm τ = Γ(ΓᵀΓ)⁻¹w for d = 2, with det(ΓᵀΓ) by Cauchy–Binet (see :mod:`distributors.kernels.d2_common`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from distributors.kernels.d2_common import (
    _OK,
    CompiledResult,
    _check,
    _finish,
    at_unit_scale,
    default_rcond,
    outputs,
    with_messages,
)
from distributors.kernels.warmup import kernel_cache, kernel_inputs, read_only, warm_up
from distributors.problem import Array, ForceProblem


def _make_min_norm(actuators: int):
    """The minimum-norm kernel, specialised on r (as in :mod:`distributors.kernels.averages`)."""
    ACTUATORS = actuators  # noqa: N806 - a constant of the compiled kernel

    def kernel(gamma, wrench, rcond, torques, status, residual, relative):
        """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        for n in range(count):
            code, gram_det, g00, g01, g11 = _check(gamma, wrench, n, rcond, n_actuators)
            if code == _OK:
                y0 = (g11 * wrench[n, 0] - g01 * wrench[n, 1]) / gram_det
                y1 = (g00 * wrench[n, 1] - g01 * wrench[n, 0]) / gram_det
                for i in range(n_actuators):
                    torques[n, i] = gamma[n, i, 0] * y0 + gamma[n, i, 1] * y1
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True)(kernel)


_MIN_NORMS: dict[int, Any] = {}


def _min_norm_d2(gamma, wrench, rcond, torques, status, residual, relative):
    """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet."""
    actuators = gamma.shape[1]
    if actuators not in _MIN_NORMS:
        _MIN_NORMS[actuators] = _make_min_norm(actuators)
    _MIN_NORMS[actuators](gamma, wrench, rcond, torques, status, residual, relative)


def instance_kernel(n_actuators: int, *, rcond: float | None = None):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)`` of :func:`min_norm_d2`, its constants bound."""
    if n_actuators not in _MIN_NORMS:
        _MIN_NORMS[n_actuators] = _make_min_norm(n_actuators)
    kernel, threshold = _MIN_NORMS[n_actuators], default_rcond(n_actuators, rcond)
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


def compiled_min_norm(problem: ForceProblem, *, rcond: float | None = None) -> CompiledResult:
    """The compiled path of :class:`~distributors.min_norm.MinimumNorm` without weights (d = 2)."""
    return with_messages(problem, *min_norm_d2(problem.gamma, problem.wrench, rcond=rcond))


@warm_up
def _compile_min_norm() -> None:
    wrench = np.array([[1.0, 2.0]])
    three = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    four = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]]])
    for example in (three, four):
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            min_norm_d2(gamma, load)

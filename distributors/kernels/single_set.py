"""Compiled single primary sets for d = 2: the switching schemes (best set by μ or r) and master–slave (a fixed set).

u_S = (w₀b₁ − w₁b₀, a₀w₁ − a₁w₀)/det Γ_S for S = {i, j} with rows (a, b) (eq. 9).
See :mod:`distributors.kernels.d2_common`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from distributors.kernels.d2_common import (
    _OK,
    _SINGULAR,
    CompiledResult,
    _check,
    _finish,
    _r_and_sigma,
    at_unit_scale,
    default_rcond,
    outputs,
    with_messages,
)
from distributors.kernels.warmup import kernel_cache, kernel_inputs, read_only, warm_up
from distributors.problem import Array, ForceProblem

SWITCH_MU, SWITCH_R, MASTER_SLAVE = 0, 1, 2
"""Which set: the largest μ_S, the largest r_S (the switching scheme of section IV), or a fixed one."""


def _make_single_set(actuators: int):
    """The kernel of :func:`single_set_d2` for one primary set per instance, specialised on r (see averages)."""
    ACTUATORS = actuators  # noqa: N806 - a constant of the compiled kernel

    def kernel(gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
        """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE)."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        for n in range(count):
            code, _, _, _, _ = _check(gamma, wrench, n, rcond, n_actuators)
            chosen[n] = -1
            if code == _OK:
                best_i = first
                best_j = second
                if method != MASTER_SLAVE:
                    best = -1.0
                    for i in range(n_actuators):
                        a0 = gamma[n, i, 0]
                        a1 = gamma[n, i, 1]
                        for j in range(i + 1, n_actuators):
                            b0 = gamma[n, j, 0]
                            b1 = gamma[n, j, 1]
                            det = a0 * b1 - a1 * b0
                            score = abs(det) if method == SWITCH_MU else _r_and_sigma(a0, a1, b0, b1, det)[0]
                            if score > best:
                                best = score
                                best_i = i
                                best_j = j
                a0 = gamma[n, best_i, 0]
                a1 = gamma[n, best_i, 1]
                b0 = gamma[n, best_j, 0]
                b1 = gamma[n, best_j, 1]
                det = a0 * b1 - a1 * b0
                chosen[n] = best_i * n_actuators + best_j
                if det == 0.0 or (method == MASTER_SLAVE and _r_and_sigma(a0, a1, b0, b1, det)[0] <= set_rcond):
                    code = _SINGULAR
                else:
                    for i in range(n_actuators):
                        torques[n, i] = 0.0
                    torques[n, best_i] = (wrench[n, 0] * b1 - wrench[n, 1] * b0) / det
                    torques[n, best_j] = (a0 * wrench[n, 1] - a1 * wrench[n, 0]) / det
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True)(kernel)


_SINGLE_SETS: dict[int, Any] = {}


def _single_set_d2(gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
    """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE)."""
    actuators = gamma.shape[1]
    if actuators not in _SINGLE_SETS:
        _SINGLE_SETS[actuators] = _make_single_set(actuators)
    _SINGLE_SETS[actuators](gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen)


def instance_kernel(
    n_actuators: int, choice: int, *, rcond: float | None = None, primary: tuple[int, int] = (0, 1), set_rcond: float | None = None
):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)`` of :func:`single_set_d2`, its constants bound."""
    if n_actuators not in _SINGLE_SETS:
        _SINGLE_SETS[n_actuators] = _make_single_set(n_actuators)
    kernel = _SINGLE_SETS[n_actuators]
    first, second = sorted(primary)
    threshold = 2 * np.finfo(np.float64).eps if set_rcond is None else float(set_rcond)
    rank_rcond = default_rcond(n_actuators, rcond)
    chosen = np.empty(1, dtype=np.int64)

    def run(gamma: Array, wrench: Array, torques: Array, status: np.ndarray, residual: Array, relative: Array) -> None:
        chosen[0] = -1
        kernel(gamma, wrench, choice, rank_rcond, first, second, threshold, torques, status, residual, relative, chosen)

    return run


def single_set_d2(
    gamma: Array,
    wrench: Array,
    choice: int,
    *,
    rcond: float | None = None,
    primary: tuple[int, int] = (0, 1),
    set_rcond: float | None = None,
):
    """τ, status, residuals and the chosen set (as i·r + j, −1 for none) of a flat batch.

    ``primary`` is the fixed set of ``MASTER_SLAVE`` (0-based), singular when
    r_S ≤ ``set_rcond`` (default 2·eps).
    """
    gamma, wrench = kernel_inputs(gamma, wrench)
    torques, status, residual, relative = outputs(gamma)
    chosen = np.empty(gamma.shape[0], dtype=np.int64)
    chosen.fill(-1)
    first, second = sorted(primary)
    threshold = 2 * np.finfo(np.float64).eps if set_rcond is None else set_rcond
    rank_rcond = default_rcond(gamma.shape[1], rcond)
    _single_set_d2(gamma, wrench, choice, rank_rcond, first, second, float(threshold), torques, status, residual, relative, chosen)

    def again(scaled: Array, load: Array) -> tuple:
        return single_set_d2(scaled, load, choice, rcond=rcond, primary=primary, set_rcond=set_rcond)

    return at_unit_scale(gamma, wrench, (torques, status, residual, relative, chosen), again)


def compiled_single_set(
    problem: ForceProblem, choice: int, *, rcond: float | None = None, primary: tuple[int, int] | None = None, set_rcond=None
) -> CompiledResult:
    """The compiled path of :class:`~distributors.switching.Switching` and :class:`~distributors.switching.MasterSlave` (d = 2)."""
    fixed = (0, 1) if primary is None else tuple(primary)
    torques, status, residual, relative, chosen = single_set_d2(
        problem.gamma, problem.wrench, choice, rcond=rcond, primary=fixed, set_rcond=set_rcond
    )
    n_actuators = problem.n_actuators
    labels = {}
    for k in np.flatnonzero((status == _SINGULAR) & (chosen >= 0)):
        members = fixed if choice == MASTER_SLAVE else (chosen[k] // n_actuators, chosen[k] % n_actuators)
        labels[int(k)] = ",".join(str(i + 1) for i in members)
    return with_messages(problem, torques, status, residual, relative, labels)


@warm_up
def _compile_single_sets() -> None:
    three = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    four = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]]])
    wrench = np.array([[1.0, 2.0]])
    for example in (three, four):
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            for choice in (SWITCH_MU, SWITCH_R, MASTER_SLAVE):
                single_set_d2(gamma, load, choice)

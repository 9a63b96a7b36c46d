"""Compiled single primary sets for d = 2: the switching schemes (best set by μ or r) and master–slave (a fixed set).

u_S = (w₀b₁ − w₁b₀, a₀w₁ − a₁w₀)/det Γ_S for S = {i, j} with rows (a, b) (eq. 9).
See :mod:`distributors.kernels.d2_blocks`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from distributors.core.problem import ForceProblem
from distributors.core.solve_output import CompiledOutput
from distributors.core.types import Array
from distributors.kernels.d2_blocks import (
    BLOCK,
    CODE_OK,
    CODE_SINGULAR,
    FREE_ROW,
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

SWITCH_MU, SWITCH_R, MASTER_SLAVE = 0, 1, 2
"""Which set: the largest μ_S, the largest r_S (the switching scheme of section IV), or a fixed one."""

_A0, _A1, _B0, _B1, _U0, _U1 = range(FREE_ROW, FREE_ROW + 6)
"""Rows of a block's lanes: the chosen set's rows (a, b), and u_S (eq. 9)."""


def _make_single_set(actuators: int, method: int, block_size: int = BLOCK):
    """The kernel of :func:`single_set_d2` for one primary set per instance, specialised on r and the choice of the
    set (see averages: each its own loops, without the others' branches)."""
    ACTUATORS, METHOD, BLOCK_SIZE = actuators, method, block_size  # noqa: N806 - constants of the compiled kernel

    def kernel(gamma, wrench, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
        """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE),
        in blocks of instances (:data:`BLOCK`). The best is the first set of the largest score, as in a loop over
        the pairs in order; its rows are carried along instead of looked up."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        rows, load, block, lanes, codes, picks = block_scratch(ACTUATORS, BLOCK_SIZE)
        for start in range(0, count, BLOCK_SIZE):
            here = min(BLOCK_SIZE, count - start)
            open_block(gamma, wrench, start, here, rows, load, lanes, n_actuators)
            for k in range(here):  # the pairs inside: r is a constant, so they unroll, and the best stays in registers
                best = -1.0
                pick0 = first
                pick1 = second
                best_a0 = rows[first, 0, k]
                best_a1 = rows[first, 1, k]
                best_b0 = rows[second, 0, k]
                best_b1 = rows[second, 1, k]
                for i in range(n_actuators):
                    for j in range(i + 1, n_actuators):
                        a0, a1, b0, b1, det = pair_rows(rows, lanes, i, j, k)
                        if METHOD != MASTER_SLAVE:
                            score = abs(det) if METHOD == SWITCH_MU else r_and_sigma(a0, a1, b0, b1, det)[0]
                            better = score > best
                            best = score if better else best
                            pick0 = i if better else pick0
                            pick1 = j if better else pick1
                            best_a0 = a0 if better else best_a0
                            best_a1 = a1 if better else best_a1
                            best_b0 = b0 if better else best_b0
                            best_b1 = b1 if better else best_b1
                picks[0, k] = pick0
                picks[1, k] = pick1
                lanes[_A0, k] = best_a0
                lanes[_A1, k] = best_a1
                lanes[_B0, k] = best_b0
                lanes[_B1, k] = best_b1
            classify_block(here, rcond, lanes, codes)
            for k in range(here):
                a0 = lanes[_A0, k]
                a1 = lanes[_A1, k]
                b0 = lanes[_B0, k]
                b1 = lanes[_B1, k]
                w0 = load[0, k]
                w1 = load[1, k]
                det = a0 * b1 - a1 * b0
                ok = codes[k] == CODE_OK
                set_singular = det == 0.0 or (METHOD == MASTER_SLAVE and r_and_sigma(a0, a1, b0, b1, det)[0] <= set_rcond)
                codes[k] = CODE_SINGULAR if ok and set_singular else codes[k]
                picks[0, k] = picks[0, k] if ok else -1  # the set's label is wanted only where the rank test passed
                lanes[_U0, k] = (w0 * b1 - w1 * b0) / det
                lanes[_U1, k] = (a0 * w1 - a1 * w0) / det
            for k in range(here):  # the chosen set only where the status is not OK: rare, and the branch is predicted
                if codes[k] != CODE_OK:
                    chosen[start + k] = picks[0, k] * n_actuators + picks[1, k] if picks[0, k] >= 0 else -1
            for i in range(n_actuators):
                for k in range(here):
                    block[i, k] = lanes[_U0, k] if i == picks[0, k] else (lanes[_U1, k] if i == picks[1, k] else 0.0)
            residual_block(rows, load, here, block, lanes, codes, n_actuators)
            store_block(torques, status, residual, relative, start, here, block, lanes, codes, n_actuators)

    with kernel_cache():  # made at run time, after the import: cached with the others
        return njit(cache=True, nogil=True, error_model="numpy")(kernel)


_SINGLE_SETS: dict[tuple[int, int, int], Any] = {}
"""The kernel of each (r, choice of the set, block size), made on first use."""


def _kernel(n_actuators: int, method: int, block_size: int = BLOCK):
    key = (n_actuators, method, block_size)
    if key not in _SINGLE_SETS:
        _SINGLE_SETS[key] = _make_single_set(*key)
    return _SINGLE_SETS[key]


def _single_set_d2(gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
    """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE)."""
    _kernel(gamma.shape[1], method)(gamma, wrench, rcond, first, second, set_rcond, torques, status, residual, relative, chosen)


def instance_kernel(
    n_actuators: int, choice: int, *, rcond: float | None = None, primary: tuple[int, int] = (0, 1), set_rcond: float | None = None
):
    """``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)`` of :func:`single_set_d2`, its constants bound,
    compiled for blocks of one."""
    kernel = _kernel(n_actuators, choice, block_size=1)
    first, second = sorted(primary)
    threshold = 2 * np.finfo(np.float64).eps if set_rcond is None else float(set_rcond)
    rank_rcond = default_rcond(n_actuators, rcond)
    chosen = np.empty(1, dtype=np.int32)

    def run(gamma: Array, wrench: Array, torques: Array, status: np.ndarray, residual: Array, relative: Array) -> None:
        kernel(gamma, wrench, rank_rcond, first, second, threshold, torques, status, residual, relative, chosen)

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
    """τ, status, residuals and the chosen set (as i·r + j in int32, −1 for none) of a flat batch.

    ``primary`` is the fixed set of ``MASTER_SLAVE`` (0-based), singular when
    r_S ≤ ``set_rcond`` (default 2·eps).
    """
    gamma, wrench = kernel_inputs(gamma, wrench)
    torques, status, residual, relative = outputs(gamma)
    chosen = np.empty(gamma.shape[0], dtype=np.int32)  # written only where the status is not OK (−1: the rank test failed)
    first, second = sorted(primary)
    threshold = 2 * np.finfo(np.float64).eps if set_rcond is None else set_rcond
    rank_rcond = default_rcond(gamma.shape[1], rcond)
    _single_set_d2(gamma, wrench, choice, rank_rcond, first, second, float(threshold), torques, status, residual, relative, chosen)

    def again(scaled: Array, load: Array) -> tuple:
        return single_set_d2(scaled, load, choice, rcond=rcond, primary=primary, set_rcond=set_rcond)

    return at_unit_scale(gamma, wrench, (torques, status, residual, relative, chosen), again)


def compiled_single_set(
    problem: ForceProblem, choice: int, *, rcond: float | None = None, primary: tuple[int, int] | None = None, set_rcond=None
) -> CompiledOutput:
    """The compiled path of :class:`~distributors.methods.paper.switching.Switching` and
    :class:`~distributors.methods.paper.switching.MasterSlave` (d = 2)."""
    fixed = (0, 1) if primary is None else tuple(primary)
    torques, status, residual, relative, chosen = single_set_d2(
        problem.gamma, problem.wrench, choice, rcond=rcond, primary=fixed, set_rcond=set_rcond
    )
    n_actuators = problem.n_actuators
    labels = {}
    not_ok = np.flatnonzero(status != CODE_OK)  # a pass over the statuses; the set's label only where they are not OK
    for k in not_ok[(status[not_ok] == CODE_SINGULAR) & (chosen[not_ok] >= 0)]:
        members = fixed if choice == MASTER_SLAVE else (chosen[k] // n_actuators, chosen[k] % n_actuators)
        labels[int(k)] = ",".join(str(i + 1) for i in members)
    return with_messages(problem, torques, status, residual, relative, labels)


@warm_up
def _compile_single_sets(scope: Scope = EVERYTHING) -> None:
    wrench = np.array([[1.0, 2.0]])
    for n_actuators in scope.sizes(2, (3, 4)):
        example = d2_example(n_actuators)
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            for choice in (SWITCH_MU, SWITCH_R, MASTER_SLAVE):
                single_set_d2(gamma, load, choice)
        if scope.prepared_calls:
            for choice in (SWITCH_MU, SWITCH_R, MASTER_SLAVE):
                instance_kernel(n_actuators, choice)(example, wrench, *outputs(example))

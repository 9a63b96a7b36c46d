"""Compiled blocks of the batch's warm daqp stages: a block of instances' unit-scale data at once before the loop of
solves, and the checks of their answers at once after it.

The limits QP's and the minimum-peak LP's batches run one warm ``daqp.Model`` along the batch in order (each solve
starts from the last instance's active set). The solves are Python calls, one per instance; everything around them is
done here, one compiled call per block of instances rather than two per instance, with the same single-instance
helpers as the prepared calls (:mod:`distributors.kernels.instance`, :mod:`distributors.kernels.baselines.min_peak_lp`),
so that an instance is settled on the same numbers either way:

- :func:`block_inputs`: the finite test, the unit scales (a, b) with the rank
  certificate (:func:`~distributors.kernels.instance.unit_scale_certified`), and daqp's data of each instance;
- :func:`qp_block_checks`: τ = x·b/a, the equilibrium and limit checks and the KKT conditions from daqp's own
  multipliers (:func:`~distributors.kernels.instance.qp_multipliers_pass`);
- :func:`peak_block_checks`: the polished vertex and its dual bound
  (:func:`~distributors.kernels.baselines.min_peak_lp.certify_peak_lp`), then the same equilibrium and limit checks.

An instance whose scales are not certified gets a = 0 and is not solved; one whose answer fails a check is not
accepted. Neither decides a status: the batch's next stage does.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.baselines.min_peak_lp import certify_peak_lp, fill_peak_lp, peak_lp_layout
from distributors.kernels.instance import (
    DAQP_MULTIPLIERS,
    answer_checks,
    fill_daqp,
    qp_multipliers_pass,
    unit_scale_certified,
)
from distributors.kernels.warmup import read_only, warm_up


@njit(cache=True, nogil=True)
def block_inputs(gamma, wrench, lower, upper, rcond, matrices, high, low, scales, peak):
    """For each instance n of the block Γ (N, r, d), w (N, d): its scales into ``scales[n]`` = (a, b/a), or (0, 0)
    where Γ, w are not finite or the rank certificate fails; where certified, daqp's data of the instance. For the
    limits QP (``peak`` False) A = (Γ/a)ᵀ into ``matrices[n]`` (d, r) and its bounds into ``high[n]``, ``low[n]``
    (r + d), as :func:`~distributors.kernels.instance.daqp_inputs` fills the prepared call's; for the minimum-peak LP
    the balance rows into ``matrices[n, :d, :r]`` (the rows ±τᵢ − t are the caller's, in every block row) and its
    bounds (:func:`~distributors.kernels.baselines.min_peak_lp.fill_peak_lp`)."""
    size, _, task_dim = gamma.shape
    work = np.empty((task_dim, task_dim))
    for n in range(size):
        gamma_scale, wrench_scale = unit_scale_certified(gamma[n], wrench[n], rcond, work)
        if gamma_scale == 0.0:
            scales[n, 0] = scales[n, 1] = 0.0
            continue
        if peak:
            fill_peak_lp(gamma[n], wrench[n], lower, upper, gamma_scale, wrench_scale, matrices[n], high[n], low[n])
        else:
            fill_daqp(gamma[n], wrench[n], lower, upper, gamma_scale, wrench_scale, matrices[n], high[n], low[n])
        scales[n, 0], scales[n, 1] = gamma_scale, wrench_scale / gamma_scale


@njit(cache=True, nogil=True)
def qp_block_checks(
    gamma, wrench, lower, upper, weights, lower_index, upper_index, tolerances, answers, multipliers, solved, scales, torques
):
    """τ = x·b/a of each solved instance into ``torques[n]`` and whether it passes every check of the pipeline:
    finite, the equilibrium and limit tolerances (``tolerances`` = equilibrium rtol, limit atol, KKT rtol), and the
    KKT conditions of min ½τᵀWτ with daqp's multipliers ``multipliers[n]`` (r bounds, then d rows). Returns the
    accepted mask; the rows of the others are NaN."""
    size, n_actuators, task_dim = gamma.shape
    accepted = np.zeros(size, dtype=np.bool_)
    numbers = np.empty(6)
    for n in range(size):
        if solved[n]:
            answer_checks(gamma[n], wrench[n], lower, upper, answers[n], scales[n, 1], torques[n], numbers)
            passes = numbers[0] == 1.0 and numbers[2] <= tolerances[0] and numbers[4] <= tolerances[1]
            accepted[n] = passes and qp_multipliers_pass(
                gamma[n], lower, upper, answers[n], multipliers[n], DAQP_MULTIPLIERS, lower_index, upper_index,
                scales[n, 0], scales[n, 1], weights, tolerances[2],
            )  # fmt: skip
        if not accepted[n]:
            torques[n, :] = np.nan
    return accepted


@njit(cache=True, nogil=True)
def peak_block_checks(gamma, wrench, lower, upper, peak_rtol, answers, solved, scales, torques, peaks):
    """Each solved instance's answer (τ, t) polished to its vertex and certified by its dual bound (kept where the
    bound meets the peak within ``peak_rtol``), then τ = x·b/a into ``torques[n]`` with the equilibrium and limit
    checks at 1e-9 (as the prepared call's); its peak max|τᵢ| into ``peaks[n]``. Returns the accepted mask; the rows of
    the others are NaN."""
    size, n_actuators, task_dim = gamma.shape
    floats, integers = peak_lp_layout(n_actuators, task_dim)
    space, pivots = np.zeros(floats), np.zeros(integers, dtype=np.int64)
    unit, numbers = np.empty(n_actuators), np.empty(6)
    accepted = np.zeros(size, dtype=np.bool_)
    for n in range(size):
        if solved[n]:
            gamma_scale, torque_scale = scales[n, 0], scales[n, 1]
            wrench_scale = torque_scale * gamma_scale  # a product of powers of two: b exactly
            peak, bound = certify_peak_lp(
                gamma[n], wrench[n], lower, upper, gamma_scale, wrench_scale, answers[n], unit, space, pivots
            )
            if peak - bound <= peak_rtol * peak:
                answer_checks(gamma[n], wrench[n], lower, upper, unit, torque_scale, torques[n], numbers)
                accepted[n] = numbers[0] == 1.0 and numbers[2] <= 1e-9 and numbers[4] <= 1e-9
                peaks[n] = peak * torque_scale
        if not accepted[n]:
            torques[n, :] = np.nan
            peaks[n] = np.nan
    return accepted


@warm_up
def _compile_warm_blocks() -> None:
    """The signatures of the batch stages: read-only blocks of Γ, w and limits (the forms they hand these kernels),
    writeable buffers."""
    gamma, wrench = read_only(np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]]), np.array([[1.0, 2.0]]))
    lower, upper = read_only(np.full(3, -5.0), np.full(3, 5.0))
    scales, solved = np.zeros((1, 2)), np.ones(1, dtype=np.bool_)
    transposed, high, low = np.zeros((1, 2, 3)), np.zeros((1, 5)), np.zeros((1, 5))
    block_inputs(gamma, wrench, lower, upper, 1e-12, transposed, high, low, scales, False)
    index = np.arange(3, dtype=np.int64)
    qp_block_checks(gamma, wrench, lower, upper, np.ones(3), index, index, np.array([1e-9, 1e-9, 1e-6]),
                    np.ones((1, 3)), np.zeros((1, 5)), solved, scales, np.zeros((1, 3)))  # fmt: skip
    constraints, peak_high, peak_low = np.zeros((1, 8, 4)), np.zeros((1, 12)), np.zeros((1, 12))
    block_inputs(gamma, wrench, lower, upper, 1e-12, constraints, peak_high, peak_low, scales, True)
    peak_block_checks(gamma, wrench, lower, upper, 1e-9, np.array([[0.0, 1.0, 1.0, 1.0]]), solved, scales,
                      np.zeros((1, 3)), np.zeros(1))  # fmt: skip

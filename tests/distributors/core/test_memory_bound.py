"""Bounded memory at any batch size: methods that enumerate the C(r, d) sets solve in slices within their budget.

The bound is checked with tracemalloc, which sees numpy's allocations. The
allowance beyond the budget is what grows with the batch by design: a few
copies of the inputs and outputs per instance, of which the largest is the
per-set weights of ``info`` (C(r, d) floats).
"""

from __future__ import annotations

import tracemalloc
from math import comb

import numpy as np
import pytest

import distributors
from distributors.core.solve_output import merge_outputs, solve_within_budget

R, D = 12, 6
SETS = comb(R, D)  # 924
BUDGET = 8 * 1024**2
ALLOWANCE_PER_INSTANCE = 4 * (SETS + R * D + 4 * R) * 8
"""Four copies of: the weights per set, Γ, and τ with its bounds and checks."""


def peak_bytes(distributor: distributors.Distributor, gamma: np.ndarray, wrench: np.ndarray) -> int:
    distributor.distribute(gamma[:2], wrench[:2])  # compile and import outside the measurement
    tracemalloc.start()
    try:
        distributor.distribute(gamma, wrench)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def enumerating() -> list[str]:
    found = []
    for name in distributors.names():
        distributor = distributors.get(name)
        if distributor.working_bytes(R, D) > 0:
            found.append(name)
    return found


def test_the_set_enumerating_methods_declare_their_temporaries():
    names = enumerating()
    assert {"r", "mu", "mu2", "mu-adjugate", "eq15-as-printed", "switch-mu", "switch-r"} <= set(names)
    # Γ_S alone for every set is C(r, d)·d² floats per instance: a declaration below that cannot hold
    assert all(distributors.get(name).working_bytes(R, D) >= SETS * D * D * 8 for name in names)


@pytest.mark.parametrize("name", ["r", "mu-adjugate", "switch-r", "mu"])
def test_peak_memory_stays_within_the_budget_at_any_batch_size(name):
    rng = np.random.default_rng(12)
    gamma, wrench = rng.normal(size=(160, R, D)), rng.normal(size=(160, D))
    distributor = distributors.get(name, kernel="generic") if name == "mu" else distributors.get(name)
    distributor.memory_budget = BUDGET
    assert distributor.working_bytes(R, D) * 160 > 4 * BUDGET, "the batch must be larger than one slice"
    peaks = {}
    for count in (40, 160):
        peaks[count] = peak_bytes(distributor, gamma[:count], wrench[:count])
        assert peaks[count] <= BUDGET + count * ALLOWANCE_PER_INSTANCE, (count, peaks[count] / 1e6)
    assert peaks[160] - peaks[40] <= 120 * ALLOWANCE_PER_INSTANCE


def test_slices_give_the_answers_of_one_call():
    rng = np.random.default_rng(3)
    gamma, wrench = rng.normal(size=(30, 6, 3)), rng.normal(size=(30, 3))
    gamma[4, :, 0] = 0.0  # one rank-deficient instance, so statuses differ along the batch
    for name in ["r", "mu-adjugate", "switch-mu", "eq15-as-printed"]:
        whole = distributors.get(name).distribute(gamma, wrench)
        sliced = distributors.get(name)
        sliced.memory_budget = sliced.working_bytes(6, 3) * 7  # slices of 7 instances
        parts = sliced.distribute(gamma, wrench)
        np.testing.assert_array_equal(parts.status, whole.status)
        np.testing.assert_allclose(parts.torques, whole.torques, rtol=1e-13, atol=1e-13)
        assert set(parts.info) == set(whole.info)


def test_merge_keeps_every_field_of_every_slice():
    from distributors.core.distribution import SolverReport, Status
    from distributors.core.distributor import SolveOutput
    from distributors.core.problem import prepare_problem

    problem = prepare_problem(np.eye(3)[None].repeat(5, axis=0), np.ones((5, 3)))

    def solve(part):
        n = part.size
        report = SolverReport.blank(n)
        report.iterations[:] = part.flat_index
        status = np.full(n, Status.OK, np.int8) if part.flat_index[0] else np.full(n, Status.FAILED, np.int8)
        return SolveOutput(part.wrench.copy(), status=status, per_instance={"index": part.flat_index.copy()}, solver=report)

    merged = solve_within_budget(solve, problem, bytes_per_instance=10, budget=20)  # slices of 2
    np.testing.assert_array_equal(merged.per_instance["index"], np.arange(5))
    np.testing.assert_array_equal(merged.solver.iterations, np.arange(5))
    np.testing.assert_array_equal(merged.status, [Status.FAILED, Status.FAILED, Status.OK, Status.OK, Status.OK])
    assert merge_outputs([solve(problem)]).torques.shape == (5, 3)

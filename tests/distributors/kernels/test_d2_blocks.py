"""The d = 2 kernels run in blocks of instances; each instance's answer must be what it gets alone.

A kernel fills a block's rows with up to BLOCK instances and runs each step over the whole block. A step that
read a row another instance had written, or a remainder block that kept the previous block's values, would make
an instance's answer depend on its neighbours. The single-instance path's kernel, the same code compiled for
blocks of one instance and called on each instance alone, is the reference, to the bit. The numpy paths stay
the reference for the numbers themselves (``tests/distributors/kernels/test_kernels.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors.kernels.baselines import min_norm_d2
from distributors.kernels.d2_blocks import BLOCK, outputs
from distributors.kernels.paper import averages_d2 as averages
from distributors.kernels.paper import single_set_d2 as single_set
from tests.distributors.kernels.test_kernels import hostile_batch

AVERAGES = [(averages.MU_POWER, 1.0), (averages.MU_POWER, 2.0), (averages.MU_POWER, 3.0), (averages.R_WEIGHTS, 1.0)]
AVERAGES += [(averages.PRINTED_EQ15, 1.0)]


def _alone(run, gamma, wrench):
    """Each instance through ``run`` on its own: τ, status, residual and relative residual of the batch."""
    torques, status, residual, relative = outputs(gamma)
    for n in range(gamma.shape[0]):
        run(gamma[n : n + 1], wrench[n : n + 1], torques[n : n + 1], status[n : n + 1], residual[n : n + 1], relative[n : n + 1])
    return torques, status, residual, relative


def _batch_and_alone(batch, run, gamma, wrench):
    torques, status, residual, relative = outputs(gamma)
    batch(gamma, wrench, torques, status, residual, relative)
    return (torques, status, residual, relative), _alone(run, gamma, wrench)


def _same_bits(first, second):
    for one, other in zip(first, second):
        assert one.dtype == other.dtype and np.array_equal(one.view(np.uint8), other.view(np.uint8))


@pytest.mark.parametrize("count", [1, BLOCK - 1, BLOCK, 3 * BLOCK + 5])
@pytest.mark.parametrize("n_actuators", [3, 4])  # the suite's r, compiled by the warm-ups
def test_every_kernel_answers_each_instance_of_a_batch_as_alone(count, n_actuators, rng):
    gamma, wrench = hostile_batch(rng, count=count, n_actuators=n_actuators)
    gamma, wrench = np.ascontiguousarray(gamma), np.ascontiguousarray(wrench)
    rcond = 4 * np.finfo(float).eps
    for weighting, power in AVERAGES:
        average = averages._kernel(n_actuators, weighting, power)
        alone = averages.instance_kernel(n_actuators, weighting, power=power, rcond=rcond)
        _same_bits(*_batch_and_alone(lambda g, w, *out, k=average, p=power: k(g, w, p, rcond, *out), alone, gamma, wrench))
    minimum = min_norm_d2._kernel(n_actuators)
    alone = min_norm_d2.instance_kernel(n_actuators, rcond=rcond)
    _same_bits(*_batch_and_alone(lambda g, w, *out: minimum(g, w, rcond, *out), alone, gamma, wrench))
    chosen = np.empty(count, dtype=np.int32)
    for choice in (single_set.SWITCH_MU, single_set.SWITCH_R, single_set.MASTER_SLAVE):
        one_set = single_set._kernel(n_actuators, choice)
        alone = single_set.instance_kernel(n_actuators, choice, rcond=rcond, primary=(0, 2), set_rcond=1e-3)
        batch = lambda g, w, *out, k=one_set: k(g, w, rcond, 0, 2, 1e-3, *out, chosen)  # noqa: E731
        _same_bits(*_batch_and_alone(batch, alone, gamma, wrench))


@pytest.mark.parametrize("scale", [1e55, 1e-55, 1.0])
def test_mu_to_a_power_other_than_one_or_two_answers_at_any_scale(scale, rng):
    """|det Γ_S|³ overflows at |Γ| ≈ 1e55 and underflows at 1e-55, inside the range where Γ itself needs no
    scaling: the kernel solves those instances again at unit scale, and answers as the numpy path does."""
    gamma, wrench = hostile_batch(rng, count=300)
    gamma[::3] *= scale
    compiled = distributors.get("mu", power=3.0, kernel="compiled")
    generic = distributors.get("mu", power=3.0, kernel="generic")
    fast, slow = compiled.distribute(gamma, wrench), generic.distribute(gamma, wrench)
    np.testing.assert_array_equal(fast.status, slow.status)
    ok = slow.ok
    assert ok[::3].sum() > 50
    size = np.abs(slow.torques[ok]).max(axis=1, keepdims=True)
    np.testing.assert_allclose(fast.torques[ok] / size, slow.torques[ok] / size, rtol=0, atol=1e-9)
    call = compiled.prepare(4, 2)
    for n, size_n in list(zip(np.flatnonzero(ok), size[:, 0]))[::7]:
        answer = call(gamma[n], wrench[n])  # the single-instance path: no arithmetic error escapes, the same answer
        assert answer.status == slow.status[n]
        np.testing.assert_allclose(answer.torques / size_n, slow.torques[n] / size_n, rtol=0, atol=1e-9)


def test_mu_weights_out_of_range_even_at_unit_scale_go_to_the_numpy_path(rng):
    """With p = 2000 every μ_Sᵖ of a unit-scale Γ underflows: the kernel gives the batch to the numpy path."""
    gamma, wrench = hostile_batch(rng, count=50)
    with pytest.raises(FloatingPointError, match="float range"):
        averages.average_d2(gamma, wrench, averages.MU_POWER, power=2000.0)
    auto = distributors.get("mu", power=2000.0).distribute(gamma, wrench)
    generic = distributors.get("mu", power=2000.0, kernel="generic").distribute(gamma, wrench)
    np.testing.assert_array_equal(auto.status, generic.status)
    assert generic.ok.sum() > 10
    size = np.abs(generic.torques[generic.ok]).max(axis=1, keepdims=True)
    np.testing.assert_allclose(auto.torques[generic.ok] / size, generic.torques[generic.ok] / size, rtol=0, atol=1e-12)

"""The compiled entry points the prepared calls' fast paths take instead of numba's type dispatch."""

from __future__ import annotations

import numpy as np

import distributors
from distributors.kernels import instance
from distributors.kernels.warmup import direct_entry


def test_the_entry_point_answers_as_the_dispatcher():
    """daqp's unit-scale inputs through the entry point and through the dispatcher: the same scale and the same data,
    bit for bit, on a random Γ (9, 6); and the entry point is not the dispatcher."""
    rng = np.random.default_rng(3)
    gamma, wrench = rng.normal(size=(9, 6)), rng.normal(size=6)
    size = instance.qp_layout(9, 6)[-1]
    by_dispatch, by_entry = np.zeros(size), np.zeros(size)
    for data in (by_dispatch, by_entry):
        data[instance.RCOND] = 1e-12
    entry = direct_entry(instance.daqp_inputs, gamma, wrench, by_entry)
    assert entry is not instance.daqp_inputs
    assert entry(gamma, wrench, by_entry) == instance.daqp_inputs(gamma, wrench, by_dispatch) > 0.0
    assert by_entry.tobytes() == by_dispatch.tobytes()


def test_without_a_compiled_specialisation_the_dispatcher_is_kept():
    """Something that is not a numba dispatcher (a plain function) comes back as it is."""

    def plain(x):
        return x + 1

    assert direct_entry(plain, 1.0) is plain


def test_a_prepared_call_takes_read_only_and_foreign_inputs_as_distribute_does():
    """A read-only Γ (what a caller's frozen buffer gives), a transposed (Fortran-ordered) Γ and integer w reach the
    fast path only as C-contiguous float64 arrays or as they are: every form answers as ``distribute`` does."""
    rng = np.random.default_rng(4)
    gamma, wrench = rng.normal(size=(9, 6)), rng.normal(size=6).round() * 3
    method = distributors.get("qp-daqp")
    call = method.prepare(9, 6, -2.0, 2.0)
    reference = method.distribute(gamma, wrench, -2.0, 2.0)
    frozen = gamma.copy()
    frozen.flags.writeable = False
    for g, w in ((gamma, wrench), (frozen, wrench), (np.asfortranarray(gamma), wrench), (gamma, wrench.astype(np.int64))):
        answer = call(g, w)
        assert answer.status == reference.status[()]
        np.testing.assert_allclose(answer.torques, reference.torques, rtol=0, atol=1e-9)

"""A prepared call shared by two threads: the second one in is refused with ConcurrentUseError, never served a wrong
answer (the issue: another instance's τ returned as OK, and a crash inside HiGHS)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import distributors
from tests.conftest import well_conditioned


def test_a_call_entered_while_another_thread_is_inside_is_refused():
    call = distributors.get("mu").prepare(4, 2)
    gamma, wrench = well_conditioned(np.random.default_rng(0), 1, 4, 2)
    assert call._in_use.acquire(blocking=False)  # as if another thread were inside the call
    try:
        with pytest.raises(distributors.ConcurrentUseError, match="prepare one per thread"):
            call(gamma[0], wrench[0])
    finally:
        call._in_use.release()
    assert call(gamma[0], wrench[0]).status == distributors.Status.OK  # free again


@pytest.mark.parametrize("name, shape", [("mu", (4, 2)), ("qp-daqp", (4, 2)), ("min-norm", (9, 6)), ("min-max", (9, 6))])
def test_two_threads_on_one_call_get_only_right_answers_or_the_error(name, shape):
    """Each thread balances its own instances; whatever interleaving the machine gives, every OK answer balances the
    thread's own w (recomputed here), and every refusal is ConcurrentUseError."""
    call = distributors.get(name).prepare(*shape, -5.0, 5.0)
    problems = [well_conditioned(np.random.default_rng(seed), 300, *shape) for seed in (1, 2)]
    wrong, errors, other = [], [], []

    def work(gammas, wrenches):
        for gamma, wrench in zip(gammas, wrenches):
            try:
                answer = call(gamma, wrench)
            except distributors.ConcurrentUseError:
                errors.append(1)
                continue
            except Exception as error:  # noqa: BLE001 - recorded: the test fails on it
                other.append(error)
                continue
            if answer.status == distributors.Status.OK and not np.allclose(gamma.T @ answer.torques, wrench, atol=1e-7):
                wrong.append(answer)

    threads = [threading.Thread(target=work, args=problem) for problem in problems]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert wrong == [] and other == []

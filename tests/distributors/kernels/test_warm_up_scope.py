"""What a run compiles before its workers fork: its cases' shapes, without the prepared calls' kernels."""

from __future__ import annotations

import numpy as np
import pytest

from distributors.kernels.baselines import min_norm_d2
from distributors.kernels.paper import averages_d2, single_set_d2
from distributors.kernels.warmup import EVERYTHING, Scope, d2_example

RUN = Scope(frozenset({(4, 2), (6, 3), (8, 6)}), prepared_calls=False)


def test_a_scope_names_the_r_of_each_d_and_what_it_covers():
    assert EVERYTHING.sizes(2, (3, 4)) == (3, 4)
    assert RUN.sizes(2, (3, 4)) == (4,) and RUN.sizes(3, ()) == (6,) and RUN.sizes(5, (3,)) == ()
    assert EVERYTHING.covers(RUN) and not RUN.covers(EVERYTHING)
    assert Scope(frozenset({(4, 2), (5, 2)})).covers(Scope(frozenset({(4, 2)}), prepared_calls=True))
    assert not RUN.covers(Scope(frozenset({(4, 2)})))  # it left out the prepared calls
    assert not RUN.covers(Scope(frozenset({(5, 2)}), prepared_calls=False))


@pytest.mark.parametrize("n_actuators", [2, 3, 4, 7])
def test_the_d2_example_has_full_rank(n_actuators):
    example = d2_example(n_actuators)
    assert example.shape == (1, n_actuators, 2)
    assert np.linalg.matrix_rank(example[0]) == 2


@pytest.mark.parametrize(
    "module, warm_up, batch, single",
    [
        (averages_d2, "_compile_averages", "average_d2", "instance_kernel"),
        (single_set_d2, "_compile_single_sets", "single_set_d2", "instance_kernel"),
        (min_norm_d2, "_compile_min_norm", "min_norm_d2", "instance_kernel"),
    ],
)
def test_a_d2_warm_up_compiles_only_the_scope(monkeypatch, module, warm_up, batch, single):
    calls = []
    monkeypatch.setattr(module, batch, lambda gamma, *args, **kwargs: calls.append(("batch", gamma.shape[1])))

    def instance(n_actuators, *args, **kwargs):
        calls.append(("single", n_actuators))
        return lambda *arrays: None

    monkeypatch.setattr(module, single, instance)
    getattr(module, warm_up)(RUN)
    assert {kind for kind, _ in calls} == {"batch"} and {r for _, r in calls} == {4}
    calls.clear()
    getattr(module, warm_up)(EVERYTHING)
    assert {(kind, r) for kind, r in calls} == {("batch", 3), ("batch", 4), ("single", 3), ("single", 4)}

"""Statuses print as names: ``Distribution.status_names`` is ``Status(code).name`` of every instance, in its shape."""

from __future__ import annotations

import numpy as np

import distributors
from distributors import Status


def test_status_names_are_the_enum_names_of_the_codes():
    gamma = np.random.default_rng(1).normal(size=(2, 3, 4, 2))
    gamma[0, 1] = np.nan  # INVALID
    gamma[1, 2] = np.outer(np.arange(1.0, 5.0), [1.0, 2.0])  # rank 1: SINGULAR
    result = distributors.get("min-norm").distribute(gamma, np.ones(2))
    assert result.status_names.shape == result.status.shape == (2, 3)
    expected = np.vectorize(lambda code: Status(code).name)(result.status)
    np.testing.assert_array_equal(result.status_names, expected)
    assert {"OK", "INVALID", "SINGULAR"} == set(result.status_names.ravel())

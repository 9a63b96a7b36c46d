"""Shared problem generators for the tests."""

from __future__ import annotations

import numpy as np
import pytest


def well_conditioned(rng: np.random.Generator, batch: int, n_actuators: int, task_dim: int, max_cond: float = 50.0):
    """Random Γ (batch, r, d) whose every instance has cond(Γ) ≤ max_cond, and w (batch, d)."""
    gammas = []
    while len(gammas) < batch:
        candidate = rng.normal(size=(n_actuators, task_dim))
        if np.linalg.cond(candidate) <= max_cond:
            gammas.append(candidate)
    return np.array(gammas), rng.normal(size=(batch, task_dim))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261215)

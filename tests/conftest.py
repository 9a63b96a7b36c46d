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


SMALL_RUN_DISTRIBUTORS = [
    "mu", "mu2", "r", "mu-adjugate", "eq15-as-printed", "switch-mu", "master-slave", "min-norm", "qp", "min-max", "smooth-qp",
    "test-raises", "test-unbuildable",
]
"""Distributors of the small run: the paper's, the baselines, and two that fail on purpose."""


def small_cases():
    """The paper's paths at 201 points, a coarse workspace grid and the cable path: a run in seconds."""
    import dataclasses

    from benchmarks import cases

    hostile = dataclasses.replace(cases.cable_path(41), description=HOSTILE_DESCRIPTION)
    return [
        cases.paper_horizontal(201),
        cases.paper_vertical(201),
        cases._paper_workspace("paper-workspace", resolution=24, ring=None),
        hostile,
    ]


HOSTILE_DESCRIPTION = 'cable path <script>window.__pwned = 1</script><img src=x onerror="window.__pwned = 2">'
"""A description that would run script if the report did not escape it."""


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """One run of :func:`small_cases` × SMALL_RUN_DISTRIBUTORS, with the report rendered."""
    import distributors
    from benchmarks.runner import run
    from distributors.base import Distributor
    from report import render_run

    class Raises(Distributor):
        def _solve(self, problem):
            raise RuntimeError("deliberate failure <b>not bold</b>")

    def unbuildable():
        raise distributors.SolverNotAvailableError("solver 'nothing' is not installed")

    distributors.register("test-raises", Raises, description="raises on every call")
    distributors.register("test-unbuildable", unbuildable, description="cannot be built")
    try:
        summary = run(small_cases(), SMALL_RUN_DISTRIBUTORS, output_root=tmp_path_factory.mktemp("runs"), run_id="small",
                      progress=False, command=["bench", "run", "(test)"], jobs=2)
    finally:
        distributors.unregister("test-raises")
        distributors.unregister("test-unbuildable")
    render_run(summary.folder)
    return summary

"""A method and a metric of a user's own, added through the public routes, reach summary.csv and the report."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from numba import njit

import distributors
from benchmarks.analysis.summary import LoadResult, register_metric, unregister_metric
from benchmarks.run.runner import run
from benchmarks.suite import cases
from distributors.kernels.warmup import registered, warm_up
from report import render_run
from run_format import Column, RunPaths, Schema

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser


@njit(cache=False)
def _toy_kernel(gamma, wrench, torques):
    """τ = Γ(ΓᵀΓ)⁻¹w for d = 2 (the minimum-norm closed form), one instance at a time."""
    for n in range(gamma.shape[0]):
        a = b = c = 0.0
        for i in range(gamma.shape[1]):
            a += gamma[n, i, 0] * gamma[n, i, 0]
            b += gamma[n, i, 0] * gamma[n, i, 1]
            c += gamma[n, i, 1] * gamma[n, i, 1]
        det = a * c - b * b
        y0 = (c * wrench[n, 0] - b * wrench[n, 1]) / det
        y1 = (a * wrench[n, 1] - b * wrench[n, 0]) / det
        for i in range(gamma.shape[1]):
            torques[n, i] = gamma[n, i, 0] * y0 + gamma[n, i, 1] * y1


@warm_up
def _compile_toy() -> None:
    _toy_kernel(np.eye(3, 2)[None] + 0.5, np.ones((1, 2)), np.empty((1, 3)))


class ToyMinimumNorm(distributors.Distributor):
    """The minimum-norm τ through a compiled kernel of its own (d = 2)."""

    capabilities = distributors.Capabilities(
        guarantees=distributors.Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=distributors.Performance(closed_form=True, cost="batch"),
        family="baseline",
    )

    def _solve(self, problem):
        torques = np.empty((problem.size, problem.n_actuators))
        _toy_kernel(np.ascontiguousarray(problem.gamma), np.ascontiguousarray(problem.wrench), torques)
        return distributors.SolveOutput(torques=torques)


def median_peak(result: LoadResult) -> dict[str, float]:
    peak = result.peak
    return {"median_peak": float(np.nanmedian(peak)) if np.isfinite(peak).any() else float("nan")}


MEDIAN_PEAK = Column("median_peak", "float", "median over points of ‖τ‖∞", "median |τ| (toy)", "max", "lower")


def test_a_toy_distributor_and_metric_reach_the_tables_and_the_report(tmp_path):
    assert f"{__name__}._compile_toy" in registered()
    distributors.register("toy-min-norm", ToyMinimumNorm, description="minimum norm through a toy kernel")
    register_metric("median peak (toy)", median_peak, [MEDIAN_PEAK])
    try:
        summary = run(
            [cases.paper_vertical(101)],
            ["mu", "min-norm", "toy-min-norm"],
            output_root=tmp_path,
            run_id="toy",
            progress=False,
            jobs=2,
        )
        page = render_run(summary.folder, jobs=1).read_text(encoding="utf-8")
    finally:
        distributors.unregister("toy-min-norm")
        unregister_metric("median peak (toy)")
    paths = RunPaths(summary.folder)
    table = pd.read_csv(paths.summary)
    schema = Schema.from_list(json.loads(paths.summary_columns.read_text()))
    assert list(table.columns) == schema.names and schema.names[-1] == "median_peak" and schema["median_peak"] == MEDIAN_PEAK
    for name in ("mu", "min-norm", "toy-min-norm"):
        points = pd.read_csv(paths.points("paper-vertical", name))
        tau = points[[column for column in points.columns if column.startswith("tau_")]].to_numpy()
        expected = np.nanmedian(np.where((points["status"] == "OK").to_numpy()[:, None], np.abs(tau), np.nan).max(axis=1))
        row = table[table["distributor"] == name].iloc[0]
        assert row["median_peak"] == expected, name  # recomputed from the per-point file, independently of the metric
    toy, reference = (table[table["distributor"] == name].iloc[0] for name in ("toy-min-norm", "min-norm"))
    assert toy["OK"] == reference["OK"] and abs(toy["peak_torque"] - reference["peak_torque"]) <= 1e-12 * reference["peak_torque"]
    assert toy["gap_norm_worst"] == 1.0 or abs(toy["gap_norm_worst"] - 1.0) < 1e-12
    records = json.loads(paths.distributors.read_text())
    assert records["distributors"]["toy-min-norm"]["capabilities"]["family"] == "baseline"
    assert "toy-min-norm" in records["path_figure"]
    assert "median |τ| (toy)" in page and "toy-min-norm" in page


def test_compile_all_leaves_nothing_to_compile_in_a_fresh_process(tmp_path):
    """In a new process, after compile_all(), the suite's distributors on its shapes compile (or load) no kernel,
    with a load of its own at every point or one load broadcast over them all (as the built-in cases give it)."""
    script = """
import numpy as np
from numba.core import event
import distributors
from distributors.kernels import compile_all
compile_all()
rng = np.random.default_rng(0)
with event.install_recorder("numba:compile") as recorder:
    for n_actuators, task_dim in ((3, 2), (4, 2), (4, 3), (6, 3)):
        gamma, wrench = rng.normal(size=(5, n_actuators, task_dim)), rng.normal(size=(5, task_dim))
        shared = np.broadcast_to(wrench[0], wrench.shape)
        for name in distributors.names():
            most = distributors.capabilities(name).max_redundancy
            if distributors.capabilities(name).cost != "slow" and (most is None or n_actuators - task_dim <= most):
                for load in (wrench, shared):
                    distributors.get(name).distribute(gamma, load)
                    distributors.get(name).distribute(gamma, load, -0.5, 0.5)
compiled = sorted({str(record.data["dispatcher"].py_func.__qualname__) for _, record in recorder.buffer})
print("compiled after compile_all:", compiled)
"""
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # a fresh machine: nothing cached on disk yet
    completed = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=3000, check=True, env=environment
    )
    line = completed.stdout.strip().splitlines()[-1]
    assert line == "compiled after compile_all: []", line

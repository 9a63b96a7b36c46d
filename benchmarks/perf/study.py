"""A CPU-bound design study, in-process and on 2 local Dask workers, timed in interleaved rounds (``bench perf``).

The study (:data:`STUDY`) is the limits QP, the minimum-peak LP and μ on a
141² workspace grid of the dual arm, for two arm geometries: per-instance
solvers, so that the time goes into computing, not into moving data. The
two ways of running it alternate round by round
(:func:`~benchmarks.perf.timing.time_interleaved`), each on the same study into a
fresh run folder, and their ``study.csv`` must be identical. The cluster
(:func:`~benchmarks.sweep.cluster.local_cluster`: the kernels compiled, then the
workers forked) is started once, and its start-up is a row of its own.
"""

from __future__ import annotations

import itertools
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.perf.timing import Timing, time_interleaved

STUDY = """
[study]
name = "perf-study"
mechanism = "dual-arm-2r"
grid = { x = [-0.5, 1.0, GRID], y = [-0.5, 1.0, GRID] }
loads = [[1.0, 2.0], [0.0, 1.0]]
distributors = ["qp", "qp-daqp", "min-max", "mu"]
chunk = 10000
lower = -1.2
upper = 1.2

[study.axes]
"parameters.lengths" = [[1.0, 1.4, 1.5, 1.25], [1.0, 1.4, 1.8, 1.25]]
"""
"""The study of the scaling rows (a TOML study file, :mod:`benchmarks.sweep.study`), GRID points a side. Its chunks of
10,000 points make each task (a combination × chunk, with its 4 methods) about half a second of work on the reference
machine:
within the 0.2–2 s at which a worker's cost per task (scheduling, moving the result) is small beside it."""

STUDY_GRID = 141
"""Points a side of the study's grid by default: a few seconds of work in one process on the reference machine. 860
makes it a study of over a minute (``bench perf --study-grid 860``), whose singularity analysis (4.4 M set-points) is
beyond the default bound of ``bench sweep``: the perf study lifts that bound, its size being its own."""

IN_PROCESS = "study in-process"
ON_WORKERS = "study on 2 local Dask workers"


def study_rows(rounds: int, make_row: Any, *, study_text: str = STUDY, grid: int = STUDY_GRID) -> list[dict[str, Any]]:
    """The in-process and 2-worker wall times of a study (per task) of ``grid`` × ``grid`` points, their ratio against
    1/1.6, and the cluster's start-up, alone and added to one run."""
    from benchmarks.sweep.cluster import local_cluster
    from benchmarks.sweep.study import load_study, plan_tasks, run_study

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "perf-study.toml"
        path.write_text(study_text.replace("GRID", str(int(grid))))
        study = load_study(str(path), max_set_points=None)
        tasks = len(plan_tasks(study))
        started = time.perf_counter()
        client, cluster = local_cluster(2)
        start_up = time.perf_counter() - started
        counter = itertools.count()
        folders: dict[str, list[Path]] = {IN_PROCESS: [], ON_WORKERS: []}

        def run(label: str, client: Any) -> None:
            output = run_study(study, output_root=folder, run_id=f"run-{next(counter)}", client=client, progress=False)
            folders[label].append(output)

        try:
            timings = time_interleaved(
                {IN_PROCESS: lambda: run(IN_PROCESS, None), ON_WORKERS: lambda: run(ON_WORKERS, client)}, tasks, rounds=rounds
            )
        finally:
            client.close()
            cluster.close()
        tables = {(output / "study.csv").read_bytes() for label in folders for output in folders[label]}
    same = "identical study.csv in every round" if len(tables) == 1 else f"{len(tables)} different study.csv (a bug)"
    note = f"{grid}² grid, {tasks} tasks; per task; {rounds} interleaved rounds after a warm-up; {same}"
    alone = timings[IN_PROCESS]
    rows = [
        make_row("study", IN_PROCESS, "(4, 2)", tasks, alone, note=note),
        make_row(
            "study",
            ON_WORKERS,
            "(4, 2)",
            tasks,
            timings[ON_WORKERS],
            IN_PROCESS,
            alone.median * 1e9,
            "<= 0.625",
            note + "; ratio ≤ 0.625 is 1.6× faster; the cluster started once, before the rounds",
        ),
        make_row(
            "study",
            "local Dask cluster start (kernels compiled, 2 workers forked)",
            "",
            1,
            Timing(start_up, start_up, start_up),
            note="once per bench sweep --workers 2",
        ),
    ]
    whole = (timings[ON_WORKERS].median * tasks + start_up) / tasks
    rows.append(
        make_row(
            "study",
            f"{ON_WORKERS}, with the cluster start",
            "(4, 2)",
            tasks,
            Timing(whole, whole, whole),
            IN_PROCESS,
            alone.median * 1e9,
            note="derived: the median run on the workers plus the start-up, per task; no target",
        )
    )
    return rows

"""Design studies: the product of axes as tasks, in-process and on a Dask LocalCluster (loopback), bitwise the same."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.suite.case_files import CaseFileError
from benchmarks.sweep import study as sweep
from tests.conftest import assert_no_process_left, running_descendants

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

STUDY = """
[study]
name = "arm-lengths"
mechanism = "dual-arm-2r"
grid = { x = [-0.5, 1.0, 12], y = [-0.5, 1.0, 12] }
loads = [[1.0, 2.0], [0.0, 1.0]]
distributors = ["mu", "mu2", "min-norm", "qp", "min-max"]
chunk = 40

[study.axes]
"parameters.lengths" = [[1.0, 1.4, 1.5, 1.25], [1.0, 1.4, 1.8, 1.25]]
limit = [0, 1.2]
"""


def study_file(tmp_path, text=STUDY, name="study.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def task_arrays(folder: Path) -> dict[str, dict[str, np.ndarray]]:
    result = {}
    for path in sorted((folder / "tasks").rglob("*.npz")):
        with np.load(path, allow_pickle=False) as data:
            result[str(path.relative_to(folder))] = {key: data[key].copy() for key in data.files}
    return result


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    before = running_descendants()
    local = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    client = Client(local)
    yield local, client
    client.close()
    local.close()
    assert_no_process_left(before, "the Dask cluster that started them")


def test_the_product_of_the_axes(tmp_path):
    study = sweep.load_study(study_file(tmp_path))
    assert len(study.combinations) == 4
    values = [c.values for c in study.combinations]
    assert values[1] == {"parameters.lengths": [1.0, 1.4, 1.5, 1.25], "limit": 1.2}
    case = study.case(study.combinations[3])
    assert case.mechanism.lengths == (1.0, 1.4, 1.8, 1.25)
    np.testing.assert_array_equal(case.upper, np.full(4, 1.2))
    assert study.case(study.combinations[0]).upper is None
    tasks = sweep.plan_tasks(study)
    assert len(tasks) == 4 * 5 * 4  # 144 points in chunks of 40
    assert sorted({(t.start, t.stop) for t in tasks}) == [(0, 40), (40, 80), (80, 120), (120, 144)]


@pytest.mark.parametrize(
    "text, key",
    [
        (STUDY.replace('"qp", "min-max"', '"qp", "nope"'), "study.distributors"),
        (STUDY.replace("limit = [0, 1.2]", "limit = []"), "study.axes.limit"),
        (STUDY.replace("chunk = 40", "chunk = 0"), "study.chunk"),
        (STUDY.replace("chunk = 40", 'chunk = "big"'), "study.chunk"),
        (STUDY.replace('mechanism = "dual-arm-2r"', 'mechanism = "dual-arm-2r"\nspeed = 1'), "study.speed"),
        (STUDY.replace("[1.0, 1.4, 1.8, 1.25]", "[1.0, 1.4]"), "study combination arm-lengths-0002.parameters"),
    ],
)
def test_study_errors_name_file_and_key(tmp_path, text, key):
    path = study_file(tmp_path, text)
    with pytest.raises(CaseFileError) as caught:
        sweep.load_study(path)
    assert str(caught.value).startswith(f"{path}: {key}: expected")


def test_summary_against_an_independent_computation(tmp_path):
    path = study_file(tmp_path)
    study = sweep.load_study(path)
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="here")
    summary = pd.read_csv(folder / "study.csv")
    assert len(summary) == 4 * 5
    for combination in study.combinations:
        case = study.case(combination)
        gamma = case.mechanism.gamma(case.points).gamma
        peaks = {}
        for name in ("mu", "min-max"):
            stacked = []
            for load in case.loads:
                result = distributors.get(name).distribute(gamma, load, case.lower, case.upper)
                stacked.append(np.where(result.ok, np.abs(np.nan_to_num(result.torques)).max(axis=1), np.nan))
            peaks[name] = np.array(stacked)
        row = summary[(summary["combination"] == combination.label) & (summary["distributor"] == "mu")].iloc[0]
        assert row["peak_torque"] == pytest.approx(np.nanmax(peaks["mu"]), rel=1e-12)
        both = np.isfinite(peaks["mu"]) & np.isfinite(peaks["min-max"])
        assert row["gap_peak_worst"] == pytest.approx(np.max(peaks["mu"][both] / peaks["min-max"][both]), rel=1e-9)
    limited = summary[summary["limit"] == 1.2]
    assert (limited.query("distributor == 'qp'")["infeasible_fraction"] > 0).all()
    assert (summary.query("limit == 0")["infeasible_fraction"] == 0).all()


def test_local_cluster_gives_bitwise_the_in_process_results(tmp_path, cluster):
    _, client = cluster
    study = sweep.load_study(study_file(tmp_path))
    here = sweep.run_study(study, output_root=tmp_path / "out", run_id="here")
    there = sweep.run_study(study, output_root=tmp_path / "out", run_id="there", client=client)
    local, remote = task_arrays(here), task_arrays(there)
    assert local.keys() == remote.keys() and len(local) == 80
    for key in local:
        for field, array in local[key].items():
            assert array.tobytes() == remote[key][field].tobytes(), (key, field)
    assert (here / "study.csv").read_bytes() == (there / "study.csv").read_bytes()


def test_resume_runs_only_what_is_missing(tmp_path):
    study = sweep.load_study(study_file(tmp_path))
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="r")
    before = (folder / "study.csv").read_bytes()
    removed = sorted((folder / "tasks").rglob("*.npz"))[::7]
    for path in removed:
        path.unlink()
    sweep.run_study(study, output_root=tmp_path / "out", run_id="r", resume=True)
    import json

    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["tasks_run"] == len(removed) and len(manifest["resumed"]) == 1
    assert (folder / "study.csv").read_bytes() == before


def test_a_resumed_study_reads_each_finished_task_once(tmp_path, monkeypatch, capsys):
    """Resuming checks every task file already there once (for the bar's start and for what to run) and keeps its
    arrays for the summary; a damaged file is reported once and its task run again."""
    from benchmarks.sweep import task_files

    study = sweep.load_study(study_file(tmp_path))
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="r")
    before = (folder / "study.csv").read_bytes()
    files = sorted((folder / "tasks").rglob("*.npz"))
    for path in files[::5]:
        path.unlink()
    files[1].write_bytes(b"not an npz")
    reads: dict[str, int] = {}
    original = task_files.read_task

    def counted(where, task):
        reads[task.key] = reads.get(task.key, 0) + 1
        return original(where, task)

    monkeypatch.setattr(task_files, "read_task", counted)
    monkeypatch.setattr(sweep, "read_task", counted)
    sweep.run_study(study, output_root=tmp_path / "out", run_id="r", resume=True)
    assert (folder / "study.csv").read_bytes() == before
    assert len(reads) == len(files) - len(files[::5]) and set(reads.values()) == {1}
    assert capsys.readouterr().err.count("resume: recomputing task") == 1


@pytest.mark.parametrize("budget", [0, 20_000, None])
def test_the_summary_of_kept_arrays_is_the_summary_of_the_files(tmp_path, monkeypatch, budget):
    """The summary reads back only the task files whose arrays were not kept (all, some, or none within the
    budget), and is the same to the byte whichever it reads."""
    study = sweep.load_study(study_file(tmp_path))
    reads = []
    original = sweep.read_task
    monkeypatch.setattr(sweep, "read_task", lambda folder, task: reads.append(task.key) or original(folder, task))
    monkeypatch.setattr(sweep.KeptResults, "BUDGET", 0)
    from_files = (sweep.run_study(study, output_root=tmp_path / "out", run_id="files") / "study.csv").read_bytes()
    every_read, reads[:] = len(reads), []
    assert every_read >= len(sweep.plan_tasks(study))
    monkeypatch.setattr(sweep.KeptResults, "BUDGET", 2**40 if budget is None else budget)
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="kept")
    assert (folder / "study.csv").read_bytes() == from_files
    if budget == 0:
        assert len(reads) == every_read
    elif budget is None:
        assert reads == []
    else:
        assert 0 < len(reads) < every_read


def test_a_worker_killed_mid_study_loses_nothing(tmp_path, cluster, monkeypatch):
    _, client = cluster
    slow = STUDY.replace('["mu", "mu2", "min-norm", "qp", "min-max"]', '["mu", "qp-cvxpy", "min-max"]').replace(
        "chunk = 40", "chunk = 12"
    )
    study = sweep.load_study(study_file(tmp_path, slow))
    reference = sweep.run_study(study, output_root=tmp_path / "out", run_id="reference")
    writes: dict[str, int] = {}
    original = sweep.write_task

    def counted(folder, task, result):
        writes[task.key] = writes.get(task.key, 0) + 1
        return original(folder, task, result)

    monkeypatch.setattr(sweep, "write_task", counted)
    outcome: dict[str, object] = {}
    runner = threading.Thread(
        target=lambda: outcome.update(folder=sweep.run_study(study, output_root=tmp_path / "out", run_id="killed", client=client))
    )
    runner.start()
    deadline = time.monotonic() + 120
    while len(writes) < 5 and time.monotonic() < deadline:
        time.sleep(0.01)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    os.kill(victim, signal.SIGKILL)  # a worker dies with tasks in flight
    runner.join(timeout=1800)
    assert not runner.is_alive()
    tasks = sweep.plan_tasks(study)
    assert sorted(writes) == sorted(task.key for task in tasks)
    assert set(writes.values()) == {1}  # each finished task written exactly once
    killed = outcome["folder"]
    assert task_arrays(killed).keys() == task_arrays(reference).keys()
    pd.testing.assert_frame_equal(pd.read_csv(killed / "study.csv"), pd.read_csv(reference / "study.csv"))
    assert len(client.run(os.getpid)) >= 1


def test_the_study_report(tmp_path):
    from report import render_run

    study = sweep.load_study(study_file(tmp_path))
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="report")
    html = render_run(folder).read_text()
    assert 'id="study-table"' in html and html.count("<tr>") >= 20 and 'src="report_figures/figure-' in html
    assert "parameters.lengths" in html


def test_the_command_line_on_an_existing_cluster(tmp_path, cluster, capsys):
    from benchmarks.cli import main

    local, _ = cluster
    path = study_file(tmp_path)
    assert (
        main(
            [
                "sweep",
                str(path),
                "--scheduler",
                local.scheduler_address,
                "--output",
                str(tmp_path / "out"),
                "--run-id",
                "remote",
                "--quiet",
                "--no-report",
            ]
        )
        == 0
    )
    assert main(["sweep", str(path), "--output", str(tmp_path / "out"), "--run-id", "inproc", "--quiet", "--no-report"]) == 0
    remote = (tmp_path / "out" / "remote" / "study.csv").read_bytes()
    assert remote == (tmp_path / "out" / "inproc" / "study.csv").read_bytes()
    assert main(["sweep", str(path), "--workers", "2", "--scheduler", local.scheduler_address]) == 2
    assert "not both" in capsys.readouterr().err
    bad = study_file(tmp_path, STUDY.replace('"qp",', '"nope",'), "bad.toml")
    assert main(["sweep", str(bad), "--output", str(tmp_path / "out")]) == 2
    assert "study.distributors" in capsys.readouterr().err


def test_studies_count_the_answers_outside_the_limits(tmp_path):
    """study.csv's violation columns against a direct call of each distributor on each combination's case."""
    study = sweep.load_study(study_file(tmp_path))
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="limits")
    table = pd.read_csv(folder / "study.csv").set_index(["combination", "distributor"])
    seen_outside = False
    for combination in study.combinations:
        case = study.case(combination)
        gamma = case.mechanism.gamma(case.points).gamma
        for name in ("mu", "min-norm", "qp", "min-max"):
            outside = ok = 0
            for load in case.loads:
                result = distributors.get(name).distribute(gamma, load, case.lower, case.upper)
                torques = result.torques[result.ok]
                ok += int(result.ok.sum())
                if case.upper is not None:
                    outside += int((np.abs(torques) - case.upper > 1e-8 * np.maximum(1.0, case.upper)).any(axis=1).sum())
            row = table.loc[(combination.label, name)]
            assert row["limit_violations"] == outside, (combination.label, name)
            assert row["limit_violation_fraction"] == pytest.approx(outside / ok)
            seen_outside |= outside > 0
            if name in ("qp", "min-max"):
                assert outside == 0
    assert seen_outside, "the study must have a combination where a closed form leaves the limits"


def test_a_progress_bar_counts_the_tasks_and_starts_at_those_done(tmp_path, capsys):
    study = sweep.load_study(study_file(tmp_path))
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="bar", progress=True)
    tasks = len(sweep.plan_tasks(study))
    shown = capsys.readouterr().err
    assert f"{tasks}/{tasks}" in shown and study.name in shown
    removed = sorted((folder / "tasks").rglob("*.npz"))[::5]
    for path in removed:
        path.unlink()
    sweep.run_study(study, output_root=tmp_path / "out", run_id="bar", resume=True, progress=True)
    resumed = capsys.readouterr().err
    assert f"{tasks - len(removed)}/{tasks}" in resumed and f"{tasks}/{tasks}" in resumed
    sweep.run_study(study, output_root=tmp_path / "out", run_id="quiet", progress=False)
    assert f"/{tasks}" not in capsys.readouterr().err


def test_a_sweep_skips_what_bench_run_skips_and_says_why(tmp_path):
    """smooth-qp needs an ordered trajectory: bench run skips it on a grid, and so does a sweep (its answers there
    depended on the chunk size): no task runs it, and its study.csv row gives the reason, with no numbers."""
    text = STUDY.replace('distributors = ["mu", "mu2", "min-norm", "qp", "min-max"]', 'distributors = ["mu", "smooth-qp"]')
    study = sweep.load_study(study_file(tmp_path, text))
    assert not [task for task in sweep.plan_tasks(study) if task.distributor == "smooth-qp"]
    folder = sweep.run_study(study, output_root=tmp_path / "out", run_id="skips")
    frame = pd.read_csv(folder / "study.csv", keep_default_na=False)
    skipped = frame[frame["distributor"] == "smooth-qp"]
    assert len(skipped) == len(study.combinations) and skipped["skipped"].str.contains("ordered trajectory").all()
    assert (skipped["peak_torque"] == "").all()
    assert (frame[frame["distributor"] == "mu"]["skipped"] == "").all()


def test_the_local_cluster_takes_a_silent_worker_for_lost_after_the_worker_timeout(tmp_path, capsys):
    """The scheduler's worker-ttl is the study's --worker-timeout (60 s by default; Dask's own is 5 minutes, which held
    a study with a stopped worker for about 10 minutes). Measuring the replacement itself is left to a benchmark."""
    from benchmarks.cli import main
    from benchmarks.sweep.cluster import local_cluster

    client, cluster = local_cluster(1, worker_timeout=3.0)
    try:
        assert client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.worker_ttl) == 3.0
    finally:
        client.close()
        cluster.close()
    assert main(["sweep", str(study_file(tmp_path)), "--workers", "1", "--worker-timeout", "0"]) == 2
    assert "--worker-timeout must be a number of seconds > 0" in capsys.readouterr().err


def test_a_stray_top_level_table_in_a_study_file_is_refused(tmp_path):
    from benchmarks.suite.case_files import CaseFileError

    with pytest.raises(CaseFileError, match="only the \\[study\\] table at the top level"):
        sweep.load_study(study_file(tmp_path, STUDY + "\n[extra]\nlimit = 3\n"))


def test_an_auto_chunk_is_sized_recorded_and_kept_on_resume(tmp_path, monkeypatch):
    """chunk = "auto": the study times its first grid combination, plans tasks of the size chosen (written into the
    manifest), gives the same numbers as a study with that chunk given, and a resumed run plans the same tasks even
    when a new probe would choose another size."""
    from benchmarks.run.resume import read_manifest
    from benchmarks.sweep import chunks

    auto = sweep.load_study(study_file(tmp_path, STUDY.replace("chunk = 40", 'chunk = "auto"'), "auto.toml"))
    assert auto.chunk is None
    with pytest.raises(ValueError, match="sized"):
        sweep.plan_tasks(auto)
    monkeypatch.setattr(chunks, "TARGET_SECONDS", 1e-9)  # any real probe asks for the least chunk: a grid of 144 in 2
    monkeypatch.setattr(chunks, "MIN_CHUNK", 100)
    lines = []
    folder = sweep.run_study(auto, output_root=tmp_path / "out", run_id="auto", log=lines.append)
    assert read_manifest(folder)["chunk"] == 100 and any("chunk: 100 points a task (auto" in line for line in lines)
    starts = sorted({path.stem for path in (folder / "tasks").rglob("*.npz")})
    assert starts == ["00000", "00001"]  # 144 points in chunks of 100
    given = sweep.load_study(study_file(tmp_path, STUDY.replace("chunk = 40", "chunk = 100"), "given.toml"))
    other = sweep.run_study(given, output_root=tmp_path / "out", run_id="given")
    assert (folder / "study.csv").read_bytes() == (other / "study.csv").read_bytes()
    removed = sorted((folder / "tasks").rglob("00001.npz"))[0]
    removed.unlink()
    monkeypatch.setattr(chunks, "TARGET_SECONDS", 1e9)  # a new probe would now make the whole grid one task
    again = sweep.run_study(auto, output_root=tmp_path / "out", run_id="auto", resume=True)
    assert removed.exists() and read_manifest(again)["chunk"] == 100


def test_sized_chunks_aim_at_the_target_and_stay_in_bounds():
    """With a work of exactly 1 ms a point (a fake clock), 0.5 s gives 500 points; the bounds hold either way."""
    from benchmarks.sweep import chunks

    clock = {"now": 0.0}

    def work(points):
        clock["now"] += 1e-3 * points

    import unittest.mock

    with unittest.mock.patch.object(chunks.time, "perf_counter", lambda: clock["now"]):
        assert chunks.sized_chunk(100_000, work, 0.5) == (500, pytest.approx(1e-3))
        assert chunks.sized_chunk(300, work, 5.0)[0] == 300  # never more than the grid
        assert chunks.sized_chunk(100_000, work, 1e-6)[0] == chunks.MIN_CHUNK
        assert chunks.sized_chunk(50, work, 1e-6)[0] == 50
    assert chunks.nice(8734) == 8700 and chunks.nice(99) == 99 and chunks.nice(123_456) == 120_000
    with pytest.raises(ValueError, match="target"):
        chunks.sized_chunk(10, work, 0.0)

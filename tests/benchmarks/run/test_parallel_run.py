"""``run(jobs=N)``: worker processes give the files and tables of a one-process run, and a dying worker costs one pair."""

from __future__ import annotations

import os
import signal

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.cli import main
from benchmarks.run.runner import run
from distributors.core.distributor import Distributor, SolveOutput
from tests.conftest import small_cases

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

NAMES = ["min-norm", "mu", "mu2", "qp", "qp-batched", "min-max", "switch-r"]
TIMING = ["seconds", "us_per_instance", "setup_seconds", "prepared_us"]


def _files(folder):
    return sorted(path.relative_to(folder) for path in folder.rglob("*") if path.is_file() and path.name != "manifest.json")


def test_workers_give_the_same_bytes_and_tables(tmp_path):
    serial = run(small_cases(), NAMES, output_root=tmp_path, run_id="serial", progress=False, jobs=1)
    parallel = run(small_cases(), NAMES, output_root=tmp_path, run_id="parallel", progress=False, jobs=2)
    assert parallel.manifest["jobs"] == 2 and serial.manifest["jobs"] == 1
    files = _files(serial.folder)
    assert files == _files(parallel.folder)
    assert any(str(path).startswith("points") for path in files)
    for path in files:
        if path.name == "summary.csv" or path.name.endswith(".done.json"):  # these hold timings
            continue
        assert (serial.folder / path).read_bytes() == (parallel.folder / path).read_bytes(), path
    pd.testing.assert_frame_equal(serial.summary.drop(columns=TIMING), parallel.summary.drop(columns=TIMING))
    assert serial.summary["gap_peak_worst"].notna().any()  # the gaps are filled in after the workers
    assert list(dict.fromkeys(parallel.summary["case"])) == [case.name for case in small_cases()]  # run order


class KillsItsWorker(Distributor):
    """SIGKILLs the process it runs in, unless that is the test process itself."""

    parent = os.getpid()

    def _solve(self, problem):
        if os.getpid() != self.parent:
            os.kill(os.getpid(), signal.SIGKILL)
        return SolveOutput(torques=np.zeros((problem.size, problem.n_actuators)))


@pytest.fixture
def killer():
    distributors.register("test-kills-worker", KillsItsWorker, description="kills its worker process")
    yield "test-kills-worker"
    distributors.unregister("test-kills-worker")


def test_a_dying_worker_costs_only_its_pair(tmp_path, killer):
    names = ["min-norm", "mu", killer, "mu2", "min-max"]
    serial = run(small_cases(), [n for n in names if n != killer], output_root=tmp_path, run_id="serial", progress=False)
    parallel = run(small_cases(), names, output_root=tmp_path, run_id="parallel", progress=False, jobs=2)
    summary = parallel.summary
    killed = summary[summary["distributor"] == killer]
    ran = killed[killed["run_status"] != "skipped"]
    assert len(ran) > 0
    assert (ran["run_status"] == "failed").all()
    assert ran["message"].str.contains("worker process running this pair died").all()
    assert (ran["FAILED"] == ran["points"]).all()  # every instance is a row with its status
    for case in ran["case"].unique():
        frame = pd.read_csv(parallel.folder / "points" / case / f"{killer}.csv.gz")
        assert (frame["status"] == "FAILED").all()
    # the pairs that shared the pool with it are complete and equal the one-process run
    others = summary[summary["distributor"] != killer].drop(columns=TIMING).reset_index(drop=True)
    pd.testing.assert_frame_equal(others, serial.summary.drop(columns=TIMING).reset_index(drop=True))


def test_jobs_must_be_positive(tmp_path, capsys):
    with pytest.raises(ValueError, match="jobs must be a positive number"):
        run(small_cases()[:1], ["mu"], output_root=tmp_path, progress=False, jobs=0)
    assert main(["run", "paper-vertical", "--jobs", "0", "--output", str(tmp_path), "--quiet"]) == 2
    assert "--jobs must be at least 1; got 0" in capsys.readouterr().err


def test_the_report_is_the_same_page_whatever_the_number_of_workers(small_run):
    from report import render_run

    folder = small_run.folder

    def figures():
        return {path.name: path.read_bytes() for path in sorted((folder / "report_figures").glob("*.png"))}

    one = render_run(folder, jobs=1).read_bytes()
    one_figures = figures()
    two = render_run(folder, jobs=2).read_bytes()
    assert one == two and one_figures == figures()  # the page and every figure file, byte for byte
    assert one.count(b'src="report_figures/figure-') >= 10 and len(one_figures) >= 10
    with pytest.raises(ValueError, match="jobs must be a positive number"):
        render_run(folder, jobs=0)


def test_cases_prepared_on_workers_are_the_cases_prepared_here():
    from benchmarks.run.prepare import prepare_cases
    from benchmarks.suite.cases import get_case

    cases = [get_case(name) for name in ("paper-vertical", "trifinger-cube-path", "cable-robot-path", "ipanema2-path")]
    here, there = prepare_cases(cases, 1), prepare_cases(cases, 2)
    for alone, forked in zip(here, there):
        assert forked.case is alone.case or forked.case == alone.case
        assert forked.fingerprint == alone.fingerprint and forked.crossings == alone.crossings
        np.testing.assert_array_equal(forked.kinematics.gamma, alone.kinematics.gamma)
        np.testing.assert_array_equal(forked.analysis.static_distance, alone.analysis.static_distance)
        assert (forked.cones is None) == (alone.cones is None)
        if alone.cones is not None:
            np.testing.assert_array_equal(forked.cones.force_maps, alone.cones.force_maps)


_MARKS: dict = {}


def _marking_warm_up(name, scope=None):
    """A stand-in for a kernel module's warm-up: it leaves a file named after itself and its process."""
    import time

    (_MARKS["folder"] / f"{name}.{os.getpid()}").write_text("")
    time.sleep(0.2)  # long beside a fork, so that both processes get some on a loaded machine too


def test_kernel_warm_ups_are_shared_between_this_process_and_a_forked_one(tmp_path, monkeypatch):
    """compile_kernels(2): every warm-up runs once in one of the two processes (the forked one from the front of the
    list, this one from the back), then compile_all runs here, once per process."""
    from benchmarks.run import pool

    names = [f"warm-up {k}" for k in range(12)]
    loaded = []
    monkeypatch.setitem(_MARKS, "folder", tmp_path)  # set before the fork
    monkeypatch.setattr(pool, "registered", lambda: names)
    monkeypatch.setattr(pool, "run_warm_up", _marking_warm_up)  # module level: it travels to the worker by name
    monkeypatch.setattr(pool, "compile_all", lambda scope: loaded.append(True))
    monkeypatch.setattr(pool, "_KERNELS_READY", [])
    pool.compile_kernels(2)
    runs = [path.name.rsplit(".", 1) for path in tmp_path.iterdir()]
    assert sorted(name for name, _ in runs) == sorted(names)  # each exactly once
    here = {name for name, pid in runs if int(pid) == os.getpid()}
    assert here and len(here) < len(names)  # both processes took some
    assert names[-1] in here and names[0] not in here
    assert loaded == [True]
    pool.compile_kernels(2)  # once per process
    assert loaded == [True]

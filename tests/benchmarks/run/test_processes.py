"""No process outlives what started it: the suite's own check, and a run stopped by SIGTERM."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.benchmarks.run.test_resume import CASE_FILE, DISTRIBUTORS, ROOT, alive, children, resume_in_a_new_process, run_arguments
from tests.conftest import lingering_processes, running_descendants

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser


def test_the_suite_sees_a_process_a_test_leaves_behind():
    before = running_descendants()
    leaked = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        assert leaked.pid in lingering_processes(before, grace=0.2)
    finally:
        leaked.kill()
        leaked.wait(timeout=30)
    assert leaked.pid not in lingering_processes(before, grace=5)


def test_sigterm_to_a_parallel_run_ends_its_workers_and_the_run_resumes(tmp_path):
    case_file = tmp_path / "case.toml"
    case_file.write_text(CASE_FILE)
    output = tmp_path / "results"
    arguments = [*run_arguments(case_file, output, "stopped"), "--jobs", "2"]
    process = subprocess.Popen(arguments, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    points = output / "stopped" / "points" / "vertical"
    deadline = time.monotonic() + 300
    while not list(points.glob("*.done.json")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    workers = children(process.pid)
    assert workers, "the run had no workers to stop"
    process.send_signal(signal.SIGTERM)
    process.wait(timeout=60)
    deadline = time.monotonic() + 30
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if alive(pid)], "a worker outlived the run stopped by SIGTERM"
    markers = {path.name: path.stat().st_mtime_ns for path in points.glob("*.done.json")}
    time.sleep(1.0)  # no done-marker appears after the workers are gone
    assert {path.name: path.stat().st_mtime_ns for path in points.glob("*.done.json")} == markers
    assert json.loads((output / "stopped" / "manifest.json").read_text())["status"] == "running"
    resume_in_a_new_process(output, "stopped")
    assert json.loads((output / "stopped" / "manifest.json").read_text())["status"] == "complete"
    assert len(list(Path(points).glob("*.done.json"))) == len(DISTRIBUTORS)

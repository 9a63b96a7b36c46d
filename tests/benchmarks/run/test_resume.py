"""Interrupted runs: kill -9 in the middle, then --resume, gives the files of an uninterrupted run; runs never collide."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

ROOT = Path(__file__).resolve().parents[3]
CASE_FILE = """
[[case]]
name = "vertical"
description = "Fig. 4's path"
mechanism = "dual-arm-2r"
path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 1001, follow_branch = false }
loads = [[1.0, 2.0]]
lower = -1.2
upper = 1.2
"""
DISTRIBUTORS = ["min-norm", "mu", "mu2", "qp-cvxpy", "qp-osqp", "qp", "min-max", "eq15-as-printed", "mu-adjugate", "r"]
TIMING = ["seconds", "us_per_instance", "setup_seconds", "prepared_us"]


def bench(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "benchmarks.cli", *arguments]


def run_arguments(case_file: Path, output: Path, run_id: str) -> list[str]:
    return bench(
        "run",
        str(case_file),
        "--distributors",
        *DISTRIBUTORS,
        "--output",
        str(output),
        "--run-id",
        run_id,
        "--quiet",
        "--no-report",
    )


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` is a process that still runs (a zombie does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def resume_in_a_new_process(output: Path, run_id: str) -> None:
    """``bench run --resume run_id`` in a fresh process; it must succeed."""
    resumed = subprocess.run(
        bench("run", "--resume", run_id, "--output", str(output), "--quiet", "--no-report"),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert resumed.returncode == 0, resumed.stderr


def test_kill_9_then_resume_equals_an_uninterrupted_run(tmp_path):
    case_file = tmp_path / "case.toml"
    case_file.write_text(CASE_FILE)
    output = tmp_path / "results"
    subprocess.run(run_arguments(case_file, output, "whole"), cwd=ROOT, check=True, capture_output=True, timeout=1800)

    process = subprocess.Popen(
        run_arguments(case_file, output, "cut"), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    first = output / "cut" / "points" / "vertical" / "min-norm.done.json"
    deadline = time.monotonic() + 300
    while not first.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    workers = children(process.pid)
    process.kill()  # SIGKILL: no clean-up of any kind
    process.wait(timeout=60)
    deadline = time.monotonic() + 30
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if alive(pid)], "a worker outlived the run that started it"
    assert first.exists(), "the run ended before its first case × distributor was written"
    manifest = json.loads((output / "cut" / "manifest.json").read_text())
    assert manifest["status"] == "running" and not (output / "cut" / "summary.csv").exists()
    finished_before = {path.name: path.stat().st_mtime_ns for path in first.parent.glob("*.done.json")}
    assert len(finished_before) < len(DISTRIBUTORS)

    resume_in_a_new_process(output, "cut")
    for name, mtime in finished_before.items():  # finished work is read back, not redone
        assert (first.parent / name).stat().st_mtime_ns == mtime
    manifest = json.loads((output / "cut" / "manifest.json").read_text())
    assert manifest["status"] == "complete" and len(manifest["resumed"]) == 1

    whole, cut = output / "whole", output / "cut"
    point_files = sorted(path.relative_to(whole) for path in (whole / "points").rglob("*.csv.gz"))
    assert len(point_files) == len(DISTRIBUTORS)
    for relative in point_files:
        assert (cut / relative).read_bytes() == (whole / relative).read_bytes(), relative
    pd.testing.assert_frame_equal(
        pd.read_csv(cut / "summary.csv").drop(columns=TIMING), pd.read_csv(whole / "summary.csv").drop(columns=TIMING)
    )
    for table in ("crossings.csv", "claims.csv"):
        assert (cut / table).read_bytes() == (whole / table).read_bytes(), table
    # the killed writer may leave its temporary behind: hidden, never under a result's name
    leftovers = [path for path in cut.rglob("*") if path.is_file() and path.suffix == ".tmp"]
    assert all(path.name.startswith(".") for path in leftovers)
    assert sorted(p.relative_to(cut) for p in cut.rglob("*.csv.gz")) == sorted(
        p.relative_to(whole) for p in whole.rglob("*.csv.gz")
    )


def test_resume_refuses_what_it_cannot_do(tmp_path):
    missing = subprocess.run(
        bench("run", "--resume", "nothing-here", "--output", str(tmp_path)), cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert missing.returncode == 2 and "no run at" in missing.stderr
    both = subprocess.run(
        bench("run", "paper-horizontal", "--resume", "x", "--output", str(tmp_path)),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert both.returncode == 2 and "give nothing else" in both.stderr


def test_two_runs_at_once_never_share_a_folder(tmp_path):
    case_file = tmp_path / "case.toml"
    case_file.write_text(CASE_FILE.replace("points = 1001", "points = 101"))
    output = tmp_path / "results"
    arguments = bench(
        "run", str(case_file), "--distributors", "mu", "min-norm", "qp", "--output", str(output), "--quiet", "--no-report"
    )
    processes = [subprocess.Popen(arguments, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(3)]
    results = [process.communicate(timeout=300) for process in processes]
    assert all(process.returncode == 0 for process in processes), results
    folders = sorted(output.iterdir())
    assert len(folders) == 3
    summaries = []
    for folder in folders:
        manifest = json.loads((folder / "manifest.json").read_text())
        assert manifest["status"] == "complete" and manifest["run_id"] == folder.name
        summaries.append(pd.read_csv(folder / "summary.csv").drop(columns=TIMING))
        assert len(summaries[-1]) == 3 and (summaries[-1]["run_status"] == "ran").all()
    for other in summaries[1:]:
        pd.testing.assert_frame_equal(other, summaries[0])

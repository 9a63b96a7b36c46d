"""The bench command: exit codes, messages that list valid names, a full run from a case file, re-rendering."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import distributors
from benchmarks.cli import main
from benchmarks.suite import cases

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

CASE_FILE = """
[[case]]
name = "tiny-path"
description = "a short piece of Fig. 3's path"
mechanism = "dual-arm-2r"
path = { start = [-0.5, 0.1], end = [-0.3, 0.1], points = 21 }
loads = [[1.0, 2.0]]
"""


def test_list_names_every_case_and_distributor(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in cases.case_names() + distributors.names():
        assert f"  {name} " in out


def test_unknown_case_is_usage_error_with_the_valid_names(capsys, tmp_path):
    assert main(["run", "no-such-case", "--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown case 'no-such-case'" in err and "paper-horizontal" in err and "paper-workspace-ring" in err
    assert list(tmp_path.iterdir()) == []


def test_unknown_distributor_is_usage_error_with_the_valid_names(capsys, tmp_path):
    assert main(["run", "paper-horizontal", "--distributors", "mu", "nope", "--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "'nope'" in err and "min-max" in err and "mu2" in err
    assert list(tmp_path.iterdir()) == []


def test_malformed_case_file_is_usage_error_naming_file_and_key(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(CASE_FILE.replace("points = 21", 'points = "21"'))
    assert main(["run", str(path), "--output", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "case[0].path.points" in err and "an integer" in err


def test_no_targets_and_both_targets_and_all(capsys):
    assert main(["run"]) == 2
    assert "--all" in capsys.readouterr().err
    assert main(["run", "paper-horizontal", "--all"]) == 2


def test_run_a_case_file_then_rerender(capsys, tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(CASE_FILE)
    output = tmp_path / "results"
    assert main(["run", str(path), "--distributors", "mu", "min-norm", "--output", str(output), "--run-id", "r1", "--quiet"]) == 0
    out = capsys.readouterr().out
    report = output / "r1" / "report.html"
    assert f"report:  {report}" in out and report.exists()
    report.unlink()
    assert main(["report", "r1", "--output", str(output)]) == 0
    assert report.exists()
    assert main(["report", "absent", "--output", str(output)]) == 2


def test_nothing_ran_exits_1(capsys, tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text(
        CASE_FILE.replace(
            "path = { start = [-0.5, 0.1], end = [-0.3, 0.1], points = 21 }", "grid = { x = [-0.5, -0.3, 3], y = [0.1, 0.2, 2] }"
        )
    )
    code = main(["run", str(path), "--distributors", "smooth-qp", "--output", str(tmp_path / "out"), "--quiet", "--no-report"])
    assert code == 1
    assert "nothing ran" in capsys.readouterr().err


def test_the_console_script_is_installed(tmp_path):
    script = shutil.which("bench", path=str(Path(sys.executable).parent))
    assert script is not None, "the bench console script is missing: install the project (pip install -e .)"
    listed = subprocess.run([script, "list"], capture_output=True, text=True, timeout=120)
    assert listed.returncode == 0 and "paper-horizontal" in listed.stdout
    bad = subprocess.run([script, "run", "nope"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown case" in bad.stderr


def test_an_output_folder_that_cannot_be_made_is_usage_error_before_work(capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert main(["run", "paper-horizontal", "--distributors", "mu", "--output", str(blocker / "results")]) == 2
    assert "cannot create the output folder" in capsys.readouterr().err


def test_case_names_from_files_cannot_leave_the_output_folder_or_carry_markup(capsys, tmp_path):
    for name in ("../escape", "/abs", "<script>alert(1)</script>", ".hidden"):
        path = tmp_path / "bad.toml"
        path.write_text(CASE_FILE.replace('name = "tiny-path"', f"name = {name!r}".replace("'", '"')))
        assert main(["run", str(path), "--output", str(tmp_path / "out")]) == 2
        assert "case[0].name" in capsys.readouterr().err
    assert not (tmp_path / "out").exists() and not (tmp_path / "escape").exists()


def test_user_strings_in_skip_reasons_are_escaped_in_the_report(tmp_path):
    path = tmp_path / "skip.toml"
    path.write_text(CASE_FILE + 'skip = { "qp" = "<script>window.__pwned = 3</script>" }\n')
    assert main(["run", str(path), "--distributors", "mu", "qp", "--output", str(tmp_path), "--run-id", "s", "--quiet"]) == 0
    html = (tmp_path / "s" / "report.html").read_text()
    assert "&lt;script&gt;window.__pwned = 3&lt;/script&gt;" in html and "<script>window.__pwned" not in html


def test_bench_perf_writes_its_table_and_report(tmp_path, capsys):
    import pandas as pd

    from benchmarks.perf.targets import PERF_COLUMNS

    code = main(
        [
            "perf",
            "--size",
            "3000",
            "--solver-count",
            "40",
            "--loop-sample",
            "20",
            "--memory-size",
            "0",
            "--repeats",
            "1",
            "--latency-calls",
            "0",
            "--study-rounds",
            "0",
            "--trajectory-calls",
            "0",
            "--output",
            str(tmp_path),
            "--run-id",
            "p",
            "--quiet",
        ]
    )
    assert code == 0
    assert not (tmp_path / "p" / "latency_path.csv").exists()  # --trajectory-calls 0 skips them
    table = pd.read_csv(tmp_path / "p" / "perf.csv")
    assert "latency" not in set(table["group"])  # --latency-calls 0 skips them (test_perf_measure times them)
    assert list(table.columns) == PERF_COLUMNS
    expected = {"mu", "min-norm", "qp-quadprog", "qp-batched (the whole batch at once)"}
    assert expected | {"min-max, dual_d2=False (HiGHS updated in place)"} <= set(table["method"])
    assert (table["ns_median"].dropna() > 0).all()
    targeted = table[table["target"].notna()]
    assert set(targeted["meets"]) <= {"yes", "no"} and len(targeted) >= 12
    fresh = float(table.loc[table["method"] == "cvxpy, a fresh problem per instance", "ns_median"].iloc[0])
    mu = table[table["method"] == "mu"].iloc[0]
    assert mu["times_faster_than_cvxpy"] == pytest.approx(fresh / mu["ns_median"])
    assert table.loc[table["group"] == "memory", "times_faster_than_cvxpy"].isna().all()
    html = (tmp_path / "p" / "report.html").read_text()
    assert 'id="speed-table"' in html and "memory bound (read Γ, w; write τ)" in html
    assert "faster than a fresh cvxpy problem" in html
    assert main(["perf", "--size", "0", "--output", str(tmp_path)]) == 2
    assert "--size must be at least 1" in capsys.readouterr().err


def test_bench_perf_times_the_trajectories_and_draws_them(tmp_path, monkeypatch):
    """A few calls along two shipped trajectories (one with cones, one with infeasible instances; the reference run
    times all of them): the rows, every call in latency_path.csv, and the report's figure."""
    import pandas as pd

    from benchmarks.perf import trajectories
    from run_format.columns import LATENCY_PATH

    chosen = {"trifinger-cube-path": ("qp-cones", "qp-daqp"), "paper-horizontal-limits": ("qp-daqp",)}
    monkeypatch.setattr(trajectories, "TRAJECTORIES", chosen)
    TRAJECTORIES = chosen

    small = ["--size", "100", "--solver-count", "2", "--loop-sample", "1", "--memory-size", "0", "--repeats", "1"]
    code = main(["perf", *small, "--latency-calls", "0", "--study-rounds", "0", "--trajectory-calls", "12",
                 "--output", str(tmp_path), "--run-id", "t", "--quiet"])  # fmt: skip
    assert code == 0
    table = pd.read_csv(tmp_path / "t" / "perf.csv")
    rows = table[table["group"] == "trajectory latency"]
    for case, names in TRAJECTORIES.items():
        for name in names:
            assert f"{name} on {case}" in set(rows["method"]), (name, case)
    held = rows[rows["target"] == "<= 2"]
    assert (held["ratio"] == held["ns_median"] / held["baseline_ns"]).all() and set(held["meets"]) <= {"yes", "no"}
    samples = pd.read_csv(tmp_path / "t" / "latency_path.csv")
    assert list(samples.columns) == LATENCY_PATH.names
    assert set(samples["case"]) == set(TRAJECTORIES) and (samples.groupby(["case", "method"]).size() == 12).all()
    html = (tmp_path / "t" / "report.html").read_text()
    assert "calls along the shipped trajectories" in html
    assert 'alt="µs per call along each trajectory"' in html

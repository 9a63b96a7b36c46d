"""The bench command: exit codes, messages that list valid names, a full run from a case file, re-rendering."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import distributors
from benchmarks import cases
from benchmarks.cli import main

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

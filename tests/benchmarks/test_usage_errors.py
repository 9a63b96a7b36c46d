"""Usage errors end in exit 2 and a message that names what is wrong, never a traceback or a partial file."""

from __future__ import annotations

import errno
import shutil
import subprocess
from pathlib import Path

import pytest

from benchmarks.cli import main

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

STUDY = """
[study]
name = "tiny"
mechanism = "dual-arm-2r"
path = {{ start = [0.5, -0.5], end = [0.5, 1.5], points = 21 }}
loads = [[1.0, 2.0]]
distributors = ["mu", "min-norm"]

[study.axes]
{axes}
"""
CASE = """
[[case]]
name = "small"
mechanism = "dual-arm-2r"
{points}
{loads}
"""
PATH = "path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 51 }"


def usage_error(capfd, arguments: list[str]) -> str:
    """Run ``bench`` in this process, assert exit 2 without a traceback, and return stderr."""
    code = main(arguments)
    captured = capfd.readouterr()
    assert code == 2, captured
    assert "Traceback" not in captured.err and captured.err.startswith("bench: error: "), captured.err
    return captured.err


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("address", "says"),
    [
        ("tcp://127.0.0.1:1", "no scheduler answers there"),
        ("not-an-address", "expected host:port"),
        ("inproc://x", "not inproc://"),
        ("tcp://127.0.0.1:99999", "expected host:port"),
        ("ws://127.0.0.1:8786", "not ws://"),
    ],
)
def test_a_bad_scheduler_address_is_a_usage_error(tmp_path, capfd, address, says):
    study = write(tmp_path / "study.toml", STUDY.format(axes="limit = [0, 1.5]"))
    error = usage_error(capfd, ["sweep", str(study), "--scheduler", address, "--output", str(tmp_path / "out"), "--quiet"])
    assert says in error and repr(address) in error
    assert not (tmp_path / "out").exists()  # refused before any folder is made


@pytest.mark.parametrize("value", ["[[1, 2]]", '["1.5"]', "[-1]", "[true]", "[nan]", "[inf]"])
def test_a_limit_axis_needs_numbers(tmp_path, capfd, value):
    study = write(tmp_path / "study.toml", STUDY.format(axes=f"limit = {value}"))
    assert "study.axes.limit" in usage_error(capfd, ["sweep", str(study), "--output", str(tmp_path), "--quiet"])


def test_a_deeply_nested_file_is_a_usage_error(tmp_path, capfd):
    deep = "a = " + "[" * 50_000 + "]" * 50_000
    case = write(tmp_path / "deep.toml", "[[case]]\n" + deep + "\n")
    assert "nested less deeply" in usage_error(capfd, ["run", str(case), "--output", str(tmp_path), "--quiet"])
    study = write(tmp_path / "deep-study.toml", "[study]\n" + deep + "\n")
    assert "nested less deeply" in usage_error(capfd, ["sweep", str(study), "--output", str(tmp_path), "--quiet"])
    tables = write(tmp_path / "deep-tables.toml", "[study]\n" + "[study.parameters" + ".a" * 20_000 + "]\nb = 1\n")
    assert "deep-tables.toml" in usage_error(capfd, ["sweep", str(tables), "--output", str(tmp_path), "--quiet"])


@pytest.mark.parametrize(
    ("points", "loads", "key"),
    [
        ("path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 1000000000 }", "loads = [[1.0, 2.0]]", "path.points"),
        ("grid = { x = [-1.0, 1.0, 100000], y = [-1.0, 1.0, 100000] }", "loads = [[1.0, 2.0]]", "grid"),
        (PATH, "load_ring = 100000000", "load_ring"),
        ("grid = { x = [-1.0, 1.0, 3000], y = [-1.0, 1.0, 3000] }", "load_ring = 8", "case[0]"),
    ],
)
def test_a_case_too_large_is_refused_before_it_is_built(tmp_path, capfd, points, loads, key):
    case = write(tmp_path / "big.toml", CASE.format(points=points, loads=loads))
    error = usage_error(capfd, ["run", str(case), "--output", str(tmp_path / "out"), "--quiet", "--no-report"])
    assert key in error and "--max-instances" in error
    assert not (tmp_path / "out").exists()


def test_the_size_bound_can_be_raised_or_lowered(tmp_path, capfd):
    case = write(tmp_path / "small.toml", CASE.format(points=PATH, loads="loads = [[1.0, 2.0], [0.0, 1.0]]"))
    arguments = ["run", str(case), "--distributors", "mu", "--output", str(tmp_path / "out"), "--quiet", "--no-report"]
    assert "= 102" in usage_error(capfd, [*arguments, "--max-instances", "101"])  # 51 points × 2 loads
    assert main([*arguments, "--max-instances", "102"]) == 0
    assert main([*arguments, "--max-instances", "0"]) == 0  # no bound
    assert "--max-instances must be" in usage_error(capfd, [*arguments, "--max-instances", "-3"])


def test_a_study_with_too_many_combinations_is_refused_at_once(tmp_path, capfd):
    axes = "\n".join(f"{name} = [{', '.join(str(v) for v in range(10))}]" for name in "abcdefghi")
    study = write(tmp_path / "study.toml", STUDY.format(axes=axes))
    error = usage_error(capfd, ["sweep", str(study), "--output", str(tmp_path), "--quiet"])
    assert "1,000,000,000" in error and "--max-combinations" in error
    small = write(tmp_path / "two.toml", STUDY.format(axes="limit = [0, 1.5, 2.0]"))
    assert "give 3" in usage_error(capfd, ["sweep", str(small), "--output", str(tmp_path), "--max-combinations", "2"])


@pytest.mark.parametrize(
    "arguments",
    [["--size", "1"], ["--size", "2"], ["--size", "10"], ["--solver-count", "1"], ["--size", "100", "--loop-sample", "101"]],
)
def test_perf_sizes_too_small_to_measure_are_usage_errors(tmp_path, capfd, arguments):
    error = usage_error(capfd, ["perf", *arguments, "--output", str(tmp_path), "--quiet", "--no-report"])
    assert arguments[-2] in error


def test_dollars_in_axis_values_are_drawn_as_written(tmp_path, capfd):
    study = write(tmp_path / "study.toml", STUDY.format(axes='description = ["$a$", "cost $5", "$$", "\\\\$"]'))
    assert main(["sweep", str(study), "--output", str(tmp_path), "--run-id", "dollars", "--quiet"]) == 0
    assert (tmp_path / "dollars" / "report.html").stat().st_size > 0


def _no_space(*_arguments, **_options):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_while_writing_the_report_leaves_no_partial_file(tmp_path, capfd, monkeypatch):
    case = write(tmp_path / "small.toml", CASE.format(points=PATH, loads="loads = [[1.0, 2.0]]"))
    assert main(["run", str(case), "--distributors", "mu", "--output", str(tmp_path), "--run-id", "r", "--no-report"]) == 0
    capfd.readouterr()
    from run_format import files

    real = files.Path.write_text

    def half_then_full(self, text, *arguments, **options):
        real(self, text[: len(text) // 2], *arguments, **options)
        _no_space()

    monkeypatch.setattr(files.Path, "write_text", half_then_full)
    assert "No space left on device" in usage_error(capfd, ["report", str(tmp_path / "r")])
    assert not [path for path in (tmp_path / "r").iterdir() if path.name.endswith(".tmp") or path.name == "report.html"]


@pytest.fixture
def tiny_filesystem(tmp_path):
    """A 256 kB tmpfs (root only; skipped where mounting is not allowed), unmounted afterwards."""
    if shutil.which("mount") is None:
        pytest.skip("no mount command")
    where = tmp_path / "tiny"
    where.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(where)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def test_a_really_full_disk_is_a_usage_error_with_nothing_partial(tiny_filesystem, tmp_path, capfd):
    grid = "grid = { x = [-1.0, 1.0, 120], y = [-1.0, 1.0, 120] }"
    case = write(tmp_path / "big.toml", CASE.format(points=grid, loads="loads = [[1.0, 2.0]]"))
    arguments = ["run", str(case), "--distributors", "mu", "min-norm", "r", "--output", str(tiny_filesystem), "--jobs", "1"]
    error = usage_error(capfd, [*arguments, "--run-id", "full", "--quiet"])
    assert "No space left on device" in error
    leftovers = [path for path in tiny_filesystem.rglob("*") if path.is_file() and path.name.endswith(".tmp")]
    assert not leftovers

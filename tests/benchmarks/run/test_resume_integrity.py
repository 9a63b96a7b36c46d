"""Resumes that cannot mix results: changed inputs are recomputed, damaged files repaired, wrong runs refused.

Each expected file comes from an independent fresh run of the same inputs,
never from the resumed run itself.
"""

from __future__ import annotations

import gzip
import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.run import fingerprints

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

CASE_FILE = """
[[case]]
name = "vertical"
description = "Fig. 4's path"
mechanism = "dual-arm-2r"
path = {{ start = [0.5, -0.5], end = [0.5, 1.5], points = 41, follow_branch = false }}
loads = [[{load}]]
lower = -1.2
upper = 1.2
"""
DISTRIBUTORS = ["min-norm", "qp", "mu"]
TIMING = ["seconds", "us_per_instance", "setup_seconds", "prepared_us"]


def write_case(path: Path, load: str = "1.0, 2.0") -> Path:
    path.write_text(CASE_FILE.format(load=load))
    return path


def run(case: Path | str, output: Path, run_id: str) -> int:
    arguments = ["run", str(case), "--distributors", *DISTRIBUTORS, "--output", str(output), "--run-id", run_id]
    return main([*arguments, "--quiet", "--no-report"])


def resume(output: Path, run_id: str) -> int:
    return main(["run", "--resume", run_id, "--output", str(output), "--quiet", "--no-report"])


def point_bytes(folder: Path) -> dict[str, bytes]:
    return {str(path.relative_to(folder)): path.read_bytes() for path in sorted((folder / "points").rglob("*.csv.gz"))}


def assert_same_tables(folder: Path, expected: Path) -> None:
    assert point_bytes(folder) == point_bytes(expected)
    pd.testing.assert_frame_equal(
        pd.read_csv(folder / "summary.csv").drop(columns=TIMING), pd.read_csv(expected / "summary.csv").drop(columns=TIMING)
    )


def test_an_edited_case_file_is_recomputed_on_resume(tmp_path, capfd):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "edited") == 0
    write_case(case, "-7.0, 30.0")
    capfd.readouterr()
    assert resume(output, "edited") == 0
    stderr = capfd.readouterr().err
    assert "cases 'vertical'" in stderr and "recomputing vertical × min-norm" in stderr
    assert run(case, output, "fresh") == 0  # the edited problem, from scratch
    assert_same_tables(output / "edited", output / "fresh")
    summary = pd.read_csv(output / "edited" / "summary.csv")
    assert set(summary["load_label"]) == set(pd.read_csv(output / "fresh" / "summary.csv")["load_label"])


def test_a_changed_code_version_is_recomputed(tmp_path, capfd, monkeypatch):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "code") == 0
    marker = output / "code" / "points" / "vertical" / "qp.done.json"
    before = json.loads(marker.read_text())["inputs"]
    monkeypatch.setattr(fingerprints, "code_version", lambda: "another version")
    capfd.readouterr()
    assert resume(output, "code") == 0
    assert "the code version" in capfd.readouterr().err
    after = json.loads(marker.read_text())["inputs"]
    assert after != before and after == fingerprints.digest("another version", *_case_and_registration(output / "code", "qp"))


def _case_and_registration(folder: Path, name: str) -> tuple[str, str]:
    manifest = json.loads((folder / "manifest.json").read_text())
    return manifest["inputs"]["cases"]["vertical"], fingerprints.distributor_fingerprint(name)


def test_unchanged_inputs_are_read_back_not_recomputed(tmp_path, capfd):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "same") == 0
    markers = {path: path.stat().st_mtime_ns for path in (output / "same" / "points").rglob("*.done.json")}
    capfd.readouterr()
    assert resume(output, "same") == 0
    assert "recomputing" not in capfd.readouterr().err
    assert {path: path.stat().st_mtime_ns for path in markers} == markers


def test_a_resume_from_another_directory_reads_the_same_case_file(tmp_path, monkeypatch, capfd):
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    write_case(first / "case.toml")
    write_case(second / "case.toml", "-7.0, 30.0")  # same relative name, another problem
    output = tmp_path / "results"
    monkeypatch.chdir(first)
    assert run("case.toml", output, "moved") == 0
    expected = point_bytes(output / "moved")
    monkeypatch.chdir(second)
    capfd.readouterr()
    assert resume(output, "moved") == 0
    assert "recomputing" not in capfd.readouterr().err
    assert point_bytes(output / "moved") == expected


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


def _fewer_rows(path: Path) -> None:
    with gzip.open(path, "rt") as handle:
        lines = handle.readlines()
    with gzip.open(path, "wt") as handle:
        handle.writelines(lines[:-3])


def _swap_columns(path: Path) -> None:
    frame = pd.read_csv(path)
    frame[list(reversed(frame.columns))].to_csv(path, index=False)


def _edit_rows(column: str, value) -> Callable[[Path], None]:
    """Rewrite the first OK row's ``column`` (a τ to 9.0, a status relabelled): well-formed, only the content differs."""

    def edit(path: Path) -> None:
        frame = pd.read_csv(path, keep_default_na=False)
        first = frame.index[frame["status"] == "OK"][0]
        frame[column] = frame[column].astype(object)
        frame.loc[first, column] = value
        frame.to_csv(path, index=False, compression="gzip")

    return edit


DAMAGES = {
    "truncated gzip": ("qp.csv.gz", _truncate),
    "empty points": ("qp.csv.gz", lambda path: path.write_bytes(b"")),
    "not gzip": ("qp.csv.gz", lambda path: path.write_text("case,distributor\nvertical,qp\n")),
    "rows missing": ("qp.csv.gz", _fewer_rows),
    "columns reordered": ("qp.csv.gz", _swap_columns),
    "marker not JSON": ("qp.done.json", lambda path: path.write_text("{not json")),
    "marker a list": ("qp.done.json", lambda path: path.write_text("[1, 2]")),
    "marker without loads": ("qp.done.json", lambda path: path.write_text('{"inputs": "x"}')),
    "marker nested deeply": ("qp.done.json", lambda path: path.write_text("[" * 100_000 + "]" * 100_000)),
    "a tau edited": ("qp.csv.gz", _edit_rows("tau_1", 9.0)),
    "an OK relabelled FAILED": ("qp.csv.gz", _edit_rows("status", "FAILED")),
}


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_a_damaged_pair_is_repaired_by_recomputing_it(tmp_path, capfd, damage):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "whole") == 0
    assert run(case, output, "damaged") == 0
    name, spoil = DAMAGES[damage]
    spoilt = output / "damaged" / "points" / "vertical" / name
    spoil(spoilt)
    capfd.readouterr()
    assert resume(output, "damaged") == 0
    stderr = capfd.readouterr().err
    assert "recomputing vertical × qp" in stderr and str(spoilt.name) in stderr
    assert "recomputing vertical × mu" not in stderr and "recomputing vertical × min-norm" not in stderr
    assert_same_tables(output / "damaged", output / "whole")


@pytest.mark.parametrize(
    "content",
    ["{truncated", "", "[]", "\x00\xff", "[" * 100_000 + "]" * 100_000],
    ids=["truncated", "empty", "a list", "binary", "nested"],
)
def test_a_damaged_manifest_is_refused_naming_the_file(tmp_path, capfd, content):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "broken") == 0
    (output / "broken" / "manifest.json").write_bytes(content.encode("latin-1"))
    capfd.readouterr()
    assert resume(output, "broken") == 2
    stderr = capfd.readouterr().err
    assert "manifest.json" in stderr and "damaged" in stderr and "Traceback" not in stderr


def test_a_manifest_without_what_to_resume_is_refused(tmp_path, capfd):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "partial") == 0
    path = output / "partial" / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["distributors"] = "qp"
    path.write_text(json.dumps(manifest))
    capfd.readouterr()
    assert resume(output, "partial") == 2
    assert "lists no distributors" in capfd.readouterr().err


STUDY = """
[study]
name = "tiny"
mechanism = "dual-arm-2r"
path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 21 }
loads = [[1.0, 2.0]]
distributors = ["mu", "min-max"]

[study.axes]
limit = [0, 1.5]
"""


def test_resuming_a_run_of_the_other_kind_is_refused(tmp_path, capfd):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert main(["sweep", str(study), "--output", str(output), "--run-id", "a-sweep", "--quiet", "--no-report"]) == 0
    assert run(case, output, "a-run") == 0
    capfd.readouterr()
    assert resume(output, "a-sweep") == 2
    assert "is a sweep run, not a run run; resume it with bench sweep" in capfd.readouterr().err
    assert main(["sweep", str(study), "--output", str(output), "--resume", "a-run", "--quiet", "--no-report"]) == 2
    assert "is a run run, not a sweep run; resume it with bench run --resume" in capfd.readouterr().err
    assert main(["sweep", str(study), "--output", str(output), "--resume", "no-such-run", "--quiet", "--no-report"]) == 2
    assert "no run at" in capfd.readouterr().err
    assert resume(output, "../a-run") == 2


def _study_peaks(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "study.csv")


def test_a_sweep_resumed_with_other_axis_values_recomputes_them(tmp_path, capfd):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    output = tmp_path / "results"
    assert main(["sweep", str(study), "--output", str(output), "--run-id", "changed", "--quiet", "--no-report"]) == 0
    study.write_text(STUDY.replace("limit = [0, 1.5]", "limit = [0, 1.2]"))
    capfd.readouterr()
    assert main(["sweep", str(study), "--output", str(output), "--resume", "changed", "--quiet", "--no-report"]) == 0
    stderr = capfd.readouterr().err
    assert "combinations 'tiny-0001'" in stderr and "recomputing task tiny-0001/min-max" in stderr
    assert "recomputing task tiny-0000" not in stderr
    assert main(["sweep", str(study), "--output", str(output), "--run-id", "fresh", "--quiet", "--no-report"]) == 0
    pd.testing.assert_frame_equal(_study_peaks(output / "changed"), _study_peaks(output / "fresh"))
    limited = pd.read_csv(output / "changed" / "study.csv").query("distributor == 'min-max' and limit == 1.2")
    assert len(limited) == 1 and not limited["peak_torque"].iloc[0] > 1.2 * (1 + 1e-9)


@pytest.mark.parametrize("spoil", ["truncate", "empty", "text"])
def test_a_damaged_sweep_task_is_recomputed(tmp_path, capfd, spoil):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    output = tmp_path / "results"
    for run_id in ("whole", "damaged"):
        assert main(["sweep", str(study), "--output", str(output), "--run-id", run_id, "--quiet", "--no-report"]) == 0
    task = next(path for path in sorted((output / "damaged").rglob("*.npz")))
    data = task.read_bytes()
    task.write_bytes({"truncate": data[: len(data) // 2], "empty": b"", "text": b"not a zip"}[spoil])
    capfd.readouterr()
    assert main(["sweep", str(study), "--output", str(output), "--resume", "damaged", "--quiet", "--no-report"]) == 0
    assert "recomputing task" in capfd.readouterr().err
    assert task.read_bytes() == (output / "whole" / task.relative_to(output / "damaged")).read_bytes()
    pd.testing.assert_frame_equal(_study_peaks(output / "damaged"), _study_peaks(output / "whole"))


def test_fingerprints_see_every_input(tmp_path):
    from benchmarks.run.prepare import prepare_case, problem_arrays
    from benchmarks.suite.cases import get_case

    prepared = prepare_case(get_case("paper-horizontal"))
    same = prepare_case(get_case("paper-horizontal"))
    assert prepared.fingerprint == same.fingerprint
    case, kinematics = prepared.case, prepared.kinematics
    problem = problem_arrays(case, kinematics, prepared.cones)
    assert fingerprints.case_fingerprint(case, kinematics.gamma, problem) == prepared.fingerprint  # what prepare hashes
    moved = type(case)(**{**vars(case), "loads": case.loads + 1e-12})
    assert fingerprints.case_fingerprint(moved, kinematics.gamma, problem_arrays(moved, kinematics, None)) != prepared.fingerprint
    assert fingerprints.case_fingerprint(case, kinematics.gamma * (1 + 1e-15), problem) != prepared.fingerprint
    assert fingerprints.distributor_fingerprint("mu") != fingerprints.distributor_fingerprint("mu2")  # power=1 vs 2


@pytest.mark.parametrize("name", ["manifest.json", "summary_columns.json", "distributors.json", "cases/vertical.json"])
def test_a_deeply_nested_run_file_stops_the_report_with_its_name(tmp_path, capfd, name):
    """JSON nested beyond the parser's depth is damage like any other: exit 2 naming the file, no RecursionError."""
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "deep") == 0
    (output / "deep" / name).write_text("[" * 100_000 + "]" * 100_000)
    capfd.readouterr()
    assert main(["report", str(output / "deep")]) == 2
    stderr = capfd.readouterr().err
    assert Path(name).name in stderr and "nested too deeply" in stderr and "Traceback" not in stderr


URDF_EDITS = {
    "friction": ("friction = 0.5", "friction = 0.2"),
    "min_normal": ("min_normal = 0.05", "min_normal = 0.6"),
    "mass": ("mass = 0.094", "mass = 0.3"),
    "centre_of_mass": ("mass = 0.094", "mass = 0.094, centre_of_mass = [0.0, 0.0, 0.02]"),
}


@pytest.mark.parametrize("edit", list(URDF_EDITS))
def test_an_edit_of_a_urdf_cases_contact_or_mass_fields_is_recomputed_on_resume(tmp_path, capfd, edit):
    """These fields leave Γ as it was (the issue: socp kept 6 OK answers for the old friction and mass); the
    fingerprint sees the wrenches and cones the distributors are handed, so the resumed run equals a fresh one."""
    from tests.benchmarks.suite.test_urdf_case_file import _case_text

    case = tmp_path / "fingers.toml"
    case.write_text(_case_text("finger_edu"), encoding="utf-8")
    output = tmp_path / "results"
    arguments = ["--distributors", "socp", "mu", "--output", str(output), "--quiet", "--no-report"]
    assert main(["run", str(case), *arguments, "--run-id", "edited"]) == 0
    old, new = URDF_EDITS[edit]
    text = case.read_text(encoding="utf-8")
    assert old in text
    case.write_text(text.replace(old, new, 3), encoding="utf-8")
    capfd.readouterr()
    assert resume(output, "edited") == 0
    assert "recomputing my-fingers × socp" in capfd.readouterr().err
    assert main(["run", str(case), *arguments, "--run-id", "fresh"]) == 0
    assert_same_tables(output / "edited", output / "fresh")


def test_a_sweep_resumed_after_its_urdf_changed_recomputes_every_task(tmp_path, capfd):
    """The study names the URDF by path; a link made 2 cm longer must not leave tasks of the old robot beside new ones
    (the issue: 3 stale tasks were kept beside 1 recomputed): the tasks hash the file's content."""
    import shutil

    from benchmarks.robots import robot_file
    from tests.benchmarks.suite.test_urdf_case_file import _chain_tables

    shutil.copy(robot_file("finger_edu"), tmp_path / "finger.urdf")
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nname = "fingers"\nmechanism = "urdf-chains"\n'
        f"parameters = {{ mass = 0.094, chains = [{_chain_tables('finger.urdf')}] }}\n"
        "path = { start = [-0.01, 0.0, 0.055, 0.0, 0.0, -0.1], end = [0.01, 0.005, 0.07, 0.1, 0.05, 0.15], points = 5 }\n"
        'loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]\nweight = true\ndistributors = ["min-norm"]\n\n'
        '[study.axes]\n"parameters.mass" = [0.05, 0.094]\n',
        encoding="utf-8",
    )
    output = tmp_path / "results"
    sweep = ["sweep", str(study), "--output", str(output), "--quiet", "--no-report"]
    assert main([*sweep, "--run-id", "edited"]) == 0
    urdf = tmp_path / "finger.urdf"
    text = urdf.read_text(encoding="utf-8")
    longer = text.replace('xyz="0 -0.03745 -0.16"', 'xyz="0 -0.03745 -0.18"', 1)
    assert longer != text
    urdf.write_text(longer, encoding="utf-8")
    capfd.readouterr()
    assert main([*sweep, "--resume", "edited"]) == 0
    assert main([*sweep, "--run-id", "fresh"]) == 0
    pd.testing.assert_frame_equal(_study_peaks(output / "edited"), _study_peaks(output / "fresh"))


def test_the_report_refuses_a_per_point_file_edited_after_the_run(tmp_path, capfd):
    case = write_case(tmp_path / "case.toml")
    output = tmp_path / "results"
    assert run(case, output, "edited") == 0
    _edit_rows("tau_1", 9.0)(output / "edited" / "points" / "vertical" / "qp.csv.gz")
    capfd.readouterr()
    assert main(["report", str(output / "edited")]) == 2
    stderr = capfd.readouterr().err
    assert "qp.csv.gz" in stderr and "not what the run wrote" in stderr and "Traceback" not in stderr

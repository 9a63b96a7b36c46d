"""The run format: one schema per table, its documentation generated from it, paths, workers and atomic writes."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from run_format import Column, RunPaths, Schema, read_columns, worker_count, write_csv
from run_format.columns import SCHEMAS, SUMMARY, markdown_table
from run_format.readme import PAGE, marked_sections, with_generated_tables

ROOT = Path(__file__).resolve().parents[2]


def test_the_documented_tables_are_the_generated_ones():
    text = (ROOT / PAGE).read_text(encoding="utf-8")
    assert sorted(marked_sections(text)) == sorted(SCHEMAS)
    assert with_generated_tables(text) == text, f"the column tables of {PAGE} are stale: run python -m run_format.readme"


def test_a_stale_table_is_rewritten():
    text = "before\n<!-- columns:crossings -->\n| old | table |\n<!-- /columns:crossings -->\nafter\n"
    updated = with_generated_tables(text)
    assert "| old | table |" not in updated and "`band_peak`" in updated and updated.endswith("after\n")


def test_markdown_escapes_bars_in_a_meaning():
    table = markdown_table(Schema((Column("peak", "float", "peak |τ|"),)))
    assert "peak \\|τ\\|" in table and table.count("\n") == 2


def test_a_schema_names_each_column_once_and_round_trips():
    with pytest.raises(ValueError, match="repeated"):
        Schema((Column("a", "int", "x"), Column("a", "float", "y")))
    assert Schema.from_list(SUMMARY.to_list()) == SUMMARY
    with pytest.raises(ValueError, match="peak_torque"):
        SUMMARY.extended([Column("peak_torque", "float", "again")])


def test_the_built_in_metrics_give_the_summary_schema():
    from benchmarks.analysis.summary import IDENTITY, metric_names, summary_schema

    assert summary_schema() == SUMMARY
    assert SUMMARY.names[: len(IDENTITY)] == list(IDENTITY)
    assert "gaps to the lower bounds" in metric_names()


def test_run_paths_are_inside_the_run_folder(tmp_path):
    paths = RunPaths(tmp_path / "run")
    assert paths.points("case", "mu") == tmp_path / "run" / "points" / "case" / "mu.csv.gz"
    assert paths.done_marker("case", "mu").name == "mu.done.json"
    assert paths.task("combo", "mu", 3).name == "00003.npz"
    assert {paths.summary.name, paths.summary_columns.name, paths.distributors.name} == {
        "summary.csv",
        "summary_columns.json",
        "distributors.json",
    }


def test_worker_count_is_validated():
    assert worker_count(3, 2) == 2 and worker_count(1) == 1 and worker_count(None) >= 1
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="jobs must be a positive number"):
            worker_count(bad)


def test_an_interrupted_write_leaves_no_file(tmp_path, monkeypatch):
    import pyarrow.csv

    target = tmp_path / "table.csv"

    def breaks(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(pyarrow.csv, "write_csv", breaks)
    with pytest.raises(OSError, match="disk full"):
        write_csv(pd.DataFrame({"a": [1.0]}), target)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["table.csv", "table.csv.gz"])
def test_read_columns_gives_back_what_write_csv_wrote(tmp_path, name):
    """The wanted columns only, in file order, with the values written: floats to the last bit (NaN where empty),
    integers as int64, text as text, whichever form pandas itself would parse."""
    import numpy as np

    rng = np.random.default_rng(3)
    frame = pd.DataFrame(
        {
            "load": np.arange(50) % 3,
            "s": np.linspace(0.0, 1.0, 50),
            "status": np.where(np.arange(50) % 7 == 0, "SINGULAR", "OK"),
            "tau_1": rng.normal(size=50) * 10.0 ** rng.integers(-300, 300, size=50),
            "tau_2": np.where(np.arange(50) % 7 == 0, np.nan, rng.normal(size=50)),
            "message": ['a, "quoted" text'] * 50,
        }
    )
    write_csv(frame, tmp_path / name)
    read = read_columns(tmp_path / name, lambda column: column != "message", text=("status",), integer=("load",))
    assert list(read.columns) == ["load", "s", "status", "tau_1", "tau_2"]
    assert read["load"].dtype == np.int64 and read["tau_2"].dtype == np.float64
    np.testing.assert_array_equal(read["load"].to_numpy(), frame["load"].to_numpy())
    for column in ("s", "tau_1", "tau_2"):
        np.testing.assert_array_equal(read[column].to_numpy(), frame[column].to_numpy())
    assert read["status"].tolist() == frame["status"].tolist()


def test_gzipped_tables_are_standard_gzip_and_equal_tables_give_equal_bytes(tmp_path):
    """Any gzip reader (here the standard library's, and pandas') reads the file back; writing the same table again,
    at another time and under another name, gives the same bytes (no name, no time in the header)."""
    import gzip
    import io
    import os

    import numpy as np

    frame = pd.DataFrame({"s": np.linspace(0.0, 1.0, 2000), "tau_1": np.sin(np.arange(2000.0)), "status": "OK"})
    first, second = tmp_path / "a.csv.gz", tmp_path / "b.csv.gz"
    write_csv(frame, first)
    os.utime(first, (0, 0))
    write_csv(frame, second)
    assert first.read_bytes() == second.read_bytes()
    text = gzip.decompress(first.read_bytes()).decode("utf-8")
    back = pd.read_csv(io.StringIO(text))
    np.testing.assert_array_equal(back["tau_1"].to_numpy(), frame["tau_1"].to_numpy())
    pd.testing.assert_frame_equal(pd.read_csv(first), back)


def test_the_transition_columns_are_summary_columns_of_the_transitions_group():
    """What the runner writes for a scheduled path and what the report's transition table reads: the same names, in
    the summary's order, each one combined over loads (so that the table can show it)."""
    from run_format.columns import SUMMARY, TRANSITION_COLUMNS

    names = list(SUMMARY.names)
    positions = [names.index(name) for name in TRANSITION_COLUMNS]
    assert positions == list(range(positions[0], positions[0] + len(TRANSITION_COLUMNS)))
    assert all(SUMMARY[name].aggregation is not None for name in TRANSITION_COLUMNS)

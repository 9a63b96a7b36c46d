"""The README's speed table is what the generator writes from the committed run, and names no machine path."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from benchmarks.perf.speed_table import PAGES, WITH_BATCHES, speed_markdown, with_speed_table

ROOT = Path(__file__).resolve().parents[3]
RUN = ROOT / "results" / "reference" / "perf"


def test_the_committed_pages_hold_the_generated_table():
    for page in PAGES:
        table = speed_markdown(RUN, batches=page in WITH_BATCHES)
        text = (ROOT / page).read_text(encoding="utf-8")
        assert "<!-- speed -->" in text, page
        assert with_speed_table(text, table) == text, f"{page}: run python -m benchmarks.perf.speed_table {RUN.relative_to(ROOT)}"


def test_each_line_is_a_row_of_the_run_with_its_ratio():
    perf = pd.read_csv(RUN / "perf.csv")
    prepared = (perf["group"] == "trajectory latency") & (perf["target"] == "<= 2")
    batched = (perf["group"] == "batch along a trajectory") & (perf["target"] == "<= 1.5")
    rows = perf[prepared | batched]
    table = speed_markdown(RUN)
    assert len([line for line in table.splitlines() if line.startswith("| ") and " on " in line]) == len(rows)
    for row in rows.itertuples():  # the ratio is the two medians' (recomputed here), to the table's two decimals
        assert f"| {row.ns_median / row.baseline_ns:.2f} |" in table
    assert "/tmp" not in table and "--output" not in table

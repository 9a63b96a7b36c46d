"""The report's view of contact transitions: windows, the methods drawn, the metric table's marks, and a rendered crawl."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from report.transitions import transition_series, transition_table, windows
from run_format.columns import SUMMARY


def test_windows_are_the_marked_runs_widened_by_half_a_step():
    """s in steps of 0.1, marked at 0.1–0.2 and at 0.5: spans (0.05, 0.25) and (0.45, 0.55)."""
    analysis = pd.DataFrame({"s": np.round(np.arange(7) / 10, 10), "in_transition": [0, 1, 1, 0, 0, 1, 0]})
    np.testing.assert_allclose(windows(analysis), [(0.05, 0.25), (0.45, 0.55)])
    assert windows(analysis.assign(in_transition=0)) == []


def test_the_figure_draws_the_instant_switch_and_the_remedies_or_else_the_baselines():
    ran = ["mu", "min-norm", "qp", "socp", "ramp-b", "ramp-a"]
    assert transition_series(ran, ["ramp-a", "ramp-b", "not-run"]) == ["socp", "ramp-b", "ramp-a"]
    assert transition_series(ran, []) == ["qp", "min-norm"]


def test_the_table_never_marks_an_unbalanced_or_incomplete_row():
    """b has the smallest step but does not balance the load, c answers fewer instances: of a and d, a is marked."""
    frame = pd.DataFrame(
        {"distributor": ["a", "b", "c", "d"], "run_status": ["ran"] * 4, "load": [0] * 4, "OK": [10, 10, 9, 10],
         "max_relative_residual": [1e-15, 0.2, 1e-15, 1e-15], "step_in_windows": [0.3, 0.1, 0.05, 0.4],
         "step_away": [0.2] * 4}
    )  # fmt: skip
    table = transition_table(frame, SUMMARY)
    column = table.headings.index(SUMMARY["step_in_windows"].title)
    assert [row[column].best for row in table.rows] == [True, False, False, False]
    assert table.extra == [False] * len(table.headings)  # every column shown


@pytest.mark.integration
def test_a_rendered_crawl_has_its_transition_table_and_figure(tmp_path):
    """The table's steps are summary.csv's, worst over loads, and the figure names the instant switch and the ramp."""
    from benchmarks.run.runner import run
    from benchmarks.suite.cases import get_case
    from report import render_run

    names = ["socp", "socp-normal-ramp"]
    result = run([get_case("solo12-crawl-path").every(8)], names, output_root=tmp_path, run_id="t", progress=False, variants=False)
    page = render_run(result.folder, jobs=1).read_text()
    table = re.search(r'<table class="sortable transitions"[^>]*>(.*?)</table>', page, re.S)
    assert table, "no transition table in the page"
    headings = re.findall(r"<th>(.*?)</th>", table.group(1))
    rows = re.findall(r"<tr>(.*?)</tr>", table.group(1).split("<tbody>")[1], re.S)
    summary = pd.read_csv(result.folder / "summary.csv")
    column = headings.index(SUMMARY["step_in_windows"].title)
    for row in rows:
        cells = re.findall(r'data-sort="([^"]*)"', row)
        worst = summary.loc[summary["distributor"] == cells[0], "step_in_windows"].max()
        assert float(cells[column]) == pytest.approx(worst, rel=1e-12)
    assert sorted(re.findall(r'data-sort="([^"]*)"', row)[0] for row in rows) == names
    captions = re.findall(r"<figcaption>(Contacts made and broken.*?)</figcaption>", page)
    assert len(captions) == 1 and "socp, socp-normal-ramp" in captions[0] and "FL lifted on" in captions[0]

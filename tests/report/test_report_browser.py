"""The HTML report in a real headless browser (Debian's chromium, driven by Playwright)."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest
from playwright.sync_api import sync_playwright

from benchmarks.suite.claims import CLAIMS
from tests.conftest import HOSTILE_DESCRIPTION, SMALL_RUN_DISTRIBUTORS, small_cases

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser


def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    assert path, "Debian's chromium is needed for the report test: apt-get install chromium (make test does it)"
    return path


@pytest.fixture(scope="module")
def page(small_run):
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_path(), args=["--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        problems, requests = [], []
        page.on(
            "console",
            lambda message: problems.append(f"{message.type}: {message.text}") if message.type in ("error", "warning") else None,
        )
        page.on("pageerror", lambda error: problems.append(f"pageerror: {error}"))
        page.on("request", lambda request: requests.append(request.url))
        page.goto((small_run.folder / "report.html").as_uri(), wait_until="load")
        page.problems, page.requests = problems, requests
        yield page
        browser.close()


def test_loads_without_errors_or_network(page):
    assert page.problems == []
    remote = [url for url in page.requests if not url.startswith(("file:", "data:"))]
    assert remote == []
    assert page.title().startswith("Force-distribution benchmark")


def test_tables_are_there(page):
    assert page.locator("#claims-table tbody tr").count() == len(CLAIMS)
    summaries = page.locator("table.summary")
    assert summaries.count() == len(small_cases())
    for index in range(summaries.count()):
        assert summaries.nth(index).locator("tbody tr").count() == len(SMALL_RUN_DISTRIBUTORS)
        assert summaries.nth(index).locator("td.best").count() > 0
    assert page.locator("table.crossings").count() >= 1
    assert page.locator("#manifest").inner_text().count("quadprog") == 1


def test_figures_are_there_and_decoded(page):
    images = page.locator("figure img")
    # every path case: the path, u_S, r_S/μ_S, force ellipses, torques, torque vs distance; the grid: Fig. 2 (the first
    # grid of the dual arm), heat map, torque vs distance
    assert images.count() == 3 * 6 + 3
    sizes = page.evaluate(
        "Array.from(document.querySelectorAll('figure img')).map(i => [i.complete, i.naturalWidth, i.naturalHeight])"
    )
    assert all(complete and width > 100 and height > 100 for complete, width, height in sizes)


def test_figures_are_files_beside_a_small_page(page, small_run):
    """Each figure is a PNG in report_figures/ (loaded above from there), none inline, so the page itself stays small."""
    sources = page.evaluate("Array.from(document.querySelectorAll('figure img')).map(i => i.getAttribute('src'))")
    assert sources and all(source.startswith("report_figures/figure-") for source in sources)
    written = sorted((small_run.folder / "report_figures").glob("figure-*.png"))
    assert len(written) == len(set(sources))
    assert all(path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for path in written)
    assert (small_run.folder / "report.html").stat().st_size < 1_000_000


def test_sorting_by_a_column(page):
    table = page.locator("table.summary").first
    headings = table.locator("thead th")
    column = [headings.nth(i).inner_text() for i in range(headings.count())].index("peak |τ|")
    cells = table.locator(f"tbody tr td:nth-child({column + 1})")

    def values():
        return [cells.nth(i).get_attribute("data-sort") for i in range(cells.count())]

    headings.nth(column).click()
    ascending = values()
    numbers = [float(v) for v in ascending if v]
    assert numbers == sorted(numbers) and all(v == "" for v in ascending[len(numbers) :])
    headings.nth(column).click()
    descending = [float(v) for v in values() if v]
    assert descending == sorted(numbers, reverse=True)


def test_best_peak_is_the_smallest_among_balancing_rows(page, small_run):
    summary = small_run.summary.query("case == 'paper-horizontal' and run_status == 'ran'")
    covered = summary.groupby("distributor")["OK"].transform("sum") == summary.groupby("distributor")["OK"].sum().max()
    balancing = summary[(summary["max_relative_residual"] <= 1e-6) & covered]  # balanced, and answering as many as any
    smallest = balancing["peak_torque"].min()
    table = page.locator("table.summary").first
    headings = table.locator("thead th")
    column = [headings.nth(i).inner_text() for i in range(headings.count())].index("peak |τ|")
    best = table.locator(f"tbody tr td.best:nth-child({column + 1})")
    assert best.count() >= 1
    assert float(best.first.get_attribute("data-sort")) == pytest.approx(smallest, rel=1e-12)
    # eq. (15) as printed has a smaller peak but does not balance the load: UNBALANCED, so no OK peak, never best
    printed = summary.set_index("distributor").loc["eq15-as-printed"]
    assert printed["OK"] == 0 and printed["UNBALANCED"] > 0 and np.isnan(printed["peak_torque"])
    points = pd.read_csv(small_run.folder / "points" / "paper-horizontal" / "eq15-as-printed.csv.gz")
    drawn = np.abs(points[[c for c in points.columns if c.startswith("tau_")]].to_numpy()).max(axis=1)
    assert np.nanmax(drawn) < smallest  # its τ, kept for the errata figures, peaks lower than any balancing method


def test_user_strings_are_escaped(page):
    assert page.evaluate("window.__pwned === undefined")
    assert HOSTILE_DESCRIPTION in page.locator("body").inner_text()
    failures = page.locator("#failures ~ div table.failures").first.inner_text()
    assert "deliberate failure <b>not bold</b>" in failures
    assert page.locator("table.failures b").count() == 0


def test_summary_csv_matches_the_page(page, small_run):
    frame = pd.read_csv(small_run.folder / "summary.csv")
    table = page.locator("table.summary").nth(1)
    text = table.inner_text()
    for value in frame.query("case == 'paper-vertical' and distributor == 'mu2'")["peak_torque"]:
        assert f"{value:.4g}" in text


def test_solver_reliability_table(page, small_run):
    table = page.locator("#reliability-table")
    names = set(table.locator("tbody tr td:first-child").all_inner_texts())
    assert {"qp", "min-max", "smooth-qp"} <= names and "mu" not in names
    headings = table.locator("thead th").all_inner_texts()
    assert "correct when it said solved" in headings and "success rate" in headings


def test_at_1400_px_nothing_overflows_and_every_image_says_what_it_shows(page):
    widths = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
    assert widths[0] <= widths[1], f"the page is {widths[0]} px wide in a {widths[1]} px window"
    alts = page.evaluate("Array.from(document.querySelectorAll('img')).map(i => (i.getAttribute('alt') || '').trim())")
    assert alts and all(alts)


def test_the_summary_shows_its_key_columns_and_the_rest_on_request(page):
    table = page.locator("table.summary").first
    visible = "t => Array.from(t.querySelectorAll('thead th')).filter(h => h.offsetParent !== null).length"
    shown = table.evaluate(visible)
    every = table.locator("thead th").count()
    assert 3 <= shown < every
    page.locator("button.columns-toggle").first.click()
    assert table.evaluate(visible) == every
    widths = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
    assert widths[0] <= widths[1]  # the wide table scrolls inside its box, not the page
    page.locator("button.columns-toggle").first.click()
    assert table.evaluate(visible) == shown


def test_figures_name_the_panels_of_the_paper_they_redraw(page):
    captions = page.evaluate("Array.from(document.querySelectorAll('figcaption')).map(c => c.textContent)")
    for expected in ("Fig. 3(a)", "Fig. 3(b, c)", "Fig. 3(d)", "Fig. 4(a)", "Fig. 4(b)", "Fig. 4(c)"):
        assert any(expected in caption for caption in captions), expected


def test_every_summary_table_names_its_rows_at_1400_px(page):
    """The distributor column is visible in every case table before 'all columns' is pressed, and its cells hold the
    methods' names (issue 36: the tables once showed numbers without names)."""
    tables = page.locator("table.summary")
    assert tables.count() > 0
    for index in range(tables.count()):
        table = tables.nth(index)
        shown = "t => Array.from(t.querySelectorAll('thead th')).filter(h => h.offsetParent !== null)"
        headings = table.evaluate(f"{shown}.map(h => h.textContent.trim())")
        assert headings and headings[0] == "distributor", headings
        first_cells = "t => Array.from(t.querySelectorAll('tbody tr td:first-child'))"
        names = table.evaluate(f"{first_cells}.filter(c => c.offsetParent !== null).map(c => c.textContent.trim())")
        assert names and all(names), names


def test_the_answer_first_table_ranks_only_complete_balanced_constraint_honouring_rows(page, small_run):
    """Each case opens with the answer table; a ranked row (a number in 'rank'), recomputed here from summary.csv over
    the case's loads: answers within the limits and cones as many instances as any row, no UNBALANCED instance, every
    residual ≤ 1e-6, within the limits and cones at every answer; ranked rows come first, by peak."""
    summary = pd.read_csv(small_run.folder / "summary.csv")
    tables = page.locator("table.answers")
    assert tables.count() == len(small_cases())
    for index in range(tables.count()):
        table = tables.nth(index)
        case = table.get_attribute("data-case")
        rows = summary[(summary["case"] == case) & (summary["run_status"] == "ran")]
        group = rows.groupby("distributor")
        honest = (group["OK"].sum() - group["limit_violations"].sum() - group["cone_violations"].sum().fillna(0)).clip(lower=0)
        eligible = (
            (honest == honest.max())
            & (group["UNBALANCED"].sum() == 0)
            & (group["max_relative_residual"].max().fillna(0) <= 1e-6)
            & group["within_limits_all"].apply(lambda values: values.astype(str).str.lower().eq("true").all())
            & (honest > 0)
        )
        cells = table.evaluate(
            "t => Array.from(t.querySelectorAll('tbody tr')).map(r => Array.from(r.cells).map(c => c.textContent.trim()))"
        )
        ranked = [row[1] for row in cells if row[0] != "–"]
        assert ranked and set(ranked) == set(eligible[eligible].index), (case, ranked)
        assert [row[0] for row in cells[: len(ranked)]] == [str(k) for k in range(1, len(ranked) + 1)]  # ranked rows first
        peaks = group["peak_torque"].max()[ranked].to_numpy()
        assert (np.diff(peaks) >= 0).all(), (case, ranked, peaks)
        assert all(row[-1] for row in cells[len(ranked) :])  # every other row says why it does not rank

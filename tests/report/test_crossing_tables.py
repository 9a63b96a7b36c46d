"""The crossings table: one row per crossing, numbered in path order as the panels number them, with each
distributor's band peak; grouped by the chains of the crossed sets when there are many; set names by chain and joint."""

from __future__ import annotations

import pandas as pd

from report.crossings import MAX_LISTED_CROSSINGS, crossing_table, crossing_tag

ACTUATORS = [f"{chain}.j{k}" for chain in ("finger0", "finger1", "finger2") for k in (1, 2, 3)]


def _crossing(s, tag, name, kind="static"):
    return {"s": s, "set": tag, "case": name, "kind": kind, "position": 10 * s}


def test_one_row_per_crossing_in_path_order_with_each_distributors_peak_near_it():
    meta = {"actuators": ACTUATORS, "crossings": [_crossing(0.7, "1-2-3", "finger0 1,2,3"), _crossing(0.2, "4-5-7", "x")]}
    rows = pd.DataFrame(
        [
            {"distributor": d, "crossing": c, "set": t, "band_peak": p, "away_peak": a}
            for d, a in (("mu", 1.0), ("qp", 2.0))
            for c, t, p in (("finger0 1,2,3", "1-2-3", 3.0 if d == "mu" else 4.0), ("x", "4-5-7", 5.0))
        ]
    )
    table = crossing_table(meta, rows)
    assert table.headings == ["#", "crossing", "set", "kind", "s", "mu: peak near it (away 1)", "qp: peak near it (away 2)"]
    texts = [[cell.text for cell in row] for row in table.rows]
    assert texts == [["1", "x", "4-5-7", "static", "0.2", "5", "5"], ["2", "finger0 1,2,3", "1-2-3", "static", "0.7", "3", "4"]]
    # the panels mark the long name by the same number, a short one (Table I's letters) by itself
    assert crossing_tag(meta["crossings"][0], 2) == "2" and crossing_tag({"case": "B"}, 7) == "B"


def test_many_crossings_are_grouped_by_the_chains_of_their_sets():
    crossings = [_crossing(k / 100, "1-4-7", "a") for k in range(20)] + [_crossing(0.5 + k / 100, "1-2-4", "b") for k in range(10)]
    assert len(crossings) > MAX_LISTED_CROSSINGS
    table = crossing_table({"actuators": ACTUATORS, "crossings": crossings}, pd.DataFrame())
    texts = {row[0].text: [cell.text for cell in row[1:]] for row in table.rows}
    assert texts == {
        "finger0, finger1, finger2": ["20", "20", "0", "1", "0", "0.19"],
        "finger0, finger1": ["10", "10", "0", "1", "0.5", "0.59"],
    }


def test_a_path_without_crossings_has_no_table():
    assert crossing_table({"crossings": []}, pd.DataFrame()) is None

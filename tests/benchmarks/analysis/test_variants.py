"""The claims measured again on nearby geometries and loads: what varies, and how verdicts are counted."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.analysis import variants
from benchmarks.mechanisms import DualArm2R
from benchmarks.run.runner import run

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser


def test_sixteen_variants_each_change_one_thing():
    built = [(variant.label, variant.build()) for variant in variants.claim_variants() if "paper-horizontal" in variant.varies]
    assert len(built) == 16 and len({label for label, _ in built}) == 16
    paper = DualArm2R.paper()
    geometry = [cases for label, cases in built if label.startswith("l")]
    loads = [cases for label, cases in built if label.startswith("w")]
    assert len(geometry) == 8 and len(loads) == 8
    for cases in geometry:
        changed = np.array(cases[0].mechanism.lengths) / np.array(paper.lengths)
        assert np.count_nonzero(~np.isclose(changed, 1)) == 1
        assert np.isclose(np.abs(changed - 1).max(), variants.PERTURBATION)
        np.testing.assert_array_equal(cases[0].loads, [[1.0, 2.0]])
    directions = {tuple(np.round(cases[0].loads[0], 12)) for cases in loads}
    assert len(directions) == 8 and all(np.isclose(np.hypot(*d), 1) for d in directions)
    assert all(case.name in ("paper-horizontal", "paper-vertical") for _, cases in built for case in cases)


def test_the_transition_variants_each_change_one_setting_of_the_built_in_case():
    """Crawl: the window, μ, the body's height or its circle, one at a time; slack path: its end, one coordinate or the
    corner. Each keeps the built-in case's name, so that the claims find it."""
    from benchmarks.suite.cases import get_case

    crawl, slack = get_case("solo12-crawl-path"), get_case("ipanema2-slack-path")
    found = {"crawl": 0, "slack": 0}
    for variant in variants.claim_variants():
        if variant.varies == ("solo12-crawl-path",):
            (case,) = variant.build()
            assert case.name == crawl.name and set(variant.distributors) >= {"socp", "socp-normal-ramp", "socp-weight-ramp"}
            changes = [
                case.schedule.window != crawl.schedule.window,
                case.mechanism.chains[0].friction != crawl.mechanism.chains[0].friction,
                not np.allclose(case.points[:, 2], crawl.points[:, 2]),
                not np.isclose(np.hypot(*case.points[0, :2]), np.hypot(*crawl.points[0, :2])),
            ]
            assert sum(changes) == 1, variant.label
            found["crawl"] += 1
        elif variant.varies == ("ipanema2-slack-path",):
            (case,) = variant.build()
            assert case.name == slack.name
            np.testing.assert_allclose(case.points[0], slack.points[0])
            assert not np.allclose(case.points[-1], slack.points[-1])
            found["slack"] += 1
    assert found == {"crawl": 8, "slack": 4}


def test_only_the_variants_of_the_cases_a_run_measured_are_measured():
    everything = variants.claim_variants()
    claims = pd.DataFrame(
        {"case": ["paper-horizontal, paper-vertical", "solo12-crawl-path", "ipanema2-slack-path"],
         "holds": ["yes", "not measured", "no"]}
    )  # fmt: skip
    measured = variants.measured_cases(claims)
    assert measured == {"paper-horizontal", "paper-vertical", "ipanema2-slack-path"}
    chosen = [everything[index] for index in variants.variants_of(everything, measured)]
    assert len(chosen) == 16 + 4 and not any("solo12-crawl-path" in variant.varies for variant in chosen)
    assert len(variants.variants_of(everything, None)) == len(everything) == 28


def test_verdicts_are_counted_among_the_variants_that_measured_them():
    frame = pd.DataFrame(
        {
            "claim_id": ["a", "a", "a", "b", "b"],
            "variant": ["1", "2", "3", "1", "2"],
            "holds": ["yes", "no", "not measured", "not measured", "not measured"],
            "value": [1.0, 0.0, np.nan, np.nan, np.nan],
        }
    )
    assert variants.holds_in_variants(frame) == {"a": "1 of 2", "b": "not measured"}


def test_identities_hold_in_every_variant(tmp_path):
    """Identities (not geometry-dependent verdicts) must hold on all 16: a variant that breaks one is a bug."""
    from benchmarks.run.runner import run
    from benchmarks.suite.cases import paper_horizontal, paper_vertical

    summary = run([paper_horizontal(201), paper_vertical(201)], list(variants.PAPER_DISTRIBUTORS), output_root=tmp_path,
                  run_id="v", progress=False, variants=True)  # fmt: skip
    table = pd.read_csv(summary.folder / "claims.csv").set_index("claim_id")
    for claim in ("mu2-equals-min-norm", "eq15-as-printed-violates-equilibrium"):
        assert table.loc[claim, "holds_in_variants"] == "16 of 16", claim
    verdicts = pd.read_csv(summary.folder / "claim_variants.csv")
    assert set(verdicts["variant"]) and len(verdicts) == 16 * len(table)


def test_variants_on_two_workers_give_the_table_of_one(monkeypatch):
    everything = variants.claim_variants()
    monkeypatch.setattr(variants, "VARIANT_POINTS", 101)
    monkeypatch.setattr(variants, "claim_variants", lambda: [everything[0], everything[9], everything[3]])  # forked: seen there
    lines = []
    alone = variants.measure_variants(run, jobs=1)
    together = variants.measure_variants(run, lines.append, jobs=2)
    pd.testing.assert_frame_equal(alone, together)
    assert list(dict.fromkeys(together["variant"])) == [everything[0].label, everything[9].label, everything[3].label]
    assert len(lines) == 3 and lines[-1].startswith("claim variants: 3/3 measured")

"""A cable path's report draws its tension-distribution methods in a figure of their own."""

from __future__ import annotations

import re

import pytest

pytestmark = pytest.mark.integration  # a whole run, rendered


def test_a_cable_path_has_the_tension_methods_figure(tmp_path):
    from benchmarks.run.runner import run
    from benchmarks.suite.cases import get_case
    from report import render_run

    names = ["mu", "cable-closed-form", "analytic-centre"]
    result = run([get_case("ipanema2-slack-path")], names, output_root=tmp_path, run_id="t", progress=False, variants=False)
    page = render_run(result.folder, jobs=1).read_text()
    captions = re.findall(r"<figcaption>(Tensions along s for the tension-distribution methods.*?)</figcaption>", page)
    assert len(captions) == 1 and "cable-closed-form, analytic-centre" in captions[0] and "mu" not in captions[0].split("(")[0]
    figure = re.search(r'<img src="(report_figures/figure-\d+\.png)" alt="Tensions along s', page)
    assert figure and (result.folder / figure.group(1)).stat().st_size > 10_000

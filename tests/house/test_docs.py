"""The examples of the README and of docs/extending.md run as printed, and the README's case file is the robot it
says it is (the built-in TriFinger: the same Γ at every pose, computed independently of the file)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def blocks(page: str, language: str) -> list[str]:
    """The fenced ``language`` blocks of ``page``, in order."""
    text = (ROOT / page).read_text(encoding="utf-8")
    return re.findall(rf"```{language}\n(.*?)```", text, re.DOTALL)


@pytest.mark.parametrize("page", ["README.md", "docs/extending.md", "docs/your-robot.md"])
def test_the_python_examples_run_as_printed(page):
    namespace: dict = {}
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        for block in blocks(page, "python"):
            exec(compile(block, page, "exec"), namespace)  # noqa: S102 - the page's own examples
    if page == "README.md":
        assert printed.getvalue().splitlines() == ["['OK', 'OK']", "OK fast path", "OK fast path"]  # what the comments promise
    if page == "docs/your-robot.md":
        assert printed.getvalue().splitlines() == ["OK True"]


def test_the_readme_case_file_is_the_trifinger_it_describes(tmp_path):
    from benchmarks.mechanisms.urdf.robots import trifinger
    from benchmarks.suite.case_files import load_case_file

    (toml,) = [block for block in blocks("README.md", "toml") if "urdf-chains" in block]
    path = tmp_path / "my_grasp.toml"
    path.write_text(toml, encoding="utf-8")
    (case,) = load_case_file(path)
    mine, built_in = case.mechanism.gamma(case.points, ordered=True), trifinger().gamma(case.points, ordered=True)
    assert mine.valid.all() and case.count == 21 and case.loads.shape == (2, 6)
    np.testing.assert_allclose(mine.gamma, built_in.gamma, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(case.task_wrench(0), trifinger().weight_wrench(case.points))  # weight = true, zero disturbance
    np.testing.assert_allclose(mine.wrench_offset, built_in.wrench_offset, rtol=1e-12, atol=1e-15)  # the fingers' weight

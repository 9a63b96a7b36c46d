"""The shape the code keeps: short modules and functions, and the run format spelled in one place."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("distributors", "benchmarks", "report", "run_format")
MODULE_LINES, FUNCTION_LINES = 500, 80


def sources():
    return [path for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))]


@pytest.mark.parametrize("path", sources(), ids=lambda path: path.relative_to(ROOT).as_posix())
def test_modules_and_functions_are_short(path):
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= MODULE_LINES, f"{path.relative_to(ROOT)} has {text.count(chr(10))} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            assert length <= FUNCTION_LINES, f"{path.relative_to(ROOT)}:{node.lineno} {node.name} has {length} lines"


def string_constants(path: Path) -> list[str]:
    return [
        node.value
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
    ]


def test_run_folder_paths_are_built_only_in_run_format():
    """No ``folder / "points"``-style path and no ``.csv.gz`` name outside run_format."""
    folders = {"points", "analysis", "cases", "tasks"}
    for path in sources():
        if path.parent.name == "run_format":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
                parts = [side.value for side in (node.left, node.right) if isinstance(side, ast.Constant)]
                assert not set(parts) & folders, f"{path.relative_to(ROOT)}:{node.lineno} builds a run-folder path by hand"
        for value in string_constants(path):
            assert not value.endswith(".csv.gz"), f"{path.relative_to(ROOT)} names a run file ({value!r}); use run_format.RunPaths"


def test_no_distributor_name_decides_what_runs_or_is_drawn():
    """Skips, perf groups, lower bounds and figure members come from capabilities, never from a list of names."""
    names = {"min-max", "min-norm", "qp-osqp", "qp-clarabel", "qp-cvxpy", "smooth-qp", "qp-quadprog"}
    modules = (
        "benchmarks/skips.py",
        "benchmarks/runner.py",
        "benchmarks/summary.py",
        "benchmarks/perf.py",
        "benchmarks/latency.py",
        "report/render.py",
    )
    for module in modules:
        found = {value for value in string_constants(ROOT / module) if value in names}
        assert not found, f"{module} names {sorted(found)}"

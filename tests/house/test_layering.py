"""Imports point one way: distributors ← benchmarks; report reads files and imports neither; run_format is a leaf."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize(
    "package, forbidden",
    [
        ("distributors", {"benchmarks", "report", "run_format"}),
        ("report", {"benchmarks", "distributors"}),
        ("run_format", {"distributors", "benchmarks", "report"}),
    ],
)
def test_no_import_points_back(package, forbidden):
    for path in sorted((ROOT / package).rglob("*.py")):
        assert not imported_packages(path) & forbidden, f"{path.relative_to(ROOT)} imports {imported_packages(path) & forbidden}"


def test_only_the_cli_renders_reports():
    users = [
        path.relative_to(ROOT).as_posix() for path in (ROOT / "benchmarks").rglob("*.py") if "report" in imported_packages(path)
    ]
    assert users == ["benchmarks/cli.py"]


def test_no_pickle_eval_or_exec_of_user_files():
    for package in ("distributors", "benchmarks", "report", "run_format"):
        for path in (ROOT / package).rglob("*.py"):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            calls = {node.func.id for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
            assert not calls & {"eval", "exec"}, path
            assert "pickle" not in imported_packages(path), path

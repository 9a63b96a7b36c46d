"""Users' imports from the former, flat module paths keep working: the same module objects as at the new places."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from benchmarks.compat import MOVED as HARNESS_MOVES
from distributors.compat import MOVED as LIBRARY_MOVES

MOVES = {**LIBRARY_MOVES, **HARNESS_MOVES}


@pytest.mark.parametrize("former, current", sorted(MOVES.items()))
def test_a_former_path_imports_the_module_at_its_new_place(former, current):
    module = importlib.import_module(former)
    assert module is importlib.import_module(current)
    assert module.__name__ == module.__spec__.name == current  # still the module of its new place


def test_the_imports_the_former_readme_showed():
    """Written as the README of before the move wrote them, in a fresh interpreter (nothing imported beforehand)."""
    code = """
import distributors
from distributors.cones import FrictionCones
from distributors.base import Distributor
from benchmarks.cases import get_case, register_case, Case, line_path
from benchmarks.runner import run
from benchmarks.mechanisms import DualArm2R
from benchmarks.sweep import run_study
from benchmarks.perf import measure_all
from report import render_run
import distributors.geometry.cones as cones
assert FrictionCones is cones.FrictionCones
assert get_case("paper-vertical").count == 1001
assert distributors.get("mu").distribute([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]], [1.0, 2.0]).all_ok()
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


def test_a_package_that_was_a_module_hands_out_its_former_names_and_refuses_others():
    import benchmarks.perf
    import benchmarks.sweep
    from benchmarks.perf import targets
    from benchmarks.sweep import study

    assert benchmarks.sweep.run_study is study.run_study
    assert benchmarks.perf.PERF_COLUMNS is targets.PERF_COLUMNS
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        benchmarks.sweep.nothing_here  # noqa: B018

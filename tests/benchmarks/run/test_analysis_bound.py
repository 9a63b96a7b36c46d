"""The singularity analysis is bounded in C(r, d) × points before any work starts, with a message naming the size."""

from __future__ import annotations

import pytest

from benchmarks.cli import main
from benchmarks.run.prepare import analysis_size, check_analysis_sizes, prepare_case
from benchmarks.suite.cases import get_case


@pytest.mark.parametrize("name", ["trifinger-cube-path", "allegro-grasp-path", "ipanema2-path", "paper-vertical"])
def test_the_estimate_is_the_analysis_the_case_gets(name):
    """The sets counted from the mechanism alone are those of the Γ the case computes (d from the chains)."""
    case = get_case(name)
    sets, size = analysis_size(case)
    prepared = prepare_case(case.every(max(case.count // 5, 1)) if case.count > 50 else case)
    assert sets == len(prepared.analysis.set_labels)
    assert size == sets * case.count


def test_a_case_beyond_the_bound_is_refused_naming_its_size():
    case = get_case("allegro-grasp-path")  # C(16, 10) = 8,008 sets × 41 points
    with pytest.raises(ValueError, match=r"8,008 primary sets × 41 points = 328,328 set-points, beyond the bound of 300,000"):
        check_analysis_sizes([case], 300_000)
    check_analysis_sizes([case], None)  # no bound
    check_analysis_sizes([case])  # the default bound holds every built-in case


def test_bench_run_refuses_it_before_any_work(tmp_path, capfd):
    arguments = ["run", "allegro-grasp-path", "--distributors", "mu", "--output", str(tmp_path), "--max-set-points", "1000"]
    assert main(arguments) == 2
    assert "--max-set-points" in capfd.readouterr().err
    assert not any(tmp_path.iterdir())  # no run folder was made


def test_a_sweep_refuses_a_combination_beyond_the_bound_before_any_task(tmp_path, capfd):
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nname = "wide"\nmechanism = "dual-arm-2r"\ngrid = { x = [-0.5, 1.0, 30], y = [-0.5, 1.0, 30] }\n'
        'loads = [[1.0, 2.0]]\ndistributors = ["mu"]\n\n[study.axes]\nlimit = [0, 1.5]\n'
    )  # 6 sets × 900 points
    arguments = ["sweep", str(study), "--output", str(tmp_path / "out"), "--quiet", "--no-report"]
    assert main([*arguments, "--max-set-points", "5000"]) == 2
    assert "6 primary sets × 900 points = 5,400 set-points" in capfd.readouterr().err
    assert not (tmp_path / "out").exists()
    assert main([*arguments, "--max-set-points", "6000"]) == 0

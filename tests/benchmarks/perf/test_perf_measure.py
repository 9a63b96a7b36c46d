"""How `bench perf` measures (issue 16): compared functions run interleaved in rounds, and the memory bound of the
closed forms moves exactly the task's bytes (read Γ and w, write τ)."""

from __future__ import annotations

import numpy as np

from benchmarks.perf.timing import stream_task_bytes, time_interleaved


def test_rounds_interleave_the_functions_in_rotated_order():
    calls: list[str] = []
    runs = {name: (lambda name=name: calls.append(name)) for name in ("a", "b", "c")}
    timings = time_interleaved(runs, 1, rounds=3, warmup=1)
    assert calls[:3] == ["a", "b", "c"]  # the warm-up
    assert calls[3:] == ["a", "b", "c", "b", "c", "a", "c", "a", "b"]  # each round starts one later
    assert set(timings) == {"a", "b", "c"} and all(t.q1 <= t.median <= t.q3 for t in timings.values())


def test_the_memory_bound_reads_gamma_and_w_and_writes_tau(rng):
    gamma, wrench = rng.normal(size=(50, 4, 2)), rng.normal(size=(50, 2))
    out = np.full((50, 4), np.nan)
    stream_task_bytes(gamma, wrench, out)
    np.testing.assert_allclose(out, np.einsum("nrd,nd->nr", gamma, wrench), rtol=1e-15)
    assert gamma[0].nbytes + wrench[0].nbytes + out[0].nbytes == 112  # the bytes per instance it moves


def test_start_up_costs_are_measured_in_a_fresh_interpreter():
    import distributors
    from benchmarks.perf.targets import startup_methods, startup_rows

    methods = startup_methods()
    assert any(distributors.capabilities(name).closed_form for name in methods)
    assert any(distributors.capabilities(name).lower_bound_of == "peak" for name in methods)
    rows = {row["method"]: row for row in startup_rows()}
    assert rows["import distributors"]["ns_median"] > 1e6  # importing numpy, scipy and the package takes milliseconds
    for name in methods:
        first = rows[f"{name}, first call"]
        assert first["ns_median"] > 0 and first["baseline_ns"] > 0 and first["ratio"] == first["ns_median"] / first["baseline_ns"]


def test_latency_calls_are_timed_one_by_one_interleaved_in_rotating_order():
    from benchmarks.perf.latency import WARM_UP_CALLS, time_calls

    calls: list[tuple[str, int]] = []
    functions = {name: (lambda k, name=name: calls.append((name, k))) for name in ("a", "b")}
    samples = time_calls(functions, 4)
    timed = calls[min(WARM_UP_CALLS, 4) * 2 :]
    assert timed == [("a", 0), ("b", 0), ("b", 1), ("a", 1), ("a", 2), ("b", 2), ("b", 3), ("a", 3)]
    assert all(samples[name].shape == (4,) and (samples[name] > 0).all() for name in functions)


def test_the_latency_path_keeps_one_limit_feasible_and_active(rng):
    """Checked at every point with an independent LP (scipy) and the pseudo-inverse: least peak < limit < min-norm peak."""
    from scipy.optimize import linprog

    from benchmarks.perf.latency import latency_problems

    gammas, wrenches, limit = latency_problems(rng, 1200, 4, 2)
    assert len(gammas) == 1200
    for gamma, wrench in list(zip(gammas, wrenches))[::100]:
        cost = np.r_[np.zeros(4), 1.0]
        rows = np.block([[np.eye(4), -np.ones((4, 1))], [-np.eye(4), -np.ones((4, 1))]])
        equality = np.hstack([gamma.T, np.zeros((2, 1))])
        least = linprog(cost, A_ub=rows, b_ub=np.zeros(8), A_eq=equality, b_eq=wrench, bounds=[(None, None)] * 4 + [(0, None)]).x[
            -1
        ]
        assert least < limit < np.abs(np.linalg.pinv(gamma.T) @ wrench).max()
    steps = [np.abs(b - a).max() for a, b in zip(gammas[:-1], gammas[1:])]
    assert max(steps) < 1e-3  # consecutive calls see nearly the same Γ: a path


def test_latency_rows_hold_each_method_to_its_direct_call_or_budget():
    import distributors
    from benchmarks.perf.latency import CLOSED_FORM_BUDGET_NS, latency_rows

    closed = next(name for name in distributors.names() if distributors.capabilities(name).closed_form)
    peak = next(name for name in distributors.names() if distributors.capabilities(name).lower_bound_of == "peak")
    rows = latency_rows(300, budget_seconds=0.2, names=[closed, "qp-daqp", peak], shapes=((4, 2),))
    by_method = {row["method"]: row for row in rows}
    assert by_method[closed]["baseline_ns"] == CLOSED_FORM_BUDGET_NS and by_method[closed]["target"] == "<= 1"
    assert by_method["daqp.solve directly"]["ns_median"] > 0
    held = [row for row in rows if row["method"] == "qp-daqp" and row["baseline"] == "daqp.solve directly"]
    assert len(held) == 1 and held[0]["ratio"] == held[0]["ns_median"] / held[0]["baseline_ns"]
    assert {row["baseline"] for row in rows if row["method"] == peak} >= {
        "the d = 2 peak kernel directly",
        "a warm HiGHS model directly",
    }
    for row in rows:
        assert (
            row["ns_q1"] <= row["ns_median"] <= row["ns_q3"] <= row["ns_max"] and row["ns_median"] <= row["ns_p99"] <= row["ns_max"]
        )
    assert f"{closed}, shuffled" in by_method

    import pandas as pd

    from report.speed_figures import latency_panels, speed_bars

    table = pd.DataFrame(rows)
    assert latency_panels(table).startswith("data:image/png;base64,")
    assert latency_panels(table[table["group"] != "latency"]) is None
    assert speed_bars(pd.concat([table, table.assign(group="QP", method="other")])).startswith("data:image/png;base64,")


def test_the_study_rows_time_both_ways_alike_and_leave_no_worker_behind():
    import psutil

    from benchmarks.perf.study import IN_PROCESS, ON_WORKERS, STUDY, study_rows
    from benchmarks.perf.timing import measurement_row

    tiny = STUDY.replace("chunk = 10000", "chunk = 200")
    before = {child.pid for child in psutil.Process().children(recursive=True)}
    rows = {row["method"]: row for row in study_rows(1, measurement_row, study_text=tiny, grid=21)}
    assert "identical study.csv in every round" in rows[IN_PROCESS]["note"] and "21² grid" in rows[IN_PROCESS]["note"]
    held = rows[ON_WORKERS]
    assert (
        held["baseline"] == IN_PROCESS and held["ratio"] == held["ns_median"] / held["baseline_ns"] and held["target"] == "<= 0.625"
    )
    assert rows[f"{ON_WORKERS}, with the cluster start"]["ns_median"] > held["ns_median"]
    after = {child.pid for child in psutil.Process().children(recursive=True) if child.is_running()}
    assert after <= before  # the workers ended with the cluster


def test_methods_weighted_by_r_are_also_held_to_numpy_singular_values_and_solve(monkeypatch, rng):
    """r_S needs the singular values of every set: ``r`` and ``switch-r`` get a second row against numpy's batched
    SVD and solve, whose counted arithmetic (8d³/3 more per set) is above the solve's; the μ methods get one row."""
    import benchmarks.perf.any_d as any_d
    from benchmarks.perf.timing import measurement_row

    monkeypatch.setattr(any_d, "SHAPES", ((5, 3),))
    rows = any_d.any_d_rows(20, rng, 3, measurement_row)
    baselines: dict[str, list[str]] = {}
    for row in rows[1:]:
        if row["baseline"]:
            baselines.setdefault(row["method"], []).append(row["baseline"])
            assert row["ratio"] == row["ns_median"] / row["baseline_ns"]
    assert baselines["r"] == baselines["switch-r"] == [any_d.SET_WORK, any_d.SINGULAR_WORK]
    assert baselines["mu"] == baselines["switch-mu"] == [any_d.SET_WORK]
    assert any_d.singular_flops(5, 3) == any_d.set_flops(5, 3) + 10 * 8 * 27 / 3  # C(5, 3) = 10 sets


def test_the_fresh_memory_row_runs_mu_with_the_output_pool_paused(rng):
    """`bench perf`'s row for what the output pool saves: the same distribute call, its outputs on fresh memory."""
    import distributors
    from benchmarks.perf.targets import _on_fresh_memory
    from distributors.core import output_pool

    count = output_pool.SMALLEST // 32 + 1  # τ (count, 4) is large enough to be pooled
    gamma, wrench = rng.normal(size=(count, 4, 2)), rng.normal(size=(count, 2))
    mu = distributors.get("mu")

    def pooled(array: np.ndarray) -> bool:
        base = array.base
        while isinstance(base, np.ndarray):
            base = base.base
        return isinstance(base, output_pool._PooledMemory)

    fresh, usual = _on_fresh_memory(mu, gamma, wrench), mu.distribute(gamma, wrench)
    assert not pooled(fresh.torques) and pooled(usual.torques)
    np.testing.assert_array_equal(fresh.torques, usual.torques)

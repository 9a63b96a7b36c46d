"""How `bench perf` measures (issue 16): compared functions run interleaved in rounds, and the memory bound of the
closed forms moves exactly the task's bytes (read Γ and w, write τ)."""

from __future__ import annotations

import numpy as np

from benchmarks.timing import stream_task_bytes, time_interleaved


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
    from benchmarks.perf import startup_methods, startup_rows

    methods = startup_methods()
    assert any(distributors.capabilities(name).closed_form for name in methods)
    assert any(distributors.capabilities(name).lower_bound_of == "peak" for name in methods)
    rows = {row["method"]: row for row in startup_rows()}
    assert rows["import distributors"]["ns_median"] > 1e6  # importing numpy, scipy and the package takes milliseconds
    for name in methods:
        first = rows[f"{name}, first call"]
        assert first["ns_median"] > 0 and first["baseline_ns"] > 0 and first["ratio"] == first["ns_median"] / first["baseline_ns"]

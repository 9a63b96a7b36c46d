"""The batched closed forms at d ≥ 3, against numpy doing the same linear algebra, with GFLOP/s against a compute bound.

For each of :data:`SHAPES`, every registered closed form of unbounded
problems is timed on one batch, in rounds interleaved (:func:`~benchmarks.perf.timing.time_interleaved`)
with its baseline:

- the methods built on the C(r, d) primary sets (eqs. 9, 14): numpy's batched
  ``np.linalg.solve`` of every Γ_Sᵀu = w on the same batch;
- the minimum norm (no sets): numpy's batched normal equations,
  (ΓᵀΓ)y = w, τ = Γy;
- the methods whose weights or choice are the sets' r_S = σ_min/σ_max (eq. 10)
  get a second row, against numpy's batched singular values of every Γ_S and
  the same solve: r_S needs the singular values, which cost several times an
  LU, so against the solve alone they cannot come within 2×.

GFLOP/s counts the baseline's arithmetic (the least a method built on it must
do: an LU and two triangular solves per set, 2d³/3 + 2d² flops; or the normal
matrix, its solve and Γy) over each one's time, so that a method and its
baseline are compared on the same work. The compute bound is a large float64
matrix product measured in the same run (2n³ flops).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

import distributors
from benchmarks.perf.timing import Timing, time_interleaved
from distributors.geometry.primary_sets import primary_sets

SHAPES = ((6, 3), (8, 4), (8, 6), (12, 6))
"""The (r, d) of the rows: grasps and parallel robots of three to six task freedoms."""

SET_WORK = "numpy batched solve of the C(r, d) sets"
NORMAL_WORK = "numpy batched normal equations"
SINGULAR_WORK = "numpy batched singular values and solve of the C(r, d) sets"


def set_flops(n_actuators: int, task_dim: int) -> float:
    """Flops of an LU and two triangular solves of every d × d primary set (per instance)."""
    return math.comb(n_actuators, task_dim) * (2.0 * task_dim**3 / 3.0 + 2.0 * task_dim**2)


def singular_flops(n_actuators: int, task_dim: int) -> float:
    """Flops of the singular values of every d × d primary set (a bidiagonalisation, 8d³/3; the iterations on the
    bidiagonal, O(d²), not counted) and of :func:`set_flops`' solve, per instance."""
    return math.comb(n_actuators, task_dim) * 8.0 * task_dim**3 / 3.0 + set_flops(n_actuators, task_dim)


def needs_singular_values(method: distributors.Distributor) -> bool:
    """Whether the method's weights or choice of set are the sets' r_S = σ_min/σ_max (eq. 10): ``r``, ``switch-r``."""
    return getattr(method, "weighting", None) == "r" or getattr(method, "criterion", None) == "r"


def normal_flops(n_actuators: int, task_dim: int) -> float:
    """Flops of ΓᵀΓ (r·d², symmetric), its Cholesky solve (d³/3 + 2d²) and τ = Γy (2rd), per instance."""
    return n_actuators * task_dim * (task_dim + 1) + task_dim**3 / 3.0 + 2.0 * task_dim**2 + 2.0 * n_actuators * task_dim


def compute_bound(size: int = 1024, repeats: int = 5) -> float:
    """GFLOP/s of a (size × size) float64 matrix product here: the machine's practical compute bound."""
    rng = np.random.default_rng(0)
    first, second = rng.normal(size=(2, size, size))
    first @ second
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        first @ second
        samples.append(time.perf_counter() - started)
    return 2.0 * size**3 / float(np.median(samples)) / 1e9


def _set_baseline(gamma: np.ndarray, wrench: np.ndarray):
    sets = primary_sets(*gamma.shape[1:])
    transposed = np.swapaxes(gamma[:, sets, :], -1, -2)  # Γ_Sᵀ (N, C, d, d), built once: not part of the solve
    right = np.ascontiguousarray(np.broadcast_to(wrench[:, None, :, None], transposed.shape[:2] + (gamma.shape[2], 1)))
    return lambda: np.linalg.solve(transposed, right)


def _singular_baseline(gamma: np.ndarray, wrench: np.ndarray):
    sets = primary_sets(*gamma.shape[1:])
    matrices = np.ascontiguousarray(gamma[:, sets, :])  # Γ_S (N, C, d, d)
    transposed = np.swapaxes(matrices, -1, -2)
    right = np.ascontiguousarray(np.broadcast_to(wrench[:, None, :, None], transposed.shape[:2] + (gamma.shape[2], 1)))

    def solve() -> np.ndarray:
        np.linalg.svd(matrices, compute_uv=False)
        return np.linalg.solve(transposed, right)

    return solve


def _normal_baseline(gamma: np.ndarray, wrench: np.ndarray):
    def solve() -> np.ndarray:
        gram = np.einsum("nri,nrj->nij", gamma, gamma)
        return np.einsum("nri,ni->nr", gamma, np.linalg.solve(gram, wrench[..., None])[..., 0])

    return solve


def any_d_rows(instances_per_set: int, rng: np.random.Generator, repeats: int, make_row) -> list[dict[str, Any]]:
    """The rows of every closed form at each of :data:`SHAPES`, and the compute bound's row."""
    bound = compute_bound()
    rows = [make_row("compute bound", "numpy float64 matrix product (1024²)", "", 1, Timing(np.nan, np.nan, np.nan))]
    rows[0].update(gflop_per_s=bound, note="2n³ flops over its median time; the practical peak the GFLOP/s compare with")
    names = [
        name
        for name in distributors.names()
        if distributors.capabilities(name).closed_form and not distributors.capabilities(name).needs_bounds
    ]
    for shape in SHAPES:
        # at least 200 instances (fewer only when asked for fewer): a call's fixed cost must not be what is timed
        count = max(min(200, instances_per_set), instances_per_set // math.comb(*shape))
        gamma, wrench = rng.normal(size=(count, *shape)), rng.normal(size=(count, shape[1]))
        runs = {
            SET_WORK: _set_baseline(gamma, wrench),
            NORMAL_WORK: _normal_baseline(gamma, wrench),
            SINGULAR_WORK: _singular_baseline(gamma, wrench),
        }
        methods = {}
        for name in names:
            method = distributors.get(name)
            method.distribute(gamma[:3], wrench[:3])  # compiled and loaded before timing
            methods[name] = method
            runs[name] = lambda method=method, gamma=gamma, wrench=wrench: method.distribute(gamma, wrench)
        timings = time_interleaved(runs, count, rounds=max(3, repeats))
        label = "({}, {})".format(*shape)
        for baseline, flops in (
            (SET_WORK, set_flops(*shape)),
            (NORMAL_WORK, normal_flops(*shape)),
            (SINGULAR_WORK, singular_flops(*shape)),
        ):
            row = make_row("closed form, d ≥ 3", baseline, label, count, timings[baseline], note=f"{flops:,.0f} flops per instance")
            row["gflop_per_s"] = flops / timings[baseline].median / 1e9
            rows.append(row)
        for name, method in methods.items():
            uses_sets = method.capabilities.lower_bound_of != "norm2"
            compared = [(SET_WORK, set_flops(*shape)) if uses_sets else (NORMAL_WORK, normal_flops(*shape))]
            if needs_singular_values(method):
                compared.append((SINGULAR_WORK, singular_flops(*shape)))
            for baseline, flops in compared:
                rows.append(_method_row(make_row, name, label, count, timings, baseline, flops, bound, math.comb(*shape)))
    return rows


def _method_row(make_row, name: str, label: str, count: int, timings: dict, baseline: str, flops: float, bound: float, sets: int):
    """A method's row against one baseline: the ratio of their medians, and GFLOP/s on the baseline's arithmetic."""
    timing = timings[name]
    note = f"distribute() end to end, C{label} = {sets} sets; interleaved in rounds with the baselines"
    row = make_row("closed form, d ≥ 3", name, label, count, timing, baseline, timings[baseline].median * 1e9, "<= 2", note)
    row["gflop_per_s"] = flops / timing.median / 1e9
    row["note"] += f"; {row['gflop_per_s'] / bound:.1%} of the compute bound on the baseline's arithmetic"
    return row

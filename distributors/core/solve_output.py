"""What ``Distributor._solve`` returns (:class:`SolveOutput`), what a compiled path returns (:class:`CompiledOutput`),
and the slicing of a batch within a memory budget."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.core.distribution import MessageTexts, SolverReport, Status, blank_texts
from distributors.core.problem import Array, ForceProblem


@dataclass
class SolveOutput:
    """What :meth:`Distributor._solve` returns for a sub-batch of n instances.

    Attributes
    ----------
    torques : Array
        Shape (n, r); NaN where there is no solution.
    status : ndarray of int8, optional
        Shape (n,); defaults to ``OK`` everywhere.
    messages : ndarray of object, optional
        Shape (n,); defaults to ''.
    per_instance : dict of arrays
        Arrays with leading dimension n, scattered back to the batch shape.
    meta : dict
        Anything that is not per instance (labels, solver names).
    solver : SolverReport, optional
        Solver-backed methods: what the backend said per instance.
    """

    torques: Array
    status: npt.NDArray[np.int8] | None = None
    messages: npt.NDArray[np.object_] | None = None
    per_instance: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    solver: SolverReport | None = None


@dataclass
class CompiledOutput:
    """What :meth:`Distributor._compiled` returns for the whole flat batch of N instances, invalid and rank-deficient
    ones included, as :meth:`Distributor.distribute` would give them.

    Attributes
    ----------
    torques : Array
        τ (N, r), NaN where there is no solution.
    status : ndarray of int8
        (N,) :class:`~distributors.core.distribution.Status` codes.
    residual, relative : Array
        (N,) the equilibrium residual ‖Γᵀτ − w‖∞ and its relative form.
    messages : MessageTexts
        (N,) why an instance is not OK ('' where it is).
    per_instance : dict of arrays
        Info arrays with leading dimension N.
    meta : dict
        Anything that is not per instance.
    """

    torques: Array
    status: npt.NDArray[np.int8]
    residual: Array
    relative: Array
    messages: MessageTexts
    per_instance: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)


def fill_value(array: np.ndarray) -> Any:
    if array.dtype == object:
        return ""
    if np.issubdtype(array.dtype, np.floating):
        return np.nan
    if np.issubdtype(array.dtype, np.bool_):
        return False
    return -1


def slice_length(bytes_per_instance: int, budget: int) -> int:
    """Instances per slice so that ``bytes_per_instance`` × slice ≤ ``budget`` (at least 1)."""
    if bytes_per_instance <= 0:
        return np.iinfo(np.int64).max
    return max(1, int(budget // bytes_per_instance))


def solve_within_budget(solve: Any, problem: ForceProblem, bytes_per_instance: int, budget: int) -> SolveOutput:
    """``solve(problem)`` on consecutive slices of the batch, merged; one call when the budget allows it.

    Each slice's temporaries are ``bytes_per_instance`` × its length ≤
    ``budget``, so the peak memory does not grow with the batch beyond the
    O(r·d) inputs and outputs.
    """
    step = slice_length(bytes_per_instance, budget)
    if problem.size <= step:
        return solve(problem)
    parts = [solve(problem.subset(np.arange(start, min(start + step, problem.size)))) for start in range(0, problem.size, step)]
    return merge_outputs(parts)


def merge_outputs(parts: list[SolveOutput]) -> SolveOutput:
    """The :class:`SolveOutput` of consecutive slices, as one (meta from the first slice)."""
    sizes = [part.torques.shape[0] for part in parts]
    status = None
    if any(part.status is not None for part in parts):
        status = np.concatenate([np.full(n, Status.OK, np.int8) if p.status is None else p.status for p, n in zip(parts, sizes)])
    messages = None
    if any(part.messages is not None for part in parts):
        messages = np.concatenate([blank_texts(n) if p.messages is None else p.messages for p, n in zip(parts, sizes)])
    per_instance = {}
    for key in dict.fromkeys(key for part in parts for key in part.per_instance):
        example = np.asarray(next(part.per_instance[key] for part in parts if key in part.per_instance))
        pieces = [
            np.asarray(p.per_instance[key])
            if key in p.per_instance
            else np.full((n,) + example.shape[1:], fill_value(example), example.dtype)
            for p, n in zip(parts, sizes)
        ]
        per_instance[key] = np.concatenate(pieces)
    solver = None
    if any(part.solver is not None for part in parts):
        solver = SolverReport.blank(sum(sizes))
        for start, part, n in zip(np.cumsum([0, *sizes[:-1]]), parts, sizes):
            if part.solver is not None:
                solver.put(np.arange(start, start + n), part.solver)
    torques = np.concatenate([part.torques for part in parts])
    return SolveOutput(torques, status, messages, per_instance, dict(parts[0].meta), solver)

"""One primary set at a time: the paper's switching scheme and master–slave.

Kumar & Gardner (1990), section IV: "The simplest coordination scheme involves
switching from one set of primary actuators to another in order to constantly
command the optimal primary actuator set while the secondary actuator set is
idle." Its torques jump where the best set changes. A master–slave scheme keeps
one fixed set (Figs. 3(b), 3(c) use sets 1,2 and 3,4).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distribution import Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.primary_sets import (
    manipulability,
    primary_set_labels,
    primary_sets,
    reciprocal_condition,
    set_rconds,
    set_temporaries_bytes,
)
from distributors.kernels import validated_kernel
from distributors.kernels.paper import single_set_d2 as single_set
from distributors.kernels.paper.instance_sets import single_set_passes
from distributors.kernels.paper.single_set_d2 import SWITCH_R
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult


def _solve_set(gamma: Array, wrench: Array, chosen: Array) -> Array:
    """u_S (eq. 9) on all r actuators for one chosen set per instance.

    Parameters
    ----------
    gamma : Array, shape (N, r, d)
    wrench : Array, shape (N, d)
    chosen : ndarray of int, shape (N, d)
        The actuators of each instance's set; every Γ_S must be nonsingular.
    """
    rows = np.take_along_axis(gamma, chosen[:, :, None], axis=1)
    set_torques = np.linalg.solve(np.swapaxes(rows, 1, 2), wrench[:, :, None])[:, :, 0]
    torques = np.zeros(gamma.shape[:2])
    np.put_along_axis(torques, chosen, set_torques, axis=1)
    return torques


R_TIE = 1e-12
"""For d ≥ 3, sets whose r_S agree to this relative amount tie, and the first in order wins: symmetry makes sets'
r_S equal (a symmetric cable robot, a grasp), and the last bits of an SVD (LAPACK's or the compiled one) must not
decide between them. The single-instance path leaves near ties (within 1e-9) to ``distribute``."""


class Switching(Distributor):
    """Use the single best primary set at each instance; the others stay idle.

    The best set maximises μ_S (``switch-mu``) or r_S (``switch-r``) of
    eq. (10); ties go to the first set in lexicographic order. Its basic
    solution u_S (eq. 9) is returned. ``info['chosen_set']`` holds the
    0-based index of the set, ``info['primary_sets']`` the labels.

    Parameters
    ----------
    criterion : {'mu', 'r'}
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=Performance(closed_form=True, cost="batch"),
        family="single set",
        paper_equation="9, 10 (switching scheme of section IV)",
    )

    def __init__(self, criterion: Literal["mu", "r"] = "mu", *, kernel: str = "auto", rcond: float | None = None) -> None:
        if criterion not in ("mu", "r"):
            raise ValueError(f"criterion must be 'mu' or 'r'; got {criterion!r}")
        super().__init__(rcond=rcond)
        self.criterion = criterion
        self.kernel = validated_kernel(kernel)

    def _compiled(self, problem: ForceProblem):
        if self.kernel == "generic" or problem.task_dim != 2:
            return None
        return single_set.compiled_single_set(problem, self._choice(), rcond=self.rcond)

    def _choice(self) -> int:
        return single_set.SWITCH_MU if self.criterion == "mu" else single_set.SWITCH_R

    def _instance_kernel(self, n_actuators: int, task_dim: int):
        if self.kernel == "generic" or task_dim != 2:
            return None
        return single_set.instance_kernel(n_actuators, self._choice(), rcond=self.rcond)

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): the d = 2 kernel, else the compiled LU kernel of any d, which
        scores the sets by their determinants (μ) or by their compiled singular values (r), as :meth:`_solve` does."""
        if task_dim == 2 or self.kernel == "generic":
            return super()._instance_fast(n_actuators, task_dim, limits)
        sets = np.ascontiguousarray(primary_sets(n_actuators, task_dim), dtype=np.int64)
        labels = primary_set_labels(n_actuators, task_dim)
        rcond = rank_threshold(n_actuators, task_dim, self.rcond)
        return single_set_any_d(sets, labels, self._choice(), rcond, 0.0, limits, self.capabilities.equilibrium_rtol)

    def working_bytes(self, n_actuators: int, task_dim: int) -> int:
        """The scores of every set need about two copies of its Γ_S per instance (measured: 0.9–1.0)."""
        return set_temporaries_bytes(n_actuators, task_dim, copies=2)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        compiled = self.kernel != "generic"
        score = manipulability(problem.gamma) if self.criterion == "mu" else reciprocal_condition(problem.gamma, compiled=compiled)
        if self.criterion == "r" and problem.task_dim >= 3:  # the first of the sets that tie (see R_TIE)
            best = np.argmax(score >= score.max(axis=1, keepdims=True) * (1.0 - R_TIE), axis=1)
        else:
            best = np.argmax(score, axis=1)
        combos = primary_sets(problem.n_actuators, problem.task_dim)
        torques = _solve_set(problem.gamma, problem.wrench, combos[best])
        return SolveOutput(
            torques=torques,
            per_instance={"chosen_set": best, "chosen_score": score[np.arange(best.size), best]},
            meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
        )


MASTER_SET_RCOND = 1e-12
"""The master set is singular below this r_S: its basic solution is then accurate to fewer than about four digits
(cond · eps ≥ 2e-4). A structurally singular set of a TriFinger grasp has r_S of 4e-15 after unit scaling, above the
former default d · eps, and answered OK with 3e13 N·m; on the built-in paper, 3-RRR, cable, UR5 and Solo12 paths
no answer changes."""


class MasterSlave(Distributor):
    """A fixed primary set S: τ = u_S of eq. (9), the other actuators idle.

    Parameters
    ----------
    primary : sequence of int, optional
        The d actuators of S, 0-based (the paper's "set 3,4" is ``(2, 3)``).
        Default: the first d actuators.
    set_rcond : float
        The instance is ``SINGULAR`` when r_S = 1/cond(Γ_S) ≤ set_rcond,
        even if Γ itself has full rank. Default :data:`MASTER_SET_RCOND` (1e-12).
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=Performance(closed_form=True, cost="batch"),
        family="single set",
        paper_equation="9 (master-slave, Figs. 3(b), 3(c))",
    )

    def __init__(
        self,
        primary: Sequence[int] | None = None,
        *,
        set_rcond: float | None = None,
        kernel: str = "auto",
        rcond: float | None = None,
    ) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)
        if primary is not None:
            if not all(isinstance(i, int | np.integer) and not isinstance(i, bool) for i in primary):
                raise ValueError(f"primary must list actuator indices (integers); got {tuple(primary)!r}")
            primary = tuple(int(i) for i in primary)
            if len(set(primary)) != len(primary) or any(i < 0 for i in primary):
                raise ValueError(f"primary must list distinct non-negative actuator indices; got {primary!r}")
        self.primary = primary
        self.set_rcond = MASTER_SET_RCOND if set_rcond is None else float(set_rcond)

    def _kernel_set(self, n_actuators: int, task_dim: int) -> tuple[int, ...] | None:
        """The fixed set the compiled d = 2 kernel solves, or None where the numpy path runs (and decides the errors)."""
        chosen = (0, 1) if self.primary is None else self.primary
        if len(chosen) != 2 or max(chosen) >= n_actuators or self.kernel == "generic" or task_dim != 2:
            return None
        return chosen

    def _compiled(self, problem: ForceProblem):
        chosen = self._kernel_set(problem.n_actuators, problem.task_dim)
        if chosen is None:
            return None
        fixed = single_set.MASTER_SLAVE
        return single_set.compiled_single_set(problem, fixed, rcond=self.rcond, primary=chosen, set_rcond=self.set_rcond)

    def _instance_kernel(self, n_actuators: int, task_dim: int):
        chosen = self._kernel_set(n_actuators, task_dim)
        if chosen is None:
            return None
        return single_set.instance_kernel(
            n_actuators, single_set.MASTER_SLAVE, rcond=self.rcond, primary=chosen, set_rcond=self.set_rcond
        )

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): the d = 2 kernel, else the compiled LU kernel of any d, which
        answers only where it certifies r_S well above the singular threshold (a SINGULAR set is distribute's)."""
        chosen = tuple(range(task_dim)) if self.primary is None else self.primary
        if task_dim == 2 or self.kernel == "generic" or len(chosen) != task_dim or max(chosen) >= n_actuators:
            return super()._instance_fast(n_actuators, task_dim, limits)
        sets = np.array([chosen], dtype=np.int64)
        rcond = rank_threshold(n_actuators, task_dim, self.rcond)
        threshold = task_dim * np.finfo(np.float64).eps if self.set_rcond is None else float(self.set_rcond)
        return single_set_any_d(sets, None, single_set.MASTER_SLAVE, rcond, threshold, limits, self.capabilities.equilibrium_rtol)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        task_dim, n_actuators = problem.task_dim, problem.n_actuators
        chosen = tuple(range(task_dim)) if self.primary is None else self.primary
        if len(chosen) != task_dim or max(chosen) >= n_actuators:
            raise ValueError(f"primary = {chosen!r} must name d = {task_dim} of the r = {n_actuators} actuators (0-based)")
        rows = problem.gamma[:, list(chosen), :]
        sigma = np.linalg.svd(rows, compute_uv=False)
        threshold = task_dim * np.finfo(np.float64).eps if self.set_rcond is None else self.set_rcond
        nonsingular = sigma[:, -1] > threshold * sigma[:, 0]
        torques = np.full((problem.size, n_actuators), np.nan)
        index = np.flatnonzero(nonsingular)
        chosen_array = np.broadcast_to(np.array(chosen, dtype=np.intp), (index.size, task_dim))
        torques[index] = _solve_set(problem.gamma[index], problem.wrench[index], chosen_array)
        status = np.where(nonsingular, Status.OK, Status.SINGULAR).astype(np.int8)
        messages = np.where(nonsingular, "", f"primary set {','.join(str(i + 1) for i in chosen)} is singular")
        return SolveOutput(torques=torques, status=status, messages=messages.astype(object))


def single_set_any_d(
    sets: np.ndarray, labels: list[str] | None, criterion: int, rcond: float, set_rcond: float, limits: InstanceLimits, rtol: float
) -> FastPath:
    """The fast path of the switching schemes (``criterion`` ``SWITCH_MU`` or ``SWITCH_R``, the best of ``sets``) and
    of master–slave (``MASTER_SLAVE``, ``sets`` holding its one set) for any d
    (:func:`~distributors.kernels.paper.instance_sets.single_set_passes`).

    ``info`` holds what ``distribute`` gives: for the switching schemes the set labels, the chosen set's index and
    its score; nothing for master–slave (``labels`` None).
    """
    n_actuators = limits.lower.size
    numbers, torques, scores = np.empty(6), np.empty(n_actuators), np.zeros(sets.shape[0])
    lower, upper = limits.lower, limits.upper

    def fast(gamma: Array, wrench: Array) -> InstanceResult | None:
        if criterion == SWITCH_R:
            rconds = set_rconds(gamma, sets)
            if rconds is None:
                return None
            scores[:] = rconds
        best = single_set_passes(gamma, wrench, sets, scores, criterion, rcond, set_rcond, lower, upper, rtol, torques, numbers)
        if best < 0:
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        info = {} if labels is None else {"primary_sets": labels, "chosen_set": np.int64(best), "chosen_score": scores[best]}
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation, info=info)

    return fast

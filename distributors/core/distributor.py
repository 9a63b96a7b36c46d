"""The common interface of every force distributor.

A distributor turns a batch of problems (Γ (..., r, d), w (..., d), optional
limits) into torques τ (..., r) with Γᵀτ = w (eq. 7 of Kumar & Gardner 1990).
Subclasses implement :meth:`Distributor._solve` on the flattened batch of valid,
full-rank instances; validation, broadcasting, statuses for invalid and
rank-deficient instances, the residual check and reshaping live here once.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from distributors.checks.rank import full_rank_mask
from distributors.checks.rank_deficient import solve_reduced
from distributors.checks.residuals import equilibrium_residuals, limit_violations
from distributors.core.capabilities import Capabilities
from distributors.core.distribution import Distribution, MessageTexts, PendingTexts, SolverReport, Status, blank_texts
from distributors.core.errors import InvalidProblemError
from distributors.core.output_pool import empty
from distributors.core.problem import Array, ArrayLike, ForceProblem, prepare_problem, usable_numbers
from distributors.core.rows import row_all
from distributors.core.solve_output import CompiledOutput, SolveOutput, fill_value, solve_within_budget
from distributors.geometry.cones import FrictionCones, cone_violations, judge_cones
from distributors.kernels.answer_screen import screen_answers
from distributors.prepared.call import ConeFastPath, FastPath, InstanceLimits, PreparedCall, closed_form_d2

MEMORY_BUDGET = 2 * 1024**3
"""Default :attr:`Distributor.memory_budget`: 2 GiB of temporaries per call, at any batch size."""

NUMERICAL_ERRORS = (np.linalg.LinAlgError, ArithmeticError)
"""Exceptions that numbers, not usage, cause: :meth:`Distributor.distribute` turns them into ``FAILED`` instances."""


def _scattered(values: np.ndarray, index: npt.NDArray[np.intp], size: int) -> np.ndarray:
    """Per-instance ``values`` of the instances at ``index``, in a batch of ``size`` (the fill value elsewhere)."""
    full = np.full((size,) + values.shape[1:], fill_value(values), dtype=values.dtype)
    full[index] = values
    return full


class Distributor(abc.ABC):
    """A force-distribution method: Γ (..., r, d) and w (..., d) to τ (..., r).

    Subclasses store their options in the constructor and nothing else
    (caches must not change results), declare :attr:`capabilities`, and
    implement :meth:`_solve`.

    Parameters
    ----------
    rcond : float, optional
        Scale-free rank threshold: an instance is ``SINGULAR`` when
        σ_min(Γ) ≤ rcond · σ_max(Γ). Default ``max(r, d) · eps``.
    """

    capabilities: ClassVar[Capabilities] = Capabilities()

    memory_budget: int = MEMORY_BUDGET
    """Bytes of temporaries one call may hold beyond its inputs and outputs (see :meth:`working_bytes`); set it on an
    instance to lower or raise it."""

    def __init__(self, *, rcond: float | None = None) -> None:
        if rcond is not None and not (isinstance(rcond, int | float) and not isinstance(rcond, bool) and 0 <= rcond < 1):
            raise ValueError(f"rcond must be None or a number in [0, 1); got {rcond!r}")
        self.rcond = rcond

    def __repr__(self) -> str:
        options = ", ".join(f"{key}={value!r}" for key, value in self.get_options().items())
        return f"{type(self).__name__}({options})"

    def force_form_power(self) -> float | None:
        """p if this method is eq. (14) with ρ_S = μ_S^p, else None.

        Such a method has a finite value at kinematic singularities, where Γ is
        unbounded: :func:`distributors.methods.paper.force_form.force_form_average` computes
        it from the chains' force maps, and it is the limit from either side.
        """
        return None

    def get_options(self) -> dict[str, Any]:
        """The options this distributor was constructed with."""
        return {key: value for key, value in vars(self).items() if not key.startswith("_")}

    def distribute(
        self,
        gamma: ArrayLike,
        wrench: ArrayLike,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        *,
        cones: FrictionCones | None = None,
    ) -> Distribution:
        """Torques that balance ``wrench`` (eq. 7), for a batch of problems.

        Parameters
        ----------
        gamma : array_like, shape (..., r, d)
            Γ of eq. (4); row i belongs to actuator i.
        wrench : array_like, shape (..., d)
            w: the wrench the actuators must supply.
        lower, upper : array_like, shape (..., r) or scalar, optional
            Torque limits (±inf: none on that side). Leading dimensions of all
            inputs broadcast together.
        cones : FrictionCones, optional
            Point contacts' friction cones (:mod:`distributors.geometry.cones`): kept by methods with ``honours_cones``,
            ignored by the others; every answer's violation is in :attr:`Distribution.cone_violation`.

        Returns
        -------
        Distribution
            τ (..., r) with per-instance status, residual and limit violation.

        Raises
        ------
        InvalidProblemError
            Wrong shapes, r < d, non-numeric dtype, lower > upper, or r − d above the method's
            ``max_redundancy``. Bad *numbers* never raise: those instances are ``INVALID``.
        """
        fused = type(self)._compiled is not Distributor._compiled
        if cones is not None and not isinstance(cones, FrictionCones):
            kind = type(cones).__name__
            raise InvalidProblemError(f"cones must be a FrictionCones (distributors.geometry.cones) or None; got {kind}")
        problem = prepare_problem(gamma, wrench, lower, upper, defer_number_check=fused, cones=cones)
        self._check_redundancy(problem)
        try:
            compiled = self._compiled(problem) if problem.size else None
        except NUMERICAL_ERRORS:  # the generic path below decides, and keeps any error per instance
            compiled = None
        if compiled is not None:
            arrays = compiled.torques, compiled.status, compiled.residual, compiled.relative, compiled.messages
            self._fill_rank_deficient(problem, *arrays)
            return self._finish(problem, *arrays, per_instance=compiled.per_instance, meta=compiled.meta)
        return self._standard_path(problem)

    def _with_deferred(
        self,
        problem: ForceProblem,
        torques: Array,
        decided: npt.NDArray[np.bool_],
        residual: Array,
        relative: Array,
        per_instance: dict[str, np.ndarray] | None = None,
        meta: dict[str, Any] | None = None,
    ) -> CompiledOutput:
        """A :meth:`_compiled` result: OK where a compiled pass ``decided`` (and the instance is valid), and for every
        other instance what :meth:`_standard_path` gives (its info arrays merged into ``per_instance``)."""
        decided = decided & problem.valid
        status = np.where(decided, Status.OK, Status.INVALID).astype(np.int8)
        messages = PendingTexts(problem.size)
        per_instance = dict(per_instance or {})
        rest = np.flatnonzero(~decided)
        torques[rest] = np.nan
        if rest.size:
            # distribute fills the rank-deficient instances of the whole batch afterwards: not here as well
            other = self._standard_path(replace(problem.subset(rest), batch_shape=(rest.size,)), fill_rank_deficient=False)
            torques[rest], status[rest], messages[rest] = other.torques, other.status, other.messages
            residual[rest], relative[rest] = other.residual, other.relative_residual
            for key, values in other.info.items():
                if key in per_instance and isinstance(values, np.ndarray) and values.shape[:1] == rest.shape:
                    per_instance[key][rest] = values
        return CompiledOutput(torques, status, residual, relative, messages, per_instance, dict(meta or {}))

    def _standard_path(self, problem: ForceProblem, *, fill_rank_deficient: bool = True) -> Distribution:
        """:meth:`distribute` without the compiled path: the rank screen, :meth:`_solve` on the full-rank instances, the
        checks. A :meth:`_compiled` path hands it the instances it leaves undecided (a flat sub-batch)."""
        fused = type(self)._compiled is not Distributor._compiled
        if fused and problem.lower is None and problem.upper is None:
            problem = replace(problem, valid=usable_numbers(problem.gamma, problem.wrench, None, None))
        size, n_actuators = problem.size, problem.n_actuators
        torques = np.full((size, n_actuators), np.nan)
        status = np.full(size, Status.INVALID, dtype=np.int8)
        messages = PendingTexts(size)  # the object array is built when someone reads it
        if not problem.valid.all():
            messages[~problem.valid] = "non-finite entry in gamma, wrench or limits"

        solvable = self._rank_screen(problem, status, messages)

        index = np.flatnonzero(solvable)
        per_instance: dict[str, np.ndarray] = {}
        meta: dict[str, Any] = {}
        report: SolverReport | None = None
        if index.size:
            output = self._solve_guarded(problem.subset(index))
            torques[index] = output.torques
            status[index] = Status.OK if output.status is None else output.status
            if output.messages is not None:
                messages[index] = output.messages
            per_instance = {key: _scattered(np.asarray(values), index, size) for key, values in output.per_instance.items()}
            meta = output.meta
            if output.solver is not None and index.size == size:
                report = output.solver
            elif output.solver is not None:
                report = SolverReport.blank(size)
                report.put(index, output.solver)
        torques[status != Status.OK] = np.nan
        residual, relative = equilibrium_residuals(problem.gamma, problem.wrench, torques)
        if fill_rank_deficient:
            self._fill_rank_deficient(problem, torques, status, residual, relative, messages)
        return self._finish(
            problem, torques, status, residual, relative, messages, per_instance=per_instance, meta=meta, solver=report
        )

    def _rank_screen(self, problem: ForceProblem, status: npt.NDArray[np.int8], messages: MessageTexts):
        """The valid instances of full rank; the others of rank < d are marked SINGULAR (in place)."""
        solvable = problem.valid.copy()
        valid_index = np.flatnonzero(problem.valid)
        valid = problem.gamma if valid_index.size == problem.size else problem.gamma[valid_index]  # no copy of a whole batch
        singular_index = valid_index[~full_rank_mask(valid, self.rcond)]
        status[singular_index] = Status.SINGULAR
        messages[singular_index] = "rank of gamma is below d"
        solvable[singular_index] = False
        return solvable

    def _check_redundancy(self, problem: ForceProblem) -> None:
        """InvalidProblemError where r − d exceeds the method's ``max_redundancy``."""
        most = self.capabilities.max_redundancy
        if most is not None and problem.n_actuators - problem.task_dim > most:
            raise InvalidProblemError(
                f"{type(self).__name__} handles r − d ≤ {most}; got r = {problem.n_actuators}, d = {problem.task_dim}"
            )

    def _fill_rank_deficient(
        self,
        problem: ForceProblem,
        torques: Array,
        status: npt.NDArray[np.int8],
        residual: Array,
        relative: Array,
        messages: MessageTexts,
    ) -> None:
        """Solve, in place, the SINGULAR instances whose w is in the range of Γᵀ (see ``solves_rank_deficient``)."""
        if not self.capabilities.solves_rank_deficient:
            return
        singular = np.flatnonzero((status == Status.SINGULAR) & problem.valid)
        if singular.size == 0:
            return
        found, found_status, found_messages = solve_reduced(self, problem.subset(singular), self.rcond)
        torques[singular] = np.where((found_status == Status.OK)[:, None], found, np.nan)
        status[singular] = found_status
        messages[singular] = found_messages
        residual[singular], relative[singular] = equilibrium_residuals(
            problem.gamma[singular], problem.wrench[singular], torques[singular]
        )

    def working_bytes(self, n_actuators: int, task_dim: int) -> int:
        """Bytes of temporaries :meth:`_solve` needs per instance, beyond its O(r·d) inputs and outputs (0: no more).

        Methods that enumerate the C(r, d) primary sets say so here, and
        :meth:`distribute` then solves the batch in slices that keep these
        temporaries within :attr:`memory_budget`.
        """
        return 0

    def _solve_guarded(self, problem: ForceProblem) -> SolveOutput:
        """:meth:`_solve` in slices within :attr:`memory_budget`, with numerical exceptions as ``FAILED`` instances.

        Numbers near the ends of the float range must not end a batch: a
        ``LinAlgError`` or an arithmetic error fails those instances (of its
        slice), and the caller's sweep goes on. Any other exception (a usage
        error, a bug in a method) is raised, so that it is seen.
        """
        return solve_within_budget(
            self._solve_one_slice, problem, self.working_bytes(problem.n_actuators, problem.task_dim), self.memory_budget
        )

    def _solve_one_slice(self, problem: ForceProblem) -> SolveOutput:
        try:
            return self._solve(problem)
        except NUMERICAL_ERRORS as error:
            message = f"{type(error).__name__}: {error}"
            status = np.full(problem.size, Status.FAILED, dtype=np.int8)
            messages = blank_texts(problem.size)
            messages.fill(message)
            return SolveOutput(torques=np.full((problem.size, problem.n_actuators), np.nan), status=status, messages=messages)

    def _finish(
        self,
        problem: ForceProblem,
        torques: Array,
        status: npt.NDArray[np.int8],
        residual: Array,
        relative: Array,
        messages: MessageTexts,
        *,
        per_instance: dict[str, np.ndarray],
        meta: dict[str, Any],
        solver: SolverReport | None = None,
    ) -> Distribution:
        """The checks every method shares, then the Distribution in the caller's shape."""
        n_actuators = problem.n_actuators
        unlimited = problem.lower is None and problem.upper is None
        screened = problem.cones is None  # cones are judged by the numpy checks
        violation = empty(problem.size) if unlimited and screened else None  # the screen writes 0 where OK, NaN elsewhere
        cone_violation = None
        if not screened or not self._nothing_to_catch(torques, status, relative, violation):
            cone_violation = self._checked_answers(problem, torques, status, residual, relative, messages)
            if unlimited:
                # τ is NaN exactly where the status is neither OK nor UNBALANCED (which keeps its τ)
                violation = np.where((status == Status.OK) | (status == Status.UNBALANCED), 0.0, np.nan)
        if not unlimited:
            violation = limit_violations(torques, problem.lower, problem.upper)
        shape = problem.batch_shape
        info = dict(meta)
        info.update({key: value.reshape(shape + value.shape[1:]) for key, value in per_instance.items()})
        return Distribution(
            torques=torques.reshape(shape + (n_actuators,)),
            status=status.reshape(shape),
            residual=residual.reshape(shape),
            relative_residual=relative.reshape(shape),
            limit_violation=violation.reshape(shape),
            messages=messages.reshape(shape),
            info=info,
            solver=None if solver is None else solver.reshaped(shape),
            cone_violation=None if cone_violation is None else cone_violation.reshape(shape),
        )

    def _nothing_to_catch(self, torques: Array, status: np.ndarray, relative: Array, violation: Array | None) -> bool:
        """Whether :meth:`_checked_answers`'s two rules (a finite τ, the residual within tolerance) catch nothing, by
        one compiled pass (:mod:`distributors.kernels.answer_screen`), which also fills ``violation`` (if given) with
        0 where OK and NaN elsewhere. False (the numpy checks decide) where the arrays are not the pass's types."""
        arrays = (torques, status, relative)
        if not (torques.dtype == relative.dtype == np.float64 and status.dtype == np.int8) or not all(
            array.flags.c_contiguous and array.flags.writeable for array in arrays
        ):
            return False
        rtol = self.capabilities.equilibrium_rtol  # every method: an unbalanced answer is caught (FAILED or UNBALANCED)
        return screen_answers(torques, status, relative, rtol, True, violation) == 0

    def _checked_answers(self, problem, torques, status, residual, relative, messages) -> Array | None:
        """The checks every method shares, in place: an OK answer with a non-finite τ, one that does not balance w
        (``balances_wrench``) or that leaves a friction cone (``honours_cones``) becomes FAILED, with its message.
        Returns the cone violations (None without cones)."""
        capabilities = self.capabilities
        unanswered = (status == Status.OK) & ~row_all(np.isfinite(torques))
        if unanswered.any():  # an OK with an infinite or NaN τ is no answer, whatever the method
            for k in np.flatnonzero(unanswered):
                messages[k] = "failed: the answer is not finite"
            status[unanswered] = Status.FAILED
            torques[unanswered] = np.nan
            residual[unanswered] = relative[unanswered] = np.nan
        # the last line of defence: an OK answer that does not balance the wrench is not OK
        inaccurate = (status == Status.OK) & ~(relative <= capabilities.equilibrium_rtol)
        if inaccurate.any() and capabilities.balances_wrench:  # a sound method's inaccurate answer: no answer
            for k in np.flatnonzero(inaccurate):
                messages[k] = f"inaccurate: relative equilibrium residual {relative[k]:.3g} > {capabilities.equilibrium_rtol:.3g}"
            status[inaccurate] = Status.FAILED
            torques[inaccurate] = np.nan
            residual[inaccurate] = relative[inaccurate] = np.nan
        elif inaccurate.any():  # a formula that does not balance w: its τ is kept, under its own status
            for k in np.flatnonzero(inaccurate):
                messages[k] = (
                    f"unbalanced: relative equilibrium residual {relative[k]:.3g} > {capabilities.equilibrium_rtol:.3g} "
                    "(the method does not balance the wrench; τ kept for comparison)"
                )
            status[inaccurate] = Status.UNBALANCED
        return judge_cones(problem.cones, torques, status, messages, residual, relative, capabilities.honours_cones)

    def prepare(
        self,
        n_actuators: int,
        task_dim: int,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        *,
        cones: FrictionCones | None = None,
    ) -> PreparedCall:
        """``solve(gamma (r, d), wrench (d,))`` for one instance per call, with these sizes and limits fixed.

        Same answers and statuses as :meth:`distribute`, which it calls for
        whatever its fast path cannot certify (see :mod:`distributors.prepared.call`).
        Raises the errors of :meth:`distribute` for bad sizes or limits, here.
        """
        return PreparedCall(self, n_actuators, task_dim, lower, upper, cones=cones)

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: InstanceLimits) -> FastPath | None:
        """The fast path of :meth:`prepare` for these sizes and limits, or None (every call is :meth:`distribute`).

        By default, the compiled d = 2 kernel of :meth:`_instance_kernel` where the method has one.
        """
        run = self._instance_kernel(n_actuators, task_dim)
        if run is None:
            return None
        capabilities = self.capabilities
        return closed_form_d2(run, n_actuators, limits, capabilities.equilibrium_rtol)

    def _instance_fast_cones(
        self, n_actuators: int, task_dim: int, limits: InstanceLimits, cones: FrictionCones
    ) -> ConeFastPath | None:
        """The fast path of :meth:`prepare` with friction cones of the layout of ``cones`` (contact count, offsets, soft
        fingers), or None (every call is :meth:`distribute`). The path takes each call's own cones.

        By default, for a method that does not honour cones, its own fast path without them, with the answer's cone
        violation measured as :meth:`distribute` measures it (the cones never change its τ or its status); a method
        that honours cones needs a path of its own (None here)."""
        if self.capabilities.honours_cones:
            return None
        fast = self._instance_fast(n_actuators, task_dim, limits)
        if fast is None:
            return None

        def with_cones(gamma: Array, wrench: Array, instance_cones: FrictionCones) -> Any:
            answer = fast(gamma, wrench)
            if answer is not None:
                answer.cone_violation = float(cone_violations(instance_cones, answer.torques[None])[0])
            return answer

        return with_cones

    def _instance_kernel(self, n_actuators: int, task_dim: int) -> Callable[..., None] | None:
        """The batch kernel of :meth:`_compiled` for one instance (:func:`~distributors.prepared.call.closed_form_d2`), or None."""
        return None

    def _compiled(self, problem: ForceProblem) -> CompiledOutput | None:
        """A fused compiled path for the whole flat batch, or None to use :meth:`_solve`.

        When given, it returns a :class:`~distributors.core.solve_output.CompiledOutput`: τ, status, residual,
        relative residual and messages for every instance (invalid and rank-deficient ones included), as
        :meth:`distribute` would, with the per-instance info arrays and the meta dict; see :mod:`distributors.kernels`.
        Instances it cannot decide it hands to :meth:`_standard_path`.
        """
        return None

    @abc.abstractmethod
    def _solve(self, problem: ForceProblem) -> SolveOutput:
        """Solve a flattened sub-batch of valid, full-rank instances."""

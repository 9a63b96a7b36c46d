"""The solve pipeline every optimisation distributor assembles: scale → solve → judge → fall back → decide → merge.

A distributor lists its :class:`Stage` s, fastest first; :func:`solve_in_stages`
runs them on a flat batch of valid, full-rank instances:

1. **scale**: a stage sees its instances at unit scale (Γ/a, w/b, limits·a/b
   with exact powers of two, :func:`~distributors.checks.verification.unit_scales`)
   if it asks to, and its τ is scaled back by b/a;
2. **solve**: the stage's attempt returns τ per instance, what its backend said
   (:class:`Attempt`), and any verdict it reached itself (an exception, a time-out,
   a Farkas certificate);
3. **judge**: every answer is re-checked on the original data, by
   :func:`~distributors.checks.verification.check_answers` (equilibrium, limits), the
   stage's own certificate, and its optimality check (the KKT conditions);
4. **fall back**: the instances a stage does not settle go to the next stage;
5. **decide**: after the last stage, an unsolved instance with limits is
   ``INFEASIBLE`` when a Farkas certificate (d = 2) or a feasibility LP proves it,
   and ``FAILED`` with the reason otherwise;
6. **merge**: torques, statuses, messages and the :class:`~distributors.core.distribution.SolverReport`
   of each instance come from the stage that handled it last.

:func:`per_instance_stage` calls a backend once per instance, with a time limit;
:func:`batch_stage` settles a whole sub-batch at once (a closed form, a kernel).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.checks.instance_clock import InstanceTimeout, alarm, as_count
from distributors.checks.verification import (
    CERTIFICATE,
    certified_infeasible,
    check_answers,
    infeasible_by_lp,
    proven_infeasible,
    unit_scales,
)
from distributors.core.capabilities import Tolerances  # what the judge holds every answer to
from distributors.core.distribution import SolverReport, Status, blank_texts
from distributors.core.problem import Array, ForceProblem
from distributors.core.solve_output import SolveOutput

DEFAULT_TIME_LIMIT = 10.0
"""Seconds one instance may take before it is stopped and recorded as FAILED ("timeout")."""

InstanceAnswer = tuple["Array | None", str, dict[str, Any]]
"""What a per-instance solve returns: τ (None if none), the backend's status text, extra numbers."""

InstanceSolver = Callable[[Array, Array, "Array | None", "Array | None"], InstanceAnswer]
"""``solve(gamma (r, d), wrench (d,), lower (r,) or None, upper (r,) or None)`` for one instance."""

Optimality = Callable[[Array, Array, "Array | None", "Array | None"], npt.NDArray[np.object_]]
"""``check(gamma, torques, lower, upper)`` of a batch: per instance '' where the answer is optimal, else why not."""


@dataclass
class Attempt:
    """What a stage's attempt gives for the n instances it was handed.

    Attributes
    ----------
    torques : Array
        Shape (n, r), at the scale the stage saw (NaN where there is none).
    report : SolverReport
        Per instance: whether it is returned as solved, the backend's text, iterations, seconds.
    verdict : ndarray of int8, optional
        A status the stage reached itself (``FAILED`` for an exception or a
        time-out): those instances are settled with ``messages`` and not judged.
    if_rejected : ndarray of int8, optional
        A status for the instances the judge does not accept (e.g.
        ``INFEASIBLE`` where the stage's own Farkas certificate holds), with ``messages``.
    messages : ndarray of object, optional
        The messages of ``verdict`` and ``if_rejected``.
    certified : ndarray of bool, optional
        The stage's own certificate (e.g. a dual bound the peak meets): an
        answer without it is not accepted.
    """

    torques: Array
    report: SolverReport
    verdict: npt.NDArray[np.int8] | None = None
    if_rejected: npt.NDArray[np.int8] | None = None
    messages: npt.NDArray[np.object_] | None = None
    certified: npt.NDArray[np.bool_] | None = None


@dataclass(frozen=True)
class Stage:
    """One way of solving, tried on the instances the stages before it did not settle.

    Attributes
    ----------
    attempt : callable
        ``attempt(problem) -> Attempt`` on the sub-batch (at unit scale if ``scaling`` says so).
    scaling : {'instance', 'batch', 'none'}
        How the attempt's data are brought to unit scale (see :func:`~distributors.checks.verification.unit_scales`).
    applies : callable, optional
        ``applies(problem)``: which instances this stage tries (default all); the others go on.
    optimality : callable, optional
        Re-checks the optimality of the answers that passed the equilibrium and
        limit checks (see :data:`Optimality`); a refuted answer goes on, or is
        ``FAILED`` at the last stage.
    judge : callable, optional
        ``judge(problem, torques, attempt)``: the accepted mask, replacing the
        default checks (e.g. their compiled twin).
    after_certificates : bool
        Before this stage, the instances that a Farkas certificate
        (:func:`~distributors.checks.verification.certified_infeasible`: an edge of the
        zonotope for d = 2, a facet of it for d ≥ 3) proves infeasible are
        settled as ``INFEASIBLE`` (a fallback backend then meets only the
        instances worth its time).
    certify_first : bool
        Before this stage, for any d, the instances that
        :func:`~distributors.checks.verification.proven_infeasible` proves infeasible
        are settled as ``INFEASIBLE``: an iterative backend (OSQP) would spend
        up to its iteration limit on each before giving up.
    """

    attempt: Callable[[ForceProblem], Attempt]
    scaling: str = "none"
    applies: Callable[[ForceProblem], npt.NDArray[np.bool_]] | None = None
    optimality: Optimality | None = None
    judge: Callable[[ForceProblem, Array, Attempt], npt.NDArray[np.bool_]] | None = None
    after_certificates: bool = False
    certify_first: bool = False


@dataclass
class _Outcome:
    """The pipeline's output arrays for the whole batch, filled stage by stage (the report once a stage gives one)."""

    torques: Array
    status: npt.NDArray[np.int8]
    messages: npt.NDArray[np.object_]
    report: SolverReport | None
    answered_by: npt.NDArray[np.int64]

    @classmethod
    def empty(cls, size: int, n_actuators: int) -> _Outcome:
        return cls(
            torques=np.full((size, n_actuators), np.nan),
            status=np.full(size, Status.OK, dtype=np.int8),
            messages=blank_texts(size),
            report=None,
            answered_by=np.full(size, -1, dtype=np.int64),
        )

    def put_report(self, tried: np.ndarray, report: SolverReport) -> None:
        """The report of a stage for the instances it tried (taken as it is when it tried the whole batch)."""
        if self.report is None and tried.size == self.status.size:
            self.report = report
            return
        self.report = SolverReport.blank(self.status.size) if self.report is None else self.report
        self.report.put(tried, report)


def scaled_problem(problem: ForceProblem, mode: str) -> tuple[ForceProblem, Array]:
    """``problem`` at unit scale (:func:`~distributors.checks.verification.unit_scales`), and the factor b/a that scales τ back."""
    gamma_scale, wrench_scale = unit_scales(problem.gamma, problem.wrench, mode)
    torque_scale = wrench_scale / gamma_scale
    scaled = replace(
        problem,
        gamma=problem.gamma / gamma_scale[:, None, None],
        wrench=problem.wrench / wrench_scale[:, None],
        lower=None if problem.lower is None else problem.lower / torque_scale[:, None],
        upper=None if problem.upper is None else problem.upper / torque_scale[:, None],
    )
    return scaled, torque_scale


def solve_in_stages(problem: ForceProblem, stages: list[Stage], tolerances: Tolerances) -> tuple[SolveOutput, np.ndarray]:
    """Run ``stages`` on a flat batch of valid, full-rank instances (see the module docstring).

    Returns
    -------
    output : SolveOutput
        τ, statuses and messages for every instance, with its :class:`~distributors.core.distribution.SolverReport`.
    answered_by : ndarray of int, shape (N,)
        The index of the stage whose answer each OK instance has (−1 elsewhere).
    """
    outcome = _Outcome.empty(problem.size, problem.n_actuators)
    pending = np.ones(problem.size, dtype=bool)
    unsolved_reasons = blank_texts(problem.size)
    for position, stage in enumerate(stages):
        remaining = np.flatnonzero(pending)
        if remaining.size == 0:
            break
        last = position == len(stages) - 1
        if stage.certify_first or (stage.after_certificates and outcome.report is not None):
            outcome.report = SolverReport.blank(problem.size) if outcome.report is None else outcome.report
            proven = _prove_infeasible(problem, remaining, outcome, with_lp=stage.certify_first)
            pending[proven] = False
            remaining = np.flatnonzero(pending)
        tried = remaining if stage.applies is None else remaining[stage.applies(problem.subset(remaining))]
        if tried.size == 0:
            continue
        settled = _run_stage(problem, stage, tried, position, last, tolerances, outcome, unsolved_reasons)
        pending[tried[settled]] = False
    if outcome.report is None:
        outcome.report = SolverReport.blank(problem.size)
    _decide_unsolved(problem, np.flatnonzero(pending), unsolved_reasons, outcome)
    output = SolveOutput(torques=outcome.torques, status=outcome.status, messages=outcome.messages, solver=outcome.report)
    return output, outcome.answered_by


def _run_stage(
    problem: ForceProblem,
    stage: Stage,
    tried: np.ndarray,
    position: int,
    last: bool,
    tolerances: Tolerances,
    outcome: _Outcome,
    unsolved_reasons: npt.NDArray[np.object_],
) -> npt.NDArray[np.bool_]:
    """One stage on the instances ``tried``: writes what it settles into ``outcome``; returns the settled mask."""
    subproblem = problem.subset(tried)
    scaled, torque_scale = scaled_problem(subproblem, stage.scaling) if stage.scaling != "none" else (subproblem, None)
    attempt = stage.attempt(scaled)
    torques = attempt.torques if torque_scale is None else attempt.torques * torque_scale[:, None]
    status_text = attempt.report.solver_status
    outcome.put_report(tried, attempt.report)
    count = tried.size
    decided = np.zeros(count, dtype=bool) if attempt.verdict is None else attempt.verdict != Status.OK
    refuted = np.zeros(count, dtype=bool)
    problems: npt.NDArray[np.object_] | None = None
    if stage.judge is not None:
        accepted = ~decided & stage.judge(subproblem, torques, attempt)
    else:
        problems = check_answers(
            subproblem.gamma,
            subproblem.wrench,
            subproblem.lower,
            subproblem.upper,
            torques,
            attempt.report.claimed_solved,
            equilibrium_rtol=tolerances.equilibrium_rtol,
            limit_atol=tolerances.limit_atol,
        )
        accepted = ~decided & (problems == "")
        if attempt.certified is not None:
            accepted &= attempt.certified
        if stage.optimality is not None and accepted.any():
            refuted = _refuted(subproblem, torques, accepted, stage.optimality, status_text, outcome.messages, tried, last)
            accepted &= ~refuted
    if count == outcome.status.size:  # the whole batch (tried is every index, in order): no index arrays
        outcome.torques = np.where(accepted[:, None], torques, outcome.torques)
        outcome.answered_by[accepted] = position
    else:
        where = tried[accepted]
        outcome.torques[where] = torques[accepted]
        outcome.answered_by[where] = position
    settled = accepted | decided
    if attempt.verdict is not None and decided.any():
        _settle(outcome, tried, decided, attempt.verdict, attempt.messages)
    if attempt.if_rejected is not None:
        rejected_with_verdict = ~accepted & ~decided & (attempt.if_rejected != Status.OK)
        if rejected_with_verdict.any():
            _settle(outcome, tried, rejected_with_verdict, attempt.if_rejected, attempt.messages)
            outcome.report.claimed_solved[tried[rejected_with_verdict]] = False  # the stage did not return it as solved
            settled |= rejected_with_verdict
    if last:
        outcome.status[tried[refuted]] = Status.FAILED
        settled |= refuted
        unsolved = ~settled
        if problems is None:
            problems = blank_texts(count)
            problems[unsolved] = "not accepted by the stage's checks"
        unsolved_reasons[tried[unsolved]] = problems[unsolved]
    return settled


def _settle(outcome: _Outcome, tried: np.ndarray, mask: np.ndarray, status: np.ndarray, messages: np.ndarray | None) -> None:
    index = tried[mask]
    outcome.status[index] = status[mask]
    if messages is not None:
        outcome.messages[index] = messages[mask]


def _refuted(
    problem: ForceProblem,
    torques: Array,
    accepted: np.ndarray,
    optimality: Optimality,
    status_text: np.ndarray,
    messages: np.ndarray,
    tried: np.ndarray,
    last: bool,
) -> npt.NDArray[np.bool_]:
    """Which accepted answers the optimality check refutes; at the last stage they are FAILED with its verdict."""
    index = np.flatnonzero(accepted)
    verdicts = optimality(
        problem.gamma[index],
        torques[index],
        None if problem.lower is None else problem.lower[index],
        None if problem.upper is None else problem.upper[index],
    )
    refuted = np.zeros(accepted.size, dtype=bool)
    refuted[index[verdicts != ""]] = True
    if last:
        for k, verdict in zip(index[verdicts != ""], verdicts[verdicts != ""]):
            messages[tried[k]] = f"{verdict} (solver status: {status_text[k]})"
    return refuted


def proven_infeasible_message(how: str, solver_status: str) -> str:
    """The message of an instance settled INFEASIBLE by a proof (``how``: the certificate or the LP), with what its
    solver said."""
    return f"limits cannot balance the wrench ({how}; solver status: {solver_status or 'not run'})"


def _prove_infeasible(problem: ForceProblem, unsolved: np.ndarray, outcome: _Outcome, *, with_lp: bool = False) -> np.ndarray:
    """With limits: settle as INFEASIBLE the instances that a Farkas certificate
    (:func:`~distributors.checks.verification.certified_infeasible`; ``with_lp``: and for d ≥ 3 then a feasibility LP,
    :func:`~distributors.checks.verification.proven_infeasible`) proves so; return them."""
    if unsolved.size == 0 or (problem.lower is None and problem.upper is None):
        return unsolved[:0]
    status_text = outcome.report.solver_status
    lower = None if problem.lower is None else problem.lower[unsolved]
    upper = None if problem.upper is None else problem.upper[unsolved]
    gamma, wrench = problem.gamma[unsolved], problem.wrench[unsolved]
    if with_lp:
        mask, means = proven_infeasible(gamma, wrench, lower, upper)
    else:
        mask = certified_infeasible(gamma, wrench, lower, upper)
        means = np.where(mask, CERTIFICATE, "")
    for k, how in zip(unsolved[mask], means[mask]):
        outcome.status[k] = Status.INFEASIBLE
        outcome.messages[k] = proven_infeasible_message(how, status_text[k])
    return unsolved[mask]


def _decide_unsolved(problem: ForceProblem, unsolved: np.ndarray, reasons: np.ndarray, outcome: _Outcome) -> None:
    """INFEASIBLE where a Farkas certificate or a feasibility LP proves the limits cannot balance w, else FAILED."""
    status_text = outcome.report.solver_status
    unsolved = np.setdiff1d(unsolved, _prove_infeasible(problem, unsolved, outcome), assume_unique=True)
    lower = None if problem.lower is None else problem.lower[unsolved]
    upper = None if problem.upper is None else problem.upper[unsolved]
    infeasible = infeasible_by_lp(problem.gamma[unsolved], problem.wrench[unsolved], lower, upper)
    for k, proven in zip(unsolved, infeasible.tolist()):
        if proven:
            outcome.status[k] = Status.INFEASIBLE
            outcome.messages[k] = f"limits cannot balance the wrench (solver status: {status_text[k]})"
        else:
            outcome.status[k] = Status.FAILED
            outcome.messages[k] = f"{reasons[k]} (solver status: {status_text[k]})"


def validated_time_limit(time_limit: float | None) -> float | None:
    """``time_limit`` as seconds (or None), else a ValueError that names it."""
    if time_limit is None:
        return None
    if not (isinstance(time_limit, int | float) and np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds or None; got {time_limit!r}")
    return float(time_limit)


def per_instance_stage(
    solve_instance: InstanceSolver | None = None,
    *,
    prepare: Callable[[ForceProblem], Callable[[int], InstanceAnswer]] | None = None,
    time_limit: float | None = DEFAULT_TIME_LIMIT,
    scaling: str = "instance",
    optimality: Optimality | None = None,
) -> Stage:
    """A stage that calls a backend once per instance, on unit-scale data.

    ``solve_instance(gamma, wrench, lower, upper)`` returns (τ or None, the
    backend's status text, extra numbers such as ``iterations``); or
    ``prepare(problem)``, given the whole unit-scale sub-batch before the
    loop, returns ``solve(k)`` for instance k, so that whatever a backend
    needs can be built for all instances at once. An exception in one instance
    makes that instance ``FAILED`` with the message kept; the rest of the
    batch goes on. An instance that runs past ``time_limit`` seconds is
    stopped where it can be (an alarm signal, in the main thread on POSIX,
    interrupts it when it next runs Python code) and is ``FAILED``
    ("timeout") in any case. The loop only calls the solver; the pipeline
    checks every answer afterwards, batched.
    """
    if (solve_instance is None) == (prepare is None):
        raise ValueError("per_instance_stage takes exactly one of solve_instance and prepare")

    def attempt(problem: ForceProblem) -> Attempt:
        solve = prepare(problem) if prepare is not None else indexed(solve_instance, problem)
        return _solve_each(problem, solve, time_limit)

    return Stage(attempt=attempt, scaling=scaling, optimality=optimality)


def indexed(solve_instance: InstanceSolver, problem: ForceProblem) -> Callable[[int], InstanceAnswer]:
    """``solve(k)`` for instance k of ``problem``, from a ``solve_instance(gamma, wrench, lower, upper)``."""

    def solve(k: int) -> InstanceAnswer:
        return solve_instance(
            problem.gamma[k],
            problem.wrench[k],
            None if problem.lower is None else problem.lower[k],
            None if problem.upper is None else problem.upper[k],
        )

    return solve


def _solve_each(problem: ForceProblem, solve: Callable[[int], InstanceAnswer], time_limit: float | None) -> Attempt:
    """The loop of :func:`per_instance_stage`: one call per instance, each timed and guarded."""
    size, n_actuators = problem.size, problem.n_actuators
    answers = np.full((size, n_actuators), np.nan)
    report = SolverReport.blank(size)
    verdict = np.full(size, Status.OK, dtype=np.int8)
    messages = blank_texts(size)
    with warnings.catch_warnings(), alarm(time_limit) as arm:
        warnings.simplefilter("ignore")
        for k in range(size):
            started = time.perf_counter()
            try:
                arm(True)  # restarts the clock; it is stopped once, when the loop ends
                answer, backend_status, extras = solve(k)
                if answer is not None:
                    answers[k] = np.asarray(answer, dtype=np.float64).reshape(n_actuators)
                    report.claimed_solved[k] = True
            except Exception as error:  # a backend error must not abort the batch
                arm(False)
                report.wall_time[k] = time.perf_counter() - started
                verdict[k] = Status.FAILED
                messages[k] = str(error) if isinstance(error, InstanceTimeout) else f"{type(error).__name__}: {error}"
                continue
            report.wall_time[k] = time.perf_counter() - started
            report.solver_status[k] = backend_status
            report.iterations[k] = as_count(extras.get("iterations"))
    if time_limit is not None:
        for k in np.flatnonzero((verdict == Status.OK) & (report.wall_time > time_limit)):
            verdict[k] = Status.FAILED
            messages[k] = f"timeout: {report.wall_time[k]:.3g} s > {time_limit:g} s (solver status: {report.solver_status[k]})"
    return Attempt(torques=answers, report=report, verdict=verdict, messages=messages)


def shared_limits(problem: ForceProblem) -> npt.NDArray[np.bool_]:
    """Every instance where all of them have the first instance's limits, none otherwise: the ``applies`` of a stage
    that keeps one solver model along the batch."""
    shared = all(bound is None or (bound == bound[:1]).all() for bound in (problem.lower, problem.upper))
    return np.full(problem.size, shared)


def as_certified(problem: ForceProblem, torques: Array, attempt: Attempt) -> npt.NDArray[np.bool_]:
    """A ``judge`` that accepts what the attempt certified itself (its own compiled checks, as the prepared calls')."""
    return attempt.certified


def batch_stage(
    attempt: Callable[[ForceProblem], Attempt],
    *,
    status_text: str,
    applies: Callable[[ForceProblem], npt.NDArray[np.bool_]] | None = None,
    scaling: str = "none",
    judge: Callable[[ForceProblem, Array, Attempt], npt.NDArray[np.bool_]] | None = None,
) -> Stage:
    """A stage that settles a whole sub-batch at once (a closed form, a compiled kernel), timed as a whole.

    ``attempt(problem)`` returns an :class:`Attempt` whose report need only say
    ``claimed_solved``; the stage fills ``solver_status`` with ``status_text``
    where claimed, iterations with 0 where the attempt did not count them, and
    the wall time with the stage's time per instance.
    """

    def timed(problem: ForceProblem) -> Attempt:
        started = time.perf_counter()
        result = attempt(problem)
        seconds = (time.perf_counter() - started) / max(problem.size, 1)
        report = result.report
        report.solver_status[report.claimed_solved] = status_text
        report.iterations[report.iterations < 0] = 0
        report.wall_time[:] = seconds
        return result

    return Stage(attempt=timed, scaling=scaling, applies=applies, judge=judge)

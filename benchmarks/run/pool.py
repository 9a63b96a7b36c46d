"""Case × distributor pairs on forked worker processes, or in this process; a worker that dies costs only its pair.

The run folder and the prepared cases are set before the workers fork, so
nothing large is pickled: a task is a (case index, distributor name) pair,
and its result (:class:`~benchmarks.run.point_files.PairResult`) holds only the
summary rows, crossing rows and per-point norms. Each worker writes its
pair's per-point file itself.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import TYPE_CHECKING, Any

import distributors
from distributors.kernels import compile_all, registered, run_warm_up
from distributors.kernels.warmup import EVERYTHING, Scope
from run_format import RunPaths

if TYPE_CHECKING:  # the prepared cases are this module's payload; preparing them uses its forked map
    from benchmarks.run.prepare import PreparedCase

Pair = tuple[int, str]
"""A task: the index of a prepared case, and a distributor name."""

PairWork = Callable[[RunPaths, "PreparedCase", str, bool], Any]
"""``work(paths, prepared, name, resume)``: compute (or read back) one pair and return its result."""

DeadPair = Callable[[RunPaths, "PreparedCase", str, BaseException], Any]
"""``dead(paths, prepared, name, error)``: the result of a pair whose worker died twice."""

_STATE: dict[str, Any] = {}
"""The run's paths, prepared cases and work, set before the workers fork."""


PR_SET_PDEATHSIG = 1
"""Linux's prctl option: the signal a process gets when its parent dies."""


def die_with_parent(parent: int) -> None:
    """In a forked worker: be killed when the parent dies (SIGKILL through prctl on Linux), and exit now if it is gone.

    A worker must not outlive the run that started it: a parent killed by
    SIGKILL or SIGTERM takes its workers with it.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the parent's own shutdown still ends the workers
        pass
    if os.getppid() != parent:
        os._exit(1)


def _executor(context: Any, workers: int) -> ProcessPoolExecutor:
    """A pool of forked workers that die with this process."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=die_with_parent, initargs=(os.getpid(),))


_KERNELS_READY: list[Scope] = []
"""The scopes :func:`compile_kernels` has compiled in this process (their kernels are then in memory)."""


def compile_kernels(workers: int, scope: Scope = EVERYTHING) -> None:
    """:func:`~distributors.kernels.compile_all` in this process, before it forks workers that then share the kernels.

    On a machine whose kernel cache is cold (the first run, or after a change of the kernels' sources) compiling them
    all takes over a minute on one core. With ``workers`` > 1 the modules' warm-ups are shared out: ``workers`` − 1
    forked processes take them from the front of the list, compiling into the on-disk cache, while this process takes
    them from the back; it then loads what the others compiled. A warm-up that fails in a forked process is left to
    this one, which raises its error. Once per process and scope (a run's :class:`~distributors.kernels.warmup.Scope`
    names its cases' shapes and leaves out the prepared calls' kernels); on a warm cache it costs what
    ``compile_all`` does.
    """
    if any(done.covers(scope) for done in _KERNELS_READY):
        return
    for name in distributors.names():  # a method's own kernels register their warm-ups when its module is imported
        with contextlib.suppress(Exception):  # a factory that cannot load fails on its own pairs, with its message
            distributors.registration(name)
    names = registered()
    if workers > 1 and len(names) > 1:
        try:
            with _executor(multiprocessing.get_context("fork"), min(workers - 1, len(names) - 1)) as pool:
                futures = [pool.submit(run_warm_up, name, scope) for name in names]
                for name, future in zip(reversed(names), reversed(futures)):
                    if not future.cancel():  # already started over there: the rest are theirs too
                        break
                    run_warm_up(name, scope)
                for future in futures:
                    if not future.cancelled():
                        future.exception()  # wait; an error is raised below, by compile_all
        except BrokenProcessPool:
            pass
    compile_all(scope)
    _KERNELS_READY.append(scope)


def forked_pool(workers: int, scope: Scope = EVERYTHING) -> ProcessPoolExecutor:
    """``workers`` forked processes that die with this one, sharing the kernels (of ``scope``) compiled here first."""
    compile_kernels(workers, scope)
    return _executor(multiprocessing.get_context("fork"), workers)


_MAPPED: dict[str, Callable[[int], Any]] = {}
"""The function of :func:`forked_map`, set before its workers fork (so that it need not be picklable)."""


def _mapped(index: int) -> Any:
    return _MAPPED["function"](index)


def forked_map(function: Callable[[int], Any], count: int, workers: int, scope: Scope = EVERYTHING) -> list[Any]:
    """``[function(i) for i in range(count)]``, computed on ``workers`` forked processes (in this one if 1).

    The results come back pickled, in order. An index whose worker dies is
    computed again in this process, so that its error (if any) is raised here.
    """
    if workers <= 1 or count <= 1:
        return [function(index) for index in range(count)]
    _MAPPED["function"] = function
    results: dict[int, Any] = {}
    try:
        with forked_pool(min(workers, count), scope) as pool:
            futures = {pool.submit(_mapped, index): index for index in range(count)}
            for future in as_completed(futures):
                try:
                    results[futures[future]] = future.result()
                except BrokenProcessPool:
                    continue
    finally:
        _MAPPED.clear()
    return [results[index] if index in results else function(index) for index in range(count)]


def _run_pair(case_index: int, name: str, resume: bool) -> Any:
    prepared: PreparedCase = _STATE["prepared"][case_index]
    return _STATE["work"](_STATE["paths"], prepared, name, resume)


def run_pairs(
    paths: RunPaths,
    prepared_cases: list[PreparedCase],
    pairs: list[Pair],
    *,
    work: PairWork,
    dead: DeadPair,
    resume: bool,
    workers: int,
    meanwhile: Callable[[], None],
    finished: Callable[[Pair], None],
    scope: Scope = EVERYTHING,
) -> dict[Pair, Any]:
    """Every pair's result: in this process (one worker) or in forked worker processes, as they finish.

    ``meanwhile()`` runs in this process while the workers work (e.g. writing
    the case files); ``finished(pair)`` is called as each pair completes. A
    pair whose worker dies is run again alone; if it kills its worker again,
    ``dead`` gives its result.
    """
    _STATE.update(paths=paths, prepared=prepared_cases, work=work)
    results: dict[Pair, Any] = {}
    try:
        if workers == 1:
            meanwhile()
            for pair in pairs:
                results[pair] = _run_pair(*pair, resume)
                finished(pair)
            return results
        compile_kernels(workers, scope)  # once here, not once per worker: the forked workers share the compiled kernels
        context = multiprocessing.get_context("fork")
        lost = _in_pool(context, workers, pairs, resume, meanwhile, finished, results)
        for pair in sorted(lost, key=pairs.index):  # one worker each, so that a pair that kills it is found
            with _executor(context, 1) as solo:
                try:
                    results[pair] = solo.submit(_run_pair, *pair, resume).result()
                except BrokenProcessPool as error:
                    case_index, name = pair
                    results[pair] = dead(paths, prepared_cases[case_index], name, error)
            finished(pair)
        return results
    finally:
        _STATE.clear()


def _in_pool(
    context: Any,
    workers: int,
    pairs: list[Pair],
    resume: bool,
    meanwhile: Callable[[], None],
    finished: Callable[[Pair], None],
    results: dict[Pair, Any],
) -> list[Pair]:
    """Run the pairs on ``workers`` forked processes into ``results``; return the pairs lost to a dead worker."""
    lost: list[Pair] = []
    with _executor(context, workers) as pool:
        futures = {pool.submit(_run_pair, *pair, resume): pair for pair in pairs}  # workers fork here
        meanwhile()  # the parent writes the case files while they work
        try:
            for future in as_completed(futures):
                pair = futures[future]
                try:
                    results[pair] = future.result()
                except BrokenProcessPool:
                    lost.append(pair)
                    continue
                finished(pair)
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return lost

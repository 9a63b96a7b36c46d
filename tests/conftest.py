"""Shared problem generators for the tests."""

from __future__ import annotations

import numpy as np
import pytest


def well_conditioned(rng: np.random.Generator, batch: int, n_actuators: int, task_dim: int, max_cond: float = 50.0):
    """Random Γ (batch, r, d) whose every instance has cond(Γ) ≤ max_cond, and w (batch, d) (the contract's problems)."""
    from distributors import contract

    return contract.well_conditioned(rng, batch, n_actuators, task_dim, max_cond)


def no_limits(name: str) -> dict:
    """No limits, or for a method defined by its bounds (``needs_bounds``) a box that never binds on unit-scale problems."""
    import distributors
    from distributors import contract

    return contract.no_limits(distributors.get(name))


def fits(name: str, shape: tuple[int, ...]) -> bool:
    """Whether the method handles problems of this (…, r, d) (its ``max_redundancy``)."""
    import distributors
    from distributors import contract

    return contract.fits(distributors.get(name), shape)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261215)


SMALL_RUN_DISTRIBUTORS = [
    "mu",
    "mu2",
    "r",
    "mu-adjugate",
    "eq15-as-printed",
    "switch-mu",
    "master-slave",
    "min-norm",
    "qp",
    "min-max",
    "smooth-qp",
    "test-raises",
    "test-unbuildable",
]
"""Distributors of the small run: the paper's, the baselines, and two that fail on purpose."""


def small_cases():
    """The paper's paths at 201 points, a coarse workspace grid and the cable path: a run in seconds."""
    import dataclasses

    from benchmarks.suite import cases, paper_cases

    hostile = dataclasses.replace(cases.cable_path(41), description=HOSTILE_DESCRIPTION)
    return [
        cases.paper_horizontal(201),
        cases.paper_vertical(201),
        paper_cases.workspace_case("paper-workspace", resolution=24, ring=None),
        hostile,
    ]


HOSTILE_DESCRIPTION = 'cable path <script>window.__pwned = 1</script><img src=x onerror="window.__pwned = 2">'
"""A description that would run script if the report did not escape it."""


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """One run of :func:`small_cases` × SMALL_RUN_DISTRIBUTORS, with the report rendered."""
    import distributors
    from benchmarks.run.runner import run
    from distributors.core.distributor import Distributor
    from report import render_run

    class Raises(Distributor):
        def _solve(self, problem):
            raise RuntimeError("deliberate failure <b>not bold</b>")

    def unbuildable():
        raise distributors.SolverNotAvailableError("solver 'nothing' is not installed")

    distributors.register("test-raises", Raises, description="raises on every call")
    distributors.register("test-unbuildable", unbuildable, description="cannot be built")
    try:
        summary = run(
            small_cases(),
            SMALL_RUN_DISTRIBUTORS,
            output_root=tmp_path_factory.mktemp("runs"),
            run_id="small",
            progress=False,
            command=["bench", "run", "(test)"],
            jobs=2,
        )
    finally:
        distributors.unregister("test-raises")
        distributors.unregister("test-unbuildable")
    render_run(summary.folder)
    return summary


def pytest_collection_modifyitems(config, items):
    """A test that reads the shared small run (a whole ``bench run`` and its report) is an integration test too."""
    for item in items:
        if "small_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.integration)


# --- no process outlives the test that started it -------------------------------------------------

INTERPRETER_HELPERS = ("multiprocessing.resource_tracker", "multiprocessing.forkserver")
"""Helpers Python itself starts once per interpreter and ends with it: they belong to the session, not to a test."""

PROCESS_GRACE_SECONDS = 15.0
"""How long a test's processes may take to exit after it ends (a Dask worker closes in a few seconds)."""


def _descendants() -> dict:
    import psutil

    found = {}
    try:
        for process in psutil.Process().children(recursive=True):
            try:
                if process.status() == psutil.STATUS_ZOMBIE:
                    continue
                command = " ".join(process.cmdline())
            except psutil.Error:  # gone meanwhile
                continue
            if not any(helper in command for helper in INTERPRETER_HELPERS):
                found[process.pid] = (process, command, process.ppid())
    except psutil.Error:
        pass
    return found


def _started_since(before: set[int]) -> dict:
    """Running descendants not in ``before`` whose ancestry back to this process holds none of ``before``.

    A process started by one that was already there (a Dask nanny restarting
    its worker, for a cluster fixture shared by several tests) belongs to
    that older process, and is checked when it ends.
    """
    import os

    now = _descendants()
    own = {}
    for pid, (process, command, parent) in now.items():
        chain, ancestor = pid, parent
        while ancestor in now and ancestor not in before:
            chain, ancestor = ancestor, now[ancestor][2]
        if pid not in before and ancestor == os.getpid() and chain not in before:
            own[pid] = (process, command)
    return own


def lingering_processes(before: set[int], grace: float = PROCESS_GRACE_SECONDS) -> dict:
    """Processes this one started since ``before`` (see :func:`_started_since`) still running after ``grace`` seconds."""
    import time

    deadline = time.monotonic() + grace
    while True:
        left = _started_since(before)
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.05)


PROCESS_OWNING_FIXTURES = {"cluster"}
"""Fixtures shared by several tests that start processes from this one, and may restart them during a test (a Dask
nanny lives in this process and restarts its worker when a test kills it). They check at their own teardown, with
:func:`assert_no_process_left`, that everything started since their setup has ended."""


def assert_no_process_left(before: set[int], who: str) -> None:
    """Fail (naming them) if processes started since ``before`` still run after the grace period; end them."""
    left = lingering_processes(before)
    if left:
        for process, _ in left.values():
            try:
                process.kill()
            except Exception:  # noqa: BLE001 - it may have exited meanwhile
                pass
        names = "; ".join(f"{pid}: {command[:120]}" for pid, (_, command) in left.items())
        pytest.fail(f"processes outlived {who}: {names}")


def running_descendants() -> set[int]:
    """The processes this one has started that still run (interpreter helpers aside)."""
    return set(_descendants())


@pytest.fixture(autouse=True)
def no_process_left_behind(request):
    """Fail the test that leaves a process running (a worker, a server, a browser), and end that process."""
    before = running_descendants()
    yield
    if PROCESS_OWNING_FIXTURES.isdisjoint(request.fixturenames):
        assert_no_process_left(before, "the test that started them")


def _xdist_controller(config) -> bool:
    """Whether this process hands the tests out to pytest-xdist workers (``-n N``) rather than running them."""
    return not hasattr(config, "workerinput") and bool(getattr(config.option, "numprocesses", None))


def pytest_configure(config):
    """With xdist workers, compile the kernels once here, on two processes, before the workers start and load them
    from the on-disk cache (each would otherwise compile all of them on a cold cache)."""
    if _xdist_controller(config):
        from benchmarks.run.pool import compile_kernels

        compile_kernels(2)


def pytest_sessionfinish(session, exitstatus):
    """After the session fixtures are torn down, nothing the suite started may still run (each xdist worker checks
    its own; the controller's children are the workers themselves)."""
    if _xdist_controller(session.config):
        return
    try:
        assert_no_process_left(set(), "the test suite")
    except pytest.fail.Exception as error:
        print(f"\n{error}")
        session.exitstatus = 1


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figures the report's functions draw, kept open instead of encoded (closed afterwards)."""
    from report import figures, heat_maps

    kept = []

    def keep(figure):
        kept.append(figure)
        return "data:image/png;base64,"

    monkeypatch.setattr(figures, "to_data_uri", keep)
    monkeypatch.setattr(heat_maps, "to_data_uri", keep)
    yield kept
    for figure in kept:
        figures.plt.close(figure)

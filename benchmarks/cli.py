"""The ``bench`` command: run cases, list what there is, re-render a saved run.

Exit codes: 0 when something ran (failed instances are data, not errors);
1 when nothing ran; 2 for bad usage (an unknown case or distributor, a
malformed case file, an output folder that cannot be written).
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import distributors
from benchmarks.run.folders import OutputError, UnsafeNameError, check_name
from benchmarks.run.prepare import MAX_SET_POINTS, check_analysis_sizes
from benchmarks.run.resume import check_resumable, close_run, open_run
from benchmarks.run.runner import canonical_name, read_manifest, run
from benchmarks.suite.case_files import MAX_INSTANCES, CaseFileError, load_case_file
from benchmarks.suite.cases import Case, UnknownCaseError, case_names, describe_case, get_case
from benchmarks.sweep.study import MAX_COMBINATIONS, load_study, run_study
from run_format import write_csv

EXIT_OK, EXIT_NOTHING_RAN, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad usage: reported on stderr with exit code 2."""


def _resolve_targets(targets: Sequence[str], run_all: bool, max_instances: int | None = MAX_INSTANCES) -> list[Case]:
    if run_all and targets:
        raise UsageError("give case names or --all, not both")
    if run_all:
        return [get_case(name) for name in case_names()]
    if not targets:
        raise UsageError(f"name one or more cases (or a .toml case file), or use --all; cases: {', '.join(case_names())}")
    cases: list[Case] = []
    for target in targets:
        if target.endswith(".toml"):
            cases.extend(load_case_file(target, max_instances=max_instances))
        else:
            try:
                cases.append(get_case(target))
            except UnknownCaseError as error:
                raise UsageError(f"{error}; or give a path to a .toml case file") from None
    names = [case.name for case in cases]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise UsageError(f"case names must be unique in a run; repeated: {', '.join(repeated)}")
    return cases


def _bound(value: int, option: str) -> int | None:
    """A size bound from the command line: a positive integer, or 0 for none."""
    if value < 0:
        raise UsageError(f"{option} must be a positive integer, or 0 for no bound; got {value}")
    return value or None


def _check_distributors(names: Sequence[str] | None) -> list[str] | None:
    if names is None:
        return None
    names = [canonical_name(name) for name in names]
    unknown = [name for name in names if not distributors.known(name)]
    for name in unknown:  # say what is wrong with a spec: an unknown option, a bad value
        try:
            distributors.get(name)
        except distributors.UnknownDistributorError as error:
            if "(" in name:
                raise UsageError(str(error)) from None
        except Exception as error:  # noqa: BLE001 - e.g. a ValueError from the method's own option checks
            raise UsageError(f"distributor {name!r}: {error}") from None
    if unknown:
        raise UsageError(f"unknown distributor(s) {', '.join(map(repr, unknown))}; registered: {', '.join(distributors.names())}")
    repeated = sorted({name for name in names if list(names).count(name) > 1})
    if repeated:
        raise UsageError(f"--distributors names {', '.join(map(repr, repeated))} more than once")
    return list(names)


def command_run(arguments: argparse.Namespace) -> int:
    """``bench run``: run the cases, write the results and the report, print where they are."""
    if arguments.resume is not None:
        if arguments.targets or arguments.all or arguments.distributors or arguments.run_id:
            raise UsageError("--resume RUN_ID takes the cases and distributors from the run's manifest; give nothing else")
        manifest = read_manifest(Path(arguments.output) / check_name(arguments.resume, "run"))
        check_resumable(arguments.resume, manifest, {"kind": "run"})
        targets = manifest.get("targets")
        if not targets or not isinstance(targets, list) or not all(isinstance(target, str) for target in targets):
            raise UsageError(f"run {arguments.resume!r} does not record what its cases were made from; it cannot be resumed")
        bound = _bound(arguments.max_instances, "--max-instances")
        cases = _resolve_targets([] if targets == ["--all"] else targets, targets == ["--all"], bound)
        names = manifest.get("distributors")
        if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
            raise UsageError(f"run {arguments.resume!r}: its manifest lists no distributors; it cannot be resumed")
        run_id, resume = arguments.resume, True
    else:
        cases = _resolve_targets(arguments.targets, arguments.all, _bound(arguments.max_instances, "--max-instances"))
        names, run_id, resume = _check_distributors(arguments.distributors), arguments.run_id, False
        # case files by absolute path, so that a resume from another directory reads the same file
        targets = ["--all"] if arguments.all else [str(Path(t).resolve()) if t.endswith(".toml") else t for t in arguments.targets]
    if arguments.jobs is not None and arguments.jobs < 1:
        raise UsageError(f"--jobs must be at least 1; got {arguments.jobs}")
    try:  # the singularity analysis grows with C(r, d): bounded, before any work, like the instances
        check_analysis_sizes(cases, _bound(arguments.max_set_points, "--max-set-points"))
    except ValueError as error:
        raise UsageError(str(error)) from None
    quiet = arguments.quiet
    log = None if quiet else (lambda line: print(line, file=sys.stderr))
    started = time.perf_counter()
    summary = run(
        cases,
        names,
        output_root=arguments.output,
        run_id=run_id,
        resume=resume,
        progress=False if quiet else None,
        command=["bench", *arguments.argv],
        targets=targets,
        log=log,
        jobs=arguments.jobs,
        variants=not arguments.no_variants,
    )
    runs_seconds = time.perf_counter() - started
    print(f"results: {summary.folder}")
    report_seconds = 0.0
    if not arguments.no_report:
        from report import render_run

        started = time.perf_counter()
        print(f"report:  {render_run(summary.folder)}")
        report_seconds = time.perf_counter() - started
    total = runs_seconds + report_seconds
    print(f"time:    {total:.0f} s: runs, claims and variants {runs_seconds:.0f} s, report {report_seconds:.0f} s")
    if not summary.ran_anything:
        print("nothing ran: every case × distributor was skipped or failed", file=sys.stderr)
        return EXIT_NOTHING_RAN
    return EXIT_OK


PERF_MINIMA = (
    ("--size", lambda a: a.size, 100, "the numpy path is timed on a tenth of the batch, and a timing needs 10 instances"),
    ("--solver-count", lambda a: a.solver_count, 2, "the warm-started path needs two consecutive instances"),
    ("--loop-sample", lambda a: a.loop_sample, 1, "a loop needs an instance"),
    ("--repeats", lambda a: a.repeats, 1, "a median needs a timing"),
    ("--latency-calls", lambda a: a.latency_calls, 0, "0 skips the latency rows"),
    ("--study-rounds", lambda a: a.study_rounds, 0, "0 skips the study rows"),
    ("--study-grid", lambda a: a.study_grid, 2, "a grid has at least 2 points a side"),
    ("--trajectory-calls", lambda a: a.trajectory_calls, 0, "0 skips the trajectory latency rows"),
)
"""The least value of each ``bench perf`` size option, and why."""


def command_perf(arguments: argparse.Namespace) -> int:
    """``bench perf``: the speed measurements, side by side, into a run folder with its report."""
    from benchmarks.perf.targets import measure_all

    for label, value, least, why in PERF_MINIMA:
        if value(arguments) < least:
            raise UsageError(f"{label} must be at least {least} ({why}); got {value(arguments)}")
    if arguments.loop_sample > arguments.size:
        raise UsageError(f"--loop-sample ({arguments.loop_sample}) must not exceed --size ({arguments.size}): it loops over it")
    if arguments.memory_size < 0:
        raise UsageError(f"--memory-size must be 0 (skip) or more; got {arguments.memory_size}")
    paths, manifest = open_run(
        arguments.output,
        arguments.run_id,
        resume=False,
        expected={"kind": "perf", "cases": [], "distributors": []},
        command=["bench", *arguments.argv],
    )
    manifest["seed"] = 20261215
    log = None if arguments.quiet else (lambda line: print(line, file=sys.stderr))
    path_samples: list[dict] = []
    table = measure_all(
        arguments.size,
        solver_count=arguments.solver_count,
        loop_sample=arguments.loop_sample,
        memory_size=arguments.memory_size,
        repeats=arguments.repeats,
        latency_calls=arguments.latency_calls,
        latency_budget=arguments.latency_budget,
        study_rounds=arguments.study_rounds,
        study_grid=arguments.study_grid,
        trajectory_calls=arguments.trajectory_calls,
        path_samples=path_samples,
        log=log,
    )
    write_csv(table, paths.perf)
    if path_samples:
        import pandas as pd

        from run_format.columns import LATENCY_PATH

        write_csv(pd.DataFrame(path_samples, columns=LATENCY_PATH.names), paths.latency_path)
    close_run(paths, manifest)
    folder = paths.folder
    print(f"results: {folder}")
    if not arguments.no_report:
        from report import render_run

        print(f"report:  {render_run(folder)}")
    return EXIT_OK


def command_export(arguments: argparse.Namespace) -> int:
    """``bench export``: the cases' problems as a solver test set (qpbenchmark's Parquet format, conic data)."""
    from benchmarks.export.solver_sets import export_cases

    cases = _resolve_targets(arguments.targets, arguments.all, _bound(arguments.max_instances, "--max-instances"))
    if arguments.per_case < 1:
        raise UsageError(f"--per-case must be at least 1; got {arguments.per_case}")
    log = None if arguments.quiet else (lambda line: print(line, file=sys.stderr))
    try:
        folder = export_cases(cases, arguments.output, max_instances=arguments.per_case, log=log)
    except OSError as error:
        raise OutputError(f"cannot write the test set to {arguments.output}: {error}") from None
    print(f"test set: {folder}")
    return EXIT_OK


SCHEDULER_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler given with ``--scheduler``."""


def scheduler_endpoint(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of a scheduler address such as ``tcp://10.0.0.5:8786`` (a UsageError when it is not one)."""
    scheme, separator, rest = address.partition("://")
    if not separator:
        scheme, rest = "tcp", address
    if scheme not in ("tcp", "tls"):
        raise UsageError(f"--scheduler {address!r}: expected a tcp:// or tls:// address such as tcp://host:8786 (not {scheme}://)")
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UsageError(f"--scheduler {address!r}: expected host:port, e.g. tcp://127.0.0.1:8786")
    return scheme, host, int(port)


def _connect(client_type: Any, address: str) -> Any:
    """A Dask client of the scheduler at ``address``; a UsageError, within :data:`SCHEDULER_TIMEOUT`, if there is none."""
    import socket

    _, host, port = scheduler_endpoint(address)
    try:  # a plain probe first: a failed Client leaves a noisy finaliser behind
        socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT).close()
    except OSError as error:
        raise UsageError(f"--scheduler {address!r}: no scheduler answers there ({error})") from None
    try:
        return client_type(address, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as error:
        raise UsageError(f"--scheduler {address!r}: cannot connect to a Dask scheduler there ({error})") from None


def command_sweep(arguments: argparse.Namespace) -> int:
    """``bench sweep STUDY.toml``: every combination of the study's axes, in-process or on a Dask cluster."""

    if arguments.workers is not None and arguments.scheduler is not None:
        raise UsageError("give --workers N (a local cluster) or --scheduler ADDRESS (an existing one), not both")
    if arguments.workers is not None and arguments.workers < 1:
        raise UsageError(f"--workers must be at least 1; got {arguments.workers}")
    if not arguments.worker_timeout > 0:
        raise UsageError(f"--worker-timeout must be a number of seconds > 0; got {arguments.worker_timeout}")
    study = load_study(
        arguments.study,
        max_instances=_bound(arguments.max_instances, "--max-instances"),
        max_combinations=_bound(arguments.max_combinations, "--max-combinations"),
        max_set_points=_bound(arguments.max_set_points, "--max-set-points"),
    )
    log = None if arguments.quiet else (lambda line: print(line, file=sys.stderr))
    run_id = arguments.resume or arguments.run_id
    if arguments.workers is None and arguments.scheduler is None:
        folder = run_study(
            study,
            output_root=arguments.output,
            run_id=run_id,
            resume=arguments.resume is not None,
            command=["bench", *arguments.argv],
            log=log,
            progress=None if not arguments.quiet else False,
        )
    else:
        from distributed import Client

        from benchmarks.sweep.cluster import local_cluster

        if arguments.scheduler is not None:
            client, cluster = _connect(Client, arguments.scheduler), None
        else:
            client, cluster = local_cluster(arguments.workers, arguments.worker_timeout)
        try:
            folder = run_study(
                study,
                output_root=arguments.output,
                run_id=run_id,
                resume=arguments.resume is not None,
                client=client,
                command=["bench", *arguments.argv],
                log=log,
                progress=None if not arguments.quiet else False,
            )
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    print(f"results: {folder}")
    print(f"summary: {folder / 'study.csv'}")
    if not arguments.no_report:
        from report import render_run

        print(f"report:  {render_run(folder)}")
    return EXIT_OK


def command_list(arguments: argparse.Namespace) -> int:
    """``bench list``: the cases and distributors, one line each."""
    print("cases:")
    width = max(map(len, case_names()))
    for name in case_names():
        print(f"  {name:<{width}}  {describe_case(name)}")
    print("distributors:")
    width = max(map(len, distributors.names()))
    for name in distributors.names():
        try:
            equation = distributors.capabilities(name).paper_equation
        except Exception:  # noqa: BLE001 - a distributor that cannot be built is still listed
            equation = None
        print(f"  {name:<{width}}  {distributors.describe(name)}" + (f" [paper: eq. {equation}]" if equation else ""))
    return EXIT_OK


def command_report(arguments: argparse.Namespace) -> int:
    """``bench report RUN``: render the report of a saved run again."""
    from report import render_run

    folder = Path(arguments.run)
    if not folder.is_dir():
        folder = Path(arguments.output) / arguments.run
    if not (folder / "manifest.json").is_file():
        raise UsageError(
            f"no run at {str(arguments.run)!r} (nor under {str(arguments.output)!r}): expected a folder with manifest.json"
        )
    manifest = read_manifest(folder)  # an OutputError naming the file if it is damaged
    try:
        page = render_run(folder)
    except (ValueError, KeyError, TypeError, EOFError, zlib.error) as error:  # a damaged or unfinished run's files
        state = "unfinished" if manifest.get("status") != "complete" else "damaged"
        why = f"{type(error).__name__}: {error}"
        raise UsageError(f"cannot render the report of {str(folder)!r}: its files look {state} ({why})") from None
    print(f"report:  {page}")
    return EXIT_OK


def _size_bound_option(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--max-instances",
        type=int,
        default=MAX_INSTANCES,
        metavar="N",
        help=f"refuse {what} with more points × loads than this (default {MAX_INSTANCES:,}; 0: no bound)",
    )
    parser.add_argument(
        "--max-set-points",
        type=int,
        default=MAX_SET_POINTS,
        metavar="N",
        help=f"refuse {what} whose singularity analysis covers more primary sets × points than this (default "
        f"{MAX_SET_POINTS:,}, about 0.8 GB; 0: no bound)",
    )


def _add_run_parser(commands: Any) -> None:
    """The ``bench run`` command and its options."""
    run_parser = commands.add_parser("run", help="run cases and write results/<run-id>/ with a report")
    run_parser.add_argument("targets", nargs="*", metavar="CASE", help="case names or .toml case files")
    run_parser.add_argument("--all", action="store_true", help="run every built-in case")
    run_parser.add_argument("--distributors", nargs="+", metavar="NAME", help="distributors to run (default: all)")
    run_parser.add_argument("--output", default="results", help="folder that receives the run folder (default: results)")
    run_parser.add_argument("--run-id", help="name of the run folder (default: UTC time and a random suffix)")
    run_parser.add_argument(
        "--resume", metavar="RUN_ID", help="complete an interrupted run (its cases and distributors come from its manifest)"
    )
    run_parser.add_argument(
        "--jobs",
        type=int,
        metavar="N",
        help="worker processes for the case × distributor pairs (default: one per available core; 1: this process only)",
    )
    _size_bound_option(run_parser, "a case")
    run_parser.add_argument(
        "--no-variants", action="store_true", help="do not measure the paper's claims again on 16 nearby variants"
    )
    run_parser.add_argument("--no-report", action="store_true", help="do not render report.html")
    run_parser.add_argument("--quiet", action="store_true", help="no progress bar and no per-case lines")
    run_parser.set_defaults(handler=command_run)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bench``."""
    parser = argparse.ArgumentParser(
        prog="bench", description="Force-distribution benchmarks for redundantly actuated closed chains."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    _add_run_parser(commands)

    perf_parser = commands.add_parser("perf", help="measure speed: every target as a ratio taken side by side in one run")
    perf_parser.add_argument("--size", type=int, default=1_000_000, help="instances for the closed forms (default 1000000)")
    perf_parser.add_argument("--solver-count", type=int, default=2000, help="instances for the QP and LP paths (default 2000)")
    perf_parser.add_argument("--loop-sample", type=int, default=2000, help="instances for the per-instance loops (default 2000)")
    perf_parser.add_argument(
        "--memory-size",
        type=int,
        default=10_000_000,
        help="instances pushed through mu in chunks in a fresh process (0 skips; default 10000000)",
    )
    perf_parser.add_argument("--repeats", type=int, default=5, help="timed repeats after one warm-up (default 5)")
    perf_parser.add_argument(
        "--latency-calls", type=int, default=10_000, help="single-instance calls per method and size (default 10000; 0 skips)"
    )
    perf_parser.add_argument(
        "--trajectory-calls",
        type=int,
        default=10_000,
        help="prepared calls per method along each shipped trajectory, beside the raw solver (default 10000; 0 skips)",
    )
    perf_parser.add_argument(
        "--study-rounds",
        type=int,
        default=3,
        help="rounds of the study timed in-process and on 2 Dask workers (default 3; 0 skips)",
    )
    perf_parser.add_argument(
        "--study-grid",
        type=int,
        default=141,
        help="points a side of that study's grid (default 141, a few seconds of work; 860: over a minute)",
    )
    perf_parser.add_argument(
        "--latency-budget",
        type=float,
        default=None,
        help="seconds one method may take at one size, slower ones making fewer calls (default: none, every method "
        "makes --latency-calls calls)",
    )
    perf_parser.add_argument("--output", default="results", help="folder that receives the run folder (default: results)")
    perf_parser.add_argument("--run-id", help="name of the run folder")
    perf_parser.add_argument("--no-report", action="store_true", help="do not render report.html")
    perf_parser.add_argument("--quiet", action="store_true", help="no progress lines")
    perf_parser.set_defaults(handler=command_perf)

    sweep_parser = commands.add_parser("sweep", help="run a design study: the product of parameter axes, optionally on Dask")
    sweep_parser.add_argument("study", metavar="STUDY.toml", help="the study file")
    sweep_parser.add_argument("--workers", type=int, help="run on a local Dask cluster of N worker processes")
    sweep_parser.add_argument(
        "--worker-timeout",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="with --workers: a worker silent this long is taken for lost and its tasks run elsewhere (default 60)",
    )
    sweep_parser.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster, e.g. tcp://host:8786")
    sweep_parser.add_argument("--output", default="results", help="folder that receives the run folder (default: results)")
    sweep_parser.add_argument("--run-id", help="name of the run folder")
    sweep_parser.add_argument("--resume", metavar="RUN_ID", help="complete an interrupted study (finished tasks are kept)")
    _size_bound_option(sweep_parser, "a combination")
    sweep_parser.add_argument(
        "--max-combinations",
        type=int,
        default=MAX_COMBINATIONS,
        metavar="N",
        help=f"refuse a study whose axes give more combinations than this (default {MAX_COMBINATIONS:,}; 0: no bound)",
    )
    sweep_parser.add_argument("--no-report", action="store_true", help="do not render report.html")
    sweep_parser.add_argument("--quiet", action="store_true", help="no progress bar and no progress lines")
    sweep_parser.set_defaults(handler=command_sweep)

    export_parser = commands.add_parser(
        "export", help="write the cases' problems as a solver test set (qpbenchmark's Parquet format, conic data)"
    )
    export_parser.add_argument("targets", nargs="*", metavar="CASE", help="built-in case names or .toml case files")
    export_parser.add_argument("--all", action="store_true", help="every built-in case")
    export_parser.add_argument(
        "--output", default="results/solver-set", help="folder of the test set (default: results/solver-set)"
    )
    export_parser.add_argument(
        "--per-case", type=int, default=2000, help="most instances per case and load; grids are thinned evenly (default 2000)"
    )
    export_parser.add_argument(
        "--max-instances",
        type=int,
        default=MAX_INSTANCES,
        help=f"most points a case file may ask for (default {MAX_INSTANCES}; 0: none)",
    )
    export_parser.add_argument("--quiet", action="store_true", help="no progress lines")
    export_parser.set_defaults(handler=command_export)

    list_parser = commands.add_parser("list", help="list the cases and distributors")
    list_parser.set_defaults(handler=command_list)

    report_parser = commands.add_parser("report", help="re-render the report of a saved run")
    report_parser.add_argument("run", metavar="RUN", help="a run folder, or a run id under --output")
    report_parser.add_argument("--output", default="results", help="folder that holds the runs (default: results)")
    report_parser.set_defaults(handler=command_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``bench`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    arguments = parser.parse_args(argv)
    arguments.argv = argv
    try:
        return arguments.handler(arguments)
    except (UsageError, CaseFileError, OutputError, UnsafeNameError, distributors.UnknownDistributorError) as error:
        print(f"bench: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:  # a full disk, a folder that cannot be written: what failed, where, and no traceback
        where = f" ({error.filename})" if error.filename else ""
        print(f"bench: error: {error.strerror or error}{where}; nothing partial is left under a result's name", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())

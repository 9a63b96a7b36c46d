"""The manifest of a run: what ran, on what machine, with which versions and commit.

Every saved run carries one, so that a table or figure in a report can be
traced to the code and environment that produced it.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

DISTRIBUTION = "closed-chain-force-bench"
"""The project's distribution, whose declared requirements name the packages a manifest records."""

REQUIREMENT = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?")


def required_packages() -> tuple[str, ...]:
    """Every package the project requires to run (``pyproject.toml``'s dependencies and its ``solvers`` extra, as the
    installed metadata declares them), with the extras they pull in (``dask[distributed]``: dask and distributed);
    the ``dev`` extra (tests, lint) is left out. One list, kept by the packaging: no second one here."""
    try:
        requirements = metadata.requires(DISTRIBUTION) or []
    except metadata.PackageNotFoundError:  # run from a source tree that was never installed
        return ()
    names: list[str] = []
    for requirement in requirements:
        if 'extra == "dev"' in requirement:
            continue
        match = REQUIREMENT.match(requirement)
        if match is None:
            continue
        names.append(match.group(1))
        names += [extra.strip() for extra in (match.group(2) or "").split(",") if extra.strip()]
    return tuple(dict.fromkeys(names))


PACKAGES = required_packages()
"""Packages whose versions every manifest records (every solver included)."""


def package_versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str | None]:
    """Installed version of each package, ``None`` where it is not installed."""
    versions: dict[str, str | None] = {}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def git_commit(directory: Path | None = None) -> dict[str, Any]:
    """The commit of the source tree and whether it has uncommitted changes (``None`` outside git)."""
    where = Path(directory) if directory is not None else Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, check=True)
        status = subprocess.run(["git", "status", "--porcelain"], cwd=where, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip())}


def machine() -> dict[str, Any]:
    """Processor, core count, operating system and Python of this machine."""
    return {
        "hostname": platform.node(),
        "processor": platform.processor() or platform.machine(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()}",
        "python": sys.version.split()[0],
        "python_implementation": platform.python_implementation(),
    }


def now() -> str:
    """The current time in UTC, ISO 8601."""
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def build_manifest(command: list[str] | None = None, seed: int | None = None, **extra: Any) -> dict[str, Any]:
    """A JSON-ready manifest: command line, seed, start time, machine, versions and git commit."""
    return {
        "command": list(sys.argv if command is None else command),
        "seed": seed,
        "started": now(),
        "machine": machine(),
        "versions": package_versions(),
        "git": git_commit(),
        **extra,
    }

"""The manifest of a run: what ran, on what machine, with which versions and commit.

Every saved run carries one, so that a table or figure in a report can be
traced to the code and environment that produced it.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES = (
    "numpy",
    "scipy",
    "pandas",
    "cvxpy",
    "qpsolvers",
    "quadprog",
    "daqp",
    "osqp",
    "clarabel",
    "highspy",
    "proxsuite",
    "piqp",
    "scs",
    "jinja2",
    "matplotlib",
    "tqdm",
    "numba",
    "pyarrow",
    "dask",
    "distributed",
)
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

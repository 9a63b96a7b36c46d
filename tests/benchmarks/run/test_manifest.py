"""The run manifest records versions, machine and commit."""

from __future__ import annotations

import json
import subprocess
from importlib import metadata

import numpy as np

from benchmarks.run.manifest import build_manifest, git_commit, package_versions


def test_versions_are_the_installed_ones():
    versions = package_versions(("numpy", "qpsolvers", "no-such-package-xyz"))
    assert versions["numpy"] == np.__version__
    assert versions["qpsolvers"] == metadata.version("qpsolvers")
    assert versions["no-such-package-xyz"] is None


def test_manifest_is_json_and_names_the_commit(tmp_path):
    manifest = build_manifest(command=["bench", "run", "--all"], seed=7, note="x")
    again = json.loads(json.dumps(manifest))
    assert again["command"] == ["bench", "run", "--all"] and again["seed"] == 7 and again["note"] == "x"
    assert again["machine"]["cpu_count"] >= 1
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode == 0:
        assert again["git"]["commit"] == head.stdout.strip()
    assert git_commit(tmp_path) == {"commit": None, "dirty": None}


def test_the_recorded_packages_are_those_pyproject_requires():
    """One list of packages, the packaging's: every dependency and every solver of the ``solvers`` extra, not the
    ``dev`` tools (read here from pyproject.toml itself)."""
    import re
    import tomllib
    from pathlib import Path

    from benchmarks.run.manifest import PACKAGES

    project = tomllib.loads((Path(__file__).resolve().parents[3] / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    declared = project["dependencies"] + project["optional-dependencies"]["solvers"]
    names = {re.match(r"[A-Za-z0-9._-]+", requirement).group(0) for requirement in declared}
    assert names <= set(PACKAGES)
    assert "distributed" in PACKAGES  # dask[distributed]
    assert not {re.match(r"[A-Za-z0-9._-]+", r).group(0) for r in project["optional-dependencies"]["dev"]} & set(PACKAGES)

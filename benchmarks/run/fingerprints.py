"""Content hashes of a run's inputs, so that a resumed run never mixes results of different problems.

A finished piece of work (a case × distributor pair of ``bench run``, a task
of ``bench sweep``) records the hash of everything its numbers depend on:

- the code version (:func:`code_version`): the source of the packages that
  compute the numbers and the installed versions of the libraries they call;
- the input as resolved: the case as built (its points, loads, limits, and
  Γ at every point, so a change of geometry shows even when the case file
  text does not change), or a study combination's table;
- the distributor's registration (:func:`distributor_fingerprint`): its
  factory and bound options.

Resuming reuses a piece only when its recorded hash equals the one computed
now; otherwise the piece is recomputed, and the run says what changed.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

import distributors
from benchmarks.run.manifest import package_versions

SOURCE_PACKAGES = ("distributors", "benchmarks", "run_format")
"""Packages whose source files make up :func:`code_version`."""


def _update(hasher: Any, value: Any) -> None:
    """Feed ``value`` to ``hasher`` unambiguously: arrays by dtype, shape and bytes; the rest as canonical JSON."""
    if isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        hasher.update(f"array:{array.dtype.str}:{array.shape}:".encode())
        hasher.update(array.tobytes() if array.dtype != object else json.dumps(array.tolist(), default=str).encode())
        return
    if isinstance(value, list | tuple) and any(isinstance(item, np.ndarray) for item in value):
        hasher.update(f"sequence:{len(value)}:".encode())
        for item in value:
            _update(hasher, item)
        return
    hasher.update(b"json:" + json.dumps(value, sort_keys=True, default=repr).encode() + b";")


def digest(*parts: Any) -> str:
    """The SHA-256 (hex) of ``parts``: numpy arrays by content, everything else as sorted JSON."""
    hasher = hashlib.sha256()
    for part in parts:
        _update(hasher, part)
    return hasher.hexdigest()


def _source_files(package: str) -> Iterable[Path]:
    root = Path(__import__(package).__file__).resolve().parent
    return sorted(root.rglob("*.py"))


@functools.cache
def code_version() -> str:
    """A hash of the source of :data:`SOURCE_PACKAGES` and the installed library versions (computed once per process).

    Uncommitted edits change it too, unlike the git commit, which the
    manifest records beside it.
    """
    hasher = hashlib.sha256()
    for package in SOURCE_PACKAGES:
        root = Path(__import__(package).__file__).resolve().parent
        for path in _source_files(package):
            hasher.update(f"{package}/{path.relative_to(root).as_posix()}:".encode())  # the path within the package
            hasher.update(path.read_bytes())
    _update(hasher, package_versions())
    return hasher.hexdigest()


def distributor_fingerprint(name: str) -> str:
    """A hash of the registration of ``name``: its factory (module and qualified name) and bound options."""
    factory, defaults = distributors.registration(name)
    where = f"{getattr(factory, '__module__', '')}.{getattr(factory, '__qualname__', repr(factory))}"
    return digest(name, where, {key: repr(value) for key, value in defaults.items()})


def differences(recorded: Mapping[str, Any] | None, current: Mapping[str, Any]) -> list[str]:
    """What changed between two ``inputs`` records of a manifest, one phrase each (empty when nothing did).

    A record maps 'code' to a hash, and 'cases' / 'distributors' (or
    'study') to hashes per name.
    """
    if not isinstance(recorded, Mapping):
        return ["the run recorded no input hashes (it was started by an older version)"]
    changes = []
    if recorded.get("code") != current.get("code"):
        changes.append("the code version (source or library versions)")
    for group, values in current.items():
        if group == "code" or not isinstance(values, Mapping):
            continue
        before = recorded.get(group)
        before = before if isinstance(before, Mapping) else {}
        changed = [key for key, value in values.items() if key in before and before[key] != value]
        if changed:
            changes.append(f"{group} {', '.join(map(repr, changed))}")
    return changes


def referenced_files(table: Any, base: Path) -> dict[str, str]:
    """The SHA-256 of every file a case or study table names (a URDF, a trajectory CSV): each string value that is
    the name of a shipped robot model or of a file relative to ``base`` (the study or case file's folder) or
    absolute, keyed by that string. A path alone would miss an edit of the file it names."""
    from benchmarks.robots import ROBOTS, robot_file

    found: dict[str, str] = {}

    def visit(value: Any) -> None:
        if isinstance(value, Mapping):
            for item in value.values():
                visit(item)
        elif isinstance(value, list | tuple):
            for item in value:
                visit(item)
        elif isinstance(value, str) and value and len(value) < 4096:
            candidates = [Path(robot_file(value))] if value in ROBOTS else []
            candidates += [base / value, Path(value)]
            for candidate in candidates:
                try:
                    if candidate.is_file():
                        found[value] = hashlib.sha256(candidate.read_bytes()).hexdigest()
                        return
                except OSError:  # a name that is no path (too long, not allowed): not a file
                    continue

    visit(table)
    return found


def cone_arrays(cones: Any) -> list[np.ndarray]:
    """Every array of a :class:`~distributors.geometry.cones.FrictionCones` (its maps, normals, friction, least normal
    forces, offsets and soft fingers' torsion), for a fingerprint; none for a case without cones."""
    if cones is None:
        return []
    torsion = cones.torsion
    parts = [cones.force_maps, cones.normals, cones.friction, cones.min_normal, cones.offsets]
    parts += [] if torsion is None else [torsion.maps, torsion.coefficients, torsion.offsets]
    return [np.zeros(0) if part is None else np.asarray(part, dtype=np.float64) for part in parts]


def case_fingerprint(case: Any, gamma: np.ndarray, problem: Iterable[np.ndarray] = ()) -> str:
    """A hash of a case as resolved: every field of the :class:`~benchmarks.suite.cases.Case`, Γ at its points, and
    ``problem``: every other array the distributors are handed (each load's wrench as supplied, weight and inertial
    load included, and its friction cones), so that an edit of a URDF case's mass, centre of mass, friction, normal
    or least normal force, which leaves Γ as it was, is seen on resume."""
    given = (case.points, case.loads, case.lower, case.upper, case.parameter, *(case.grid_axes or ()))
    arrays = [np.zeros(0) if value is None else np.asarray(value, dtype=np.float64) for value in given]
    header = {
        "name": case.name,
        "description": case.description,
        "layout": case.layout,
        "load_labels": list(case.load_labels),
        "follow_branch": bool(case.follow_branch),
        "figure": case.figure,
        "skip": dict(case.skip),
        "mechanism": type(case.mechanism).__qualname__,
        "limits_given": [case.lower is not None, case.upper is not None],
        "weight": bool(getattr(case, "weight", False)),
        "mechanism_description": case.mechanism.describe(),
    }
    return digest(header, arrays, np.asarray(gamma), [np.asarray(part, dtype=np.float64) for part in problem])


def pair_fingerprint(case_hash: str, name: str) -> str:
    """What a case × distributor's results depend on: the code version, the case as resolved, the registration."""
    return digest(code_version(), case_hash, distributor_fingerprint(name))


def run_inputs(case_hashes: Mapping[str, str], names: Iterable[str]) -> dict[str, Any]:
    """The ``inputs`` record of a ``bench run`` manifest: code version, and a hash per case and per distributor."""
    return {
        "code": code_version(),
        "cases": dict(case_hashes),
        "distributors": {name: distributor_fingerprint(name) for name in names},
    }

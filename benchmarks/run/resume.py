"""Starting a run folder, or picking one up again: the manifest at the start, on resume and at the end.

``bench run`` and ``bench sweep`` share this: a new run gets a new folder
(never another run's) and a manifest with the machine, versions and commit;
a resumed run must be the run it claims to be (the fields in ``expected``
match), and gets the time of each resumption. Finished work is found by the
caller (done-markers, task files) and not redone.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from benchmarks.run.folders import OutputError, check_name, create_run_folder
from benchmarks.run.manifest import build_manifest, now
from run_format import RunPaths, write_json
from run_format.files import read_json

RESUME_COMMANDS = {"run": "bench run --resume RUN_ID", "sweep": "bench sweep STUDY.toml --resume RUN_ID", "perf": None}
"""How each kind of run is resumed (a perf run is not: it is measured again)."""


def read_manifest(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of the run in ``folder``.

    Raises
    ------
    OutputError
        There is no manifest, or it is not a readable JSON object (the message names the file).
    """
    path = RunPaths(folder).manifest
    if not path.is_file():
        raise OutputError(f"no run at {str(folder)!r}: expected a folder with manifest.json")
    try:
        manifest = read_json(path)
    except (OSError, ValueError) as error:
        raise OutputError(f"the manifest {str(path)!r} is damaged ({type(error).__name__}: {error}); start a new run") from None
    if not isinstance(manifest, dict):
        raise OutputError(f"the manifest {str(path)!r} is damaged (not a JSON object); start a new run")
    return manifest


def run_kind(manifest: Mapping[str, Any]) -> str:
    """'run', 'sweep' or 'perf' (manifests written before runs recorded their kind are told apart by their keys)."""
    kind = manifest.get("kind")
    if isinstance(kind, str):
        return kind
    return "sweep" if "study" in manifest else "run"


def check_resumable(run_id: str, manifest: Mapping[str, Any], expected: Mapping[str, Any]) -> None:
    """Refuse (an OutputError) to resume a run of another kind, or one started with other ``expected`` values."""
    kind, wanted = run_kind(manifest), expected.get("kind")
    if wanted is not None and kind != wanted:
        how = RESUME_COMMANDS.get(kind)
        hint = f"; resume it with {how}" if how else "; it cannot be resumed"
        raise OutputError(f"run {run_id!r} is a {kind} run, not a {wanted} run{hint}")
    differing = [key for key, value in expected.items() if key != "kind" and manifest.get(key) != value]
    if differing:
        started = " and ".join(f"{key} {manifest.get(key)}" for key in differing)
        raise OutputError(f"run {run_id!r} was started with {started}; resume it with the same ones")


def open_run(
    output_root: str | os.PathLike[str],
    run_id: str | None,
    *,
    resume: bool,
    expected: Mapping[str, Any],
    command: list[str] | None = None,
    **fields: Any,
) -> tuple[RunPaths, dict[str, Any]]:
    """The run folder and its manifest, written with status 'running'.

    New (``resume=False``): a new folder under ``output_root`` (``run_id`` or a
    fresh id) and a manifest holding ``expected`` and ``fields``. Resumed: the
    folder ``output_root/run_id``, whose manifest must hold the same values
    for every key of ``expected``.

    Raises
    ------
    OutputError
        The folder cannot be created, or (resume) there is no such run or it was started with other ``expected`` values.
    """
    if resume:
        if run_id is None:
            raise OutputError("resume needs the run id of the run to complete")
        paths = RunPaths(Path(output_root) / check_name(run_id, "run"))
        manifest = read_manifest(paths.folder)
        check_resumable(run_id, manifest, expected)
        manifest.setdefault("resumed", []).append(now())
        manifest["status"] = "running"
    else:
        paths = RunPaths(create_run_folder(output_root, run_id))
        manifest = build_manifest(command=command, seed=None, run_id=paths.folder.name, **expected, **fields, status="running")
    write_json(manifest, paths.manifest)
    return paths, manifest


def close_run(paths: RunPaths, manifest: dict[str, Any], **fields: Any) -> None:
    """Record the end of the run (time, status 'complete', and ``fields``) in its manifest."""
    manifest.update(finished=now(), status="complete", **fields)
    write_json(manifest, paths.manifest)

"""Run folders: safe names, and a new folder per run (never shared with another run).

The paths inside a run folder, its columns and the atomic writers are in :mod:`run_format`;
this module names and creates the folders.
"""

from __future__ import annotations

import datetime as dt
import os
import re
import secrets
from pathlib import Path

SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]*\Z")
"""Case, distributor and run names that may become file names (matched to the end: no trailing newline slips through)."""

SAFE_DISTRIBUTOR = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]*(\([A-Za-z0-9._+=,\[\]-]*\))?\Z")
"""A distributor name, or a spec with its options, e.g. ``qp(solver=piqp)``: also safe as a file name."""


class OutputError(OSError):
    """The output folder cannot be created or written."""


class UnsafeNameError(ValueError):
    """A case, distributor or run name that cannot be a file name."""


def check_name(name: str, what: str) -> str:
    """``name`` if it is safe as a file name, else an :class:`UnsafeNameError` (a ValueError) that names it."""
    pattern = SAFE_DISTRIBUTOR if what == "distributor" else SAFE_NAME
    if not isinstance(name, str) or not pattern.match(name) or name in (".", "..") or len(name) > 200:
        raise UnsafeNameError(
            f"{what} name {name!r} cannot be used as a file name: use letters, digits and . _ + - (not starting with . _ + -)"
        )
    return name


def new_run_id() -> str:
    """A run id that sorts by time and does not collide: UTC time plus a random suffix."""
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{secrets.token_hex(3)}"


def create_run_folder(output_root: str | os.PathLike[str], run_id: str | None = None) -> Path:
    """Create ``output_root/run_id`` (new; never shared with another run) and check it is writable."""
    root = Path(output_root)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot create the output folder {str(root)!r}: {error.strerror or error}") from error
    if not os.access(root, os.W_OK | os.X_OK):
        raise OutputError(f"the output folder {str(root)!r} is not writable")
    name = check_name(run_id, "run") if run_id is not None else new_run_id()
    folder = root / name
    try:
        folder.mkdir(exist_ok=False)
    except FileExistsError as error:
        raise OutputError(f"the run folder {str(folder)!r} already exists; choose another run id") from error
    except OSError as error:
        raise OutputError(f"cannot create the run folder {str(folder)!r}: {error.strerror or error}") from error
    return folder

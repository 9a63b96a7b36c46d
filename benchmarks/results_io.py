"""Where a run's files go, and how they are written: atomically, one folder per run.

Layout of ``<output>/<run-id>/`` (the README documents every column):

- ``manifest.json`` — command, versions, machine, commit, start and end time;
- ``summary.csv`` — one row per case × distributor × load;
- ``crossings.csv`` — peak torque near each singularity crossing of a path;
- ``claims.csv`` — the paper's claims next to our measurements;
- ``cases/<case>.json`` — what the report needs to draw a case;
- ``analysis/<case>.csv.gz`` — per point: singularity indices of every primary set and chain;
- ``points/<case>/<distributor>.csv.gz`` — per point and load: τ, status, residual, distances;
- ``report.html`` — the rendered report.
"""

from __future__ import annotations

import datetime as dt
import gzip
import json
import math
import os
import re
import secrets
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow
import pyarrow.csv

SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._+-]*$")
"""Case, distributor and run names that may become file names."""



class OutputError(OSError):
    """The output folder cannot be created or written."""


def check_name(name: str, what: str) -> str:
    """``name`` if it is safe as a file name, else a ``ValueError`` that names it."""
    if not isinstance(name, str) or not SAFE_NAME.match(name) or name in (".", ".."):
        raise ValueError(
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


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def write_atomically(path: Path, write: Any) -> None:
    """Call ``write(temporary)`` on a temporary file beside ``path``, then rename it onto ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        write(Path(temporary))
        os.chmod(temporary, 0o666 & ~_UMASK)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` to ``path`` atomically (gzip, level 1, if the name ends in .gz).

    Arrow's CSV writer formats the numbers (about 7× faster than pandas');
    floats are written at round-trip precision, so that anything recomputed
    from the files matches the run exactly. The gzip header holds no name and
    no time, so equal tables give equal bytes.
    """
    table = pyarrow.Table.from_pandas(frame, preserve_index=False)

    def write(temporary: Path) -> None:
        with open(temporary, "wb") as raw:
            if not path.name.endswith(".gz"):
                pyarrow.csv.write_csv(table, raw)
                return
            with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=1) as compressed:
                pyarrow.csv.write_csv(table, compressed)

    write_atomically(path, write)


def write_json(data: Any, path: Path) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically (NaN written as null)."""
    text = json.dumps(_json_ready(data), indent=2, ensure_ascii=False)
    write_atomically(path, lambda temporary: temporary.write_text(text + "\n", encoding="utf-8"))


def _json_ready(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(key): _json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(item) for item in value]
    if hasattr(value, "tolist"):
        return _json_ready(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value

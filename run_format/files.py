"""Writing the files of a run atomically, and reading its tables back with their text columns as text."""

from __future__ import annotations

import csv
import gzip
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow
import pyarrow.csv
from isal import igzip


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def write_atomically(path: Path, write: Callable[[Path], Any]) -> None:
    """Call ``write(temporary)`` on a temporary file beside ``path``, then rename it onto ``path``.

    A reader sees the old file or the whole new one, never a part: an
    interrupted run leaves no half-written file behind.
    """
    path = Path(path)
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


def write_csv(frame: pd.DataFrame | pyarrow.Table, path: Path) -> None:
    """Write ``frame`` (a DataFrame, or an Arrow table built without pandas) to ``path`` atomically (gzip, level 1,
    if the name ends in .gz).

    Arrow's CSV writer formats the numbers (about 7× faster than pandas');
    floats are written at round-trip precision, so that anything recomputed
    from the files matches the run exactly. ISA-L's deflate compresses them
    (about 3× faster than zlib's level 1, into standard gzip that any reader
    takes). The gzip header holds no name and no time, so equal tables give
    equal bytes.
    """
    table = frame if isinstance(frame, pyarrow.Table) else pyarrow.Table.from_pandas(frame, preserve_index=False)

    def write(temporary: Path) -> None:
        with open(temporary, "wb") as raw:
            if not Path(path).name.endswith(".gz"):
                pyarrow.csv.write_csv(table, raw)
                return
            with igzip.IGzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=1) as compressed:
                pyarrow.csv.write_csv(table, compressed)

    write_atomically(path, write)


def write_text(text: str, path: Path) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_atomically(path, lambda temporary: temporary.write_text(text, encoding="utf-8"))


def write_json(data: Any, path: Path) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically (NaN written as null)."""
    write_text(json.dumps(_json_ready(data), indent=2, ensure_ascii=False) + "\n", path)


def read_json(path: Path) -> Any:
    """The JSON document at ``path``. A document nested too deeply for the parser is a ValueError naming the file
    (as a malformed one is), never a RecursionError: run files are flat, and callers treat ValueError as damage."""
    text = Path(path).read_text(encoding="utf-8")
    try:
        return json.loads(text)
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply to be a run file") from None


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


def read_table(path: Path, text_columns: Iterable[str] = (), **options: Any) -> pd.DataFrame:
    """A CSV of the run, with ``text_columns`` as strings ('' where the field is empty, never NaN)."""
    text_columns = tuple(text_columns)
    frame = pd.read_csv(path, dtype={column: object for column in text_columns}, **options)
    for column in text_columns:
        if column in frame:
            frame[column] = frame[column].astype(object).where(frame[column].notna(), "")
    return frame


def read_columns(
    path: Path, wanted: Callable[[str], bool], *, text: Iterable[str] = (), integer: Iterable[str] = ()
) -> pd.DataFrame:
    """The ``wanted`` columns of a CSV (gzip where the name ends in .gz), in file order: ``text`` as strings,
    ``integer`` as int64, every other as float64 (an empty field is NaN); parsed by Arrow's CSV reader, about 1.5×
    pandas' on the per-point files. Arrow parses floats correctly rounded: the values are those :func:`write_csv` wrote.
    """
    opener: Any = gzip.open if Path(path).name.endswith(".gz") else open
    with opener(path, "rt", encoding="utf-8", newline="") as handle:
        header = next(csv.reader(handle), [])
    text, integer = set(text), set(integer)
    keep = [name for name in header if wanted(name)]
    types = {name: pyarrow.string() if name in text else pyarrow.int64() if name in integer else pyarrow.float64() for name in keep}
    table = pyarrow.csv.read_csv(
        path,
        read_options=pyarrow.csv.ReadOptions(use_threads=False),  # the report's readers are already one per core
        convert_options=pyarrow.csv.ConvertOptions(include_columns=keep, column_types=types),
    )
    return table.to_pandas()

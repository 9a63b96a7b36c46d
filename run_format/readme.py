"""Regenerate the documentation's column tables from :mod:`run_format.columns`:
``python -m run_format.readme [docs/results-format.md]``.

Each table sits between ``<!-- columns:NAME -->`` and ``<!-- /columns:NAME -->``
with NAME a key of :data:`run_format.columns.SCHEMAS`; a test checks that the
committed page (``docs/results-format.md``) equals what this writes.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from run_format.columns import SCHEMAS, markdown_table

PAGE = "docs/results-format.md"
"""The page of the documentation that holds every table's columns."""

_SECTION = re.compile(r"(<!-- columns:(?P<name>[a-z_]+) -->\n)(?P<body>.*?)(<!-- /columns:(?P=name) -->)", re.DOTALL)


def with_generated_tables(text: str) -> str:
    """``text`` with every marked section replaced by its generated table (a KeyError for an unknown name)."""

    def replace(match: re.Match[str]) -> str:
        return f"{match.group(1)}{markdown_table(SCHEMAS[match.group('name')])}\n{match.group(4)}"

    return _SECTION.sub(replace, text)


def marked_sections(text: str) -> list[str]:
    """The schema names that ``text`` has marked sections for."""
    return [match.group("name") for match in _SECTION.finditer(text)]


def main(argv: list[str] | None = None) -> int:
    """Rewrite the page given (default :data:`PAGE`) in place."""
    path = Path((argv if argv is not None else sys.argv[1:] or [PAGE])[0])
    text = path.read_text(encoding="utf-8")
    path.write_text(with_generated_tables(text), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The registry of cases by name (``bench run NAME``, ``--all``): every built-in case, and those a script registers.

Built-in cases are registered by name (:func:`register_case`); each is built lazily, on first use, by a factory with
no arguments. User cases come from TOML files (:mod:`benchmarks.suite.case_files`). The case type and its helpers live
in :mod:`benchmarks.suite.case`, the built-in cases in :mod:`~benchmarks.suite.paper_cases`,
:mod:`~benchmarks.suite.cable_cases` and :mod:`~benchmarks.suite.spatial_cases`; this module hands out their names too,
as it did before they moved.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from benchmarks.suite.cable_cases import CABLE_CASES
from benchmarks.suite.case import Case, as_limit, grid_points, line_path, load_ring, reachable_box, symmetric_limits, wrench_label
from benchmarks.suite.paper_cases import (
    PAPER_CASES,
    PAPER_SUBFIGURES,
    PAPER_TORQUE_LIMIT,
    PAPER_WRENCH,
    cable_grid,
    cable_path,
    paper_horizontal,
    paper_horizontal_limits,
    paper_vertical,
    paper_vertical_limits,
    paper_workspace,
    paper_workspace_ring,
    platform_path,
)
from benchmarks.suite.spatial_cases import SPATIAL_CASES
from benchmarks.suite.transition_cases import TRANSITION_CASES

__all__ = [
    "PAPER_SUBFIGURES",
    "PAPER_TORQUE_LIMIT",
    "PAPER_WRENCH",
    "Case",
    "CaseEntry",
    "UnknownCaseError",
    "as_limit",
    "cable_grid",
    "cable_path",
    "case_names",
    "describe_case",
    "get_case",
    "grid_points",
    "line_path",
    "load_ring",
    "paper_horizontal",
    "paper_horizontal_limits",
    "paper_vertical",
    "paper_vertical_limits",
    "paper_workspace",
    "paper_workspace_ring",
    "platform_path",
    "reachable_box",
    "register_case",
    "symmetric_limits",
    "unregister_case",
    "wrench_label",
]


@dataclass(frozen=True)
class CaseEntry:
    """A registered case: a factory with no arguments and one line about it."""

    factory: Callable[[], Case]
    description: str


_CASES: dict[str, CaseEntry] = {}


def register_case(name: str, factory: Callable[[], Case], description: str, *, replace: bool = False) -> None:
    """Register a case factory under ``name`` (what ``bench run NAME`` and ``--all`` use)."""
    if not name or not isinstance(name, str):
        raise ValueError(f"a case name must be a non-empty string; got {name!r}")
    if name in _CASES and not replace:
        raise ValueError(f"a case named {name!r} is already registered; pass replace=True to overwrite it")
    _CASES[name] = CaseEntry(factory, description)


def unregister_case(name: str) -> None:
    """Remove a registered case."""
    if name not in _CASES:
        raise KeyError(f"no case named {name!r}; registered: {', '.join(case_names())}")
    del _CASES[name]


def case_names() -> list[str]:
    """Registered case names, in registration order."""
    return list(_CASES)


def describe_case(name: str) -> str:
    """The one-line description of a registered case."""
    return _CASES[name].description


class UnknownCaseError(KeyError):
    """A case name that is not registered; the message lists the valid ones."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name

    def __str__(self) -> str:
        return f"unknown case {self.name!r}; registered cases: {', '.join(case_names())}"


def get_case(name: str) -> Case:
    """Build the registered case ``name``."""
    if name not in _CASES:
        raise UnknownCaseError(name)
    case = _CASES[name].factory()
    if case.name != name:
        raise ValueError(f"the factory registered as {name!r} built a case named {case.name!r}")
    return case


for _name, _factory, _description in PAPER_CASES + list(CABLE_CASES) + list(SPATIAL_CASES) + list(TRANSITION_CASES):
    register_case(_name, _factory, _description)

"""A registration as data: a name, where its class lives, the options bound to the name, and one line about it.

The built-in methods are a table of these (:data:`distributors.methods.REGISTRATIONS`), as the QP backends are a
table of :class:`~distributors.backends.Backend` records; :mod:`distributors.registry` reads the table. A factory
given as ``"package.module:Name"`` is imported when the name is first built, so that listing the names imports no
method.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Registration:
    """One registered name.

    Attributes
    ----------
    name : str
        What :func:`distributors.get`, the CLI and the CSV files call it.
    factory : str or callable
        ``"package.module:Name"``, or a callable that returns a :class:`~distributors.core.distributor.Distributor`;
        it is called as ``factory(**options, **given)``.
    description : str
        One line for ``bench list``, with its source where it has one.
    options : mapping
        Options bound to this name (``power=2`` for ``mu2``).
    solves : str or None
        A label of the problem this registration solves exactly, shared by every registration that gives the same
        answers (``'QP'`` for the limits QP, whatever the backend): a benchmark draws only the first of them.
    """

    name: str
    factory: str | Callable[..., Any]
    description: str = ""
    options: Mapping[str, Any] = field(default_factory=dict)
    solves: str | None = None

    def load(self) -> Callable[..., Any]:
        """The factory itself, imported from its module if it was given by name."""
        if callable(self.factory):
            return self.factory
        module, _, attribute = self.factory.partition(":")
        try:
            return getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ImportError(f"registration {self.name!r}: cannot load its factory {self.factory!r} ({error})") from error

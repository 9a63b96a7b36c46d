"""Registry of distributors by name: the names the CLI and CSV files use.

The built-in names come from the table :data:`distributors.methods.REGISTRATIONS`; :func:`register` adds one of
your own (for the process that calls it).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from distributors.core.capabilities import Capabilities
from distributors.core.distributor import Distributor
from distributors.core.errors import SolverNotAvailableError, UnknownDistributorError
from distributors.core.registration import Registration
from distributors.methods import REGISTRATIONS

Factory = Callable[..., Distributor]

_REGISTRY: dict[str, Registration] = {}


def register(
    name: str, factory: Factory, *, description: str = "", solves: str | None = None, replace: bool = False, **defaults: Any
) -> None:
    """Register ``factory`` under ``name``.

    Parameters
    ----------
    name : str
        The name used by :func:`get`, the CLI and the CSV files.
    factory : callable or str
        Returns a :class:`Distributor`; called as ``factory(**defaults, **options)``. A string
        ``"package.module:Name"`` is imported when the name is first built.
    description : str
        One line for ``bench list``.
    solves : str, optional
        A label of the problem this registration solves exactly, shared by
        every registration that gives the same answers (e.g. 'QP' for the
        limits QP, whatever the backend): a benchmark draws only the first of
        them, and names the others where one is left out.
    replace : bool
        Allow overwriting an existing name (otherwise a ``ValueError``).
    **defaults
        Options bound to this name, e.g. ``power=2`` for ``mu2``.
    """
    if not name or not isinstance(name, str):
        raise ValueError(f"a distributor name must be a non-empty string; got {name!r}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"a distributor named {name!r} is already registered; pass replace=True to overwrite it")
    if not (callable(factory) or (isinstance(factory, str) and ":" in factory)):
        raise TypeError(f"factory for {name!r} must be callable or 'package.module:Name'; got {factory!r}")
    _REGISTRY[name] = Registration(name, factory, description, dict(defaults), solves)


def get(name: str, **options: Any) -> Distributor:
    """A new distributor registered as ``name``, with ``options`` overriding its defaults.

    ``name`` may carry options itself, as a spec: ``'qp(solver=piqp)'``,
    ``'mu(power=3)'`` (see :func:`parse_spec`).

    Raises
    ------
    UnknownDistributorError
        ``name`` is not registered (the message lists the registered names),
        or a spec that cannot be read or names an option the method does not take.
    SolverNotAvailableError
        The distributor needs a solver that is not installed.
    """
    base, spec_options = parse_spec(name)
    entry = _REGISTRY[base]
    arguments = {**entry.options, **spec_options, **options}
    try:
        return entry.load()(**arguments)
    except TypeError as error:
        if not spec_options and not options:
            raise
        raise UnknownDistributorError(f"distributor {name!r}: {error}") from None


SPEC = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._+-]*)\s*\((.*)\)\s*\Z", re.DOTALL)
"""``base(key=value, ...)``: a registered name with options."""


def _split_top_level(text: str) -> list[str]:
    parts, depth, current = [], 0, []
    for character in text:
        depth += character in "[{(" and 1 or 0
        depth -= character in "]})" and 1 or 0
        if character == "," and depth == 0:
            parts.append("".join(current))
            current = []
        else:
            current.append(character)
    if "".join(current).strip():
        parts.append("".join(current))
    return parts


def _spec_value(text: str, name: str) -> Any:
    """An option's value: a TOML literal (number, string, list, true/false), or a bare word as a string."""
    import tomllib

    text = text.strip()
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.+-]*", text):
            return text
        raise UnknownDistributorError(f"distributor {name!r}: cannot read the option value {text!r}") from None


def parse_spec(name: str) -> tuple[str, dict[str, Any]]:
    """(registered name, options) of ``name``: a registered name, or a spec such as ``'qp(solver=piqp, time_limit=5)'``.

    Option values are TOML literals (``3``, ``0.5``, ``"piqp"``, ``[0, 2]``,
    ``true``) or bare words (``piqp``).
    """
    if not isinstance(name, str):
        raise UnknownDistributorError(f"a distributor name must be a string; got {name!r}")
    if name in _REGISTRY:
        return name, {}
    match = SPEC.match(name)
    if match is None or match.group(1) not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    options: dict[str, Any] = {}
    for part in _split_top_level(match.group(2)):
        key, equals, value = part.partition("=")
        key = key.strip()
        if not equals or not key.isidentifier():
            raise UnknownDistributorError(f"distributor {name!r}: expected key=value options; got {part.strip()!r}")
        options[key] = _spec_value(value, name)
    return match.group(1), options


def spec_name(base: str, options: dict[str, Any]) -> str:
    """The canonical spec of ``base`` with ``options`` (keys sorted), as results name it: ``qp(solver=piqp)``."""
    if not options:
        return base

    def written(value: Any) -> str:
        if isinstance(value, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.+-]*", value):
            return value
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, list | tuple):
            return "[" + ",".join(written(item) for item in value) + "]"
        return repr(value)

    return f"{base}({','.join(f'{key}={written(options[key])}' for key in sorted(options))})"


def known(name: str) -> bool:
    """Whether ``name`` is a registered name, or a spec of one whose options the method takes.

    A registered name is known even if it cannot be built here (a solver that is not installed): a run then records
    its instances as FAILED, with the reason.
    """
    try:
        _, options = parse_spec(name)
        if options:
            get(name)
    except SolverNotAvailableError:
        return True
    except Exception:  # noqa: BLE001 - an unreadable spec, or options the method refuses
        return False
    return True


def unregister(name: str) -> None:
    """Remove ``name`` from the registry (an ``UnknownDistributorError`` if it is not there)."""
    if name not in _REGISTRY:
        raise UnknownDistributorError(f"unknown distributor {name!r}; registered: {', '.join(names())}")
    del _REGISTRY[name]


def names() -> list[str]:
    """Registered names, in registration order."""
    return list(_REGISTRY)


def describe(name: str) -> str:
    """The one-line description of a registered name (and, for a spec, its options)."""
    base, options = parse_spec(name)
    description = _REGISTRY[base].description
    return f"{description} [options: {', '.join(f'{k}={v!r}' for k, v in options.items())}]" if options else description


def solves(name: str) -> str | None:
    """The label of the problem ``name`` solves exactly, as registered (None if none was given, and for a spec:
    its options may change the problem)."""
    base, options = parse_spec(name)
    return None if options else _REGISTRY[base].solves


def registration(name: str) -> tuple[Factory, dict[str, Any]]:
    """The factory and bound options of a registered name or spec (what :func:`get` builds it from)."""
    base, options = parse_spec(name)
    entry = _REGISTRY[base]
    return entry.load(), {**entry.options, **options}


def capabilities(name: str) -> Capabilities:
    """The :class:`~distributors.core.distributor.Capabilities` declared by the class behind ``name``."""
    return get(name).capabilities


for _row in REGISTRATIONS:
    _REGISTRY[_row.name] = _row

"""The warm-ups of the compiled kernels: each kernel module registers one, :func:`compile_all` runs them all."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

_WARM_UPS: dict[str, Callable[[], None]] = {}


def warm_up(function: Callable[[], None]) -> Callable[[], None]:
    """Register ``function`` (no arguments) as the warm-up of its kernel module: it calls every kernel once."""
    _WARM_UPS[f"{function.__module__}.{function.__qualname__}"] = function
    return function


def compile_all() -> None:
    """Compile every registered kernel now (e.g. once, before forking worker processes that then share them).

    Each kernel module registers a warm-up that calls each of its kernels on
    a tiny input of every type signature the distributors use. Kernels are
    cached on disk after their first compilation, so this is quick after the
    first run on a machine.
    """
    for function in list(_WARM_UPS.values()):
        function()


def registered() -> list[str]:
    """The qualified names of the registered warm-ups."""
    return list(_WARM_UPS)


def read_only(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Read-only views of ``arrays``: numba compiles a kernel apart for read-only inputs, and the distributors
    hand their kernels the read-only views that :func:`~distributors.problem.prepare_problem` makes."""
    views = []
    for array in arrays:
        view = array.view()
        view.flags.writeable = False
        views.append(view)
    return tuple(views)

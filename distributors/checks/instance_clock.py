"""The per-instance loop's helpers: the clock of a time limit (SIGALRM), and iteration counts as backends give them."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np


class InstanceTimeout(Exception):
    """Raised inside a solver call that ran past its time limit."""


@contextlib.contextmanager
def alarm(seconds: float | None) -> Iterator[Callable[[bool], None]]:
    """The SIGALRM handler installed once; ``arm(True)`` (re)starts one instance's clock, ``arm(False)`` stops it.

    The loop restarts the clock before each instance and the context stops it
    at the end, so the little work between two solves runs on the next
    instance's clock, well inside any sensible limit.
    """
    usable = seconds is not None and hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield lambda on: None
        return

    def expire(signum: int, frame: Any) -> None:
        raise InstanceTimeout(f"timeout: no answer within {seconds:g} s")

    def arm(on: bool) -> None:
        signal.setitimer(signal.ITIMER_REAL, seconds if on else 0)

    previous = signal.signal(signal.SIGALRM, expire)
    try:
        yield arm
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def as_count(value: Any) -> int:
    """An iteration count from whatever a backend reports (-1 if none)."""
    if isinstance(value, int | np.integer):
        return int(value)
    try:
        flat = np.ravel(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError):
        return -1
    return int(flat[0]) if flat.size and np.isfinite(flat[0]) else -1

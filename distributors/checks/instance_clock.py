"""The per-instance loop's helpers: the clock of a time limit (SIGALRM), and iteration counts as backends give them."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np


class InstanceTimeout(Exception):
    """Raised inside a solver call that ran past its time limit."""


@contextlib.contextmanager
def alarm(seconds: float | None) -> Iterator[Callable[[bool], None]]:
    """The SIGALRM handler installed once; ``arm(True)`` starts one instance's clock, ``arm(False)`` stops it.

    The loop calls ``arm(True)`` before each instance and the context stops the clock at the end. The timer is set
    to 1.5 × ``seconds`` and set again only once half of ``seconds`` has passed since it was last set, so that an
    instance is interrupted between ``seconds`` and 1.5 × ``seconds`` after it starts, never before, and a loop of
    fast instances makes one system call per half limit rather than one per instance (a tenth of a fast batch's
    time went to them). The loop's own check of each instance's wall time calls it a time-out from ``seconds`` on.
    """
    usable = seconds is not None and hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield lambda on: None
        return

    def expire(signum: int, frame: Any) -> None:
        raise InstanceTimeout(f"timeout: no answer within {seconds:g} s")

    clock, state = time.monotonic, {"set at": None}

    def arm(on: bool) -> None:
        if not on:
            signal.setitimer(signal.ITIMER_REAL, 0)
            state["set at"] = None
            return
        now = clock()
        if state["set at"] is None or now - state["set at"] > 0.5 * seconds:
            signal.setitimer(signal.ITIMER_REAL, 1.5 * seconds)
            state["set at"] = now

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

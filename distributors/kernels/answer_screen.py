"""The shared last checks of every answer (:meth:`distributors.core.distributor.Distributor._finish`), fused into one pass.

``_finish`` holds every method's OK answers to two rules: τ is finite, and (for a method that balances w) the
relative residual of eq. (7) is within the method's tolerance. Where neither rule catches anything, which is
nearly always, one compiled pass over the batch says so and, without limits, writes the limit violation
(0 where OK, NaN elsewhere) on the way. Where either catches something, ``_finish`` applies its numpy checks,
unchanged, and they give the messages. The pass reads τ once instead of the six array passes it replaces.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.core.distribution import Status
from distributors.kernels.warmup import warm_up

CODE_OK = int(Status.OK)


@njit(cache=True, nogil=True)
def _screen(torques, status, relative, rtol, balances, violation, write_violation):
    caught = 0
    for n in range(torques.shape[0]):
        ok = status[n] == CODE_OK
        if ok:
            finite = True
            for i in range(torques.shape[1]):
                finite = finite and np.isfinite(torques[n, i])
            # NaN is not within any tolerance: `not (x <= rtol)` as in the numpy check
            if not finite or (balances and not (relative[n] <= rtol)):
                caught += 1
        if write_violation:
            violation[n] = 0.0 if ok else np.nan
    return caught


def screen_answers(
    torques: np.ndarray, status: np.ndarray, relative: np.ndarray, rtol: float, balances: bool, violation: np.ndarray | None
) -> int:
    """How many OK answers ``_finish``'s checks would catch: τ (N, r) not finite, or, where ``balances``, a
    ``relative`` residual not ≤ ``rtol``. With ``violation`` (N,), it is also filled with 0 where the status is OK
    and NaN elsewhere (the limit violation of an unlimited problem), valid when nothing was caught."""
    target = violation if violation is not None else np.empty(0)
    return int(_screen(torques, status, relative, float(rtol), bool(balances), target, violation is not None))


@warm_up
def _compile_screen() -> None:
    torques, relative = np.zeros((2, 3)), np.zeros(2)
    status = np.zeros(2, dtype=np.int8)
    screen_answers(torques, status, relative, 1e-9, True, np.empty(2))
    screen_answers(torques, status, relative, 1e-9, False, None)

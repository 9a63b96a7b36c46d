"""The result of a distributor: torques, per-instance status and checks."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.problem import Array


class Status(enum.IntEnum):
    """Outcome of one instance.

    The status array of a :class:`Distribution` holds these codes as small
    integers, so ``distribution.status == Status.OK`` works element-wise.
    """

    OK = 0
    """τ was computed and balances w (eq. 7) within the method's tolerance."""
    SINGULAR = 1
    """rank Γ < d, or the method's own primary set is singular: no nonsingular primary set."""
    INFEASIBLE = 2
    """The torque limits cannot balance w."""
    INVALID = 3
    """A non-finite number in the instance's Γ, w or limits."""
    FAILED = 4
    """A solver error, a time-out or an answer that failed the re-check; the message is kept."""


def blank_texts(size: int) -> npt.NDArray[np.object_]:
    """An object array of ``size`` empty strings (about 3× faster than ``np.full(size, "", dtype=object)``)."""
    texts = np.empty(size, dtype=object)
    texts.fill("")
    return texts


@dataclass(frozen=True)
class Distribution:
    """Torques for a batch of problems, with per-instance status and checks.

    Attributes
    ----------
    torques : Array
        τ, shape (..., r); NaN where the status has no solution.
    status : ndarray of int8
        Shape (...): :class:`Status` codes.
    residual : Array
        Shape (...): ‖Γᵀτ − w‖∞ (eq. 7), computed from the problem data here,
        never taken from a solver. NaN where τ is NaN.
    relative_residual : Array
        Shape (...): residual / (‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼ τᵢ|), the scale at which
        floating-point evaluation of Γᵀτ − w itself errs.
    limit_violation : Array
        Shape (...): the largest amount by which τ leaves [lower, upper]
        (0 inside, and 0 when no limits were given).
    messages : ndarray of object
        Shape (...): a message per instance ('' where there is none), e.g.
        the solver's text for ``FAILED``.
    info : dict
        Whatever the method exposes: per-instance arrays with leading shape
        (...) (e.g. ``weights`` of the primary sets, ``solver_status``,
        ``iterations``), and metadata (e.g. ``primary_sets`` labels).
    """

    torques: Array
    status: npt.NDArray[np.int8]
    residual: Array
    relative_residual: Array
    limit_violation: Array
    messages: npt.NDArray[np.object_]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> npt.NDArray[np.bool_]:
        """Mask of the instances with status ``OK``."""
        return self.status == Status.OK

    def status_counts(self) -> dict[str, int]:
        """Number of instances of each status, by name (every status listed)."""
        return {status.name: int(np.count_nonzero(self.status == status)) for status in Status}

    def all_ok(self) -> bool:
        """Whether every instance has status ``OK``."""
        return bool(np.all(self.status == Status.OK))

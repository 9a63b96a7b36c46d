"""The result of a distributor: torques, per-instance status and checks."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from math import prod
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from distributors.core.problem import Array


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
    UNBALANCED = 5
    """τ was computed by a formula that does not balance w (Γᵀτ = w fails beyond the tolerance: eq. 15 as printed, a
    method without ``balances_wrench``). τ and its residual are kept, for comparison; such an answer is not OK, so it
    enters no ranking, share or star."""


STATUS_NAMES = np.array([member.name for member in Status])
"""The name of each status code, indexed by the code (``STATUS_NAMES[distribution.status]``)."""


def blank_texts(size: int) -> npt.NDArray[np.object_]:
    """An object array of ``size`` empty strings (about 3× faster than ``np.full(size, "", dtype=object)``)."""
    texts = np.empty(size, dtype=object)
    texts.fill("")
    return texts


class PendingTexts:
    """The messages of a batch, kept as the entries written until someone reads them.

    Most batches have no message at all, yet an object array of N empty
    strings costs about 2 ns per instance to fill, which is a third of what a
    d = 2 closed form costs. A compiled path hands this to
    :class:`Distribution` instead; :attr:`Distribution.messages` builds the
    array on its first read (:meth:`materialized`) and keeps it, so every
    read sees the same array, and in-place changes to it last.

    It takes exactly the writes the solve path makes: ``texts[index] = value``
    with an integer, an integer array or a boolean mask, and a string or an
    array of strings (both are copied, so later changes to them do not leak
    in), and ``reshape`` to the caller's batch shape.
    """

    __slots__ = ("shape", "_writes")

    def __init__(self, size: int, *, shape: tuple[int, ...] | None = None, writes: tuple = ()) -> None:
        self.shape = (size,) if shape is None else tuple(shape)
        self._writes: list[tuple[Any, Any]] = list(writes)

    @property
    def size(self) -> int:
        """Number of instances."""
        return prod(self.shape)

    def __len__(self) -> int:
        return self.shape[0]

    def __setitem__(self, index: Any, value: Any) -> None:
        if len(self.shape) != 1:
            raise TypeError(f"PendingTexts takes writes only while flat; its shape is {self.shape}")
        index = np.array(index, copy=True) if isinstance(index, np.ndarray) else index
        value = np.array(value, dtype=object, copy=True) if isinstance(value, np.ndarray) else value
        self._writes.append((index, value))

    def reshape(self, shape: tuple[int, ...] | int) -> PendingTexts:
        """The same messages in the batch ``shape`` (of the same size)."""
        shape = (shape,) if isinstance(shape, int | np.integer) else tuple(shape)
        if prod(shape) != self.size:
            raise ValueError(f"cannot reshape {self.size} messages into shape {shape}")
        return PendingTexts(self.size, shape=shape, writes=tuple(self._writes))

    def materialized(self) -> npt.NDArray[np.object_]:
        """The object array: '' everywhere but the entries written, in the order they were written."""
        texts = blank_texts(self.size)
        for index, value in self._writes:
            texts[index] = value
        return texts.reshape(self.shape)


MessageTexts = npt.NDArray[np.object_] | PendingTexts
"""What the solve path writes messages into: an object array, or :class:`PendingTexts` until read."""


class _MessagesField:
    """:attr:`Distribution.messages`: an object array, built from :class:`PendingTexts` on the first read and kept."""

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = f"_{name}"

    def __get__(self, instance: Any, owner: type | None = None) -> npt.NDArray[np.object_]:
        if instance is None:
            raise AttributeError("messages has no default")  # a dataclass field without a default
        texts = instance.__dict__[self._slot]
        if isinstance(texts, PendingTexts):
            texts = texts.materialized()
            instance.__dict__[self._slot] = texts
        return texts

    def __set__(self, instance: Any, value: Any) -> None:
        instance.__dict__[self._slot] = value  # only the dataclass's __init__ gets here: the instance is frozen


@dataclass(frozen=True)
class SolverReport:
    """Per instance, what the backend of a solver-backed method said; shape (...) like the statuses.

    The harness counts "correct when it said solved" from these fields; a
    closed form has no report (``Distribution.solver`` is None).

    Attributes
    ----------
    claimed_solved : ndarray of bool
        The backend (or the method's own fast path) returned the instance as solved.
    solver_status : ndarray of object
        The backend's own status text ('' where no backend ran).
    iterations : ndarray of int64
        Iterations of whatever answered, where reported (-1 elsewhere).
    wall_time : ndarray of float
        Seconds spent on the instance (NaN where not measured).
    """

    claimed_solved: npt.NDArray[np.bool_]
    solver_status: npt.NDArray[np.object_]
    iterations: npt.NDArray[np.int64]
    wall_time: Array

    FIELDS: ClassVar[tuple[str, ...]] = ("claimed_solved", "solver_status", "iterations", "wall_time")

    @classmethod
    def blank(cls, size: int) -> SolverReport:
        """A report of ``size`` instances where nothing was claimed, said, counted or timed."""
        return cls(
            claimed_solved=np.zeros(size, dtype=bool),
            solver_status=blank_texts(size),
            iterations=np.full(size, -1, dtype=np.int64),
            wall_time=np.full(size, np.nan),
        )

    def put(self, index: npt.NDArray[np.intp], other: SolverReport) -> None:
        """Write ``other``'s instances into this report at ``index`` (in place)."""
        for name in self.FIELDS:
            getattr(self, name)[index] = getattr(other, name)

    def reshaped(self, shape: tuple[int, ...]) -> SolverReport:
        """The same report with the instance axis reshaped to ``shape``."""
        return SolverReport(**{name: getattr(self, name).reshape(shape) for name in self.FIELDS})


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
        the solver's text for ``FAILED``. The compiled paths build this array
        on its first read (:class:`PendingTexts`); every read gives the same
        array.
    info : dict
        Whatever else the method exposes: per-instance arrays with leading
        shape (...) (e.g. ``weights`` of the primary sets, ``peak``), and
        metadata (e.g. ``primary_sets`` labels).
    solver : SolverReport or None
        Solver-backed methods: per instance, what the backend said (None
        for closed forms).
    cone_violation : Array or None
        Shape (...): given friction cones, the largest amount (a force) by
        which a contact force leaves its exact cone (0 inside, NaN where τ is
        NaN); None without cones.
    """

    torques: Array
    status: npt.NDArray[np.int8]
    residual: Array
    relative_residual: Array
    limit_violation: Array
    messages: npt.NDArray[np.object_] = _MessagesField()  # type: ignore[assignment]
    info: dict[str, Any] = field(default_factory=dict)
    solver: SolverReport | None = None
    cone_violation: Array | None = None

    @property
    def ok(self) -> npt.NDArray[np.bool_]:
        """Mask of the instances with status ``OK``."""
        return self.status == Status.OK

    @property
    def status_names(self) -> npt.NDArray[np.str_]:
        """The statuses by name ('OK', 'INFEASIBLE', …), in the batch's shape: what ``status`` holds as codes."""
        return STATUS_NAMES[self.status]

    @property
    def answered(self) -> npt.NDArray[np.bool_]:
        """Mask of the instances that carry a τ: ``OK``, and ``UNBALANCED`` (a τ that does not balance w)."""
        return (self.status == Status.OK) | (self.status == Status.UNBALANCED)

    def status_counts(self) -> dict[str, int]:
        """Number of instances of each status, by name (every status listed)."""
        return {status.name: int(np.count_nonzero(self.status == status)) for status in Status}

    def all_ok(self) -> bool:
        """Whether every instance has status ``OK``."""
        return bool(np.all(self.status == Status.OK))

"""Validation and broadcasting of force-distribution problems.

A problem is Γ of shape (..., r, d) (row i belongs to actuator i, the inverse
rate kinematics of eq. (4)), a wrench w of shape (..., d) and optional torque
limits of shape (..., r). A solution τ satisfies Γᵀτ = w (eq. 7).

Everything here works on the flattened batch: the leading dimensions of all
inputs are broadcast together and flattened to one axis of length N, so that a
distributor sees Γ (N, r, d), w (N, d), lower and upper (N, r).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from distributors.core.errors import InvalidProblemError
from distributors.core.rows import row_all, row_any
from distributors.core.types import Array, ArrayLike

if TYPE_CHECKING:
    from distributors.geometry.cones import FrictionCones


def _as_float_array(value: ArrayLike, name: str) -> Array:
    array = np.asarray(value)
    if array.dtype == object:
        try:
            array = array.astype(np.float64)
        except (TypeError, ValueError) as error:
            raise InvalidProblemError(
                f"{name} must be numeric; got an object array that cannot be converted to float ({error})"
            ) from None
    if np.issubdtype(array.dtype, np.complexfloating):
        raise InvalidProblemError(f"{name} must be real; got dtype {array.dtype}")
    if not (np.issubdtype(array.dtype, np.number) or array.dtype == np.bool_):
        raise InvalidProblemError(f"{name} must be numeric; got dtype {array.dtype}")
    return array.astype(np.float64, copy=False)


@dataclass(frozen=True)
class ForceProblem:
    """A flattened, validated batch of force-distribution problems.

    Attributes
    ----------
    gamma : Array
        Γ, shape (N, r, d).
    wrench : Array
        w, shape (N, d).
    lower, upper : Array or None
        Torque limits, shape (N, r); ``None`` when not given. Entries may be
        ±inf (no limit on that side).
    valid : ndarray of bool
        Shape (N,): every entry of the instance is usable (finite Γ and w,
        no NaN limit, no lower = +inf or upper = -inf).
    batch_shape : tuple of int
        The broadcast leading shape of the inputs; N = prod(batch_shape).
    flat_index : ndarray of int
        Shape (N,): position of each instance in the flattened batch. Equal to
        ``arange(N)`` for a full problem (made when first asked for); a subset
        keeps its original indices so that order-dependent distributors can
        find trajectory boundaries.
    cones : FrictionCones or None
        The point contacts' friction cones (:mod:`distributors.geometry.cones`), one
        batch entry per instance; ``None`` when there are none.
    """

    gamma: Array
    wrench: Array
    lower: Array | None
    upper: Array | None
    valid: npt.NDArray[np.bool_]
    batch_shape: tuple[int, ...]
    positions: npt.NDArray[np.intp] | None = None
    """A subset's positions in the full batch; None for a full problem (``flat_index`` is then ``arange(N)``)."""
    cones: FrictionCones | None = None

    @property
    def flat_index(self) -> npt.NDArray[np.intp]:
        """Shape (N,): the position of each instance in the flattened batch (see the class docstring)."""
        return np.arange(self.size, dtype=np.intp) if self.positions is None else self.positions

    @property
    def size(self) -> int:
        """Number of instances N."""
        return int(self.gamma.shape[0])

    @property
    def n_actuators(self) -> int:
        """r, the number of actuators (rows of Γ)."""
        return int(self.gamma.shape[1])

    @property
    def task_dim(self) -> int:
        """d, the dimension of the task space (columns of Γ)."""
        return int(self.gamma.shape[2])

    @property
    def has_limits(self) -> bool:
        """Whether any finite torque limit is present."""
        return any(bound is not None and bool(np.isfinite(bound).any()) for bound in (self.lower, self.upper))

    def subset(self, index: npt.NDArray[np.intp]) -> ForceProblem:
        """The sub-batch at positions ``index`` of this problem: the problem itself where ``index`` is every position
        in order (its arrays are read-only, so nothing is copied for a whole batch), else a copy."""
        if index.size == self.size and np.array_equal(index, np.arange(self.size)):
            return self
        return replace(
            self,
            gamma=self.gamma[index],
            wrench=self.wrench[index],
            lower=None if self.lower is None else self.lower[index],
            upper=None if self.upper is None else self.upper[index],
            valid=self.valid[index],
            positions=self.flat_index[index],
            cones=None if self.cones is None else self.cones.subset(index),
        )


def _flat_view(array: Array, full_shape: tuple[int, ...], flat_shape: tuple[int, ...]) -> Array:
    """``array`` broadcast to ``full_shape`` and flattened to ``flat_shape``: a read-only view when no copy is
    needed, else a read-only copy. Read-only, so that no method can write into the caller's arrays."""
    flat = np.broadcast_to(array, full_shape).reshape(flat_shape)
    if flat.flags.writeable:
        flat = flat.view()
        flat.flags.writeable = False
    return flat


def usable_numbers(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> npt.NDArray[np.bool_]:
    """Per instance: finite Γ and w, no NaN limit, no lower = +inf or upper = −inf."""
    valid = row_all(np.isfinite(gamma)) & row_all(np.isfinite(wrench))
    if lower is not None:
        valid &= ~row_any(np.isnan(lower) | (lower == np.inf))
    if upper is not None:
        valid &= ~row_any(np.isnan(upper) | (upper == -np.inf))
    return valid


def _checked_arrays(
    gamma: ArrayLike, wrench: ArrayLike, lower: ArrayLike | None, upper: ArrayLike | None
) -> tuple[Array, Array, dict[str, Array | None]]:
    """Γ, w and the limits as float arrays of consistent trailing shapes (an InvalidProblemError that names what is wrong)."""
    gamma_array = _as_float_array(gamma, "gamma")
    wrench_array = _as_float_array(wrench, "wrench")
    if gamma_array.ndim < 2:
        raise InvalidProblemError(f"gamma must have shape (..., r, d); got shape {gamma_array.shape}")
    n_actuators, task_dim = gamma_array.shape[-2:]
    if task_dim < 1:
        raise InvalidProblemError(f"gamma must have d >= 1 columns; got shape {gamma_array.shape}")
    if n_actuators < task_dim:
        raise InvalidProblemError(
            f"gamma of shape {gamma_array.shape} has r = {n_actuators} actuators "
            f"for d = {task_dim} task dimensions; a distributable problem needs r >= d"
        )
    if wrench_array.ndim < 1 or wrench_array.shape[-1] != task_dim:
        raise InvalidProblemError(
            f"wrench must have shape (..., d) with d = {task_dim} to match gamma of shape "
            f"{gamma_array.shape}; got shape {wrench_array.shape}"
        )
    bounds: dict[str, Array | None] = {}
    for name, value in (("lower", lower), ("upper", upper)):
        if value is None:
            bounds[name] = None
            continue
        bound = _as_float_array(value, name)
        if bound.ndim == 0:
            bound = np.full(n_actuators, float(bound))
        if bound.shape[-1] not in (1, n_actuators):
            raise InvalidProblemError(f"{name} must have shape (..., r) with r = {n_actuators}; got shape {bound.shape}")
        bounds[name] = bound
    return gamma_array, wrench_array, bounds


def _batch_shape(gamma: Array, wrench: Array, bounds: dict[str, Array | None]) -> tuple[int, ...]:
    """The broadcast leading shape of all inputs (an InvalidProblemError listing them when they do not broadcast)."""
    shapes = {"gamma": gamma.shape[:-2], "wrench": wrench.shape[:-1]}
    for name, bound in bounds.items():
        if bound is not None:
            shapes[name] = bound.shape[:-1]
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        described = ", ".join(f"{name} {shape}" for name, shape in shapes.items())
        raise InvalidProblemError(f"the leading (batch) dimensions do not broadcast: {described}") from None


def _check_order(lower: Array | None, upper: Array | None) -> None:
    """An InvalidProblemError naming the first entry where lower > upper."""
    if lower is None or upper is None:
        return
    with np.errstate(invalid="ignore"):
        crossed = lower > upper
    if crossed.any():
        instance, actuator = np.argwhere(crossed)[0]
        raise InvalidProblemError(
            f"lower > upper at {int(crossed.sum())} entries; first at flat instance "
            f"{int(instance)}, actuator {int(actuator)}: lower = {float(lower[instance, actuator])!r} "
            f"> upper = {float(upper[instance, actuator])!r}"
        )


def prepare_problem(
    gamma: ArrayLike,
    wrench: ArrayLike,
    lower: ArrayLike | None = None,
    upper: ArrayLike | None = None,
    *,
    defer_number_check: bool = False,
    cones: FrictionCones | None = None,
) -> ForceProblem:
    """Validate, broadcast and flatten a batch of problems.

    Parameters
    ----------
    gamma : array_like, shape (..., r, d)
        Γ of eq. (4). Requires r ≥ d ≥ 1.
    wrench : array_like, shape (..., d)
        w of eq. (7): the wrench the actuators must supply.
    lower, upper : array_like, shape (..., r) or scalar, optional
        Torque limits; ±inf means no limit on that side.
    defer_number_check : bool
        Without limits, leave ``valid`` all True for a caller whose compiled
        kernel checks the numbers in its own pass (it must otherwise call
        :func:`usable_numbers`).
    cones : FrictionCones, optional
        Friction cones of point contacts; their batch (N or 1) must match the
        flattened batch, and an instance with a non-finite map is invalid.

    Returns
    -------
    ForceProblem
        Read-only views of the inputs where no copy is needed (read-only
        copies otherwise): the caller's arrays are never written to.

    Raises
    ------
    InvalidProblemError
        Wrong number of dimensions, r < d, shapes that do not broadcast, a
        non-numeric dtype, or lower > upper somewhere. Non-finite numbers are
        *not* an error: those instances are marked invalid.
    """
    gamma_array, wrench_array, bounds = _checked_arrays(gamma, wrench, lower, upper)
    n_actuators, task_dim = gamma_array.shape[-2:]
    batch_shape = _batch_shape(gamma_array, wrench_array, bounds)
    size = int(np.prod(batch_shape, dtype=np.int64))
    gamma_flat = _flat_view(gamma_array, batch_shape + (n_actuators, task_dim), (size, n_actuators, task_dim))
    wrench_flat = _flat_view(wrench_array, batch_shape + (task_dim,), (size, task_dim))
    flat_bounds: dict[str, Array | None] = {}
    for name, bound in bounds.items():
        flat_bounds[name] = None if bound is None else _flat_view(bound, batch_shape + (n_actuators,), (size, n_actuators))
    lower_flat, upper_flat = flat_bounds["lower"], flat_bounds["upper"]
    _check_order(lower_flat, upper_flat)
    if cones is not None:
        if cones.n_actuators != n_actuators:
            raise InvalidProblemError(f"cones: force_maps have r = {cones.n_actuators} columns for gamma with r = {n_actuators}")
        cones = cones.broadcast(size)
    if defer_number_check and lower_flat is None and upper_flat is None and cones is None:
        valid = np.ones(size, dtype=bool)  # the caller's kernel checks Γ and w itself, or calls usable_numbers
    else:
        valid = usable_numbers(gamma_flat, wrench_flat, lower_flat, upper_flat)
        if cones is not None:
            valid &= cones.usable()
    return ForceProblem(
        gamma=gamma_flat,
        wrench=wrench_flat,
        lower=lower_flat,
        upper=upper_flat,
        valid=valid,
        batch_shape=tuple(int(n) for n in batch_shape),
        cones=cones,
    )


def rank_threshold(n_actuators: int, task_dim: int, rcond: float | None = None) -> float:
    """The rank threshold of :func:`~distributors.checks.rank.full_rank_mask`: ``rcond`` if given, else
    ``max(r, d) · eps`` (numpy's ``matrix_rank`` convention)."""
    return max(n_actuators, task_dim) * float(np.finfo(np.float64).eps) if rcond is None else float(rcond)

"""Bounded memory for large batches: run a distributor over slices of the batch, into preallocated outputs."""

from __future__ import annotations

import numpy as np

from distributors.core.distribution import Distribution, SolverReport
from distributors.core.distributor import Distributor
from distributors.core.problem import Array, ArrayLike

DEFAULT_CHUNK = 250_000
"""Instances per slice: small enough that a slice's temporaries stay in the tens of MB."""


def distribute_in_chunks(
    distributor: Distributor,
    gamma: ArrayLike,
    wrench: ArrayLike,
    lower: ArrayLike | None = None,
    upper: ArrayLike | None = None,
    *,
    chunk_size: int = DEFAULT_CHUNK,
) -> Distribution:
    """:meth:`Distributor.distribute` over slices of a flat batch, with the same result.

    Parameters
    ----------
    distributor : Distributor
    gamma : array_like, shape (N, r, d)
    wrench : array_like, shape (N, d) or (d,)
    lower, upper : array_like, shape (N, r), (r,) or scalar, optional
    chunk_size : int
        Instances per slice. Only the outputs and one slice's temporaries are
        held at a time besides the inputs.

    Notes
    -----
    A distributor whose answer couples the instances of a batch
    (``capabilities.needs_ordered_batch``) is run on the whole batch at once.
    Per-instance ``info`` arrays are not kept (they would cost the memory the
    slicing saves); other ``info`` entries come from the first slice. The
    :class:`~distributors.core.distribution.SolverReport`, where there is one, is kept.
    """
    gamma = np.asarray(gamma)
    if gamma.ndim != 3:
        raise ValueError(f"distribute_in_chunks takes a flat batch Γ of shape (N, r, d); got shape {gamma.shape}")
    if not (isinstance(chunk_size, int | np.integer) and chunk_size >= 1):
        raise ValueError(f"chunk_size must be a positive integer; got {chunk_size!r}")
    count = gamma.shape[0]
    if distributor.capabilities.needs_ordered_batch or count <= chunk_size:
        return distributor.distribute(gamma, wrench, lower, upper)

    def piece(value: ArrayLike | None, start: int, stop: int, batched_ndim: int) -> ArrayLike | None:
        if value is None:
            return None
        array = np.asarray(value)
        return array[start:stop] if array.ndim == batched_ndim and array.shape[0] == count else array

    outputs: dict[str, Array] = {}
    reports: dict[str, np.ndarray] = {}
    meta: dict = {}
    for start in range(0, count, chunk_size):
        stop = min(start + chunk_size, count)
        part = distributor.distribute(
            gamma[start:stop], piece(wrench, start, stop, 2), piece(lower, start, stop, 2), piece(upper, start, stop, 2)
        )
        if not outputs:
            for field in FIELDS:
                value = getattr(part, field)
                outputs[field] = np.empty((count,) + value.shape[1:], dtype=value.dtype)
            meta = {key: value for key, value in part.info.items() if not _per_instance(value, stop - start)}
            if part.solver is not None:
                reports = {name: np.empty(count, dtype=getattr(part.solver, name).dtype) for name in SolverReport.FIELDS}
        for field in FIELDS:
            outputs[field][start:stop] = getattr(part, field)
        for name, values in reports.items():
            values[start:stop] = getattr(part.solver, name)
    return Distribution(info=meta, solver=SolverReport(**reports) if reports else None, **outputs)


FIELDS = ("torques", "status", "residual", "relative_residual", "limit_violation", "messages")


def _per_instance(value: object, size: int) -> bool:
    return isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == size

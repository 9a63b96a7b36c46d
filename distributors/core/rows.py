"""Reductions over the short trailing axes of a batch, done column by column.

numpy reduces an (N, k) array along its last axis with an inner loop per
row, which costs tens of nanoseconds per row when k is small (r actuators, d
task coordinates); a loop over the k columns, each a whole-column ufunc,
costs about one. The results are those of ``np.max``/``np.sum``/``np.any``/
``np.all`` along the trailing axes (NaN propagates through the maximum as in
``np.max``; sums add the columns in order, as numpy does for fewer than eight
terms).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def _columns(values: npt.ArrayLike) -> np.ndarray:
    array = np.asarray(values)
    if array.ndim == 2:
        return array
    return array.reshape(array.shape[0], int(np.prod(array.shape[1:], dtype=np.int64)))


def row_max(values: npt.ArrayLike, initial: float | None = None) -> np.ndarray:
    """max over all but the first axis, per row (``initial`` as in ``np.max``; required when there are no columns)."""
    array = _columns(values)
    if array.shape[1] == 0:
        if initial is None:
            raise ValueError("row_max of rows without entries needs an initial value")
        return np.full(array.shape[0], initial, dtype=np.result_type(array, float))
    result = array[:, 0].copy() if initial is None else np.maximum(array[:, 0], initial)
    for column in range(1, array.shape[1]):
        np.maximum(result, array[:, column], out=result)
    return result


def row_sum(values: npt.ArrayLike) -> np.ndarray:
    """Sum over all but the first axis, per row."""
    array = _columns(values)
    result = np.zeros(array.shape[0], dtype=np.result_type(array, float))
    for column in range(array.shape[1]):
        result += array[:, column]
    return result


def row_any(mask: npt.ArrayLike) -> np.ndarray:
    """Whether any entry of each row is true."""
    array = _columns(mask)
    result = np.zeros(array.shape[0], dtype=bool)
    for column in range(array.shape[1]):
        result |= array[:, column]
    return result


def row_all(mask: npt.ArrayLike) -> np.ndarray:
    """Whether every entry of each row is true."""
    array = _columns(mask)
    result = np.ones(array.shape[0], dtype=bool)
    for column in range(array.shape[1]):
        result &= array[:, column]
    return result

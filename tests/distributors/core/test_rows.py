"""The column-by-column reductions against numpy's own."""

from __future__ import annotations

import numpy as np
import pytest

from distributors.core.rows import row_all, row_any, row_max, row_sum


@pytest.mark.parametrize("shape", [(50, 1), (50, 4), (50, 7), (30, 4, 2), (20, 6, 3)])
def test_reductions_equal_numpys(shape, rng):
    values = rng.normal(size=shape)
    values.flat[::17] = np.nan
    axes = tuple(range(1, len(shape)))
    np.testing.assert_array_equal(row_max(values), np.max(values, axis=axes))
    np.testing.assert_array_equal(row_max(values, initial=0.5), np.max(values, axis=axes, initial=0.5))
    clean = np.nan_to_num(values)
    np.testing.assert_allclose(row_sum(clean), np.sum(clean, axis=axes), rtol=1e-15, atol=1e-15)
    mask = values > 0.3
    np.testing.assert_array_equal(row_any(mask), np.any(mask, axis=axes))
    np.testing.assert_array_equal(row_all(mask), np.all(mask, axis=axes))


def test_rows_without_entries():
    empty = np.zeros((3, 0))
    np.testing.assert_array_equal(row_max(empty, initial=0.0), np.zeros(3))
    np.testing.assert_array_equal(row_sum(empty), np.zeros(3))
    np.testing.assert_array_equal(row_any(empty.astype(bool)), np.zeros(3, dtype=bool))
    np.testing.assert_array_equal(row_all(empty.astype(bool)), np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match="needs an initial value"):
        row_max(empty)


def test_no_rows():
    assert row_max(np.zeros((0, 4, 2))).shape == (0,)
    assert row_all(np.zeros((0, 3), dtype=bool)).shape == (0,)


def test_blank_texts_are_empty_strings():
    from distributors.core.distribution import blank_texts

    texts = blank_texts(4)
    assert texts.dtype == object and list(texts) == ["", "", "", ""]
    texts[1] = "changed"
    assert list(texts) == ["", "changed", "", ""]  # one array, not shared state
    assert blank_texts(0).shape == (0,)

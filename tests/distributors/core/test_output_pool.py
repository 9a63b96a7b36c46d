"""The output pool: large outputs on reused memory, never shared with an array that is alive, never stale."""

from __future__ import annotations

import gc
import threading

import numpy as np
import pytest

import distributors
from distributors.core import output_pool


@pytest.fixture
def fresh_pool():
    """An empty pool with the default limit, restored afterwards."""
    before = output_pool.pool_limit()
    output_pool.release_pool()
    yield
    output_pool.pool_limit(before)
    output_pool.release_pool()


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


def _pooled(array: np.ndarray) -> bool:
    """Whether the array's memory belongs to the pool (its chain of bases ends in a pool owner)."""
    base = array.base
    while isinstance(base, np.ndarray):
        base = base.base
    return isinstance(base, output_pool._PooledMemory)


def test_small_outputs_are_plain_arrays(fresh_pool):
    small = output_pool.empty((10, 4))
    assert not _pooled(small) and small.shape == (10, 4) and small.dtype == np.float64


def test_large_outputs_are_aligned_writeable_and_of_the_asked_type(fresh_pool):
    count = output_pool.SMALLEST // 4 + 1
    for shape, dtype in (((count, 4), np.float64), (count * 8, np.int8), ((count,), np.int32)):
        array = output_pool.empty(shape, dtype=dtype)
        assert _pooled(array)
        assert array.shape == (shape if isinstance(shape, tuple) else (shape,)) and array.dtype == dtype
        assert array.flags.writeable and array.flags.c_contiguous
        assert _address(array) % output_pool.ALIGNMENT == 0
        array[...] = 7
        assert (array == 7).all()


def test_memory_returns_only_when_every_view_is_gone(fresh_pool):
    shape = (output_pool.SMALLEST // 32 + 1, 4)
    first = output_pool.empty(shape)
    address = _address(first)
    view = first.reshape(-1)[::3]
    del first
    gc.collect()
    second = output_pool.empty(shape)
    assert _address(second) != address  # the view still reads the first block
    assert not np.shares_memory(second, view)
    del view
    gc.collect()
    third = output_pool.empty(shape)
    assert _address(third) == address  # now it is reused
    assert output_pool.pooled_bytes() == 0


def _batch(seed: int, count: int):
    rng = np.random.default_rng(seed)
    gamma, wrench = rng.normal(size=(count, 4, 2)), rng.normal(size=(count, 2))
    gamma[::7] = 0.0  # SINGULAR: τ and residuals NaN
    gamma[3::11, 0, 0] = np.nan  # INVALID
    return gamma, wrench


@pytest.mark.parametrize("name", ["mu", "r", "switch-r", "master-slave", "min-norm"])
def test_consecutive_results_neither_alias_nor_leave_stale_values(fresh_pool, name):
    """Two results held at once share no memory; a result on reused memory is the one on fresh memory, to the bit
    (the kernels write every output entry, NaN included)."""
    count = output_pool.SMALLEST // 32 + 100  # τ (count, 4) is pooled
    distributor = distributors.get(name)
    first_gamma, first_wrench = _batch(1, count)
    second_gamma, second_wrench = _batch(2, count)
    first = distributor.distribute(first_gamma, first_wrench)
    kept = first.torques.copy()
    second = distributor.distribute(second_gamma, second_wrench)
    for field in ("torques", "status", "residual", "relative_residual", "limit_violation"):
        assert not np.shares_memory(getattr(first, field), getattr(second, field)), field
    np.testing.assert_array_equal(first.torques, kept)
    reused_at = _address(first.torques)
    del first
    gc.collect()
    again = distributor.distribute(second_gamma, second_wrench)
    assert _address(again.torques) == reused_at
    output_pool.pool_limit(0)
    unpooled = distributor.distribute(second_gamma, second_wrench)
    assert _pooled(again.torques) and not _pooled(unpooled.torques)
    for field in ("torques", "status", "residual", "relative_residual", "limit_violation"):
        np.testing.assert_array_equal(getattr(again, field), getattr(unpooled, field), err_msg=field)
    assert (again.status != distributors.Status.OK).any()


def test_the_limit_drops_the_least_recently_used_sizes(fresh_pool):
    unit = output_pool.SMALLEST
    kept_sizes = [unit + 8 * k + output_pool.ALIGNMENT for k in (1, 2, 3)]
    output_pool.pool_limit(sum(kept_sizes))  # room for three of the four
    arrays = [output_pool.empty(unit + 8 * k, dtype=np.uint8) for k in range(4)]
    addresses = [_address(array) for array in arrays]
    for k in range(4):  # given back in this order
        arrays[k] = None
    # the first size given back was dropped to make room for the fourth; the other three are kept
    assert output_pool.pooled_bytes() == sum(kept_sizes)
    taken = [output_pool.empty(unit + 8 * k, dtype=np.uint8) for k in (1, 2, 3)]
    assert [_address(array) for array in taken] == addresses[1:]
    assert output_pool.pooled_bytes() == 0


def test_a_zero_limit_turns_pooling_off_and_a_bad_one_is_named(fresh_pool):
    kept = output_pool.empty(output_pool.SMALLEST, dtype=np.uint8)
    del kept
    gc.collect()
    assert output_pool.pooled_bytes() > 0
    assert output_pool.pool_limit(0) == 0 and output_pool.pooled_bytes() == 0
    assert not _pooled(output_pool.empty(output_pool.SMALLEST * 4, dtype=np.uint8))
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match=repr(bad).replace(".", r"\.")):
            output_pool.pool_limit(bad)


def test_threads_taking_and_giving_back_keep_the_books(fresh_pool):
    failures: list[BaseException] = []

    def churn(seed: int) -> None:
        rng = np.random.default_rng(seed)
        try:
            for _ in range(200):
                array = output_pool.empty(output_pool.SMALLEST + 64 * int(rng.integers(4)), dtype=np.uint8)
                array[:] = seed
                if not (array == seed).all():  # another thread wrote into memory this one holds
                    raise AssertionError("a pooled block was handed out twice")
        except BaseException as error:  # noqa: BLE001 - reported by the main thread
            failures.append(error)

    threads = [threading.Thread(target=churn, args=(seed,)) for seed in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    gc.collect()
    assert not failures
    assert 0 <= output_pool.pooled_bytes() <= output_pool.pool_limit()


def test_paused_hands_out_fresh_memory_and_keeps_what_the_pool_holds(fresh_pool):
    size = output_pool.SMALLEST
    kept = output_pool.empty(size, dtype=np.uint8)
    address = _address(kept)
    del kept
    gc.collect()
    held = output_pool.pooled_bytes()
    with output_pool.paused():
        with output_pool.paused():  # nested: still paused after the inner one ends
            pass
        fresh = output_pool.empty(size, dtype=np.uint8)
        assert not _pooled(fresh) and output_pool.pooled_bytes() == held
    again = output_pool.empty(size, dtype=np.uint8)
    assert _pooled(again) and _address(again) == address

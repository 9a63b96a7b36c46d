"""Reused memory for the large outputs of batched calls: τ, status, residuals, limit violation.

Why: a batched ``distribute`` on 10⁶ instances returns some 60 MB of fresh arrays. When the caller drops the
result, the C allocator gives most of that memory back to the operating system (glibc trims the top of its
heap once more than about 64 MB lie free there, and allocations of more than 32 MiB are unmapped at once),
so the next call's outputs start on fresh pages, each faulted in and zeroed by the kernel. On the 2-core
virtual machine of ``bench perf`` that cost about as much as the closed form's own arithmetic (29–31 against
17–19 ns per (4, 2) instance of ``mu``, in alternating runs with glibc's trimming on and off). Here the
memory of an output that is no longer referenced anywhere goes back to a small pool, and the next output of
the same size reuses it, as the caching allocators of GPU array libraries do.

How: :func:`empty` returns an array whose ``base`` is a :class:`_PooledMemory` owner. Every view of that
array (reshapes, slices) keeps it, and so the owner, alive through its chain of bases, so the owner dies,
and its memory returns to the pool, only when the last array that could read it is gone. An output is
never shared with another that is alive. The pool keeps at most :func:`pool_limit` bytes (256 MiB unless
changed; 0 turns it off), dropping the sizes used least recently first; arrays under :data:`SMALLEST` bytes
come from ``np.empty`` as usual.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import numpy.typing as npt

SMALLEST = 1 << 20
"""Outputs of fewer bytes come from ``np.empty``: the allocator keeps and reuses small blocks itself."""

ALIGNMENT = 64
"""Byte alignment of every pooled array (a cache line, and the widest vector register)."""

DEFAULT_LIMIT = 256 << 20


class _Pool:
    """Blocks of raw memory, by size, that no array references any more."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.paused = 0
        self.cached = 0
        self.free: OrderedDict[int, list[np.ndarray]] = OrderedDict()
        self.lock = threading.RLock()  # an owner may die (and give back) in a collection inside take()

    def take(self, nbytes: int) -> np.ndarray:
        with self.lock:
            blocks = self.free.get(nbytes)
            if blocks:
                block = blocks.pop()
                if not blocks:
                    del self.free[nbytes]
                self.cached -= block.nbytes
                return block
        return np.empty(nbytes + ALIGNMENT, dtype=np.uint8)

    def give_back(self, block: np.ndarray) -> None:
        with self.lock:
            if block.nbytes > self.limit:
                return
            while self.cached + block.nbytes > self.limit:  # drop the least recently used sizes first
                _, oldest = next(iter(self.free.items()))
                self.cached -= oldest.pop().nbytes
                if not oldest:
                    self.free.popitem(last=False)
            self.free.setdefault(block.nbytes - ALIGNMENT, []).append(block)
            self.free.move_to_end(block.nbytes - ALIGNMENT)
            self.cached += block.nbytes

    def release(self) -> None:
        with self.lock:
            self.free.clear()
            self.cached = 0


_POOL = _Pool(DEFAULT_LIMIT)


class _PooledMemory:
    """The owner of one pooled array's memory: numpy's ``base`` of the array and of all its views."""

    __slots__ = ("__array_interface__", "block")

    def __init__(self, block: np.ndarray, shape: tuple[int, ...], dtype: np.dtype) -> None:
        self.block = block
        address = block.ctypes.data
        start = address + (-address) % ALIGNMENT
        self.__array_interface__ = {"data": (start, False), "shape": shape, "typestr": dtype.str, "version": 3}

    def __del__(self) -> None:
        try:
            _POOL.give_back(self.block)
        except (NameError, AttributeError, TypeError):  # the interpreter is shutting down and the module is gone
            pass


def empty(shape: int | tuple[int, ...], dtype: npt.DTypeLike = np.float64) -> np.ndarray:
    """An uninitialised, writeable, C-contiguous array, like ``np.empty``, on pooled memory if it is large.

    Parameters
    ----------
    shape : int or tuple of int
    dtype : dtype, default float64
        A dtype without object references (an object array is never pooled: it comes from ``np.empty``).

    Returns
    -------
    ndarray
        Aligned to :data:`ALIGNMENT` bytes when pooled. Its memory returns to the pool when this array and
        every view of it are gone.
    """
    shape = (shape,) if isinstance(shape, int | np.integer) else tuple(shape)
    dtype = np.dtype(dtype)
    nbytes = math.prod(shape) * dtype.itemsize  # a tenth of np.prod's cost: small calls pay for this test only
    if nbytes < SMALLEST or dtype.hasobject or _POOL.limit < nbytes or _POOL.paused:
        return np.empty(shape, dtype=dtype)
    return np.asarray(_PooledMemory(_POOL.take(nbytes), shape, dtype))


def pool_limit(limit: int | None = None) -> int:
    """The pool's limit in bytes; with ``limit``, set it first (0 turns pooling off and frees what is kept).

    Raises
    ------
    ValueError
        ``limit`` negative or not an integer.
    """
    if limit is not None:
        if not isinstance(limit, int | np.integer) or isinstance(limit, bool) or limit < 0:
            raise ValueError(f"the pool's limit must be a whole number of bytes >= 0; got {limit!r}")
        with _POOL.lock:
            _POOL.limit = int(limit)
            if _POOL.cached > _POOL.limit:
                _POOL.release()
    return _POOL.limit


@contextmanager
def paused() -> Iterator[None]:
    """Within it, :func:`empty` hands out fresh memory (``np.empty``), and the pool keeps what it holds: for
    measuring what the pool saves (``bench perf``) without emptying it."""
    with _POOL.lock:
        _POOL.paused += 1
    try:
        yield
    finally:
        with _POOL.lock:
            _POOL.paused -= 1


def release_pool() -> int:
    """Free the memory the pool keeps (arrays still in use are untouched); returns the bytes it kept."""
    with _POOL.lock:
        kept = _POOL.cached
        _POOL.release()
    return kept


def pooled_bytes() -> int:
    """Bytes the pool keeps now, ready for reuse."""
    return _POOL.cached

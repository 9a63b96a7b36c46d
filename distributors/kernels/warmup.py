"""The warm-ups of the compiled kernels: each kernel module registers one, :func:`compile_all` runs them all."""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import os
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import typeof


@dataclass(frozen=True)
class Scope:
    """Which specialisations the warm-ups compile: every one (:data:`EVERYTHING`), or those a run needs.

    The compiled d = 2 closed forms are specialised on r (fixed loop bounds) and on the block size (one instance
    per call for :meth:`~distributors.core.distributor.Distributor.prepare`); a run of cases with known shapes needs
    only its own r and no single-instance kernels, which saves most of a cold compilation.

    Attributes
    ----------
    shapes : frozenset of (r, d), or None
        The shapes of the batches to be distributed; None: the shapes the warm-ups name (r = 3 and 4 at d = 2).
    prepared_calls : bool
        Whether to compile the single-instance kernels of ``prepare`` too.
    """

    shapes: frozenset[tuple[int, int]] | None = None
    prepared_calls: bool = True

    def sizes(self, task_dim: int, default: tuple[int, ...]) -> tuple[int, ...]:
        """The r to compile for batches of this d: ``default`` unless the scope names its shapes."""
        if self.shapes is None:
            return default
        return tuple(sorted({n_actuators for n_actuators, dim in self.shapes if dim == task_dim}))

    def covers(self, other: Scope) -> bool:
        """Whether compiling this scope compiles everything ``other`` asks for."""
        if self.shapes is None:
            return self.prepared_calls or not other.prepared_calls
        return other.shapes is not None and other.shapes <= self.shapes and (self.prepared_calls or not other.prepared_calls)


EVERYTHING = Scope()
"""Every specialisation the warm-ups know (what :func:`compile_all` compiles by default)."""

_WARM_UPS: dict[str, Callable[..., None]] = {}


def warm_up(function: Callable[..., None]) -> Callable[..., None]:
    """Register ``function`` as the warm-up of its kernel module: it calls every kernel once.

    It takes no argument, or one: the :class:`Scope` to compile (a warm-up whose kernels do not depend on the shapes
    ignores it)."""
    _WARM_UPS[f"{function.__module__}.{function.__qualname__}"] = function
    return function


def _run(function: Callable[..., None], scope: Scope) -> None:
    if inspect.signature(function).parameters:
        function(scope)
    else:
        function()


def compile_all(scope: Scope = EVERYTHING) -> None:
    """Compile every registered kernel now (e.g. once, before forking worker processes that then share them).

    Each kernel module registers a warm-up that calls each of its kernels on
    a tiny input of every type signature the distributors use (within ``scope``). Kernels are
    cached on disk after their first compilation, so this is quick after the
    first run on a machine.
    """
    for function in list(_WARM_UPS.values()):
        _run(function, scope)


def registered() -> list[str]:
    """The qualified names of the registered warm-ups."""
    return list(_WARM_UPS)


def run_warm_up(name: str, scope: Scope = EVERYTHING) -> None:
    """Run the registered warm-up ``name`` (one of :func:`registered`): compile, or load, its module's kernels."""
    _run(_WARM_UPS[name], scope)


def d2_example(n_actuators: int) -> np.ndarray:
    """A full-rank Γ (1, r, 2) of r unit rows at angles kπ/r: what a d = 2 warm-up compiles its kernels on."""
    angles = np.arange(n_actuators) * np.pi / n_actuators
    return np.stack([np.cos(angles), np.sin(angles)], axis=1)[None]


def read_only(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Read-only views of ``arrays``: numba compiles a kernel apart for read-only inputs, and the distributors
    hand their kernels the read-only views that :func:`~distributors.core.problem.prepare_problem` makes."""
    views = []
    for array in arrays:
        view = array.view()
        view.flags.writeable = False
        views.append(view)
    return tuple(views)


def direct_entry(dispatcher: Any, *examples: Any) -> Callable[..., Any]:
    """The compiled entry point of the numba ``dispatcher`` for the argument types of ``examples`` (compiled, or loaded
    from the cache, here), else the dispatcher itself.

    A dispatcher call first finds the types of its arguments and the specialisation for them (about 0.25 µs and
    50 ns an array); the entry point unboxes them as the specialisation's types directly. So a caller may use it only
    where every argument has the examples' types at every call (dtype, number of dimensions, layout): its own buffers,
    and inputs it has checked to be C-contiguous float64 arrays of fixed shapes. A read-only array in place of a
    writeable one is read as it is (a kernel that never writes it is not affected). The prepared calls' fast paths,
    which pay it on every control cycle, use it; where numba does not offer the entry point, the dispatcher is used.
    """
    try:
        signature = tuple(typeof(example) for example in examples)
        if signature not in dispatcher.overloads:
            dispatcher.compile(signature)
        return dispatcher.overloads[signature].entry_point
    except Exception:  # noqa: BLE001 - an internal of numba's that a version may lack: the dispatcher is always right
        return dispatcher


def kernel_inputs(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """``arrays`` as C-contiguous float64 and read-only, whatever they were: the form the closed forms' batch kernels
    (d = 2 averages, single sets, minimum norm; any-d minimum norm and μ sums) are given.

    Numba compiles a kernel once per combination of writable and read-only arguments. ``distribute`` hands over
    read-only views, but a wrench broadcast over the points (one load for a whole case) is copied to contiguous
    memory and so came out writable beside a read-only Γ: a combination no warm-up had compiled, which each worker
    compiled for seconds on a fresh machine. Read-only throughout, there is one.
    """
    return read_only(*(np.ascontiguousarray(array, dtype=np.float64) for array in arrays))


CACHE_VARIABLE = "DISTRIBUTORS_KERNEL_CACHE"
"""The environment variable that names the folder of the kernels' cache (default: the user's cache folder)."""


def user_cache_root() -> Path:
    """Where the compiled kernels are cached unless :data:`CACHE_VARIABLE` says otherwise: ``$XDG_CACHE_HOME`` (else
    ``~/.cache``) ``/closed-chain-force-bench/kernels``, outside the source tree, so that a checkout stays clean and a
    read-only install still caches."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "closed-chain-force-bench" / "kernels"


def _cache_folder() -> str | None:
    """Where the kernels' numba cache lives: a folder named after a hash of every source file of this package.

    Numba's on-disk cache notices a change in the file that defines a kernel,
    but not in a helper that the kernel calls from another module (say
    ``d2_blocks.open_block``): a cached kernel would keep the old helper. With the
    folder named after all the sources, any change starts a fresh cache. The folder is under
    ``$DISTRIBUTORS_KERNEL_CACHE`` when set, else :func:`user_cache_root`; if that cannot be written, under the
    system's temporary folder. None (numba's own choice) when the user set ``NUMBA_CACHE_DIR``.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join(path.read_bytes() for path in sorted(here.rglob("*.py")))).hexdigest()[:16]
    root = Path(os.environ[CACHE_VARIABLE]) if os.environ.get(CACHE_VARIABLE) else user_cache_root()
    try:
        root.mkdir(parents=True, exist_ok=True)
        writable = os.access(root, os.W_OK)
    except OSError:
        writable = False
    if not writable:
        root = Path(tempfile.gettempdir()) / "distributors-kernels"
    return str(root / f"numba-{digest}")


CACHE_FOLDER = _cache_folder()


@contextlib.contextmanager
def kernel_cache() -> Iterator[None]:
    """Within it, ``@njit(cache=True)`` caches into :data:`CACHE_FOLDER` (decorate the kernels of this package inside it)."""
    import numba.core.config as config

    if CACHE_FOLDER is None:
        yield
        return
    previous = config.CACHE_DIR
    config.CACHE_DIR = CACHE_FOLDER
    try:
        yield
    finally:
        config.CACHE_DIR = previous

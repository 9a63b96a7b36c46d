"""Messages built on first read: the same array as writing them eagerly, read once and kept, independent of later edits."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import distributors
from distributors.core.distribution import Distribution, PendingTexts, Status, blank_texts


def _write_both(rng: np.random.Generator, size: int) -> tuple[PendingTexts, np.ndarray]:
    """The same random writes (an int, an int array, a mask; a string or an array of strings; overlapping) on both."""
    pending, eager = PendingTexts(size), blank_texts(size)
    for step in range(12):
        kind = step % 3
        if kind == 0:
            index = int(rng.integers(size))
            value = f"one {step}"
        elif kind == 1:
            index = rng.choice(size, size=5, replace=False)
            value = np.array([f"many {step}.{j}" for j in range(5)], dtype=object) if step % 2 else f"same {step}"
        else:
            index = rng.random(size) < 0.3
            value = f"masked {step}"
        pending[index] = value
        eager[index] = value
    return pending, eager


@pytest.mark.parametrize("seed", range(5))
def test_pending_writes_give_the_array_the_same_writes_give(seed):
    pending, eager = _write_both(np.random.default_rng(seed), 40)
    built = pending.materialized()
    assert built.dtype == object and built.shape == (40,)
    np.testing.assert_array_equal(built, eager)
    np.testing.assert_array_equal(pending.reshape((5, 8)).materialized(), eager.reshape(5, 8))


def test_written_indices_and_texts_are_copied():
    pending = PendingTexts(6)
    index, texts = np.array([1, 4]), np.array(["a", "b"], dtype=object)
    pending[index] = texts
    index[:] = 0
    texts[:] = "changed"
    np.testing.assert_array_equal(pending.materialized(), np.array(["", "a", "", "", "b", ""], dtype=object))


def test_bad_reshapes_and_writes_after_reshaping_are_named():
    pending = PendingTexts(6)
    with pytest.raises(ValueError, match=r"6 messages into shape \(4,\)"):
        pending.reshape(4)
    with pytest.raises(TypeError, match=r"shape is \(2, 3\)"):
        pending.reshape((2, 3))[0] = "x"


def _distribution(messages) -> Distribution:
    size = 4
    return Distribution(
        torques=np.zeros((size, 2)),
        status=np.zeros(size, dtype=np.int8),
        residual=np.zeros(size),
        relative_residual=np.zeros(size),
        limit_violation=np.zeros(size),
        messages=messages,
    )


def test_messages_are_built_once_kept_and_survive_pickling():
    pending = PendingTexts(4)
    pending[2] = "late"
    distribution = _distribution(pending)
    first = distribution.messages
    assert distribution.messages is first  # one array, not one per read
    first[0] = "edited"  # an in-place change lasts, as on an eager array
    np.testing.assert_array_equal(distribution.messages, np.array(["edited", "", "late", ""], dtype=object))
    unread = _distribution(pending.reshape((2, 2)))
    copied = pickle.loads(pickle.dumps(unread))
    np.testing.assert_array_equal(copied.messages, np.array([["", ""], ["late", ""]], dtype=object))
    with pytest.raises(AttributeError):
        unread.messages = blank_texts(4)  # frozen, like every other field
    eager = _distribution(np.array(["a", "", "", "b"], dtype=object))
    np.testing.assert_array_equal(eager.messages, ["a", "", "", "b"])


@pytest.mark.parametrize("name", ["mu", "r", "switch-mu", "switch-r", "master-slave", "min-norm", "eq15-as-printed"])
def test_compiled_messages_follow_from_the_inputs(name):
    """The d = 2 compiled paths: '' where OK, the invalid-entry text exactly where an input is not finite, the
    rank text where Γ is zero (min-norm, which solves rank-deficient instances, adds why it found no τ), in the
    caller's batch shape."""
    rng = np.random.default_rng(7)
    gamma, wrench = rng.normal(size=(6, 50, 4, 2)), rng.normal(size=(6, 50, 2))
    gamma[1, ::7, 2, 0] = np.nan
    wrench[3, ::5, 1] = np.inf
    gamma[4, ::3] = 0.0
    result = distributors.get(name).distribute(gamma, wrench)
    not_finite = ~(np.isfinite(gamma).all(axis=(-2, -1)) & np.isfinite(wrench).all(axis=-1))
    zero = ~gamma.any(axis=(-2, -1)) & ~not_finite
    assert isinstance(result.messages, np.ndarray) and result.messages.shape == (6, 50)
    assert (result.messages[not_finite] == "non-finite entry in gamma, wrench or limits").all()
    assert (result.status[zero] == Status.SINGULAR).all() and all(
        text.startswith("rank of gamma is below d") for text in result.messages[zero]
    )
    rest = ~not_finite & ~zero
    if distributors.capabilities(name).balances_wrench:
        assert (result.status[rest] == Status.OK).all() and (result.messages[rest] == "").all()
    else:  # eq. 15 as printed: UNBALANCED wherever its dets have mixed signs, with the residual in the message
        unbalanced = result.status[rest] == Status.UNBALANCED
        assert (result.status[rest][~unbalanced] == Status.OK).all() and (result.messages[rest][~unbalanced] == "").all()
        assert all(text.startswith("unbalanced: relative equilibrium residual") for text in result.messages[rest][unbalanced])

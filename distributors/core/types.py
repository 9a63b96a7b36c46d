"""The array types of the package's signatures."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
"""The one array alias of the package: a float64 ndarray of any shape."""

ArrayLike = npt.ArrayLike
"""Anything numpy turns into an array: what the public entry points take."""

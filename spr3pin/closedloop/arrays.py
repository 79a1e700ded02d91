"""Numbers given to the generic layer's public functions: real arrays or one :class:`InputError` line."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["real_array"]


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float array; :class:`InputError` naming ``what`` for strings, booleans, ragged lists or
    anything else that is not real numbers (numpy's own TypeError/ValueError never escapes)."""
    stack, seen = [value], 0
    while stack and seen < 100_000:  # numpy turns [True, 0.5] into [1.0, 0.5] silently
        v = stack.pop()
        seen += 1
        if isinstance(v, (bool, np.bool_)):
            raise InputError(f"{what} must be real numbers, got a boolean in {str(value)[:60]}")
        if isinstance(v, (list, tuple)):
            stack.extend(v)
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"entries of type {arr.dtype}")
        return arr.astype(float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{what} must be real numbers, got {str(value)[:60]!r} ({exc})") from None

"""Which components of a twist (or a table of twists) are zero to round-off, so that no report prints or plots
round-off as a result: a symmetric machine's sideways sag, its mean rotations under its own weight.

A twist [dx dy dz dthx dthy dthz] compares translations with rotations times a length L (m, e.g. the
workspace radius): |t_i| s_i with s = (1, 1, 1, L, L, L). A component is round-off when it is below
:data:`ZERO` times the largest scaled component (of the twist, or of the whole table)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["ZERO", "cells", "footnote", "negligible", "significant"]

#: A component below this times the largest (rotations times a length) is round-off.
ZERO = 1e-6


def _scaled(values: npt.ArrayLike, length: float) -> np.ndarray:
    a = np.abs(np.asarray(values, float))
    return a * np.repeat([1.0, float(length)], 3)


def significant(mean: npt.ArrayLike, length: float) -> np.ndarray:
    """(6,) which components of a twist-like (6,) ``mean`` are above round-off: |t_i| s_i > :data:`ZERO` x the
    largest (module doc)."""
    a = _scaled(mean, length)
    return a > ZERO * a.max()


def negligible(table: npt.ArrayLike, length: float) -> np.ndarray:
    """(n, 6) which entries of a table of twists (n, 6) are round-off against the whole table's largest
    scaled entry (e.g. the rows of a map's parts: a part whose every entry is ~1e-19 is round-off, not a
    result); all False for an all-zero table (exact zeros print as zeros)."""
    a = _scaled(table, length)
    top = a.max() if a.size else 0.0
    return (a <= ZERO * top) & (a != 0.0) if top > 0.0 else np.zeros(a.shape, bool)


def footnote(length: float, kept: str = "the JSON has") -> str:
    """The line a text report prints under a table with ``~0`` entries (``kept``: what keeps the values)."""
    return (f"  (~0: below {ZERO:g} of the largest entry, rotations times {length:g} m: round-off or negligible; "
            f"{kept} the computed values)")


def cells(values: npt.ArrayLike, zero: npt.ArrayLike, width: int = 12, spec: str = ".5g") -> str:
    """``values`` as right-aligned cells of ``width`` in the format ``spec``, ``~0`` where ``zero``."""
    return "".join(f"{'~0':>{width}s}" if z else format(float(v), f">{width}{spec}") for v, z in zip(np.ravel(values), np.ravel(zero)))

"""The spring models of the 3-SPR's Pinocchio routes, by name, and their check (no Pinocchio import: the
CLI's parsers list them without loading a route)."""

from __future__ import annotations

from typing import Literal

import numpy as np

from ...errors import InputError

__all__ = ["SPRING_KINDS", "SpringKind", "check_springs"]

SpringKind = Literal["lumped", "component"]
SPRING_KINDS: tuple[str, ...] = ("lumped", "component")


def check_springs(kind: str, segments: object = 20) -> int:
    """The spring kind and the number of beam pieces per limb body, checked (InputError otherwise)."""
    if kind not in SPRING_KINDS:
        raise InputError(f"springs are one of {', '.join(SPRING_KINDS)}, not {kind!r}")
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer, float)) or int(segments) != segments \
            or segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")
    return int(segments)

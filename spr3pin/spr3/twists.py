"""Twists and wrenches at P shared by every route: the parts of Eqs. (21)-(22) and the wrench argument."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from .kinematics import as_real_array

__all__ = ["PARTS", "TwistSums", "as_wrench", "gravity_limbs_of", "gravity_of"]

#: The parts of the twist, Eqs. (21)-(22): $t,E, $t,GP, $t,GL', $t,GL''.
PARTS: tuple[str, ...] = ("external", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed")


def gravity_limbs_of(parts: dict[str, np.ndarray]) -> np.ndarray:
    """$t,GL = $t,GL' + $t,GL'' (Eq. 22) of a ``parts`` dict (PARTS -> twists). A key beyond PARTS is a
    further term of the limbs' weight that an extended model adds (the completed model's named terms,
    ``spr3pin.paper.completed.TERMS``), and is summed in too."""
    extra = [v for k, v in parts.items() if k not in PARTS]
    return parts["gravity_limbs_lumped"] + parts["gravity_limbs_distributed"] + sum(extra)


def gravity_of(parts: dict[str, np.ndarray]) -> np.ndarray:
    """$t,G = $t,GP + $t,GL (Eq. 22) of a ``parts`` dict (see :func:`gravity_limbs_of`)."""
    return parts["gravity_platform"] + gravity_limbs_of(parts)


class TwistSums:
    """The sums of Eqs. (21)-(22) over a ``parts`` dict (PARTS -> (N, 6)), for every route's result."""

    parts: dict[str, np.ndarray]

    @property
    def gravity(self) -> np.ndarray:
        """$t,G = $t,GP + $t,GL (Eq. 22, :func:`gravity_of`)."""
        return gravity_of(self.parts)

    @property
    def gravity_limbs(self) -> np.ndarray:
        """$t,GL = $t,GL' + $t,GL'' (Eq. 22), plus any further limb-weight term (:func:`gravity_limbs_of`)."""
        return gravity_limbs_of(self.parts)

    @property
    def total(self) -> np.ndarray:
        """$t = $t,E + $t,G (Eq. 21)."""
        return self.parts["external"] + self.gravity


def as_wrench(wrench: ArrayLike | None, n: int) -> np.ndarray:
    """(n, 6) wrench [F; M] at P in {R} from None (zero), one (6,) or one per pose (n, 6); finite."""
    if wrench is None:
        return np.zeros((n, 6))
    w = as_real_array(wrench, "the wrench")
    if w.shape == (6,):
        w = np.broadcast_to(w, (n, 6))
    if w.shape != (n, 6):
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz] (N, N m), one or one per pose; got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError("the wrench must be finite")
    return np.array(w)

"""The Pinocchio route held against the closed form on the same poses: largest relative differences."""

from __future__ import annotations

import numpy as np

from ..spr3.kinematics import inverse_kinematics
from ..spr3.params import Params
from ..spr3.routes.kinds import SpringKind
from .closedform import CUTTING_WRENCH, deflect

__all__ = ["CHECKED", "LUMPED_TOL", "QUANTITIES", "compare_routes", "left_out", "relative_difference"]

#: Quantities compared (the compliance matrix and the twist parts of Eqs. 21-22).
QUANTITIES: tuple[str, ...] = ("compliance", "external", "gravity_platform", "gravity_limbs_lumped",
                               "gravity_limbs_distributed", "gravity", "total")
#: Those the lumped route must reproduce to round-off: all of them ($t,GL'' from the self-weight sag of the
#: limbs on Pinocchio cantilever chains, spr3pin.spr3.routes.selfweight).
CHECKED: tuple[str, ...] = QUANTITIES
LUMPED_TOL = 1e-8


def relative_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) max |a - b| / max |b| per pose over the entries of each pose (inf where b is 0 and a is not)."""
    a2, b2 = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    num, den = np.abs(a2 - b2).max(axis=1), np.abs(b2).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / den, np.where(num > 0, np.inf, 0.0))


def left_out(params: Params, springs: str) -> dict[str, str]:
    """What the Pinocchio route with these springs leaves out by design (name -> words; see
    :attr:`spr3pin.spr3.routes.result.PinDeflection.left_out`)."""
    from ..spr3.routes import component, selfweight

    return dict(selfweight.LEFT_OUT) if springs == "lumped" else component.left_out(params)


def compare_routes(params: Params, poses: np.ndarray, springs: SpringKind = "lumped", wrench: np.ndarray = CUTTING_WRENCH,
                   segments: int = 10, progress: bool = False) -> dict[str, float]:
    """quantity -> the largest relative difference (Pinocchio route vs closed form) over the poses."""
    from ..spr3.routes.dispatch import pinocchio_deflect  # Pinocchio only when compared (the CLI's parser reads CHECKED)

    kin = inverse_kinematics(params, poses)
    d = deflect(params, poses, wrench, kin=kin)
    e = pinocchio_deflect(params, poses, wrench, springs=springs, segments=segments, kin=kin, progress=progress)
    pairs = {"compliance": (e.compliance, d.compliance), "gravity": (e.gravity, d.gravity), "total": (e.total, d.total)}
    pairs.update({k: (e.parts[k], d.parts[k]) for k in QUANTITIES if k not in pairs})
    return {k: float(relative_difference(*pairs[k]).max()) for k in QUANTITIES}

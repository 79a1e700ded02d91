"""The paper's closed form (Eqs. 9-34, :mod:`.closedform`), its reproduction of Tables 7-8
(:mod:`.reproduce`) and the cross-check of the Pinocchio routes against it (:mod:`.crosscheck`).

The closed form's public names are re-exported here: ``from spr3pin.paper import deflect, CUTTING_WRENCH``.
"""

from numpy.typing import ArrayLike

from ..spr3.kinematics import as_params, check_stroke
from ..spr3.params import Params
from . import closedform
from .closedform import (
    CUTTING_WRENCH,
    PAPER_SCALE,
    Deflection,
    gravity_wrenches,
    normal_reaction,
    rho2,
)


def deflect(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, allow_outside: bool = False) -> Deflection:
    """The closed form (Eqs. 20-22, :func:`spr3pin.paper.closedform.deflect`) at poses whose limb lengths lie in the
    stroke (:func:`spr3pin.spr3.kinematics.check_stroke`: a :class:`~spr3pin.errors.StrokeError`, an InputError,
    otherwise), as the command line's ``--allow-outside``: ``allow_outside=True`` accepts any reachable pose."""
    if not allow_outside:
        check_stroke(as_params(params), poses)
    return closedform.deflect(params, poses, wrench)

__all__ = ["CUTTING_WRENCH", "PAPER_SCALE", "Deflection", "deflect", "gravity_wrenches", "normal_reaction", "rho2"]

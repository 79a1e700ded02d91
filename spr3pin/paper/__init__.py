"""The paper's closed form (Eqs. 9-34, :mod:`.closedform`), its reproduction of Tables 7-8
(:mod:`.reproduce`) and the cross-check of the Pinocchio routes against it (:mod:`.crosscheck`).

The closed form's public names are re-exported here: ``from spr3pin.paper import deflect, CUTTING_WRENCH``.
"""

from .closedform import (
    CUTTING_WRENCH,
    PAPER_SCALE,
    Deflection,
    deflect,
    gravity_wrenches,
    normal_reaction,
    rho2,
)

__all__ = ["CUTTING_WRENCH", "PAPER_SCALE", "Deflection", "deflect", "gravity_wrenches", "normal_reaction", "rho2"]

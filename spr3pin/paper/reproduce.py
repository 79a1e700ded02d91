"""The paper's published results and their reproduction by the closed form (``spr3pin paper``).

``TABLE7`` holds the paper's own printed values (Table 7, introduced as "Table 6" in the text), in the
paper's units (mm, 1e-4 rad); everything else here is computed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..spr3.components import GROUPS
from ..spr3.kinematics import limb_length_range
from ..spr3.params import Params
from ..spr3.twists import PARTS
from .closedform import CUTTING_WRENCH, PAPER_SCALE, deflect
from .completed import deflect as completed_deflect

COMPONENTS = ("dx (mm)", "dy (mm)", "dz (mm)", "dthx (1e-4 rad)", "dthy (1e-4 rad)", "dthz (1e-4 rad)")

#: Table 7 of the paper at configuration (1): $t,E under the cutting wrench and $t,G (mm, 1e-4 rad).
TABLE7 = {
    "external": (0.0162, -0.002, -1.6698e-4, 0.0138, 0.1163, 0.0082),
    "gravity": (7.97e-6, -0.328, 1.72e-4, 1.37, 0.0015, 0.0020),
}
#: The components that the settled reading reproduces (paper-notes.md); the others are small
#: remainders of cancelling terms and do not reproduce.
DOMINANT = {"external": (0, 4), "gravity": (1, 3)}


def configurations(params: Params) -> dict[str, np.ndarray]:
    """Configuration (1) r = (0, -f, H + h/2) and (2) r = (R, -f, H + h/2) (Section 4)."""
    w = params.workspace
    return {"1": np.array([0.0, -w.f, w.H + w.h / 2]), "2": np.array([w.R, -w.f, w.H + w.h / 2])}


def _twists(params: Params, pose: np.ndarray) -> dict[str, Any]:
    d = deflect(params, pose, CUTTING_WRENCH)
    parts = {k: d.parts[k][0] for k in PARTS}
    return {
        "pose": pose,
        "limb_lengths": d.kin.q[0],
        "twist": {
            "external": parts["external"],
            "gravity": d.gravity[0],
            "gravity_platform": parts["gravity_platform"],
            "gravity_limbs_lumped": parts["gravity_limbs_lumped"],
            "gravity_limbs_distributed": parts["gravity_limbs_distributed"],
            "gravity_limbs": d.gravity_limbs[0],
            "total": d.total[0],
        },
        "contributions": {g: {k: v[0] for k, v in c.items()} for g, c in d.contributions().items()},
    }


def reproduce(params: Params) -> dict[str, Any]:
    """Table 7 side by side with the computed values (the paper's closed form, and the completed model of
    :mod:`spr3pin.completed` in ``completed``), and the twists at configurations (1) and (2)."""
    conf = configurations(params)
    res = {k: _twists(params, p) for k, p in conf.items()}
    dc = completed_deflect(params, conf["1"], CUTTING_WRENCH)
    completed = {"external": dc.parts["external"][0], "gravity": dc.gravity[0]}
    rows = []
    for row, paper_vals in TABLE7.items():
        comp = res["1"]["twist"][row] * PAPER_SCALE
        compl = completed[row] * PAPER_SCALE
        for i, (pv, cv) in enumerate(zip(paper_vals, comp)):
            rows.append({
                "row": row, "component": COMPONENTS[i], "paper": pv, "computed": float(cv),
                "relative_error": float((cv - pv) / abs(pv)), "dominant": i in DOMINANT[row],
                "completed": float(compl[i]), "completed_relative_error": float((compl[i] - pv) / abs(pv)),
            })
    qmin, qmax = limb_length_range(params)
    return {
        "cutting_wrench": CUTTING_WRENCH,
        "limb_length_range": [qmin, qmax],
        "table7": rows,
        "configurations": res,
        "readings": params.readings.__dict__,
        "c_motor": params.compliance.c_motor,
        "groups": GROUPS,
    }

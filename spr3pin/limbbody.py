"""Table 2's limb body at B as a straight beam plus a coupled spring: the split shared by the component
route and the FE model (a straight beam has no y4-z4 coupling, so Table 2's c_y4z4,L_body goes to a spring)."""

from __future__ import annotations

import numpy as np

from .paper import lbody_compliance
from .params import Params


def lbody_split(params: Params, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Table 2's limb body at B (c_y4y4,L_body, c_y4z4,L_body, c_z4z4,L_body; Eq. 27) as a straight beam
    plus a coupled spring at B: (spring (..., 2, 2) [[a, c], [c, b]] in (y4, z4), beam tip compliance along
    y4 c_y4y4 - a, beam axial compliance c_z4z4 - b, c), with b = c_z4z4 / 2 and a = 2 c^2 / b when c != 0
    (a = b = 0 otherwise): the beam has no coupling, the sum at B is Table 2's exactly. The FE model
    (:mod:`spr3pin.fe`) and the component route use this same split."""
    cyy, cyz = lbody_compliance(params, np.asarray(q, float))
    czz = params.compliance.c_z4z4_lbody
    coupled = cyz != 0.0
    b = np.where(coupled, 0.5 * czz, 0.0)
    a = np.where(coupled, 2.0 * cyz**2 / np.where(coupled, b, 1.0), 0.0)
    spring = np.stack([np.stack([a, cyz], -1), np.stack([cyz, b], -1)], -2)
    return spring, cyy - a, czz - b, cyz

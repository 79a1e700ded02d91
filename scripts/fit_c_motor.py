"""Recover the motor's torsional compliance c_motor from Table 7 (its mantissa is lost in the paper's OCR).

The twist is affine in c_motor (Eq. 32 enters Cbar linearly and rho_w does not depend on compliances), so a
least-squares fit of the relative errors of Table 7's dominant components is a 1-D linear problem. Fitting
each row alone shows the floor that the paper's own data sets: the two rows want different c_motor.

    python scripts/fit_c_motor.py
"""

from __future__ import annotations

import numpy as np

from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.paper.reproduce import DOMINANT, PAPER_SCALE, TABLE7, configurations
from spr3pin.spr3.components import joint_compliance
from spr3pin.spr3.params import paper_params


def _rows(c_motor: float) -> dict[str, np.ndarray]:
    p = paper_params().replace(compliance__c_motor=c_motor)
    d = deflect(p, configurations(p)["1"], CUTTING_WRENCH)
    return {"external": d.parts["external"][0] * PAPER_SCALE, "gravity": d.gravity[0] * PAPER_SCALE}


def fit(rows: tuple[str, ...]) -> float:
    """c_motor minimising the sum of squared relative errors of the dominant components of ``rows``."""
    t0, t1 = _rows(0.0), _rows(1e-3)
    a, b = [], []
    for row in rows:
        for i in DOMINANT[row]:
            ref = TABLE7[row][i]
            slope = (t1[row][i] - t0[row][i]) / 1e-3
            a.append(slope / ref)
            b.append((ref - t0[row][i]) / ref)
    a, b = np.array(a), np.array(b)
    return float(a @ b / (a @ a))


def main() -> None:
    p = paper_params()
    kin = deflect(p, configurations(p)["1"]).kin

    def caa(c: float) -> float:  # total axial joint-space compliance c_aa (Eq. 26), mean over the limbs
        return float(sum(v.caa for v in joint_compliance(p.replace(compliance__c_motor=c), kin).values()).mean())

    print("c_motor fitted to Table 7's dominant components (rad/(N m)):")
    fits = {}
    for rows in (("external",), ("gravity",), ("external", "gravity")):
        c = fit(rows)
        fits[rows] = c
        print(f"  {' + '.join(rows):<20s} c_motor = {c:.3e}   axial joint-space compliance c_aa at conf. (1): {caa(c) * 1e9:.2f} nm/N")
    c_e, c_g = fits[("external",)], fits[("gravity",)]
    print(f"  the rows alone want axial compliances c_aa {abs(caa(c_g) - caa(c_e)) / caa(c_e):.1%} apart")
    print(f"  default parameter set: c_motor = {p.compliance.c_motor:.2e} (the joint fit, rounded to 2 digits)")


if __name__ == "__main__":
    main()

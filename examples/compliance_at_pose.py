"""Demonstrates the compliance and the gravity sag of P at one pose: the paper's closed form next to the
Pinocchio route on the URDF with the paper's lumped springs.

    python examples/compliance_at_pose.py [X Y Z]       # default configuration (1), (0, -0.2, 1.42) m
"""

from __future__ import annotations

import sys

import numpy as np

from spr3pin.paper import CUTTING_WRENCH, deflect
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect


def main() -> None:
    pose = np.array([float(v) for v in sys.argv[1:4]]) if len(sys.argv) >= 4 else np.array([0.0, -0.2, 1.42])
    p = paper_params()
    cf = deflect(p, pose, CUTTING_WRENCH)  # closed form, Eqs. (20)-(22)
    pn = pinocchio_deflect(p, pose, CUTTING_WRENCH, springs="lumped")  # Pinocchio, URDF + lumped springs
    np.set_printoptions(precision=4, suppress=False, linewidth=120)
    print(f"P = {pose} m")
    print("Cartesian compliance C at P (6x6, SI: m/N, rad/(N m), ...; closed form):")
    print(cf.compliance[0])
    print("max |C_pinocchio - C_closed form| / max |C| =",
          f"{np.abs(pn.compliance[0] - cf.compliance[0]).max() / np.abs(cf.compliance[0]).max():.1e}")
    names = ["dx (mm)", "dy (mm)", "dz (mm)", "dthx (1e-4 rad)", "dthy (1e-4 rad)", "dthz (1e-4 rad)"]
    scale = np.array([1e3, 1e3, 1e3, 1e4, 1e4, 1e4])
    rigid = pn.parts["gravity_platform"][0] + pn.parts["gravity_limbs_lumped"][0]
    print(f"{'':18s}{'gravity (closed form)':>24s}{'  of which self-weight':>24s}{'rigid limbs (Pinocchio)':>26s}{'cutting wrench':>18s}")
    for k, name in enumerate(names):
        print(f"{name:18s}{cf.gravity[0, k] * scale[k]:24.5g}{cf.parts['gravity_limbs_distributed'][0, k] * scale[k]:24.5g}"
              f"{rigid[k] * scale[k]:26.5g}{cf.parts['external'][0, k] * scale[k]:18.5g}")


if __name__ == "__main__":
    main()

"""Demonstrates the MJCF springs twin in MuJoCo: it settles under gravity, and its sag of P is compared
with the lumped Pinocchio route (rigid limbs, $t,GP + $t,GL').

    python examples/mujoco_sag.py [X Y Z] [--out DIR]     # default configuration (1)
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from spr3pin.spr3 import springtwin
from spr3pin.spr3.params import paper_params


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pose", nargs="*", type=float, default=[0.0, -0.2, 1.42], help="P in the base frame (m)")
    ap.add_argument("--out", default=None, help="also write the MJCF springs twin spr3_lumped.xml into DIR")
    args = ap.parse_args()
    p = paper_params()
    pose = np.array(args.pose)
    texts = springtwin.files(p, pose)  # {spr3_lumped.xml: the MJCF springs twin at the pose}
    if args.out:
        for path in springtwin.write(p, args.out, pose).values():
            print("wrote", path)
    xml = texts[f"{springtwin.STEM}.xml"]
    model = mujoco.MjModel.from_xml_string(xml)
    print(f"MuJoCo {mujoco.__version__}: nq = {model.nq}, {model.neq} welds, timestep {model.opt.timestep} s")
    settled = springtwin.settle(xml, duration=1.0)  # damped, from the keyframe "pose"
    ref = springtwin.rigid_limb_gravity(p, pose)
    for k, name in ((1, "dy (mm)"), (3, "dthx (1e-4 rad)")):
        s = 1e3 if k < 3 else 1e4
        print(f"{name:16s} MuJoCo {settled.twist[k] * s:+.5f}   lumped Pinocchio {ref[k] * s:+.5f}   "
              f"difference {(settled.twist[k] - ref[k]) / abs(ref[k]):+.3%}")
    print(f"left: joint speed {settled.speed:.0e}, weld violation {settled.weld_violation[0]:.1e} m / {settled.weld_violation[1]:.1e} rad")


if __name__ == "__main__":
    main()

"""Demonstrates loading the 3-SPR's URDF in yourdfpy and pybullet (the installed file, from any directory):
the tool frame at the zero configuration (configuration (1)) and the masses each tool reads.

    python examples/other_tools.py
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import spr3pin


def main() -> None:
    urdf = spr3pin.description.path("urdf")
    try:
        import yourdfpy
    except ImportError:
        print("yourdfpy is not installed (pip install yourdfpy)")
    else:
        robot = yourdfpy.URDF.load(str(urdf), load_meshes=False)
        T = robot.get_transform("tool", "base")
        print(f"yourdfpy: {len(robot.actuated_joints)} moving joints, P = {np.round(T[:3, 3], 12)} m")
    # pybullet prints from C; run it in a child process so that its banner stays out of the way
    code = ("import sys, pybullet as pb; pb.connect(pb.DIRECT); r = pb.loadURDF(sys.argv[1]); "
            "print(pb.getNumJoints(r), sum(pb.getDynamicsInfo(r, j)[0] for j in range(-1, pb.getNumJoints(r))))")
    res = subprocess.run([sys.executable, "-c", code, str(urdf)], capture_output=True, text=True)
    if res.returncode != 0:
        print("pybullet is not installed or failed (pip install pybullet)")
    else:
        joints, mass = res.stdout.split()[-2:]
        print(f"pybullet: {joints} joints, total mass {float(mass):.3f} kg, "
              f"'No inertial data' warnings: {(res.stdout + res.stderr).count('No inertial data')}")


if __name__ == "__main__":
    main()

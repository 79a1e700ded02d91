"""Demonstrates loading the 3-SPR into Pinocchio with spr3pin.load() and showing it in Meshcat.

    python examples/load_meshcat.py [--out spr3.html]   # a self-contained page (no network needed)
    python examples/load_meshcat.py --serve             # a live Meshcat server; Ctrl-C stops it
"""

from __future__ import annotations

import argparse
import time

import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

import spr3pin
from spr3pin.closedloop.scene import MeshcatServer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="spr3.html", help="HTML page to write (default spr3.html)")
    ap.add_argument("--serve", action="store_true", help="keep a live Meshcat server open instead of writing a page")
    args = ap.parse_args()

    robot = spr3pin.load()  # the installed URDF + closures: model, geometry models, constraint models, q0
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    print(f"nq = {robot.model.nq}, {robot.visual_model.ngeoms} visual geometries, {len(robot.constraint_models)} loop closures")
    tool, paper = (data.oMf[robot.model.getFrameId(f)] for f in ("tool", "paper_R"))  # the world is z up
    print("tool frame P at q0 (configuration (1)), world:", tool.translation, "in the paper's {R} (paper_R):",
          paper.actInv(tool).translation)

    with MeshcatServer() as server:  # a local meshcat server, stopped on exit
        viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
        viz.initViewer(viewer=server.vis)
        viz.loadViewerModel()
        viz.display(robot.q0)
        if args.serve:
            print("open", server.url, "(Ctrl-C stops)")
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
        else:
            with open(args.out, "w", encoding="utf-8") as f:
                f.write(server.static_html())
            print("wrote", args.out)


if __name__ == "__main__":
    main()

"""Regenerate the ready-to-open Meshcat pages of configurations (1) and (2) under gravity plus the cutting
wrench (viz/conf1.html, viz/conf2.html), their numbers (viz/scenes.json) and the README screenshot of
configuration (1) rendered by headless Chromium (docs/img/viz_conf1.png).

    PYTHONPATH=. python scripts/make_viz.py [--no-screenshot]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from spr3pin.closedloop import scene as closedloop_scene
from spr3pin.io import write_bytes_atomic, write_json_atomic
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.paper.reproduce import configurations
from spr3pin.spr3.params import paper_params
from spr3pin.viz import headless
from spr3pin.viz import scene as spr3_viz

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-screenshot", action="store_true", help="do not render docs/img/viz_conf1.png")
    args = ap.parse_args(argv)
    params = paper_params()
    record = {}
    for name, pose in configurations(params).items():
        scene = spr3_viz.spr3_scene(params, pose, CUTTING_WRENCH, title=f"3-SPR, configuration ({name}): gravity + cutting wrench (closed form, Eq. 21)")
        path = closedloop_scene.write_html(scene, ROOT / "viz" / f"conf{name}.html")
        record[name] = {
            "pose": pose, "wrench": CUTTING_WRENCH, "scale": scene.scale, "size_m": scene.size,
            "twist": scene.twist, "ghost_twist": scene.achieved_twist,
            "largest_shown_displacement_m": closedloop_scene.largest_displacement(scene.robot, scene.q_nominal, scene.q_deflected),
            "closure_residual": scene.solve.residuals[0], "label": list(scene.label),
        }
        print(f"configuration ({name}): {path.relative_to(ROOT)}  x{scene.scale:g}")
        print("  " + "\n  ".join(scene.label))
    write_json_atomic(ROOT / "viz" / "scenes.json", {k: {kk: (np.asarray(vv).tolist() if isinstance(vv, np.ndarray) else vv) for kk, vv in v.items()} for k, v in record.items()})
    if not args.no_screenshot:
        why = headless.missing()
        if why:
            print(f"no screenshot: {why}", file=sys.stderr)
            return 1
        write_bytes_atomic(ROOT / "docs" / "img" / "viz_conf1.png", headless.page_png(ROOT / "viz" / "conf1.html"))
        print("docs/img/viz_conf1.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The Gough-Stewart platform (machines/stewart) through the generic path: every number of the walk-through
in docs/machines.md. Writes docs/machines_stewart_tables.md, viz/stewart.html and (with headless Chromium)
docs/img/viz_stewart.png.

    PYTHONPATH=. python scripts/stewart_study.py [--grid N] [--no-screenshot]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.closedloop.scene import write_html
from spr3pin.io import write_bytes_atomic, write_text_atomic
from spr3pin.studies.machine_compensate import compensate
from spr3pin.studies.machine_map import machine_map
from spr3pin.viz.machine import machine_scene

ROOT = Path(__file__).resolve().parents[1]
DIR = ROOT / "machines" / "stewart"
SCALE = np.array([1e6] * 3 + [1e6] * 3)  # um, urad
COMP = ("dx", "dy", "dz", "dthx", "dthy", "dthz")
HEADER = "| | " + " | ".join(f"{c} ({'um' if k < 3 else 'urad'})" for k, c in enumerate(COMP)) + " |\n|---|" + "---:|" * 6
WRENCH = np.array([200.0, -150.0, -400.0, 30.0, 20.0, -10.0])  # N, N m at the tool frame's origin, world axes


def row(label: str, t: np.ndarray) -> str:
    return f"| {label} | " + " | ".join(f"{v:.5g}" for v in t * SCALE) + " |"


def the_test():
    """tests/machines/test_stewart.py (its textbook statics, written from geometry.toml alone)."""
    spec = importlib.util.spec_from_file_location("test_stewart", ROOT / "tests" / "machines" / "test_stewart.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=5, help="map radii per layer (default 5)")
    ap.add_argument("--no-screenshot", action="store_true")
    args = ap.parse_args(argv)
    m = cd.load(DIR)
    home = np.round(mm.tool_placement(m, pin.neutral(m.model)).translation, 9) + 0.0  # the URDF's 12 digits; no -0
    out = ["<!-- written by scripts/stewart_study.py; do not edit -->", ""]

    # 1. the reference pose
    d = mm.deflect(m, mm.as_pose(home))
    out += [f"### The reference pose: tool at ({', '.join(f'{v:g}' for v in home)}) m, platform level", "",
            "`spr3pin deflect --robot machines/stewart --pose " + " ".join(f"{v:g}" for v in home) + "`: twist of the tool frame under gravity", "",
            HEADER]
    out += [row(k, v) for k, v in d.parts.items() if k not in ("external", "total")]
    f = [float(d.spring_forces["gravity"][f"leg{i}/axial"][0]) for i in range(1, 7)]
    out += ["", "Leg spring forces under gravity (N, f = k dL, negative: compression): " + ", ".join(f"{v:.2f}" for v in f) + ".",
            "", "Diagonal of the compliance at the tool frame: " + ", ".join(f"{v:.4g}" for v in np.diag(d.compliance))
            + " (m/N for the first three, rad/(N m) for the last three).", ""]

    # 2. against the textbook of the test
    t = the_test()
    gaps: dict[str, float] = {}
    for position, rpy in t.POSES:
        dd = mm.deflect(m, mm.as_pose(position, rpy=rpy), WRENCH)
        tb = t.textbook(dd.placement[:3, 3], dd.placement[:3, :3])
        for name, x, y in (("C", dd.compliance, tb["C"]), ("wrench twist", dd.parts["external"], tb["C"] @ WRENCH),
                           ("platform weight", dd.parts["gravity/platform"], tb["C"] @ tb["w_platform"]),
                           ("legs' weight", dd.parts["gravity/legs"], tb["C"] @ tb["w_legs"])):
            gaps[name] = max(gaps.get(name, 0.0), float(np.abs(x - y).max() / np.abs(y).max()))
    out += ["### Against the textbook K = J^T diag(k) J and the legs' weight by hand (tests/machines/test_stewart.py)", "",
            f"Largest relative gap over the test's {len(t.POSES)} poses: " + ", ".join(f"{k} {v:.1e}" for k, v in gaps.items())
            + " (the URDF's 12 digits: bound 4 x 5e-13 x cond(K), cond(K) ~ 1e2).", ""]

    # 3. poses: position only (orientation resolved) and a full pose
    p1 = home + np.array([0.03, 0.02, 0.02])
    a = mm.assemble_pose(m, mm.as_pose(p1))
    R = mm.tool_placement(m, a.q).rotation
    full = mm.deflect(m, mm.as_pose(p1, rpy=[0.05, -0.08, 0.1]), WRENCH)
    out += ["### Poses", "",
            (f"`--pose {' '.join(f'{v:g}' for v in p1)}` alone: {a.resolved}; assembled (roll, pitch, yaw) = "
            f"({', '.join(f'{v:.2g}' for v in pin.rpy.matrixToRpy(R))}) rad."), "",
            f"At that position with (roll, pitch, yaw) = (0.05, -0.08, 0.1) rad, under the wrench ({', '.join(f'{v:g}' for v in WRENCH)}) (N, N m):", "",
            HEADER, row("external", full.parts["external"]), row("gravity", full.parts["gravity"]), ""]

    # 4. 6-axis compensation
    rows = []
    for label, pose in (("level (orientation not given)", mm.as_pose(p1)), ("rpy (0.05, -0.08, 0.1) rad", mm.as_pose(p1, rpy=[0.05, -0.08, 0.1])),
                        ("tool axis (0, 0, 1) given: 5 axes", mm.as_pose(p1, [0.0, 0.0, 1.0]))):
        c = compensate(m, pose, WRENCH)
        rows.append(f"| {label} | {c.corrected_axes} | {np.linalg.norm(c.twist_uncompensated[:3]) * 1e6:.4g} | "
                    f"{np.linalg.norm(c.rotation_uncompensated) * 1e6:.4g} | {np.linalg.norm(c.residual_translation):.1e} | "
                    f"{np.linalg.norm(c.residual_rotation):.1e} | {c.iterations} |")
    out += [f"### Compensation at ({', '.join(f'{v:g}' for v in p1)}) m under gravity and the wrench", "",
            "`spr3pin compensate --robot machines/stewart --pose " + " ".join(f"{v:g}" for v in p1)
            + " --wrench " + " ".join(f"{v:g}" for v in WRENCH) + "`", "",
            "| target | corrected axes | deflection before (um) | rotation before (urad) | position left (m) | rotation left (rad) | steps |",
            "|---|---:|---:|---:|---:|---:|---:|", *rows, ""]

    # 5. workspace map
    mp = machine_map(m, args.grid, None, None, order=4, progress=sys.stderr.isatty())
    ws = m.workspace
    assert ws is not None
    out += [(f"### Workspace (cylinder R = {ws.radius:g} m, h = {ws.height:g} m about the reference tool position, platform level), "
            "volume means of the gravity sag (order 4)"), "", HEADER]
    out += [row(k, v) for k, v in mp.means.items() if k not in ("gravity/other", "external", "total")]
    out += ["", f"Largest |dz| on the {args.grid}-radius grid: {np.abs(mp.twists['gravity'][..., 2]).max() * 1e6:.4f} um.", ""]
    write_text_atomic(ROOT / "docs" / "machines_stewart_tables.md", "\n".join(out) + "\n")
    print("\n".join(out))

    # 6. viz
    scene = machine_scene(m, mm.as_pose(p1, rpy=[0.05, -0.08, 0.1]), WRENCH,
                          title="Gough-Stewart platform: gravity + wrench, (roll, pitch, yaw) = (0.05, -0.08, 0.1) rad")
    write_html(scene, ROOT / "viz" / "stewart.html")
    print(f"viz/stewart.html x{scene.scale:g}")
    if not args.no_screenshot:
        from spr3pin.viz import headless

        why = headless.missing()
        if why:
            print(f"no screenshot: {why}", file=sys.stderr)
            return 1
        write_bytes_atomic(ROOT / "docs" / "img" / "viz_stewart.png", headless.page_png(ROOT / "viz" / "stewart.html"))
        print("docs/img/viz_stewart.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())

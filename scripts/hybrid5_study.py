"""The 5-axis hybrid robot (machines/hybrid5) through the generic path: every number and figure of
docs/machines.md. Writes docs/machines_tables.md, docs/img/hybrid5_map_gravity.png, viz/hybrid5.html and
(with headless Chromium) docs/img/viz_hybrid5.png.

    PYTHONPATH=. python scripts/hybrid5_study.py [--no-screenshot] [--grid N]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import tomllib

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.closedloop.scene import write_html
from spr3pin.io import write_bytes_atomic, write_text_atomic, write_with_atomic
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3 import machine_files as spr3_files
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.robot import reference_pose
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies import compensate as spr3_compensate
from spr3pin.studies.machine_compensate import compensate
from spr3pin.studies.machine_map import machine_map
from spr3pin.viz.machine import machine_scene

ROOT = Path(__file__).resolve().parents[1]
DIR = ROOT / "machines" / "hybrid5"
SCALE = np.array([1e3] * 3 + [1e4] * 3)  # mm, 1e-4 rad
COMP = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def load_script():
    spec = importlib.util.spec_from_file_location("make_hybrid5", ROOT / "scripts" / "make_hybrid5.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def row(label: str, t: np.ndarray, fmt: str = "{:.5g}") -> str:
    return f"| {label} | " + " | ".join(fmt.format(v) for v in t * SCALE) + " |"


HEADER = "| | " + " | ".join(f"{c} ({'mm' if k < 3 else '1e-4 rad'})" for k, c in enumerate(COMP)) + " |\n|---|" + "---:|" * 6


def conf1_tip(m: cd.Machine) -> np.ndarray:
    """The tip position with P at configuration (1) and the tool axis along z (fixed point on P)."""
    P1 = reference_pose(paper_params())
    tip = P1 + np.array([0.0, 0.0, 0.46])
    fid = m.model.getFrameId("tool")
    for _ in range(30):
        q = mm.assemble(m, mm.as_pose(tip, [0, 0, 1]))
        pin.framesForwardKinematics(m.model, m.data, q)
        err = m.data.oMf[fid].translation - P1
        tip = tip - err
        if np.abs(err).max() < 1e-14:
            break
    return tip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-screenshot", action="store_true")
    ap.add_argument("--grid", type=int, default=11, help="map radii per layer (default 11)")
    args = ap.parse_args(argv)
    params = paper_params()
    mod = load_script()
    head = tomllib.loads((DIR / "head.toml").read_text())
    m = cd.load(DIR)
    out: list[str] = ["<!-- written by scripts/hybrid5_study.py; do not edit -->", ""]

    # 0. the 3-SPR from its own files against the built-in lumped route
    poses = np.vstack([reference_pose(params), random_workspace_poses(params.workspace, 6, 3)])
    ref = pinocchio_deflect(params, poses, CUTTING_WRENCH, springs="lumped")
    worst: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        spr3_files.write(params, tmp)
        s3 = cd.load(tmp)
        for k, p in enumerate(poses):
            r = mm.deflect(s3, mm.as_pose(p), CUTTING_WRENCH)
            gl = ref.parts["gravity_limbs_lumped"][k] + ref.parts["gravity_limbs_distributed"][k]
            pairs = [("C", r.compliance, ref.compliance[k]), ("external twist", r.parts["external"], ref.parts["external"][k]),
                     ("gravity twist", r.parts["gravity"], ref.gravity[k]), ("limbs' weight", r.parts["gravity/limbs"], gl)]
            pairs += [("group shares", r.group_shares[g]["gravity"], sum(ref.group_parts[g][q][k] for q in ("gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed")))
                      for g in ref.group_parts]
            for name, x, y in pairs:
                worst[name] = max(worst.get(name, 0.0), float(np.abs(x - y).max() / np.abs(y).max()))
    out += ["### The 3-SPR from its own files (`spr3pin urdf --with-springs`) against the built-in lumped route", "",
            f"Largest relative gap over {len(poses)} poses (configuration (1) and six seeded workspace poses): "
            + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()) + ".", ""]

    # 1. configuration (1): P = (0, -0.2, 1.42) m, tool axis along z
    tip = conf1_tip(m)
    pose = mm.as_pose(tip, [0, 0, 1])
    d = mm.deflect(m, pose, CUTTING_WRENCH)
    a_angle = d.q[m.v_index("head_a")]
    out += [f"### Configuration (1): P = (0, -0.2, 1.42) m, tool axis along z: tip at ({', '.join(f'{v:.6f}' for v in tip)}) m, "
            f"head angles C = {d.q[m.v_index('head_c')]:+.3g} rad, A = {a_angle:+.6f} rad", "",
            "Twist of the tool tip under gravity and the cutting wrench [215, -10, -25 N; 1, 21.5, 0 N m] (lumped springs):", "",
            HEADER]
    for k, v in d.parts.items():
        if k != "gravity/other":
            out.append(row(k, v))
    with tempfile.TemporaryDirectory() as tmp:
        spr3_files.write(params, tmp)
        alone = mm.deflect(cd.load(tmp), mm.as_pose(reference_pose(params)), CUTTING_WRENCH)
    out.append(row("3-SPR alone at P (its files), gravity", alone.parts["gravity"]))
    cmd = np.round(tip, 4) + 0.0  # the documented command: the tip rounded to 0.1 mm (+ 0.0: no -0)
    dc1 = mm.deflect(m, mm.as_pose(cmd, [0, 0, 1]))
    out += ["", (f"The documented command `spr3pin deflect --robot machines/hybrid5 --pose {' '.join(f'{v:g}' for v in cmd)} "
                 f"--axis 0 0 1` (configuration (1), the tip rounded to 0.1 mm) gives under gravity dy = "
                 f"{dc1.parts['gravity'][1] * 1e3:.4f} mm, dthx = {dc1.parts['gravity'][3] * 1e4:.4f}e-4 rad.")]
    out += ["", "Shares of the component groups in the gravity sag at the tip (unit-load method; they sum to it):", "", HEADER]
    for g, s in d.group_shares.items():
        out.append(row(g, s["gravity"]))
    C = d.compliance
    out += ["", "Diagonal of the compliance at the tip: " + ", ".join(f"{v:.4g}" for v in np.diag(C))
            + " (m/N for the first three, rad/(N m) for the last three).", ""]

    # 2. the independent composition (3-SPR lumped route at P transported + head J C_h J^T)
    gaps_c, gaps_g = [], []
    for p, a in (((0.0, -0.2, 1.88), (0.0, 0.0, 1.0)), ((0.45, -0.6, 1.95), (0.1, -0.2, 1.0)), ((-0.5, 0.2, 1.8), None), (tip, (0, 0, 1))):
        dd = mm.deflect(m, mm.as_pose(p, a))
        _, Cc, tg = mod.composition(params, head, m, dd.q)
        gaps_c.append(np.abs(dd.compliance - Cc).max() / np.abs(Cc).max())
        gaps_g.append(np.abs(dd.parts["gravity"] - tg).max() / np.abs(tg).max())
    out += ["### Cross-check: tip compliance and gravity sag against the independent composition", "",
            "T C_P T^T + J C_h J^T (the 3-SPR's lumped route at P transported to the tip, plus the head's serial "
            "compliance from the head data) and, for gravity, T ($t,G(P) + C_P W_head) + J C_h f_head, at the "
            f"four poses of the test and configuration (1): largest relative gap {max(gaps_c):.1e} on C and "
            f"{max(gaps_g):.1e} on the gravity sag.", ""]

    # 3. FE: the hybrid on component springs vs spr3pin.fe with the head
    mc = cd.load(DIR / "component_conf1")
    P1 = reference_pose(params)
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in mod.component_files(params, None).items():
            (Path(tmp) / name).write_text(text)
        dc = mm.deflect(cd.load(tmp), mm.as_pose(P1), CUTTING_WRENCH)
    ref = pinocchio_deflect(params, P1[None], CUTTING_WRENCH, springs="component", segments=20)

    def rel(x, y):
        return np.abs(x - y).max() / np.abs(y).max()

    out += ["### Gravity sag at the tip on component springs vs the FE frame with the head (configuration (1))", "",
            "The 3-SPR part of these files (the same files without the head, `spr3c.*`) against the built-in component "
            f"route at configuration (1), N = 20: C {rel(dc.compliance, ref.compliance[0]):.1e}, external twist "
            f"{rel(dc.parts['external'], ref.parts['external'][0]):.1e}, gravity twist {rel(dc.parts['gravity'], ref.gravity[0]):.1e} "
            "relative.", "",
            "| head angles (C, A) rad | model | " + " | ".join(COMP) + " |", "|---|---|" + "---:|" * 6]
    for angles in ((0.0, 0.0), (0.0, round(float(a_angle), 3)), (0.4, 0.3)):
        q = pin.neutral(mc.model)
        q[mc.v_index("head_c")], q[mc.v_index("head_a")] = angles
        t = mm.deflect(mc, q=q).parts["gravity"]
        tf = mod.fe_gravity_at_tip(params, head, *angles)
        out.append(f"| {angles} | Pinocchio, component springs (N = 20) | " + " | ".join(f"{v:.5g}" for v in t * SCALE) + " |")
        out.append("| | FE (OpenSees) + head | " + " | ".join(f"{v:.5g}" for v in tf * SCALE) + " |")
        out.append("| | gap (Pinocchio - FE) / abs(FE) | " + " | ".join(f"{v:+.1e}" for v in (t - tf) / np.abs(tf)) + " |")
    out += ["", "(mm and 1e-4 rad.)", ""]

    # 4. compensation
    c5 = compensate(m, pose)
    c3h = compensate(m, mm.as_pose(tip))
    cf = spr3_compensate.compensate(params, reference_pose(params)[None])
    with tempfile.TemporaryDirectory() as tmp:
        spr3_files.write(params, tmp)
        s3 = cd.load(tmp)
        c3 = compensate(s3, mm.as_pose(reference_pose(params)))
    out += ["### Compensation under gravity at configuration (1): rotation of the deflected tool (1e-4 rad)", "",
            "| machine, model | corrected | rotation before (x, y, z) | rotation left (x, y, z) | left about the tool axis | left normal to it |",
            "|---|---|---|---|---:|---:|"]

    def vec(v):
        return "(" + ", ".join(f"{x * 1e4:+.4f}" for x in v) + ")"

    out.append(f"| 3-SPR, closed form (Eq. 21; today's study) | P: 3 limbs | {vec(cf.rotation_uncompensated[0])} | "
               f"{vec(cf.residual_rotation[0])} | | |")
    for label, what, c in (("3-SPR from its files (lumped springs with the limbs' self-weight rest)", "P: 3 limbs", c3),
                           ("hybrid5, head held", "tip: 3 limbs", c3h),
                           ("hybrid5, 5-axis", "tip and tool axis: 3 limbs + A + C", c5)):
        out.append(f"| {label} | {what} | {vec(c.rotation_uncompensated)} | {vec(c.residual_rotation)} | "
                   f"{c.residual_about_axis * 1e4:+.4f} | {c.residual_off_axis * 1e4:.2g} |")
    out += ["", "5-axis corrections: " + ", ".join(f"{k} {v * (1e6 if k.endswith('_p') else 1e6):+.2f}" for k, v in c5.dq(m).items())
            + " (um for the limbs, urad for the head axes); residual translation "
            f"{np.abs(c5.residual_translation).max():.1e} m.", ""]

    # 5. workspace map
    mp = machine_map(m, args.grid, None, None, order=4, progress=sys.stderr.isatty())
    from spr3pin.studies.workspace_plots import layers_figure

    fig = layers_figure(mp.grid, mp.twists["gravity"], "hybrid5: gravity sag at the tool tip (tool axis along z; layers about the workspace centre)", "$t")
    write_with_atomic(ROOT / "docs" / "img" / "hybrid5_map_gravity.png", lambda p: fig.savefig(p, dpi=80))
    out += ["### Workspace (cylinder of the springs file: R = 0.75 m, h = 0.24 m, tool axis along z), volume means (order 4)", "",
            HEADER]
    for k, v in mp.means.items():
        if k not in ("gravity/other", "external", "total"):
            out.append(row(k, v))
    out += ["", f"Largest |dy| on the {args.grid}-radius grid: {np.abs(mp.twists['gravity'][..., 1]).max() * 1e3:.4f} mm; "
            f"largest |dthx|: {np.abs(mp.twists['gravity'][..., 3]).max() * 1e4:.4f}e-4 rad.", ""]
    write_text_atomic(ROOT / "docs" / "machines_tables.md", "\n".join(out) + "\n")
    print("\n".join(out))

    # 6. viz
    scene = machine_scene(m, pose, CUTTING_WRENCH, title="hybrid5 (3-SPR + A/C head), configuration (1): gravity + cutting wrench")
    write_html(scene, ROOT / "viz" / "hybrid5.html")
    print(f"viz/hybrid5.html x{scene.scale:g}")
    if not args.no_screenshot:
        from spr3pin.viz import headless

        why = headless.missing()
        if why:
            print(f"no screenshot: {why}", file=sys.stderr)
            return 1
        write_bytes_atomic(ROOT / "docs" / "img" / "viz_hybrid5.png", headless.page_png(ROOT / "viz" / "hybrid5.html"))
        print("docs/img/viz_hybrid5.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())

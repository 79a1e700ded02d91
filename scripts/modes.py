#!/usr/bin/env python
"""Every number and the figure of docs/modes.md: the modes at configurations (1) and (2) (lumped and
component springs), the first frequency over the workspace (minimum, volume mean, the figure), its
sensitivity to the inertias (+-30 %), the modal expansion against the static compliance, and OpenSees'
eigen on the FE frame against the component route.

    python scripts/modes.py                          # print the report
    python scripts/modes.py --write docs/modes.md    # replace the block between the modes markers, write the figure
    python scripts/modes.py --check docs/modes.md    # exit 1 if that block differs (as numbers: spr3pin.numtext)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import _docblock
import numpy as np

from spr3pin.fe.modes import fe_modes
from spr3pin.fe.opensees import FEOptions, fe_available
from spr3pin.io import write_with_atomic
from spr3pin.spr3.components import GROUPS
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.modes import machine_modes
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies import modes_map

CONFS = {"(1)": np.array([0.0, -0.2, 1.42]), "(2)": np.array([0.75, -0.2, 1.42])}
FIGURE = "img/modes_f1.png"


def row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def pose_tables(p) -> list[str]:
    out = []
    for name, pose in CONFS.items():
        lm = machine_modes(p, pose, 6)
        cm = machine_modes(p, pose, 6, springs="component")
        out += [f"**Configuration {name}**, P = {tuple(float(v) for v in pose)} m:", "",
                row(["mode", "f lumped (Hz)", "m_eff x, y, z (kg)", *(f"{g} (%)" for g in GROUPS), "f component (Hz)"]),
                row(["---"] * (4 + len(GROUPS)))]
        for k in range(6):
            me = lm.modes.effective_mass[0, :, k]
            out.append(row([k + 1, f"{lm.frequency[0, k]:.3f}", ", ".join(f"{v:.1f}" for v in me),
                            *(f"{100 * lm.groups[g][0, k]:.1f}" for g in GROUPS), f"{cm.frequency[0, k]:.3f}"]))
        out.append("")
    return out


def expansion(p) -> list[str]:
    poses = np.vstack(list(CONFS.values()))
    out = []
    for springs in ("lumped", "component"):
        md = machine_modes(p, poses, None, springs=springs).modes
        C = pinocchio_deflect(p, poses, springs=springs).compliance
        err = np.abs(md.compliance() - C).max(axis=(1, 2)) / np.abs(C).max(axis=(1, 2))
        out.append(f"- {springs}: {md.omega2.shape[1]} modes, {md.massless[0]} massless directions; "
                   f"max |sum t t^T / w^2 + residual - C| / max |C| = {err.max():.1e}")
    return out


def fe_table(p) -> list[str]:
    if not fe_available():
        return ["(openseespy not installed: no FE comparison)"]
    poses = np.vstack([*CONFS.values(), random_workspace_poses(p.workspace, 3, 5)])
    variants = {
        "component layout (P rigid along x4)": None,
        "P rigid along x4, limb axial compliance lumped at B": FEOptions(n_span=20, n_overhang=2, p_joint_x4="rigid",
                                                                        lbody_axial="at_b"),
        "FE defaults (P lateral along x4)": FEOptions(n_span=20, n_overhang=2),
    }
    lumped_row = "lumped route, FE with its masses (rigid limbs, tube inertia) and the limb compliance at B, R joint at A"
    gaps = {name: [] for name in [*variants, lumped_row]}
    for pose in poses:
        c = machine_modes(p, pose, 6, springs="component").frequency[0]
        for name, opt in variants.items():
            gaps[name].append(fe_modes(p, pose, 6, options=opt).frequency / c - 1)
        cl = machine_modes(p, pose, 6).frequency[0]
        gaps[lumped_row].append(fe_modes(p, pose, 6, springs="lumped").frequency / cl - 1)
    out = [row(["FE model", "poses", *(f"f{k + 1} gap (%), largest" for k in range(6))]), row(["---"] * 8)]
    for name, g in gaps.items():
        g = np.array(g)
        out.append(row([name, len(poses), *(f"{100 * v:+.3f}" for v in g[np.argmax(np.abs(g), axis=0), range(6)])]))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _docblock.add_arguments(ap, "modes", also=" and write the figure next to it")
    args = ap.parse_args()
    md = args.write or args.check
    p = paper_params()
    mm = modes_map.compute(p, 31, None, 6, progress=sys.stderr.isatty())
    sens = modes_map.inertia_sensitivity(p, 0.3)
    lines = ["```text", "$ python scripts/modes.py" + (f" --write {md}" if md else ""), "```", ""]
    lines += pose_tables(p)
    lines += ["**Over the task workspace** (lumped springs; 31 radii x 120 angles x 3 layers = "
              f"{int(np.prod(mm.frequency.shape[:3])):,} poses; volume mean by the order-{mm.order} cylinder quadrature):", "",
              row(["mode", "min (Hz)", "at P (m)", "volume mean (Hz)", "max (Hz)"]), row(["---"] * 5)]
    for k in range(6):
        lines.append(row([k + 1, f"{mm.minimum[k]:.3f}", ", ".join(f"{v:.3f}" for v in mm.argmin[k]), f"{mm.mean[k]:.3f}",
                          f"{mm.frequency[..., k].max():.3f}"]))
    lines += ["", f"![f1 over the three layers]({FIGURE})", "",
              "**Inertia sensitivity** of the first frequency (lumped springs):", "",
              row(["factor", "f1 min (Hz)", "f1 volume mean (Hz)", "mean vs x1 (%)"]), row(["---"] * 4)]
    base = {r["parameter"]: r["mean_hz"] for r in sens if r["factor"] == 1.0}
    for r in sens:
        lines.append(row([f"{r['parameter']} x {r['factor']:.1f}", f"{r['min_hz']:.3f}", f"{r['mean_hz']:.3f}",
                          f"{100 * (r['mean_hz'] / base[r['parameter']] - 1):+.2f}"]))
    lines += ["", "**Modal expansion** against the static route's compliance (configurations (1) and (2), all modes kept):", ""]
    lines += expansion(p)
    lines += ["", "**OpenSees eigen** on the FE frame with the component model's masses, against the component route "
              "(configurations (1), (2) and 3 seeded random poses; gap = f_FE / f_Pinocchio - 1, the largest over the poses; "
              "the last row against the lumped route):", ""]
    lines += fe_table(p)
    text = "\n".join(lines)
    if args.check:
        return _docblock.check(args.check, "modes", text)
    print(text)
    if args.write:
        doc = Path(args.write)
        fig = modes_map.figure(mm)
        write_with_atomic(doc.parent / FIGURE, lambda path: fig.savefig(path, dpi=100))
        _docblock.write(doc, "modes", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

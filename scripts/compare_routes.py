"""Component-spring Pinocchio route vs the paper's closed form: the tables of docs/compliance.md.

Usage: python scripts/compare_routes.py [--out docs/compliance_tables.md] [--poses 40] [--segments 20] [--fe-poses 200]
                                      [--nl-segments 20] [--load-steps 10]

Writes (atomically) a markdown file with: configurations (1) and (2) per part and per component group;
the workspace statistics; the convergence of the segmented limb body in N; the sign of the self-weight
term that Pinocchio's gravity gives; the geometrically non-linear equilibrium at gravity x1, x10, x100 on
the URDF spring models (spr3pin.spr3.routes.dispatch.nonlinear_deflect).
Every number is computed here. Units: mm and 1e-4 rad as in the paper.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from spr3pin.io import write_text_atomic
from spr3pin.paper import closedform
from spr3pin.paper.crosscheck import QUANTITIES, compare_routes, relative_difference
from spr3pin.spr3 import components, twists
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import dispatch

SC = closedform.PAPER_SCALE
COLS = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def _row(label: str, v: np.ndarray) -> str:
    return f"| {label} | " + " | ".join(f"{x:.5g}" for x in v * SC) + " |"


def _head(first: str) -> list[str]:
    return [f"| {first} | " + " | ".join(COLS) + " |", "|---" * 7 + "|"]


def configurations(p, segments: int) -> list[str]:
    ws = p.workspace
    out = []
    for name, pose in (("(1)", [0.0, -ws.f, ws.H + ws.h / 2]), ("(2)", [ws.R, -ws.f, ws.H + ws.h / 2])):
        pose = np.array(pose)
        kin = inverse_kinematics(p, pose)
        d = closedform.deflect(p, pose, closedform.CUTTING_WRENCH, kin=kin)
        e = dispatch.pinocchio_deflect(p, pose, closedform.CUTTING_WRENCH, springs="component", segments=segments, kin=kin)
        dc = d.contributions()
        out += [f"### Configuration {name}, r = ({', '.join(f'{x:g}' for x in pose)}) m, component springs N = {segments}", ""]
        out += _head("part / route (mm, 1e-4 rad)")
        for part in twists.PARTS:
            out.append(_row(f"{part}: paper", d.parts[part][0]))
            out.append(_row(f"{part}: component", e.parts[part][0]))
        out.append(_row("total: paper", d.total[0]))
        out.append(_row("total: component", e.total[0]))
        out += ["", f"Per component group, gravity twist $t,G (configuration {name}):", ""]
        out += _head("group / route")
        for g in components.GROUPS:
            dg = sum(dc[g][k] for k in twists.PARTS if k != "external")[0]
            eg = sum(e.group_parts[g][k] for k in twists.PARTS if k != "external")[0]
            out.append(_row(f"{g}: paper", dg))
            out.append(_row(f"{g}: component", eg))
        out += ["", f"Per component group, external twist $t,E (configuration {name}):", ""]
        out += _head("group / route")
        for g in components.GROUPS:
            out.append(_row(f"{g}: paper", dc[g]["external"][0]))
            out.append(_row(f"{g}: component", e.group_parts[g]["external"][0]))
        out.append("")
    return out


def workspace(p, n: int, segments: int) -> list[str]:
    poses = random_workspace_poses(p.workspace, n, 0)
    res = {k: compare_routes(p, poses, k, segments=segments, progress=True) for k in ("lumped", "component")}
    out = [f"### Over {n} random workspace poses (seed 0): largest relative difference from the closed form", "",
           "| quantity | lumped | component |", "|---|---|---|"]
    out += [f"| {q} | {res['lumped'][q]:.3e} | {res['component'][q]:.3e} |" for q in QUANTITIES]
    return out + [""]


def convergence(p) -> list[str]:
    pose = np.array([0.0, -p.workspace.f, p.workspace.H + p.workspace.h / 2])
    kin = inverse_kinematics(p, pose)
    d = closedform.deflect(p, pose, None, kin=kin)
    ref = dispatch.pinocchio_deflect(p, pose, None, springs="component", segments=64, kin=kin)
    r = ref.group_parts["limb_body"]["gravity_limbs_distributed"][0]
    out = ["### Limb body as a beam of N segments (configuration (1))", "",
           "Limb-body share of $t,GL'' (dthx, 1e-4 rad; the bending and the axial sag under the limb's own weight) "
           "against N = 64, and the relative difference of C from the closed form's Eq. (20) (Table 2's coupling "
           "c_y4z4,L_body included, as the spring at B of the split shared with the FE model):", "",
           "| N | dthx limb-body GL'' (component) | N = 64 | rel. diff | C rel. diff from Eq. (20) |", "|---|---|---|---|---|"]
    for n in (1, 2, 4, 8, 16, 32):
        e = dispatch.pinocchio_deflect(p, pose, None, springs="component", segments=n, kin=kin)
        got = e.group_parts["limb_body"]["gravity_limbs_distributed"][0]
        rc = np.abs(e.compliance - d.compliance).max() / np.abs(d.compliance).max()
        out.append(f"| {n} | {got[3] * 1e4:.6g} | {r[3] * 1e4:.6g} | {abs(got[3] - r[3]) / abs(r[3]):.2e} | {rc:.2e} |")
    return out + [""]


def fe_comparison(p, n: int, segments: int) -> list[str]:
    """The component route against the FE frame (spr3pin.fe.opensees) under gravity over n random poses."""
    from spr3pin.fe import opensees as fe
    from spr3pin.spr3.routes import oracle, result

    poses = random_workspace_poses(p.workspace, n, 0)
    F = np.array([fe.fe_deflect(p, x).gravity for x in tqdm(poses, desc="FE", leave=False)])
    out = [f"### Component route vs the FE frame (`spr3pin fe`) under gravity, {n} random workspace poses (seed 0)", "",
           "Largest |component - FE| / |FE| of the gravity twist $t,G over the poses:", "",
           "| N | dy | dthx | all six (relative to the largest) |", "|---|---|---|---|"]
    for N in (segments, 4 * segments):
        e = dispatch.pinocchio_deflect(p, poses, None, springs="component", segments=N).gravity
        dy = np.abs(e[:, 1] - F[:, 1]) / np.abs(F[:, 1])
        dthx = np.abs(e[:, 3] - F[:, 3]) / np.abs(F[:, 3])
        out.append(f"| {N} | {dy.max():.2e} | {dthx.max():.2e} | {relative_difference(e, F).max():.2e} |")
    out += ["", "What the FE frame has and the component route leaves out, added to the in-code model "
            "(`oracle.pose_model(..., extras=...)`, N = 8, 5 poses): largest relative change of C and of $t,G.", "",
            "| added | C | $t,G |", "|---|---|---|"]
    kin = inverse_kinematics(p, poses[:5])

    def grav(r: dict) -> np.ndarray:
        return sum(r["parts"][k] for k in ("gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed"))

    for extra in oracle.EXTRAS:
        dc = dg = 0.0
        for k in range(5):
            a = result.pose_statics(oracle.pose_model(p, kin, k, "component", 8), np.zeros(6))
            b = result.pose_statics(oracle.pose_model(p, kin, k, "component", 8, (extra,)), np.zeros(6))
            dc = max(dc, np.abs(b["compliance"] - a["compliance"]).max() / np.abs(a["compliance"]).max())
            dg = max(dg, np.abs(grav(b) - grav(a)).max() / np.abs(grav(a)).max())
        out.append(f"| {extra} | {dc:.1e} | {dg:.1e} |")
    return out + [""]


def sign(p, segments: int) -> list[str]:
    pose = np.array([0.0, -p.workspace.f, p.workspace.H + p.workspace.h / 2])
    kin = inverse_kinematics(p, pose)
    e = dispatch.pinocchio_deflect(p, pose, None, springs="component", segments=segments, kin=kin)
    out = ["### Sign of the self-weight term $t,GL'' (configuration (1), dthx and dy)", "",
           "| route | dy (mm) | dthx (1e-4 rad) | total gravity dthx |", "|---|---|---|---|"]
    for reading in ("minus", "printed"):
        d = closedform.deflect(p.replace(readings__rho2_sign=reading), pose, None, kin=kin)
        v = d.parts["gravity_limbs_distributed"][0]
        out.append(f"| closed form, rho'' {reading} | {v[1] * 1e3:.5g} | {v[3] * 1e4:.5g} | {d.gravity[0][3] * 1e4:.5g} |")
    v = e.parts["gravity_limbs_distributed"][0]
    out.append(f"| Pinocchio gravity on the beam (component, N = {segments}) | {v[1] * 1e3:.5g} | {v[3] * 1e4:.5g} | {e.gravity[0][3] * 1e4:.5g} |")
    return out + [""]


def nonlinear(p, segments: int, steps: int = 10) -> list[str]:
    """The non-linear equilibrium on the URDF spring models (dispatch.nonlinear_deflect) at gravity x1, x10, x100."""
    pose = np.array([0.0, -p.workspace.f, p.workspace.H + p.workspace.h / 2])
    kin = inverse_kinematics(p, pose)
    out = ["### Geometrically non-linear equilibrium (configuration (1), gravity only, URDF spring models)", "",
           f"`dispatch.nonlinear_deflect`: load stepping ({steps} steps) with Newton on the full Pinocchio geometry vs "
           "the linear statics of the same model; twist = [P - P0; log3(R R0^T)] from the nominal assembly; relative "
           "gap = max |t_nl - t_lin| / max |t_lin| (m and rad together). mm and 1e-4 rad.", "",
           "| springs | gravity x | linear dy | non-linear dy | linear dz | non-linear dz | linear dthx | non-linear dthx "
           "| dz change | Newton iterations | residual (N) | relative gap |", "|---" * 12 + "|"]
    for kind in ("lumped", "component"):
        for s in tqdm((1.0, 10.0, 100.0), desc=f"non-linear {kind}", leave=False):
            r = dispatch.nonlinear_deflect(p, pose, None, springs=kind, segments=segments, gravity_scale=s, steps=steps,
                                          kin=kin)
            lin, nl = r.linear * SC, r.twist * SC
            label = kind if kind == "lumped" else f"component N={segments}"
            out.append(f"| {label} | {s:g} | {lin[1]:.5g} | {nl[1]:.5g} | {lin[2]:.4g} | {nl[2]:.4g} | {lin[3]:.5g} | "
                       f"{nl[3]:.5g} | {nl[2] - lin[2]:.4g} | {r.iterations} | {r.residual:.1e} | {r.relative_gap:.2e} |")
    return out + [""]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/compliance_tables.md"))
    ap.add_argument("--poses", type=int, default=40)
    ap.add_argument("--segments", type=int, default=20)
    ap.add_argument("--nl-segments", type=int, default=20, help="beam segments in the non-linear study")
    ap.add_argument("--load-steps", type=int, default=10, help="load steps in the non-linear study")
    ap.add_argument("--fe-poses", type=int, default=200, help="random poses of the component vs FE comparison")
    a = ap.parse_args()
    p = paper_params()
    lines = ["# Pinocchio route vs closed form (generated by scripts/compare_routes.py; do not edit)", ""]
    lines += configurations(p, a.segments)
    lines += workspace(p, a.poses, a.segments)
    lines += convergence(p)
    lines += fe_comparison(p, a.fe_poses, a.segments)
    lines += sign(p, a.segments)
    lines += nonlinear(p, a.nl_segments, a.load_steps)
    write_text_atomic(a.out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

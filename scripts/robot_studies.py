#!/usr/bin/env python
"""Every number of the ``--robot`` sections of docs/modes.md and docs/studies.md: the modes of the Stewart
platform (massless legs) against its rigid-platform model written here from machines/stewart/geometry.toml,
hybrid5's modes at a pose and over its workspace, and hybrid5's sensitivity (every exact derivative against
central differences), uncertainty band and design sweep.

    python scripts/robot_studies.py                                           # print both blocks
    python scripts/robot_studies.py --write-modes docs/modes.md --write-studies docs/studies.md
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.linalg

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import _docblock

from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import as_pose, assemble, deflect, rpy_matrix
from spr3pin.closedloop.machine_modes import machine_modes
from spr3pin.closedloop.parameters import parameters, with_values
from spr3pin.studies import modes_map
from spr3pin.studies.machine_nodes import nodes, twists
from spr3pin.studies.machine_sensitivity import machine_sensitivity
from spr3pin.studies.sweep import machine_sweep, parse_axis
from spr3pin.studies.uncertainty import machine_uncertainty, machine_value, parse_tolerance

ROOT = Path(__file__).resolve().parents[1]
STEWART, HYBRID5 = ROOT / "machines" / "stewart", ROOT / "machines" / "hybrid5"
H5_POSE = as_pose([0.0, -0.2, 1.88], [0.0, 0.0, 1.0])  # configuration (1)'s tool position, tool axis along z


def row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def stewart_rigid(data: dict, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """w^2 of the rigid platform on six axial springs, from geometry.toml alone (tool frame at p, platform
    rotation R from the reference): K = J^T diag(k) J, M = m A^T A + diag(0, R I_c R^T) at the tool point."""
    g, ms = data["geometry"], data["mass"]
    k = np.arange(3)
    a = np.radians(np.ravel(np.column_stack([120 * k - g["base_half_angle_deg"], 120 * k + g["base_half_angle_deg"]])))
    b = np.radians(np.ravel(np.column_stack([120 * k - 60 + g["platform_half_angle_deg"], 120 * k + 60 - g["platform_half_angle_deg"]])))
    A = g["base_radius"] * np.stack([np.cos(a), np.sin(a), np.zeros(6)], axis=1)
    B0 = g["platform_radius"] * np.stack([np.cos(b), np.sin(b), np.zeros(6)], axis=1)  # platform frame, origin Op (the joint plane)
    Op = p - R @ np.array([0.0, 0.0, g["tool_offset"]])
    B = Op + B0 @ R.T
    u = (B - A) / np.linalg.norm(B - A, axis=1)[:, None]
    J = np.hstack([u, np.cross(B - p, u)])
    K = J.T @ (data["stiffness"]["leg_axial"] * J)
    m = ms["platform"]
    r = Op + R @ np.asarray(ms["platform_com"], float) - p
    rx = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    Ah = np.hstack([np.eye(3), -rx])
    M = m * Ah.T @ Ah
    M[3:, 3:] += m * ms["platform_radius_of_gyration"] ** 2 * np.eye(3)
    return scipy.linalg.eigh(K, M, eigvals_only=True)


def modes_block() -> list[str]:
    data = tomllib.loads((STEWART / "geometry.toml").read_text(encoding="utf-8"))
    st = load(STEWART)
    massless = with_values(st, {p.name: 0.0 for p in parameters(st) if p.name.startswith("mass.leg")})
    home = np.array([0.0, 0.0, data["geometry"]["home_height"] + data["geometry"]["tool_offset"]])
    lines = ["```text", "$ python scripts/robot_studies.py --write-modes docs/modes.md --write-studies docs/studies.md", "```", "",
             ("**Stewart platform, legs massless** (`machines/stewart` with every `mass.leg*` at 0): the generic modes "
             "against the rigid platform (mass, inertia about its centre, at the tool point) on K = J^T diag(k) J, "
             "both from `geometry.toml`:"), "",
             row(["tool pose", "f1 ... f6 (Hz), generic", "max relative gap"]), row(["---"] * 3)]
    for label, pos, rpy in (("home", home, (0.0, 0.0, 0.0)), ("(+0.03, -0.02, +0.02) m, rpy (0.05, -0.04, 0.1) rad",
                                                               home + np.array([0.03, -0.02, 0.02]), (0.05, -0.04, 0.1))):
        q = assemble(massless, as_pose(pos, rpy=rpy))
        f = machine_modes(massless, q=q).frequency[0]
        w2 = stewart_rigid(data, pos, rpy_matrix(rpy))
        gap = np.abs(f / (np.sqrt(w2) / (2 * np.pi)) - 1).max()
        lines.append(row([label, ", ".join(f"{v:.3f}" for v in f), f"{gap:.1e}"]))
    h5 = load(HYBRID5)
    q = assemble(h5, H5_POSE)
    mm = machine_modes(h5, q=q)
    md = mm.modes
    C = deflect(h5, q=q).compliance
    groups = list(mm.groups)
    lines += ["", ("**hybrid5** at the tool position (0, -0.2, 1.88) m, tool axis z (`spr3pin modes --robot machines/hybrid5 "
              "--pose 0 -0.2 1.88 --axis 0 0 1 --n 8`), energy shares per component group (%):"), "",
              row(["mode", "f (Hz)", "m_eff x, y, z (kg)", *groups]), row(["---"] * (3 + len(groups)))]
    for k in range(8):
        lines.append(row([k + 1, f"{md.frequency[0, k]:.3f}", ", ".join(f"{v:.1f}" for v in md.effective_mass[0, :, k]),
                          *(f"{100 * mm.groups[g][0, k]:.1f}" for g in groups)]))
    exp_gap = np.abs(md.compliance()[0] - C).max() / np.abs(C).max()
    share_gap = np.abs(sum(mm.groups.values())[0] - 1).max()
    lines += ["", (f"All {md.omega2.shape[1]} modes: the modal expansion equals the statics' compliance to {exp_gap:.1e} "
              f"(relative to its largest entry); the group shares sum to 1 to {share_gap:.1e}."), ""]
    mp = modes_map.compute_machine(h5, 11, None, 3, order=4, progress=sys.stderr.isatty())
    lines += [(f"**hybrid5 over its workspace** (`spr3pin modes --robot machines/hybrid5 --map --n 3`: 11 radii x 40 angles x 3 "
              f"layers = {int(np.prod(mp.frequency.shape[:3])):,} poses, volume mean by the order-4 quadrature):"), "",
              row(["mode", "min (Hz)", "at (m)", "volume mean (Hz)", "max (Hz)"]), row(["---"] * 5)]
    for k in range(3):
        lines.append(row([k + 1, f"{mp.minimum[k]:.3f}", ", ".join(f"{v:.3f}" for v in mp.argmin[k]), f"{mp.mean[k]:.3f}",
                          f"{mp.frequency[..., k].max():.3f}"]))
    return lines


def studies_block() -> list[str]:
    h5 = load(HYBRID5)
    nd = nodes(h5, (4, 8, 2))
    s = machine_sensitivity(h5, nd=nd)
    worst = 0.0
    for name, d in s.derivative.items():
        p = s.value[name]
        h = 1e-4 * abs(p) if p else 1e-4
        fd = (nd.mean(twists(with_values(h5, {name: p + h}), nd)) - nd.mean(twists(with_values(h5, {name: p - h}), nd))) / (2 * h)
        if np.abs(d).max() > 0:
            worst = max(worst, float(np.abs(fd - d).max() / np.abs(d).max()))
    el = s.elasticity
    lines = ["```text", "$ python scripts/robot_studies.py --write-modes docs/modes.md --write-studies docs/studies.md", "```", "",
             (f"**Sensitivity** (`spr3pin sensitivity --robot machines/hybrid5`, gravity, 4 x 8 x 2 nodes): {len(s.derivative)} "
             f"named parameters; mean dy {s.mean[1] * 1e3:+.4f} mm, mean dthx {s.mean[3] * 1e4:+.4f} 1e-4 rad. The five largest "
             "|elasticities| of mean dy:"), "", row(["parameter", "value", "e(dy)", "e(dthx)"]), row(["---"] * 4)]
    for k in s.ranked(1)[:5]:
        lines.append(row([f"`{k}`", f"{s.value[k]:.4g}" + ("" if s.unit[k] == "1" else f" {s.unit[k]}"), f"{el[k][1]:+.4f}", f"{el[k][3]:+.4f}"]))
    ke = s.kind_elasticity()
    lines += ["", (f"Every derivative against central differences of the whole study (step 1e-4 relative): largest gap "
              f"{worst:.1e} relative to the derivative's largest component. The spring scales' elasticities sum to "
              f"{ke['spring'][1]:+.6f} (dy) and {ke['spring'][3]:+.6f} (dthx): Euler's identity, the twist being homogeneous "
              "of degree one in the compliances (rests with them)."), ""]
    rng = tuple(parse_tolerance(t, machine_value(h5)) for t in ("mass.head_spindle=20%", "spring.head/A_drive=50%"))
    b = machine_uncertainty(h5, rng, pose=H5_POSE, sizes=(4, 8, 2))
    mc = machine_uncertainty(h5, rng, pose=H5_POSE, method="montecarlo", n=100, seed=0, sizes=(4, 8, 2))
    lines += [("**Uncertainty** (`spr3pin uncertainty --robot machines/hybrid5 --tol mass.head_spindle=20% --tol "
              "spring.head/A_drive=50% --pose 0 -0.2 1.88 --axis 0 0 1`, interval: a vertex band, not exact, since a spring "
              "scale is uncertain; and Monte Carlo, 100 samples, seed 0):"), "",
              row(["output", "nominal", "interval lo", "interval hi", "Monte Carlo lo", "Monte Carlo hi"]), row(["---"] * 6)]
    for key, sc, unit in (("pose_dy", 1e3, "mm"), ("pose_dthx", 1e4, "1e-4 rad"), ("mean_dy", 1e3, "mm"), ("mean_dthx", 1e4, "1e-4 rad")):
        i = b.keys.index(key)
        lines.append(row([f"{key} ({unit})", f"{b.nominal[i] * sc:.4f}", f"{b.lo[i] * sc:.4f}", f"{b.hi[i] * sc:.4f}",
                          f"{mc.lo[i] * sc:.4f}", f"{mc.hi[i] * sc:.4f}"]))
    axes = (parse_axis("mass.head_spindle=40:90:3", machine_value(h5)), parse_axis("spring.head/A_drive=0.5:2:3", machine_value(h5)))
    res = machine_sweep(h5, axes)
    lines += ["", ("**Sweep** (`spr3pin sweep --robot machines/hybrid5 --param mass.head_spindle=40:90:3 --param "
              "spring.head/A_drive=0.5:2:3`):"), "",
              row(["mass.head_spindle (kg)", "spring.head/A_drive", "mean dy (mm)", "mean dthx (1e-4 rad)", "worst dp (mm)",
                   "worst dtheta (1e-4 rad)"]), row(["---"] * 6)]
    for pt, r in zip(res.points, res.table):
        lines.append(row([f"{pt[0]:g}", f"{pt[1]:g}", f"{r[1] * 1e3:.4f}", f"{r[3] * 1e4:.4f}", f"{r[6] * 1e3:.4f}", f"{r[7] * 1e4:.4f}"]))
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write-modes", metavar="MD", help="replace the block between the robot-modes markers in MD")
    ap.add_argument("--write-studies", metavar="MD", help="replace the block between the robot-studies markers in MD")
    args = ap.parse_args()
    mtext, stext = "\n".join(modes_block()), "\n".join(studies_block())
    print(mtext + "\n\n" + stext)
    if args.write_modes:
        _docblock.write(args.write_modes, "robot-modes", mtext)
    if args.write_studies:
        _docblock.write(args.write_studies, "robot-studies", stext)
    return 0


if __name__ == "__main__":
    sys.exit(main())

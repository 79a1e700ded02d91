"""``spr3pin fe``: the FE frame model's deflection of P at one pose, against the closed form; with ``--robot``
the OpenSees frame of a machine from files (``spr3pin.fe.machine``) against its generic statics."""

from __future__ import annotations

import argparse

import numpy as np

from ..errors import InputError
from ..paper.reproduce import PAPER_SCALE
from ._common import (
    LIMITS,
    TWIST_UNITS,
    add_json_arg,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    checked_pose,
    finite_float,
    params_from,
    print_json,
)
from .machine_args import TWIST_UNITS as ROBOT_TWIST_UNITS
from .machine_args import add_robot_arg, pose_from, refuse_axis_without_robot, robot_from, tool_pose

__all__ = ["LABELS", "add_parser", "robot_record", "run", "run_robot"]

LABELS = {
    "external": "$t,E  external wrench",
    "gravity_platform": "$t,GP platform weight",
    "gravity_limbs": "$t,GL limbs' weight",
    "gravity": "$t,G  all weight",
    "total": "$t    total",
}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "fe", help="FE frame model (OpenSees) against the closed form at one pose",
        description="Deflection of P at one pose by an FE frame model (rigid base and platform, joints as "
        "zero-length springs with the compliances of Tables 2-5, limb bodies as beams carrying their own "
        "weight; needs the extra spr3pin[fe]), side by side with the closed form, the modelling differences "
        "named and sized. " + TWIST_UNITS + "; printed in mm and 1e-4 rad, SI in --json. With --robot: the "
        "OpenSees frame of a machine from files (rigid bodies, its joints and spring blocks as zero-length "
        "springs, its closures, its masses' weight) against the generic statics of deflect --robot, and their gap.",
    )
    add_pose_arg(p)
    add_robot_arg(p)
    p.add_argument("--rigid-factor", type=finite_float, default=None, metavar="F",
                   help="with --robot: the penalty of a rigid direction over the stiffest spring (default 1e4, at least "
                   "1000; the frame is solved at F, F/10 and F/100 and the penalty's error removed to second order, spr3pin/data/docs/fe.md)")
    add_wrench_arg(p)
    add_params_arg(p)
    p.add_argument("--elements", nargs=2, type=bounded_int(1, "fe_elements"), metavar=("SPAN", "OVERHANG"), default=(4, 2),
                   help="beam elements per limb between A and B and beyond B (default 4 2, at most " + str(LIMITS["fe_elements"]) + " each; the result does not depend on them)")
    add_json_arg(p)
    return p


def robot_record(m, rec: dict, wrench) -> dict:
    """The JSON record of ``fe --robot`` (SI units) from :func:`spr3pin.fe.machine.compare`'s."""
    fe = rec["fe"]
    return {"robot": m.name, "files": {k: str(v) for k, v in m.files.items()}, "tool_frame": m.tool_frame, "axes": m.frame,
            "tool_pose": tool_pose(m, rec["placement"]), "orientation": rec["resolved"],
            "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float),
            "fe": {"compliance": fe.compliance, "twist": fe.parts}, "generic": {"compliance": rec["generic_compliance"],
                                                                          "twist": rec["generic"]},
            "gap": rec["gaps"], "frame": {"nodes": fe.nodes, **fe.elements, "rigid_factor": fe.rigid_factor, "levels": fe.levels,
                                           "length": fe.length},
            "units": {"twist": ROBOT_TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))",
                      "gap": "max |FE - generic| / max |generic| of the twists [u; L theta] and of D C D, D = diag(1, 1, 1, L, L, L), "
                             "L = frame.length (m), the machine's size"}}


def run_robot(args: argparse.Namespace) -> int:
    """``fe --robot PATH``: the FE frame of the machine from files at the tool pose against its generic statics."""
    from ..fe.machine import LEVELS, RIGID_FACTOR, compare

    m = robot_from(args, ("params", "allow_outside"))
    if tuple(args.elements) != (4, 2):
        raise InputError("--elements is an option of the built-in 3-SPR, not of --robot")
    rigid = RIGID_FACTOR if args.rigid_factor is None else args.rigid_factor
    if not rigid >= 10.0**LEVELS:
        raise InputError(f"--rigid-factor must be at least {10.0**LEVELS:g}, not {rigid:g}")
    rec = robot_record(m, compare(m, pose_from(args), args.wrench, rigid_factor=rigid), args.wrench)
    if args.json:
        print_json(rec)
        return 0
    fr = rec["frame"]
    pos = ", ".join(f"{v:.4f}" for v in rec["tool_pose"]["position"])
    out = [f"robot: {rec['robot']} ({rec['files']['urdf']}), tool frame {rec['tool_frame']} at ({pos}) m, axes {rec['axes']}",
           *([rec["orientation"]] if rec["orientation"] else []),
           (f"FE frame (OpenSees) of {fr['nodes']} nodes: {fr['bodies']} rigid bodies, {fr['joint elements']} joint elements "
            f"({fr['coupled blocks']} coupled blocks), {fr['closures']} closures, {fr['masses']} masses; rigid factor {fr['rigid_factor']:g}, {fr['levels']} levels"),
           f"  {'[mm, 1e-4 rad]':<26s}" + "".join(f" {c:>11s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz"))]
    for k in ("external", "gravity", "total"):
        out.append(f"  {k:<17s}{'FE':>9s}" + "".join(f" {v:>11.5g}" for v in rec["fe"]["twist"][k] * PAPER_SCALE))
        out.append(f"  {'':<17s}{'generic':>9s}" + "".join(f" {v:>11.5g}" for v in rec["generic"]["twist"][k] * PAPER_SCALE))
    out.append(f"gap FE - generic statics (max |difference| / max |generic|, rotations x L = {fr['length']:.4g} m): "
               + ", ".join(f"{k} {v:.1e}" for k, v in rec["gap"].items()))
    print("\n".join(out))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    refuse_axis_without_robot(args)
    if args.rigid_factor is not None:
        raise InputError("--rigid-factor needs --robot")
    from ..fe.opensees import COMPARED_PARTS, DIFFERENCES, FEOptions, compare  # Pinocchio and SciPy only when computing

    params = params_from(args)
    options = FEOptions(n_span=args.elements[0], n_overhang=args.elements[1])
    from ..spr3.robot import PAPER_FRAME  # the built-in 3-SPR's numbers: the paper's {R} (the URDF frame paper_R)

    rec = {"axes": PAPER_FRAME, **compare(params, checked_pose(args, params), args.wrench, options)}
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    out = [f"pose r = ({pose}) m, axes {rec['axes']} (the paper's {{R}})" + ("" if rec["in_workspace"] else "  [outside the task workspace]"),
           "limb lengths q = (" + ", ".join(f"{v:.4f}" for v in rec["limb_lengths"]) + f") m; FE frame of {rec['nodes']} nodes",
           f"  {'[mm, 1e-4 rad]':<34s}" + "".join(f" {c:>11s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz"))]
    for k in COMPARED_PARTS:
        out.append(f"  {LABELS[k]:<23s}{'FE':>11s}" + "".join(f" {v:>11.5g}" for v in rec["fe"][k] * PAPER_SCALE))
        out.append(f"  {'':<23s}{'closed':>11s}" + "".join(f" {v:>11.5g}" for v in rec["closed_form"][k] * PAPER_SCALE))
    out.append("FE - closed form under the limbs' weight, by named difference [mm, 1e-4 rad]:")
    for k, v in rec["named_differences"].items():
        out.append(f"  {k:<34s}" + "".join(f" {x:>11.3g}" for x in v * PAPER_SCALE))
    left = rec["residual_after_named"]["total"]
    scale = np.abs(rec["fe"]["total"]).max()
    out.append(f"  left after them (total): {np.abs(left).max() / scale if scale else 0.0:.1e} of the largest component")
    for k, text in DIFFERENCES.items():
        out.append(f"  {k}: {text}")
    print("\n".join(out))
    return 0

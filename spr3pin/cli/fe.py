"""``spr3pin fe``: the FE frame model's deflection of P at one pose, against the closed form."""

from __future__ import annotations

import argparse

import numpy as np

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
    params_from,
    print_json,
)

__all__ = ["LABELS", "add_parser", "run"]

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
        "named and sized. " + TWIST_UNITS + "; printed in mm and 1e-4 rad, SI in --json.",
    )
    add_pose_arg(p)
    add_wrench_arg(p)
    add_params_arg(p)
    p.add_argument("--elements", nargs=2, type=bounded_int(1, "fe_elements"), metavar=("SPAN", "OVERHANG"), default=(4, 2),
                   help="beam elements per limb between A and B and beyond B (default 4 2, at most " + str(LIMITS["fe_elements"]) + " each; the result does not depend on them)")
    add_json_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    from ..fe.opensees import COMPARED_PARTS, DIFFERENCES, FEOptions, compare  # Pinocchio and SciPy only when computing

    params = params_from(args)
    options = FEOptions(n_span=args.elements[0], n_overhang=args.elements[1])
    rec = compare(params, checked_pose(args, params), args.wrench, options)
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    out = [f"pose r = ({pose}) m" + ("" if rec["in_workspace"] else "  [outside the task workspace]"),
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

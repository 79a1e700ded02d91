"""``spr3pin deflect``: the deflection of P at one pose under gravity and an external wrench."""

from __future__ import annotations

import argparse

import numpy as np

from ..paper import deflect
from ..springs import SPRING_KINDS, pinocchio_deflect
from ..reproduce import PAPER_SCALE
from ._common import TWIST_UNITS, add_json_arg, add_params_arg, add_pose_arg, add_wrench_arg, params_from, print_json

TWIST_KEYS = ("external", "gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed", "total")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "deflect", help="deflection of P at one pose",
        description="Deflection twist of P at one pose under the weight of the platform and limbs and an external "
        "wrench, with its decomposition (Eqs. 20-22) and the Cartesian compliance matrix. " + TWIST_UNITS + ".",
    )
    add_pose_arg(p)
    add_wrench_arg(p)
    add_route_args(p)
    add_params_arg(p)
    add_json_arg(p)
    return p


def add_route_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--route", choices=("paper", "pinocchio"), default="paper",
                   help="paper: the closed form (Eqs. 20-22); pinocchio: springs on the Pinocchio model, constrained statics")
    p.add_argument("--springs", choices=SPRING_KINDS, default="lumped",
                   help="with --route pinocchio: lumped (the paper's 2x2 joint-space springs) or component (a spring per "
                   "component, limb body as a beam carrying its own weight)")
    p.add_argument("--segments", type=int, default=20, metavar="N", help="beam segments of each limb body (component springs)")


def deflection_record(params, pose, wrench, route: str = "paper", springs: str = "lumped", segments: int = 20) -> dict:
    """The JSON record of ``spr3pin deflect`` (SI units); the same schema for both routes."""
    if route == "pinocchio":
        if segments < 1:
            from ..errors import InputError

            raise InputError(f"--segments must be at least 1, not {segments}")
        d = pinocchio_deflect(params, pose, wrench, springs=springs, segments=segments)
    else:
        d = deflect(params, pose, wrench)
    tw = {
        "external": d.parts["external"][0],
        "gravity": d.gravity[0],
        "gravity_platform": d.parts["gravity_platform"][0],
        "gravity_limbs_lumped": d.parts["gravity_limbs_lumped"][0],
        "gravity_limbs_distributed": d.parts["gravity_limbs_distributed"][0],
        "total": d.total[0],
    }
    rec = {
        "route": route,
        "pose": d.kin.r[0],
        "in_workspace": bool(d.kin.in_workspace[0]),
        "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float),
        "limb_lengths": d.kin.q[0],
        "compliance": d.compliance[0],
        "twist": tw,
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
    }
    if route == "pinocchio":
        rec["springs"] = springs
        if springs == "component":
            rec["segments"] = segments
    return rec


def run(args: argparse.Namespace) -> int:
    params = params_from(args)
    rec = deflection_record(params, np.array(args.pose), args.wrench, args.route, args.springs, args.segments)
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    route = rec["route"] + (f" ({rec['springs']} springs)" if "springs" in rec else "")
    lines = [f"route: {route}", f"pose r = ({pose}) m" + ("" if rec["in_workspace"] else "  [outside the task workspace]")]
    lines.append("limb lengths q = (" + ", ".join(f"{v:.4f}" for v in rec["limb_lengths"]) + ") m")
    lines.append(f"  {'twist [mm, 1e-4 rad]':<28s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")))
    for k in TWIST_KEYS:
        lines.append(f"  {k:<28s}" + "".join(f"{v:>12.5g}" for v in rec["twist"][k] * PAPER_SCALE))
    print("\n".join(lines))
    return 0

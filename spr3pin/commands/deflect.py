"""``spr3pin deflect``: the deflection of P at one pose under gravity and an external wrench."""

from __future__ import annotations

import argparse

import numpy as np

from ..paper import deflect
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
    add_params_arg(p)
    add_json_arg(p)
    return p


def deflection_record(params, pose, wrench) -> dict:
    """The JSON record of ``spr3pin deflect`` (SI units)."""
    d = deflect(params, pose, wrench)
    tw = {
        "external": d.parts["external"][0],
        "gravity": d.gravity[0],
        "gravity_platform": d.parts["gravity_platform"][0],
        "gravity_limbs_lumped": d.parts["gravity_limbs_lumped"][0],
        "gravity_limbs_distributed": d.parts["gravity_limbs_distributed"][0],
        "total": d.total[0],
    }
    return {
        "route": "paper",
        "pose": d.kin.r[0],
        "in_workspace": bool(d.kin.in_workspace[0]),
        "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float),
        "limb_lengths": d.kin.q[0],
        "compliance": d.compliance[0],
        "twist": tw,
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
    }


def run(args: argparse.Namespace) -> int:
    params = params_from(args)
    rec = deflection_record(params, np.array(args.pose), args.wrench)
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    lines = [f"pose r = ({pose}) m" + ("" if rec["in_workspace"] else "  [outside the task workspace]")]
    lines.append("limb lengths q = (" + ", ".join(f"{v:.4f}" for v in rec["limb_lengths"]) + ") m")
    lines.append(f"  {'twist [mm, 1e-4 rad]':<28s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")))
    for k in TWIST_KEYS:
        lines.append(f"  {k:<28s}" + "".join(f"{v:>12.5g}" for v in rec["twist"][k] * PAPER_SCALE))
    print("\n".join(lines))
    return 0

"""``spr3pin deflect``: the deflection of P at one pose under gravity and an external wrench."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import InputError
from ..paper.closedform import deflect
from ..paper.reproduce import PAPER_SCALE
from ..spr3.kinematics import condition_number
from ..spr3.routes.dispatch import nonlinear_deflect, pinocchio_deflect
from ..spr3.routes.result import SPRING_KINDS
from ._common import (
    LIMITS,
    TWIST_UNITS,
    add_json_arg,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    finite_float,
    params_from,
    pose_from,
    print_json,
)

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
    p.add_argument("--segments", type=bounded_int(1, "segments"), default=20, metavar="N", help=f"beam segments of each limb body (component springs; at most {LIMITS['segments']})")
    p.add_argument("--nonlinear", action="store_true",
                   help="with --route pinocchio: also solve the geometrically non-linear equilibrium (load stepping with "
                   "Newton on the full geometry) and compare its total twist with the linear one of the same model")
    p.add_argument("--gravity-scale", type=finite_float, default=None, metavar="S",
                   help="with --nonlinear: gravity x S in the non-linear comparison (default 1; the decomposition "
                   "above stays at the machine's own weight)")
    p.add_argument("--load-steps", type=bounded_int(1, "load_steps"), default=None, metavar="N",
                   help="with --nonlinear: number of equal load increments (default 10)")


NONLINEAR_UNITS = ("total, linear_total, difference: [P - P0 (m); log3(R R0^T) (rad)] of the tool frame from the "
                   "nominal assembly, {R} axes (the linear one: J dq); relative_difference: max |difference| / "
                   "max |linear_total|; residual: max |force residual| (N, N m)")


def nonlinear_record(params, pose, wrench, springs: str = "lumped", segments: int = 20, gravity_scale: float = 1.0,
                     load_steps: int = 10) -> dict:
    """The ``nonlinear`` object of the JSON record (SI units, see NONLINEAR_UNITS)."""
    if not math.isfinite(gravity_scale):
        raise InputError(f"--gravity-scale must be finite, not {gravity_scale}")
    if load_steps < 1:
        raise InputError(f"--load-steps must be at least 1, not {load_steps}")
    r = nonlinear_deflect(params, pose, wrench, springs=springs, segments=segments, gravity_scale=gravity_scale,
                          steps=load_steps)
    return {"gravity_scale": r.gravity_scale, "load_steps": r.steps, "iterations": r.iterations,
            "step_iterations": list(r.step_iterations), "residual": r.residual, "total": r.twist,
            "linear_total": r.linear, "difference": r.difference, "relative_difference": r.relative_gap}


def deflection_record(params, pose, wrench, route: str = "paper", springs: str = "lumped", segments: int = 20,
                      nonlinear: bool = False, gravity_scale: float = 1.0, load_steps: int = 10) -> dict:
    """The JSON record of ``spr3pin deflect`` (SI units); the same schema for both routes, plus a
    ``nonlinear`` object with ``nonlinear`` (Pinocchio route only)."""
    if nonlinear and route != "pinocchio":
        raise InputError("--nonlinear needs --route pinocchio (the closed form is linear)")
    if route == "pinocchio":
        if segments < 1:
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
        "condition_number": float(condition_number(d.kin)[0]),
        "compliance": d.compliance[0],
        "twist": tw,
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
    }
    if route == "pinocchio":
        rec["springs"] = springs
        if springs == "component":
            rec["segments"] = segments
    if nonlinear:
        rec["nonlinear"] = nonlinear_record(params, pose, wrench, springs, segments, gravity_scale, load_steps)
        rec["units"]["nonlinear"] = NONLINEAR_UNITS
    return rec


def run(args: argparse.Namespace) -> int:
    if not args.nonlinear and (args.gravity_scale is not None or args.load_steps is not None):
        raise InputError("--gravity-scale and --load-steps need --nonlinear")
    params = params_from(args)
    gs = 1.0 if args.gravity_scale is None else args.gravity_scale
    steps = 10 if args.load_steps is None else args.load_steps
    rec = deflection_record(params, pose_from(args, params), args.wrench, args.route, args.springs, args.segments,
                            args.nonlinear, gs, steps)
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    route = rec["route"] + (f" ({rec['springs']} springs)" if "springs" in rec else "")
    lines = [f"route: {route}", f"pose r = ({pose}) m" + ("" if rec["in_workspace"] else "  [outside the task workspace]")]
    lines.append("limb lengths q = (" + ", ".join(f"{v:.4f}" for v in rec["limb_lengths"]) + f") m; cond(J) = {rec['condition_number']:.3g}")
    lines.append(f"  {'twist [mm, 1e-4 rad]':<28s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")))
    for k in TWIST_KEYS:
        lines.append(f"  {k:<28s}" + "".join(f"{v:>12.5g}" for v in rec["twist"][k] * PAPER_SCALE))
    if "nonlinear" in rec:
        nl = rec["nonlinear"]
        lines.append(f"non-linear equilibrium (gravity x{nl['gravity_scale']:g}, {nl['load_steps']} load steps, "
                     f"{nl['iterations']} Newton iterations, residual {nl['residual']:.2g} N, N m):")
        for label, key in (("total, linear", "linear_total"), ("total, non-linear", "total")):
            lines.append(f"  {label:<28s}" + "".join(f"{v:>12.5g}" for v in nl[key] * PAPER_SCALE))
        lines.append(f"  relative difference {nl['relative_difference']:.3e} (max |t_nl - t_lin| / max |t_lin|)")
    print("\n".join(lines))
    return 0

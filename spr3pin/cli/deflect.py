"""``spr3pin deflect``: the deflection of P at one pose under gravity and an external wrench."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import InputError
from ..paper.closedform import Deflection
from ..paper.completed import TERMS
from ..paper.reproduce import PAPER_SCALE
from ..registry import get_decomposed
from ..spr3.kinematics import condition_number
from ..spr3.routes.kinds import SPRING_KINDS, SpringKind
from ._common import (
    LIMITS,
    TWIST_UNITS,
    add_json_arg,
    add_model_arg,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    checked_pose,
    finite_float,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, format_record, pose_from, refuse_axis_without_robot, robot_from
from .machine_args import deflection_record as robot_record
from .path_args import add_poses_args, check_csv, format_table, poses_from_file
from .path_args import write_csv as write_path_csv

__all__ = ["NONLINEAR_UNITS", "ROUTE_OF", "TWIST_KEYS", "add_parser", "add_route_args", "deflection_record", "nonlinear_record", "resolve_model", "run", "run_robot"]

TWIST_KEYS = ("external", "gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed", "total")
#: --model -> (route, springs) of the --route/--springs aliases.
ROUTE_OF: dict[str, tuple[str, SpringKind | None]] = {"paper": ("paper", None), "completed": ("paper", None), "pinocchio": ("pinocchio", "lumped"),
            "pinocchio-component": ("pinocchio", "component"), "fe": ("fe", None)}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "deflect", help="deflection of P at one pose",
        description="Deflection twist of P at one pose under the weight of the platform and limbs and an external "
        "wrench, with its decomposition (Eqs. 20-22) and the Cartesian compliance matrix. " + TWIST_UNITS + ".",
    )
    add_pose_arg(p, required=False)
    add_wrench_arg(p)
    add_model_arg(p, default=None, default_text="paper, or what --route/--springs name")
    add_route_args(p)
    add_params_arg(p)
    add_robot_arg(p)
    add_poses_args(p)
    add_json_arg(p)
    return p


def add_route_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--route", choices=("paper", "pinocchio"), default=None,
                   help="alias of --model: paper = --model paper (the closed form, Eqs. 20-22); pinocchio = --model "
                   "pinocchio or, with --springs component, pinocchio-component (springs on the Pinocchio model)")
    p.add_argument("--springs", choices=SPRING_KINDS, default=None,
                   help="with --route pinocchio: lumped (the paper's 2x2 joint-space springs, default) or component (a "
                   "spring per component, limb body as a beam carrying its own weight)")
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


def nonlinear_record(params, pose, wrench, springs: SpringKind = "lumped", segments: int = 20, gravity_scale: float = 1.0,
                     load_steps: int = 10) -> dict:
    """The ``nonlinear`` object of the JSON record (SI units, see NONLINEAR_UNITS)."""
    if not math.isfinite(gravity_scale):
        raise InputError(f"--gravity-scale must be finite, not {gravity_scale}")
    if load_steps < 1:
        raise InputError(f"--load-steps must be at least 1, not {load_steps}")
    from ..spr3.routes.dispatch import nonlinear_deflect  # Pinocchio only when computing

    r = nonlinear_deflect(params, pose, wrench, springs=springs, segments=segments, gravity_scale=gravity_scale,
                          steps=load_steps)
    return {"gravity_scale": r.gravity_scale, "load_steps": r.steps, "iterations": r.iterations,
            "step_iterations": list(r.step_iterations), "residual": r.residual, "total": r.twist,
            "linear_total": r.linear, "difference": r.difference, "relative_difference": r.relative_gap}


def resolve_model(model: str | None, route: str | None, springs: str | None) -> str:
    """The model that ``--model`` and its aliases ``--route``/``--springs`` name (default ``paper``); they
    must not contradict each other."""
    if springs is not None and route not in (None, "pinocchio"):
        raise InputError("--springs needs --route pinocchio")
    if route is None and springs is not None:
        route = "pinocchio"
    alias = None if route is None else ("paper" if route == "paper" else
                                        "pinocchio-component" if springs == "component" else "pinocchio")
    if model is None:
        return alias or "paper"
    if alias is not None and not (alias == model or (route == "pinocchio" and springs is None and model == "pinocchio-component")):
        raise InputError(f"--route {route}{' --springs ' + springs if springs else ''} contradicts --model {model}")
    return model


def deflection_record(params, pose, wrench, route: str = "paper", springs: str = "lumped", segments: int = 20,
                      nonlinear: bool = False, gravity_scale: float = 1.0, load_steps: int = 10,
                      model: str | None = None) -> dict:
    """The JSON record of ``spr3pin deflect`` (SI units); the same schema for every model: ``twist`` with the
    parts of Eqs. (21)-(22), plus the completed model's named terms (:data:`spr3pin.completed.TERMS`, included
    in ``gravity`` and ``total``), and for the FE frame its limbs' part whole (``gravity_limbs``); a
    ``nonlinear`` object with ``nonlinear`` (Pinocchio route only). ``model`` (a registered name) overrides
    ``route``/``springs``."""
    from ..spr3.robot import PAPER_FRAME  # the built-in 3-SPR's numbers: the paper's {R} (the URDF frame paper_R)
    from ..spr3.routes.result import PinDeflection  # Pinocchio only when computing

    if model is None:
        model = "paper" if route == "paper" else "pinocchio-component" if springs == "component" else "pinocchio"
    route, kind = ROUTE_OF.get(model, (model, None))
    if nonlinear and route != "pinocchio":
        raise InputError("--nonlinear needs --route pinocchio (--model pinocchio or pinocchio-component; the closed "
                         "forms are linear)")
    notes = {}
    if route == "pinocchio":
        if segments < 1:
            raise InputError(f"--segments must be at least 1, not {segments}")
        from ..spr3.routes.dispatch import pinocchio_deflect

        d: PinDeflection | Deflection = pinocchio_deflect(params, pose, wrench, springs=kind or "lumped", segments=segments)
    elif route == "fe":
        return _fe_record(params, pose, wrench)
    else:
        d = get_decomposed(model)(params, pose, wrench)
    tw = {
        "external": d.parts["external"][0],
        "gravity": d.gravity[0],
        "gravity_platform": d.parts["gravity_platform"][0],
        "gravity_limbs_lumped": d.parts["gravity_limbs_lumped"][0],
        "gravity_limbs_distributed": d.parts["gravity_limbs_distributed"][0],
        "total": d.total[0],
    }
    terms = [t for t in TERMS if t in d.parts]
    if terms:
        tw.update({t: d.parts[t][0] for t in terms})
        notes["terms"] = ("the named terms of spr3pin/data/docs/fe.md that the completed model adds to the limbs' weight "
                          "response; gravity and total include them: " + ", ".join(terms))
    rec = {
        "route": route,
        "model": model,
        "axes": PAPER_FRAME,
        "pose": d.kin.r[0],
        "in_workspace": bool(d.kin.in_workspace[0]),
        "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float),
        "limb_lengths": d.kin.q[0],
        "condition_number": float(condition_number(d.kin)[0]),
        "compliance": d.compliance[0],
        "twist": tw,
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
    }
    # what a rigid-limb model of the same springs settles to (e.g. the MuJoCo springs twin spr3_lumped.xml):
    # $t,GP + $t,GL', without the limbs' self-weight bending $t,GL''
    rec["gravity_rigid_limbs"] = tw["gravity_platform"] + tw["gravity_limbs_lumped"]
    rec["units"]["gravity_rigid_limbs"] = ("gravity_platform + gravity_limbs_lumped: the gravity twist of a model whose "
                                           "limbs are rigid bodies on the lumped springs (the MuJoCo springs twin); " + TWIST_UNITS)
    if notes:
        rec["notes"] = notes
    if route == "pinocchio" and isinstance(d, PinDeflection):
        rec["springs"] = d.springs
        rec["left_out"] = dict(d.left_out)  # what this route leaves out by design, in words
        if d.springs == "component":
            rec["segments"] = segments
    if nonlinear:
        rec["nonlinear"] = nonlinear_record(params, pose, wrench, kind or "lumped", segments, gravity_scale, load_steps)
        rec["units"]["nonlinear"] = NONLINEAR_UNITS
    return rec


def _fe_record(params, pose, wrench) -> dict:
    """The record of the FE frame (``spr3pin.fe``): its compliance by six unit-wrench solves, its twist parts."""
    from ..fe.opensees import fe_compliance, fe_deflect
    from ..spr3.robot import PAPER_FRAME

    f = fe_deflect(params, pose, wrench)
    kin = f.model.kin
    tw = {"external": f.parts["external"], "gravity": f.gravity, "gravity_platform": f.parts["gravity_platform"],
          "gravity_limbs": f.gravity_limbs, "total": f.total}
    return {
        "route": "fe", "model": "fe", "axes": PAPER_FRAME, "pose": kin.r[0], "in_workspace": bool(kin.in_workspace[0]),
        "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float), "limb_lengths": kin.q[0],
        "condition_number": float(condition_number(kin)[0]), "compliance": fe_compliance(params, pose), "twist": tw,
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
        "notes": {"gravity_limbs": "the FE frame carries the limbs' own weight as one load case on its beams: "
                  "$t,GL whole, not split into $t,GL' and $t,GL'' (spr3pin fe compares it with the closed form)"},
    }


def run_robot(args: argparse.Namespace) -> int:
    """``deflect --robot PATH``: the linear statics of the machine from files at the tool pose (and, with
    --nonlinear, the geometrically non-linear equilibrium of the same springs)."""
    from ..closedloop.machine import deflect as machine_deflect
    from ..closedloop.machine import nonlinear_deflect as machine_nonlinear

    if (args.pose is None) == (args.poses is None):
        raise InputError("give --pose X Y Z or --poses FILE.csv (one of them)")
    csv_path = check_csv(args)
    m = robot_from(args, ("params", "model", "route", "springs"))
    if args.segments != 20:
        raise InputError("--segments is an option of the built-in 3-SPR, not of --robot")
    if not args.nonlinear and (args.gravity_scale is not None or args.load_steps is not None):
        raise InputError("--gravity-scale and --load-steps need --nonlinear")
    if args.poses is not None:
        return run_robot_path(args, m, csv_path)
    pose = pose_from(args)
    d = machine_deflect(m, pose, args.wrench)
    rec = robot_record(m, pose, args.wrench, d)
    if args.nonlinear:
        gs = 1.0 if args.gravity_scale is None else args.gravity_scale
        steps = 10 if args.load_steps is None else args.load_steps
        if not math.isfinite(gs):
            raise InputError(f"--gravity-scale must be finite, not {gs}")
        if steps < 1:
            raise InputError(f"--load-steps must be at least 1, not {steps}")
        nl = machine_nonlinear(m, d.q, args.wrench, gravity_scale=gs, steps=steps)
        rec["nonlinear"] = {"gravity_scale": gs, "load_steps": steps, "iterations": nl.iterations,
                            "step_iterations": list(nl.step_iterations), "residual": nl.residual, "total": nl.twist,
                            "linear_total": nl.linear, "difference": nl.twist - nl.linear,
                            "relative_difference": nl.relative_gap}
        rec["units"]["nonlinear"] = NONLINEAR_UNITS
    if args.json:
        print_json(rec)
        return 0
    print(format_record(rec, PAPER_SCALE, 1.0 if m.workspace is None else m.workspace.radius))
    if "nonlinear" in rec:
        nl = rec["nonlinear"]
        print(f"non-linear equilibrium (gravity x{nl['gravity_scale']:g}, {nl['load_steps']} load steps, "
              f"{nl['iterations']} Newton iterations, residual {nl['residual']:.2g} N, N m):")
        for label, key in (("total, linear", "linear_total"), ("total, non-linear", "total")):
            print(f"  {label:<28s}" + "".join(f"{v:>12.5g}" for v in nl[key] * PAPER_SCALE))
        print(f"  relative difference {nl['relative_difference']:.3e} (max |t_nl - t_lin| / max |t_lin|)")
    return 0


def run_robot_path(args: argparse.Namespace, m, csv_path=None) -> int:
    """``deflect --robot PATH --poses FILE.csv``: the linear statics at every pose of a tool path (batched,
    :func:`spr3pin.closedloop.machine_path.deflect_path`); each record is the one-pose command's record."""
    from ..closedloop.machine_path import deflect_path

    if args.nonlinear:
        raise InputError("--nonlinear takes one --pose, not --poses")
    poses, table = poses_from_file(args)
    path = deflect_path(m, poses, args.wrench, progress=None)
    records = [robot_record(m, pose, args.wrench, path[i]) for i, pose in enumerate(poses)]
    if args.json:
        print_json({"poses": records})
    else:
        print(format_table(m, records, PAPER_SCALE))
    if csv_path is not None:
        write_path_csv(csv_path, m, table, records)
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    refuse_axis_without_robot(args)
    if args.poses is not None or args.csv is not None:
        raise InputError("--poses and --csv need --robot")
    if args.pose is None:
        raise InputError("the following arguments are required: --pose")
    if not args.nonlinear and (args.gravity_scale is not None or args.load_steps is not None):
        raise InputError("--gravity-scale and --load-steps need --nonlinear")
    model = model_from(args, resolve_model(args.model, args.route, args.springs))
    params = params_from(args)
    gs = 1.0 if args.gravity_scale is None else args.gravity_scale
    steps = 10 if args.load_steps is None else args.load_steps
    rec = deflection_record(params, checked_pose(args, params), args.wrench, segments=args.segments, nonlinear=args.nonlinear,
                            gravity_scale=gs, load_steps=steps, model=model)
    if args.json:
        print_json(rec)
        return 0
    pose = ", ".join(f"{v:.4f}" for v in rec["pose"])
    route = rec["model"] + (f" ({rec['springs']} springs)" if "springs" in rec else "")
    lines = [f"model: {route}; axes {rec['axes']} (the paper's {{R}})", f"pose r = ({pose}) m" + ("" if rec["in_workspace"] else "  [outside the task workspace]")]
    lines.append("limb lengths q = (" + ", ".join(f"{v:.4f}" for v in rec["limb_lengths"]) + f") m; cond(J) = {rec['condition_number']:.3g}")
    lines.append(f"  {'twist [mm, 1e-4 rad]':<28s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")))
    keys = [k for k in TWIST_KEYS if k in rec["twist"]]
    keys[-1:-1] = [k for k in rec["twist"] if k not in TWIST_KEYS and k != "total"]  # terms / FE parts, before total
    from ..studies.roundoff import cells, footnote, negligible

    rows = [(k, np.asarray(rec["twist"][k], float), "") for k in keys]
    if "gravity_rigid_limbs" in rec:
        rows.append(("gravity_rigid_limbs", np.asarray(rec["gravity_rigid_limbs"], float),
                     "  (platform + lumped limbs: a rigid-limb model such as the MuJoCo springs twin)"))
    zero = negligible(np.array([v for _, v, _ in rows]), params.workspace.R)
    for (k, v, tail), z in zip(rows, zero):
        lines.append(f"  {k:<28s}" + cells(v * PAPER_SCALE, z) + tail)
    if zero.any():
        lines.append(footnote(params.workspace.R))
    lines.append("compliance C at P (SI: m/N, m/(N m), rad/N, rad/(N m)), rows dx..dthz, columns Fx..Mz:")
    lines += ["  " + "".join(f"{v:>12.4e}" for v in row) for row in np.asarray(rec["compliance"], float)]
    for note in rec.get("notes", {}).values():
        lines.append(f"note: {note}")
    for name, words in rec.get("left_out", {}).items():
        lines.append(f"left out by design: {name}: {words}")
    if "nonlinear" in rec:
        nl = rec["nonlinear"]
        lines.append(f"non-linear equilibrium (gravity x{nl['gravity_scale']:g}, {nl['load_steps']} load steps, "
                     f"{nl['iterations']} Newton iterations, residual {nl['residual']:.2g} N, N m):")
        for label, key in (("total, linear", "linear_total"), ("total, non-linear", "total")):
            lines.append(f"  {label:<28s}" + "".join(f"{v:>12.5g}" for v in nl[key] * PAPER_SCALE))
        lines.append(f"  relative difference {nl['relative_difference']:.3e} (max |t_nl - t_lin| / max |t_lin|)")
    print("\n".join(lines))
    return 0

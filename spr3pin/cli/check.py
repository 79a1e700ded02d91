"""``spr3pin check``: a model held against its independent reference over random workspace poses: the Pinocchio
routes against the closed form, the completed closed form against the FE frame."""

from __future__ import annotations

import argparse
import math
import sys
from typing import cast

from ..errors import InputError
from ..paper.crosscheck import CHECKED, LUMPED_TOL, QUANTITIES, compare_routes, left_out
from ..spr3.kinematics import random_workspace_poses
from ..spr3.routes.kinds import SpringKind
from ._common import (
    LIMITS,
    add_json_arg,
    add_model_arg,
    add_params_arg,
    bounded_int,
    check_size,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, robot_from

__all__ = ["SPRINGS_OF", "add_parser", "run", "run_robot"]

#: --model -> the --springs kind of the Pinocchio routes.
SPRINGS_OF = {"pinocchio": "lumped", "pinocchio-component": "component"}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "check", help="Pinocchio route vs closed form over random poses",
        description="For N random poses of the task workspace (seeded), the largest relative difference of each "
        "quantity (compliance matrix C and the twist parts under the cutting wrench and gravity) between the "
        "Pinocchio route and the closed form. Relative difference at a pose: max |a - b| / max |b| over the "
        f"quantity's entries. Exits 1 when the lumped route differs by more than {LUMPED_TOL:g} in "
        f"{', '.join(CHECKED)}. With --model completed: the completed closed form against the OpenSees FE frame "
        "(spr3pin[fe]) per load case, exit 1 above 1e-6.",
    )
    p.add_argument("--poses", type=bounded_int(1, "poses_pinocchio"), default=50, metavar="N", help=f"number of random workspace poses (default 50, at most {LIMITS['poses_pinocchio']:,})")
    p.add_argument("--seed", type=bounded_int(0, "seed"), default=0, help="random seed of the poses")
    add_model_arg(p, accepts=("pinocchio", "pinocchio-component", "completed"), default=None,
                  default_text="both Pinocchio routes",
                  why="check holds a model against an independent one: the Pinocchio routes against the paper's "
                  "closed form, the completed model against the FE frame")
    p.add_argument("--springs", choices=("lumped", "component", "both"), default=None,
                   help="alias of --model for the Pinocchio routes: lumped = pinocchio, component = pinocchio-component, "
                   "both (default)")
    p.add_argument("--segments", type=bounded_int(1, "segments"), default=10, metavar="N", help=f"beam segments per limb body (component springs; at most {LIMITS['segments']})")
    add_params_arg(p)
    add_robot_arg(p, axis=False, rpy=False)
    add_json_arg(p)
    return p


def run_robot(args: argparse.Namespace) -> int:
    """``check --robot PATH``: the machine's self-checks (studies.machine_check); exit 1 if one fails."""
    from ..studies.machine_check import TOLERANCES, check

    m = robot_from(args, ("params", "model", "springs"))
    if args.poses < 1:
        raise InputError(f"--poses must be at least 1, not {args.poses}")
    res = check(m, args.poses, args.seed)
    failed = [k for k, v in res.items() if not v <= TOLERANCES[k]]
    if args.json:
        print_json({"robot": m.name, "poses": args.poses, "seed": args.seed, "worst": res, "tolerances": TOLERANCES,
                    "passed": not failed})
    else:
        print(f"{m.name}: self-checks over {args.poses} random workspace poses (largest value, tolerance)")
        for k, v in res.items():
            print(f"  {k:<14s}{v:>12.3e}  (<= {TOLERANCES[k]:g})")
        print("PASS" if not failed else "FAIL (" + ", ".join(failed) + ")")
    return 1 if failed else 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    model = None if args.model is None else model_from(args)
    if model is not None and args.springs is not None and SPRINGS_OF.get(model) != args.springs:
        raise InputError(f"--springs {args.springs} contradicts --model {model}")
    if (args.springs or "both") in ("component", "both") and model != "completed":
        check_size(f"--poses {args.poses} x --segments {args.segments} (component springs)", args.poses * args.segments, "pose_segments")
    params = params_from(args)
    poses = random_workspace_poses(params.workspace, args.poses, args.seed)
    if model == "completed":
        return _run_completed(args, params, poses)
    springs = SPRINGS_OF[model] if model else (args.springs or "both")
    kinds = ("lumped", "component") if springs == "both" else (springs,)
    res = {k: compare_routes(params, poses, cast(SpringKind, k), segments=args.segments, progress=sys.stderr.isatty()) for k in kinds}
    undefined = [f"{q} ({k} springs)" for k in kinds for q in QUANTITIES if not math.isfinite(res[k][q])]
    if undefined:
        raise InputError("the relative difference is undefined where the closed form gives zero and the Pinocchio route "
                         f"does not: {', '.join(undefined[:3])} (are all the compliances zero?)")
    failed = [q for q in CHECKED if "lumped" in res and not res["lumped"][q] <= LUMPED_TOL]
    if args.json:
        print_json({"poses": args.poses, "seed": args.seed, "tolerance_lumped": LUMPED_TOL, "checked": list(CHECKED),
                    "max_relative_difference": res, "left_out": {k: left_out(params, k) for k in kinds}, "passed": not failed})
    else:
        print(f"largest relative difference from the closed form over {args.poses} random workspace poses")
        print(f"  {'quantity':<28s}" + "".join(f"{k:>14s}" for k in kinds))
        for q in QUANTITIES:
            print(f"  {q:<28s}" + "".join(f"{res[k][q]:>14.3e}" for k in kinds))
        for k in kinds:
            for name, words in left_out(params, k).items():
                print(f"  left out by design ({k}): {name}: {words}")
        if "lumped" in res:
            print("lumped route: " + ("PASS" if not failed else "FAIL (" + ", ".join(failed) + ")")
                  + f" (tolerance {LUMPED_TOL:g} on {', '.join(CHECKED)})")
    return 1 if failed else 0


def _run_completed(args: argparse.Namespace, params, poses) -> int:
    from ..fe.opensees import COMPLETED_PARTS_CHECKED, COMPLETED_TOL, compare_completed
    from ..paper.closedform import CUTTING_WRENCH

    res = compare_completed(params, poses, CUTTING_WRENCH, progress=sys.stderr.isatty())
    failed = [k for k in COMPLETED_PARTS_CHECKED if not res[k] <= COMPLETED_TOL]
    if args.json:
        print_json({"model": "completed", "reference": "fe", "poses": args.poses, "seed": args.seed,
                    "tolerance": COMPLETED_TOL, "max_relative_difference": res, "passed": not failed})
    else:
        print(f"largest relative difference of the completed model from the FE frame over {args.poses} random "
              "workspace poses (cutting wrench; max |a - b| / max |b| per pose and load case)")
        for k in COMPLETED_PARTS_CHECKED:
            print(f"  {k:<28s}{res[k]:>14.3e}")
        print("completed model: " + ("PASS" if not failed else "FAIL (" + ", ".join(failed) + ")")
              + f" (tolerance {COMPLETED_TOL:g})")
    return 1 if failed else 0

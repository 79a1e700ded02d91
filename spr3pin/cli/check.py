"""``spr3pin check``: the Pinocchio route held against the closed form over random workspace poses."""

from __future__ import annotations

import argparse
import math
import sys

from ..errors import InputError
from ..paper.crosscheck import CHECKED, LUMPED_TOL, QUANTITIES, compare_routes
from ..spr3.kinematics import random_workspace_poses
from ._common import (
    LIMITS,
    check_size,
    add_json_arg,
    add_params_arg,
    bounded_int,
    params_from,
    print_json,
)


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "check", help="Pinocchio route vs closed form over random poses",
        description="For N random poses of the task workspace (seeded), the largest relative difference of each "
        "quantity (compliance matrix C and the twist parts under the cutting wrench and gravity) between the "
        "Pinocchio route and the closed form. Relative difference at a pose: max |a - b| / max |b| over the "
        f"quantity's entries. Exits 1 when the lumped route differs by more than {LUMPED_TOL:g} in "
        f"{', '.join(CHECKED)}.",
    )
    p.add_argument("--poses", type=bounded_int(1, "poses_pinocchio"), default=50, metavar="N", help=f"number of random workspace poses (default 50, at most {LIMITS['poses_pinocchio']:,})")
    p.add_argument("--seed", type=bounded_int(0, "seed"), default=0, help="random seed of the poses")
    p.add_argument("--springs", choices=("lumped", "component", "both"), default="both", help="which spring models to check")
    p.add_argument("--segments", type=bounded_int(1, "segments"), default=10, metavar="N", help=f"beam segments per limb body (component springs; at most {LIMITS['segments']})")
    add_params_arg(p)
    add_json_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    if args.springs in ("component", "both"):
        check_size(f"--poses {args.poses} x --segments {args.segments} (component springs)", args.poses * args.segments, "pose_segments")
    params = params_from(args)
    poses = random_workspace_poses(params.workspace, args.poses, args.seed)
    kinds = ("lumped", "component") if args.springs == "both" else (args.springs,)
    res = {k: compare_routes(params, poses, k, segments=args.segments, progress=sys.stderr.isatty()) for k in kinds}
    undefined = [f"{q} ({k} springs)" for k in kinds for q in QUANTITIES if not math.isfinite(res[k][q])]
    if undefined:
        raise InputError("the relative difference is undefined where the closed form gives zero and the Pinocchio route "
                         f"does not: {', '.join(undefined[:3])} (are all the compliances zero?)")
    failed = [q for q in CHECKED if "lumped" in res and not res["lumped"][q] <= LUMPED_TOL]
    if args.json:
        print_json({"poses": args.poses, "seed": args.seed, "tolerance_lumped": LUMPED_TOL, "checked": list(CHECKED),
                    "max_relative_difference": res, "passed": not failed})
    else:
        print(f"largest relative difference from the closed form over {args.poses} random workspace poses")
        print(f"  {'quantity':<28s}" + "".join(f"{k:>14s}" for k in kinds))
        for q in QUANTITIES:
            print(f"  {q:<28s}" + "".join(f"{res[k][q]:>14.3e}" for k in kinds))
        if "lumped" in res:
            print("lumped route: " + ("PASS" if not failed else "FAIL (" + ", ".join(failed) + ")")
                  + f" (tolerance {LUMPED_TOL:g} on {', '.join(CHECKED)})")
    return 1 if failed else 0

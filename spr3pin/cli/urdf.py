"""``spr3pin urdf``: write the mechanism as URDF + loop-closure file + MJCF twin."""

from __future__ import annotations

import argparse

from ..io import check_output_dir
from ..spr3 import robot as robot_mod
from ._common import add_params_arg, params_from


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "urdf", help="write spr3.urdf, spr3.closures.yaml and the MJCF twin spr3.xml",
        description="Write the 3-SPR from the parameters: the URDF tree (S joint as three revolute joints in the "
        "frames {R_j,i}, prismatic actuator along s4, limb body, R joint along s5, platform on limb 1), the "
        "loop closures (extended-URDF keys closed_loop, type, name_mot) and an MJCF twin closed by <weld> "
        "equalities. Zero joint values are configuration (1), r = (0, -f, H + h/2).",
    )
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if missing)")
    p.add_argument("--with-springs", action="store_true",
                   help="also write the machine with its lumped springs for --robot: spr3_lumped.urdf (with the "
                   "virtual y4 joints), spr3_lumped.closures.yaml and spr3_lumped.springs.toml")
    add_params_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    check_output_dir(args.out, "--out")
    params = params_from(args)
    written = robot_mod.write(params, args.out)
    if args.with_springs:
        from ..spr3 import machine_files

        written.update(machine_files.write(params, args.out))
    for path in written.values():
        print(path)
    return 0

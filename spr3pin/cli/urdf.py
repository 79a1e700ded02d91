"""``spr3pin urdf``: write the mechanism as URDF + loop-closure file + MJCF twin (and the lumped-springs files)."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..io import check_output_dir, write_text_atomic
from ._common import LIMITS, add_params_arg, bounded_int, checked_pose, finite_float, params_from

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "urdf", help="write spr3.urdf, spr3.closures.yaml and the MJCF twin spr3.xml",
        description="Write the 3-SPR from the parameters: the URDF tree (S joint as three revolute joints in the "
        "frames {R_j,i}, prismatic actuator along s4, limb body, R joint along s5, platform on limb 1), the "
        "loop closures (extended-URDF keys closed_loop, type, name_mot) and an MJCF twin closed by <weld> "
        "equalities with PID position servos on the actuators. Zero joint values are configuration (1), "
        "r = (0, -f, H + h/2). --with-springs also writes the machine with its lumped springs (spr3_lumped.urdf, "
        ".closures.yaml, .springs.toml, for --robot), the MJCF springs twin spr3_lumped.xml and, in the subfolder "
        "spr3_component/, the machine with its component springs (the pinocchio-component model's: the limb bodies "
        "beams of --segments pieces along the P joints).",
    )
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if missing)")
    p.add_argument("--with-springs", action="store_true",
                   help="also write the machine with its lumped springs for --robot: spr3_lumped.urdf (with the "
                   "virtual y4 joints), spr3_lumped.closures.yaml and spr3_lumped.springs.toml, and the MJCF springs "
                   "twin spr3_lumped.xml (settles under gravity in MuJoCo)")
    p.add_argument("--segments", type=bounded_int(1, "segments"), default=20, metavar="N",
                   help="with --with-springs: the pieces of each limb body's beam in spr3_component/ (default 20; at most "
                   f"{LIMITS['segments']})")
    p.add_argument("--pose", nargs=3, type=finite_float, metavar=("X", "Y", "Z"), default=None,
                   help="with --with-springs: the pose of P (m) at which the MJCF springs twin's blocks are evaluated "
                   "and where it starts (default: configuration (1); the springs file holds every pose)")
    p.add_argument("--allow-outside", action="store_true",
                   help="with --pose: accept a pose whose limb lengths leave the stroke (the limb-length range over the task workspace)")
    add_params_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    from ..spr3 import robot as robot_mod  # Pinocchio only when run

    check_output_dir(args.out, "--out")
    params = params_from(args)
    if args.pose is not None and not args.with_springs:
        raise InputError("--pose needs --with-springs (the plain files are always written at configuration (1))")
    if args.segments != 20 and not args.with_springs:
        raise InputError("--segments needs --with-springs (the component machine files)")
    texts = robot_mod.files(params)
    if args.with_springs:
        from ..spr3 import machine_files, springtwin

        texts.update(machine_files.files(params))
        texts.update(springtwin.files(params, None if args.pose is None else checked_pose(args, params)))  # all computed (and checked) before anything is written
        sub = machine_files.COMPONENT_STEM
        texts.update({f"{sub}/{n}": t for n, t in machine_files.component_files(params, args.segments).items()})
    out = check_output_dir(args.out, "--out", names=tuple(texts))  # every name, before the first file is written
    subs = {name.split("/")[0] for name in texts if "/" in name}
    for d in subs:
        if (out / d).exists() and not (out / d).is_dir():
            raise InputError(f"--out: {out / d} exists and is not a folder; the run writes files into a folder of that name")
    for name, text in texts.items():
        if "/" in name:
            (out / name).parent.mkdir(parents=True, exist_ok=True)
        print(write_text_atomic(out / name, text))
    return 0

"""``spr3pin viz``: a Meshcat scene of the nominal and the (magnified) deflected 3-SPR at one pose."""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from ..errors import InputError
from ..io import check_output_file
from ._common import (
    add_model_arg,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    checked_pose,
    finite_float,
    model_from,
    params_from,
)
from .machine_args import add_robot_arg, pose_from, refuse_axis_without_robot, robot_from

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "viz", help="Meshcat scene of the deflected pose (HTML page or live server)",
        description="Draw the 3-SPR at P (its URDF geometry) and, as a transparent red ghost, the deflected "
        "mechanism under gravity and the external wrench (by --model; default the closed form, Eq. 21), the deflection magnified; "
        "arrows for the wrench at P, the weights at the centres of mass and the deflection of P; the task "
        "workspace. Either write a self-contained HTML page (--html, no network needed to open it) or "
        "start a live Meshcat server (--serve; Ctrl-C stops it).",
    )
    add_pose_arg(p)
    add_wrench_arg(p)
    p.add_argument("--scale", type=finite_float, default=None, metavar="S",
                   help="magnification of the deflection (default: a round number such that the largest "
                   "displacement shows as about 4%% of the machine's size)")
    p.add_argument("--ghost", choices=("compliant", "rigid"), default="compliant",
                   help="compliant (default): the joint deflections rho_t = J $t on the actuators and virtual y4 joints, "
                   "loops closed, so the ghost shows the whole twist; rigid: the rigid URDF moved so that P is at P + S dp")
    p.add_argument("--mode", type=int, default=None, metavar="K",
                   help="instead of the deflection, animate natural mode K (1-6, lumped springs): the ghost oscillates "
                   "along the mode shape, magnified by --scale (the exported HTML plays the animation in a loop)")
    add_model_arg(p)
    out = p.add_mutually_exclusive_group(required=True)
    out.add_argument("--html", metavar="FILE", help="write the scene as a self-contained HTML page")
    out.add_argument("--serve", action="store_true", help="serve the scene live with Meshcat until Ctrl-C")
    add_params_arg(p)
    add_robot_arg(p)
    return p


def _serve(server, scene, draw) -> int:
    """Draw, print the URL, wait until Ctrl-C (SIGINT) or SIGTERM, then stop the server and return 0.

    The signals only set an event that the loop polls: the shutdown runs in order, never from an
    exception raised inside a zmq call, and ends the server process and the zmq context before returning."""
    stop = threading.Event()
    handler = lambda signum, frame: stop.set()  # noqa: E731
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        draw(server.vis, scene)
        if not stop.is_set():
            print(f"Meshcat server (pid {server.pid}) at {server.url}  (magnification x{scene.scale:g}); Ctrl-C to stop", flush=True)
        while not stop.wait(0.2):
            if server.proc.poll() is not None:
                print("the Meshcat server exited", file=sys.stderr)
                return 1
        print("stopped", file=sys.stderr)
        return 0
    finally:
        server.shutdown()
        for s, h in old.items():
            signal.signal(s, h)


def run(args: argparse.Namespace) -> int:
    from ..closedloop.scene import (  # meshcat and pinocchio only when needed
        MeshcatServer,
        draw,
        write_html,
    )
    from ..viz.scene import mode_scene, spr3_scene

    if args.scale is not None and not args.scale > 0:
        raise InputError(f"--scale must be a positive number, got {args.scale}")
    if args.html is not None:
        check_output_file(args.html, "--html")
    if args.mode is not None:
        if args.robot is not None or args.wrench is not None or args.ghost != "compliant" or args.model != "paper":
            raise InputError("--mode animates a free vibration of the built-in 3-SPR's lumped springs: it takes no "
                             "--robot, --wrench, --ghost rigid or --model")
        params = params_from(args)
        scene = mode_scene(params, checked_pose(args, params), args.mode, scale=args.scale)
    elif args.robot is not None:
        from ..viz.machine import machine_scene

        m = robot_from(args, ("params",))
        if args.ghost != "compliant" or args.model != "paper":
            raise InputError("--ghost and --model are options of the built-in 3-SPR; --robot draws the deflection of the "
                             "springs in its files")
        scene = machine_scene(m, pose_from(args), args.wrench, scale=args.scale)
    else:
        refuse_axis_without_robot(args)
        params = params_from(args)
        scene = spr3_scene(params, checked_pose(args, params), args.wrench, scale=args.scale, ghost=args.ghost,
                           model=model_from(args))
    if args.html is not None:
        path = write_html(scene, args.html)
        print(f"wrote {path} (magnification x{scene.scale:g})")
        return 0
    return _serve(MeshcatServer(), scene, draw)

"""``--robot PATH``: the options and the output of a machine read from files (any closed-loop mechanism:
URDF + closures YAML + springs file, :mod:`spr3pin.closedloop.description`)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..robots import robot_path

if TYPE_CHECKING:  # imported where used: a parser (``--help``) loads no Pinocchio
    from ..closedloop.description import Machine
    from ..closedloop.machine import MachineDeflection, Pose

__all__ = ["ROBOT_HELP", "TWIST_UNITS", "add_robot_arg", "deflection_record", "format_record", "joint_values", "pose_from", "refuse_axis_without_robot", "robot_from", "tool_pose"]

ROBOT_HELP = ("a machine from files instead of the built-in 3-SPR: a shipped machine by name (spr3pin.machines(): "
              "stewart, spr3_lumped, ...) or a folder (or its NAME.urdf) with NAME.urdf, "
              "NAME.closures.yaml and NAME.springs.toml (spr3pin/data/docs/machines.md); --pose is then the tool frame's position, in the machine's axes (its springs file's [report] frame, e.g. "
              "paper_R, else the URDF's world)")
TWIST_UNITS = ("[dx, dy, dz] in m, [dthx, dthy, dthz] in rad, in the axes of the frame 'axes' (the springs file's "
               "[report] frame, else the URDF's world), at the tool frame's origin")


def add_robot_arg(p: argparse.ArgumentParser, axis: bool = True, rpy: bool = True) -> None:
    p.add_argument("--robot", metavar="PATH", default=None, help=ROBOT_HELP)
    if axis:
        p.add_argument("--axis", nargs=3, type=float, metavar=("AX", "AY", "AZ"), default=None,
                       help="with --robot: the direction of the tool axis in the machine's axes (frees the file's orientation joints; "
                       "default: they stay at their reference values)")
    if rpy:
        p.add_argument("--rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"), default=None,
                       help="with --robot: the tool frame's orientation, rad, in the machine's axes, R = Rz(yaw) Ry(pitch) Rx(roll) "
                       "(not with --axis; without either, the orientation the machine leaves free is held at the "
                       "reference configuration's, and the output says how it was set)")


def robot_from(args: argparse.Namespace, conflicts: tuple[str, ...] = ()) -> Machine:
    """The machine of ``--robot``; InputError if an option of the built-in 3-SPR is given with it."""
    for name in conflicts:
        if getattr(args, name, None) not in (None, False):
            raise InputError(f"--{name.replace('_', '-')} is an option of the built-in 3-SPR, not of --robot")
    from ..closedloop.description import load

    return load(robot_path(args.robot))


def refuse_axis_without_robot(args: argparse.Namespace) -> None:
    """``--axis`` and ``--rpy`` set a machine file's tool orientation: an error on the built-in 3-SPR."""
    for name in ("axis", "rpy"):
        if getattr(args, name, None) is not None:
            raise InputError(f"--{name} needs --robot")


def pose_from(args: argparse.Namespace) -> Pose:
    from ..closedloop.machine import as_pose

    return as_pose(args.pose, getattr(args, "axis", None), getattr(args, "rpy", None))


def tool_pose(m: Machine, placement: np.ndarray) -> dict:
    """The assembled tool pose of a (4, 4) placement: position (m), rotation matrix, (roll, pitch, yaw) (rad,
    R = Rz Ry Rx) and the tool axis, world axes."""
    import pinocchio as pin

    R = np.asarray(placement)[:3, :3]
    return {"position": np.asarray(placement)[:3, 3], "rotation": R, "rpy": np.array(pin.rpy.matrixToRpy(R)),
            "axis": R @ m.tool_axis}


def joint_values(m: Machine, q: np.ndarray) -> dict[str, float]:
    """Actuated joint values at q (m or rad from the reference configuration)."""
    return {n: float(q[i]) for n, i in zip(m.actuated, m.act)}


def deflection_record(m: Machine, pose: Pose, wrench: np.ndarray | None, d: MachineDeflection) -> dict:
    """The JSON record of ``deflect --robot`` (SI units)."""
    import pinocchio as pin

    M = d.placement
    return {
        "robot": m.name, "files": {k: str(v) for k, v in m.files.items()}, "tool_frame": m.tool_frame, "axes": m.frame,
        "pose": pose.position, "axis": None if pose.axis is None else pose.axis,
        "rpy": None if pose.rotation is None else np.array(pin.rpy.matrixToRpy(pose.rotation)),
        "tool_axis_world": M[:3, :3] @ m.tool_axis, "tool_pose": tool_pose(m, M), "orientation": d.resolved,
        "wrench": np.zeros(6) if wrench is None else np.asarray(wrench, float),
        "actuated": joint_values(m, d.q), "compliance": d.compliance, "twist": d.parts,
        "groups": {g: {"external": s["external"], "gravity": s["gravity"]} for g, s in d.group_shares.items()},
        "units": {"twist": TWIST_UNITS, "compliance": "SI (m/N, m/(N m), rad/N, rad/(N m))"},
    }


def format_record(rec: dict, scale: np.ndarray, length: float = 1.0) -> str:
    """Text of a :func:`deflection_record` (twists in mm and 1e-4 rad); entries that are round-off against the
    whole table (:func:`spr3pin.studies.roundoff.negligible`, rotations times ``length``, m: the workspace
    radius) print ``~0``, the JSON keeping the computed values."""
    from ..studies.roundoff import cells, footnote, negligible

    lines = [f"robot: {rec['robot']} ({rec['files']['urdf']}), tool frame {rec['tool_frame']}, axes {rec['axes']}",
             "tool position (" + ", ".join(f"{v:.4f}" for v in rec["pose"]) + ") m, tool axis ("
             + ", ".join(f"{v:+.4f}" for v in rec["tool_axis_world"]) + "), (roll, pitch, yaw) ("
             + ", ".join(f"{v:+.6f}" for v in rec["tool_pose"]["rpy"]) + ") rad",
             *([rec["orientation"]] if rec.get("orientation") else []),
             "actuated: " + (", ".join(f"{k} {v:+.6g}" for k, v in rec["actuated"].items()) or "none"),
             f"  {'twist [mm, 1e-4 rad]':<28s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz"))]
    rows = [(k, np.asarray(v)) for k, v in rec["twist"].items()]
    rows += [(f"share of {g} (gravity)", np.asarray(s["gravity"])) for g, s in rec["groups"].items()]
    zero = negligible(np.array([v for _, v in rows]), length) if rows else np.zeros((0, 6), bool)
    for (k, v), z in zip(rows, zero):
        lines.append(f"  {k:<28s}" + cells(v * scale, z))
    if zero.any():
        lines.append(footnote(length))
    return "\n".join(lines)

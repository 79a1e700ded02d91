"""``spr3pin compensate``: actuator corrections that put the deflected P on target, at a pose or as a map."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..registry import get_model
from ..spr3.kinematics import cylinder_points
from ..studies.plots import plot_compensation_map, write_csv
from ..studies.quadrature import cylinder_grid
from ._common import (
    add_json_arg,
    add_model_arg,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    check_output_prefix,
    check_size,
    checked_pose,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, pose_from, refuse_axis_without_robot, robot_from, tool_pose

__all__ = ["add_parser", "run", "run_robot"]


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compensate", help="actuator length corrections that cancel the deflection of P",
        description="Correct the commanded position of P so that the deflected P (gravity + an external wrench) lands on "
        "the target: the three actuators control P's three translations (the orientation follows from Eqs. 5-6), so the "
        "translation is cancelled (to round-off on the linear model) and the rotation error is reported as a residual. "
        "Prints the corrected command, the limb length corrections and the residuals; --map does it over the workspace.",
    )
    add_pose_arg(p, required=False)
    p.add_argument("--map", action="store_true", help="compensate over the whole task workspace; write PREFIX.csv and PREFIX.png")
    p.add_argument("--out", default="compensation_map", metavar="PREFIX", help="output prefix of --map (default: compensation_map)")
    p.add_argument("--grid", nargs=3, type=bounded_int(1), default=(7, 24, 5), metavar=("NRHO", "NTHETA", "NZ"),
                   help="--map grid (boundary included) for the CSV and the statistics; default 7 24 5")
    add_robot_arg(p)
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    return p


def _record(c, i: int) -> dict:
    return {
        "target": c.target[i], "command": c.command[i], "q_target": c.q_target[i], "q_command": c.q_command[i],
        "dq": c.dq[i], "twist_uncompensated": c.twist_uncompensated[i], "twist_at_command": c.twist_command[i],
        "residual_translation": c.residual_translation[i], "rotation_uncompensated": c.rotation_uncompensated[i],
        "residual_rotation": c.residual_rotation[i], "iterations": c.iterations, "history": c.history,
    }


def _run_pose(args, params, model) -> int:
    from ..studies.compensate import compensate

    c = compensate(params, checked_pose(args, params), args.wrench, model=model)
    rec = _record(c, 0)
    rec["model"] = args.model
    rec["units"] = "SI: m, rad; rotations as rotation vectors in {R}"
    if args.json:
        print_json(rec)
        return 0
    f3 = lambda v, s=1e3: "(" + ", ".join(f"{x * s:+.6f}" for x in v) + ")"  # noqa: E731
    print("\n".join([
        f"target P            {f3(rec['target'])} mm",
        f"deflection there    {f3(rec['twist_uncompensated'][:3])} mm, rotation {f3(rec['rotation_uncompensated'], 1e4)} 1e-4 rad",
        f"corrected command   {f3(rec['command'])} mm  ({c.iterations} iterations, residual history "
        + ", ".join(f"{h:.1e}" for h in c.history) + " m)",
        f"limb lengths        {f3(rec['q_target'])} -> {f3(rec['q_command'])} mm",
        f"corrections dq      {f3(rec['dq'], 1e6)} um",
        f"residual translation {f3(rec['residual_translation'], 1e9)} nm",
        f"residual rotation   {f3(rec['residual_rotation'], 1e4)} 1e-4 rad (not compensable with 3 actuators)",
    ]))
    return 0


def _run_map(args, params, model) -> int:
    from ..studies.compensate import compensate

    if args.grid[0] < 2:
        raise InputError("--grid needs NRHO >= 2, NTHETA >= 1, NZ >= 1")
    check_size("--grid " + " ".join(map(str, args.grid)), int(np.prod(args.grid)), "poses_unchunked")
    check_output_prefix(args.out, (".csv", ".png"))
    ws = params.workspace
    grid = cylinder_grid(ws, *args.grid)
    c = compensate(params, grid, args.wrench, model=model)
    rows = np.column_stack([
        c.target, c.command, c.dq, np.linalg.norm(c.twist_uncompensated[:, :3], axis=1), np.linalg.norm(c.residual_translation, axis=1),
        np.linalg.norm(c.rotation_uncompensated, axis=1), np.linalg.norm(c.residual_rotation, axis=1), c.residual_rotation,
    ])
    header = ["x", "y", "z", "x_cmd", "y_cmd", "z_cmd", "dq1", "dq2", "dq3", "dp_before", "dp_after", "rot_before", "rot_after",
              "rot_after_x", "rot_after_y", "rot_after_z"]
    prefix = Path(args.out)
    csv = write_csv(prefix.with_name(prefix.name + ".csv"), header, rows)
    # the figure: the mid-height slice, finer
    rho, th = np.meshgrid(np.linspace(0, ws.R, 16), np.linspace(0, 2 * np.pi, 48, endpoint=False), indexing="ij")
    sl = cylinder_points(ws, rho.ravel(), th.ravel(), np.full(rho.size, ws.H + ws.h / 2))
    sl = np.unique(sl.round(12), axis=0)
    cs = compensate(params, sl, args.wrench, model=model)
    fields = {
        "|dp| uncompensated (mm)": np.linalg.norm(cs.twist_uncompensated[:, :3], axis=1) * 1e3,
        "dq1 (um)": cs.dq[:, 0] * 1e6, "dq2 (um)": cs.dq[:, 1] * 1e6, "dq3 (um)": cs.dq[:, 2] * 1e6,
        "|rotation| uncompensated (1e-4 rad)": np.linalg.norm(cs.rotation_uncompensated, axis=1) * 1e4,
        "|rotation| after compensation (1e-4 rad)": np.linalg.norm(cs.residual_rotation, axis=1) * 1e4,
    }
    png = plot_compensation_map(
        prefix.with_name(prefix.name + ".png"), sl[:, :2], fields,
        f"Compensation at z = H + h/2 = {ws.H + ws.h / 2:.3f} m (residual translation max {np.abs(cs.residual_translation).max():.1e} m)",
    )
    summary = {
        "model": args.model, "poses": len(grid), "csv": str(csv), "png": str(png),
        "max_dp_before": float(rows[:, 9].max()), "max_dp_after": float(rows[:, 10].max()),
        "max_rot_before": float(rows[:, 11].max()), "max_rot_after": float(rows[:, 12].max()),
        "dq_range": [float(c.dq.min()), float(c.dq.max())], "iterations": c.iterations,
    }
    if args.json:
        print_json(summary)
    else:
        print(f"compensated {summary['poses']} workspace poses in {c.iterations} iterations; wrote {csv} and {png}")
        print(f"  |dp|      before max {summary['max_dp_before'] * 1e3:.4f} mm, after max {summary['max_dp_after']:.1e} m")
        print(f"  |rotation| before max {summary['max_rot_before'] * 1e4:.4f}, after max {summary['max_rot_after'] * 1e4:.4f} (1e-4 rad)")
        print(f"  dq range  {summary['dq_range'][0] * 1e6:+.2f} .. {summary['dq_range'][1] * 1e6:+.2f} um")
    return 0


def run_robot(args: argparse.Namespace) -> int:
    """``compensate --robot PATH --pose ... [--axis ...]``: the machine from files; with --axis (or a machine
    whose tool axis is set by orientation joints) the tool axis is corrected too; on a 6-axis machine
    (six actuators, three orientation freedoms) the whole orientation unless --axis is given."""
    import pinocchio as pin

    from ..closedloop.machine import tool_placement
    from ..studies.machine_compensate import compensate as machine_compensate

    m = robot_from(args, ("params", "map"))
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    if args.pose is None:
        raise InputError("give --pose X Y Z (the tool position) with --robot")
    c = machine_compensate(m, pose_from(args), args.wrench)
    rec = {"robot": m.name, "target": c.target.position, "axis": c.target.axis, "tool_axis": c.tool_axis,
           "rpy": None if c.target.rotation is None else pin.rpy.matrixToRpy(c.target.rotation),
           "corrected_axes": c.corrected_axes, "dq": c.dq(m),
           "twist_uncompensated": c.twist_uncompensated, "twist_command": c.twist_command,
           "residual_translation": c.residual_translation, "rotation_uncompensated": c.rotation_uncompensated,
           "residual_rotation": c.residual_rotation, "residual_about_tool_axis": c.residual_about_axis,
           "residual_off_tool_axis": c.residual_off_axis, "iterations": c.iterations, "history": list(c.history),
           "target_tool_pose": tool_pose(m, tool_placement(m, c.q_target).homogeneous), "orientation": c.resolved}
    if args.json:
        print_json(rec)
        return 0
    f3 = lambda v, s=1e3: "(" + ", ".join(f"{x * s:+.6f}" for x in v) + ")"  # noqa: E731
    what = {6: "tool position and orientation (6 axes)", 5: "tool position and tool axis",
            3: "tool position (give --axis or --rpy to correct the tool's orientation too)"}[c.corrected_axes]
    print("\n".join([
        f"robot {m.name}: corrects the {what}",
        f"target tool position {f3(c.target.position)} mm, tool axis {f3(c.tool_axis, 1.0)}",
        c.resolved,
        f"deflection there    {f3(c.twist_uncompensated[:3])} mm, rotation {f3(c.rotation_uncompensated, 1e4)} 1e-4 rad",
        "corrections         " + ", ".join(f"{k} {v:+.6g}" for k, v in c.dq(m).items()) + " (m, rad)",
        f"residual translation {f3(c.residual_translation, 1e9)} nm ({c.iterations} iterations)",
        (f"residual rotation   {f3(c.residual_rotation, 1e4)} 1e-4 rad: {c.residual_about_axis * 1e4:+.6f} about the tool axis, "
        f"{c.residual_off_axis * 1e4:.3g} normal to it"),
    ]))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    refuse_axis_without_robot(args)
    params = params_from(args)
    model = get_model(model_from(args))
    if args.map:
        return _run_map(args, params, model)
    if args.pose is None:
        raise InputError("give --pose X Y Z, or --map for the whole workspace")
    return _run_pose(args, params, model)

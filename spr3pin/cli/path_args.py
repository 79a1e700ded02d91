"""``--poses FILE.csv`` of a machine from files: the poses of a tool path (:mod:`spr3pin.studies.pose_file`) and
the output of the deflection along it (text table, ``{"poses": [record, ...]}`` JSON, ``--csv FILE``)."""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..io import check_output_file, write_text_atomic
from ..studies.pose_file import AXIS_COLUMNS, POSE_COLUMNS, RPY_COLUMNS, PoseTable, read_pose_table
from ._common import LIMITS

if TYPE_CHECKING:  # imported where used: a parser (``--help``) loads no Pinocchio
    from ..closedloop.description import Machine
    from ..closedloop.machine import Pose

__all__ = ["TWIST_COLUMNS", "add_poses_args", "check_csv", "format_table", "path_csv", "poses_from_file"]

TWIST_COLUMNS = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def add_poses_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--poses", metavar="FILE.csv", default=None,
                   help="with --robot: a tool path, one pose per row (columns x, y, z in m and optionally roll, pitch, "
                   f"yaw in rad or ax, ay, az; at most {LIMITS['poses_path']:,} rows), instead of --pose: the "
                   "deflection at every pose, each pose assembled from its neighbour's configuration")
    p.add_argument("--csv", metavar="FILE", default=None,
                   help="with --poses: also write one CSV row per pose (the pose, the actuated joints, every twist)")


def check_csv(args: argparse.Namespace) -> Path | None:
    """The ``--csv`` path, checked before anything is computed (InputError without --poses)."""
    if args.csv is None:
        return None
    if args.poses is None:
        raise InputError("--csv needs --poses")
    return check_output_file(args.csv, "--csv")


def poses_from_file(args: argparse.Namespace) -> tuple[list[Pose], PoseTable]:
    """The poses of ``--poses`` (orientation from the file's columns, else from --axis/--rpy for every row)."""
    from ..closedloop.machine import as_pose

    table = read_pose_table(args.poses, max_rows=LIMITS["poses_path"])
    axis, rpy = getattr(args, "axis", None), getattr(args, "rpy", None)
    if (table.axes is not None or table.rpy is not None) and (axis is not None or rpy is not None):
        raise InputError(f"{args.poses}: the file gives the orientation of each pose: --axis/--rpy do not apply")
    def pose(i: int) -> Pose:
        try:
            return as_pose(table.positions[i], table.axes[i] if table.axes is not None else axis,
                           table.rpy[i] if table.rpy is not None else rpy)
        except InputError as exc:
            raise InputError(f"{args.poses}: line {table.lines[i]}: {exc}") from None

    return [pose(i) for i in range(len(table))], table


def _columns(table: PoseTable) -> tuple[str, ...]:
    return POSE_COLUMNS + (RPY_COLUMNS if table.rpy is not None else AXIS_COLUMNS if table.axes is not None else ())


def path_csv(m: Machine, table: PoseTable, records: list[dict]) -> str:
    """CSV text: the file's pose columns, the actuated joint values (m or rad) and every twist part (m, rad)."""
    cols = list(_columns(table))
    given = [table.positions] + ([table.rpy] if table.rpy is not None else [table.axes] if table.axes is not None else [])
    parts = list(records[0]["twist"]) if records else []
    header = cols + list(m.actuated) + [f"{p}_{c}" for p in parts for c in TWIST_COLUMNS]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    pose_cells = np.hstack(given)
    for i, rec in enumerate(records):
        vals = [*pose_cells[i], *(rec["actuated"][a] for a in m.actuated), *(v for p in parts for v in rec["twist"][p])]
        w.writerow([repr(float(v)) for v in vals])
    return buf.getvalue()


def write_csv(path: Path, m: Machine, table: PoseTable, records: list[dict]) -> Path:
    return write_text_atomic(path, path_csv(m, table, records))


def format_table(m: Machine, records: list[dict], scale: np.ndarray, part: str = "total") -> str:
    """Text: one line per pose, the tool position and the twist ``part`` (mm and 1e-4 rad)."""
    lines = [f"robot: {m.name} ({m.files['urdf']}), tool frame {m.tool_frame}, axes {m.frame}, {len(records)} poses; {part} twist",
             f"{'pose':>6s}" + "".join(f"{c:>10s}" for c in ("x [m]", "y [m]", "z [m]"))
             + "".join(f"{c:>12s}" for c in ("dx [mm]", "dy [mm]", "dz [mm]", "dthx", "dthy", "dthz")) + "  [1e-4 rad]"]
    from ..studies.roundoff import cells, footnote, negligible

    length = 1.0 if m.workspace is None else m.workspace.radius
    twists = np.array([np.asarray(rec["twist"][part], float) for rec in records]).reshape(-1, 6)
    zero = negligible(twists, length)
    for i, rec in enumerate(records):
        lines.append(f"{i + 1:>6d}" + "".join(f"{v:>10.4f}" for v in rec["pose"])
                     + cells(twists[i] * scale, zero[i]))
    if zero.any():
        lines.append(footnote(length, "the JSON and the CSV have"))
    return "\n".join(lines)

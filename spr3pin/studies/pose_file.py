"""A file of poses (a tool path): the one CSV reader of every command that takes many poses.

One pose per row, a header line required (a UTF-8 byte-order mark before it is accepted), SI units, columns
(case and surrounding blanks ignored; lines that are blank or start with ``#`` are skipped):

* ``x, y, z`` (required): the position (m, base axes): of P for the built-in 3-SPR, of the tool frame's
  origin for a machine from files;
* optionally ``roll, pitch, yaw`` (rad; R = Rz(yaw) Ry(pitch) Rx(roll), world axes) or ``ax, ay, az`` (the
  world direction of the tool axis, non-zero), all three of a group or none, not both groups.

Other columns of the measurement format (:mod:`.measurements`) are accepted and ignored, so that a
measurement file is a pose file too; any other column is an error. Every error is one line naming the file,
and the line and column of the cell.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import read_text_file

__all__ = ["AXIS_COLUMNS", "POSE_COLUMNS", "RPY_COLUMNS", "PoseTable", "parse_pose_table", "read_pose_table"]

POSE_COLUMNS = ("x", "y", "z")
RPY_COLUMNS = ("roll", "pitch", "yaw")
AXIS_COLUMNS = ("ax", "ay", "az")


@dataclass(frozen=True)
class PoseTable:
    """N poses: positions (N, 3) m, and the orientation of each row when the file gives one: ``rpy`` (N, 3)
    rad or ``axes`` (N, 3) unit; ``lines``: the file line of each row (for messages)."""

    positions: np.ndarray
    rpy: np.ndarray | None
    axes: np.ndarray | None
    lines: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.positions)


def _cell(cell: str, line: int, col: str) -> float:
    s = cell.strip()
    try:
        v = float(s)
    except ValueError:
        raise InputError(f"line {line}, column {col}: not a number: {s!r}") from None
    if not math.isfinite(v):
        raise InputError(f"line {line}, column {col}: must be a finite number, got {s!r}")
    return v


def parse_pose_table(text: str, max_rows: int | None = None, ignored: tuple[str, ...] = ()) -> PoseTable:
    """The poses of CSV text (module docstring); ``ignored``: other column names accepted and ignored;
    ``max_rows``: refuse more rows than that (InputError naming the limit)."""
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark
    reader = csv.reader(io.StringIO(text))
    known = POSE_COLUMNS + RPY_COLUMNS + AXIS_COLUMNS
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    try:
        for row in reader:
            line = reader.line_num
            if not row or all(c.strip() == "" for c in row) or row[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [c.strip().lower() for c in row]
                for c in header:
                    if header.count(c) > 1:
                        raise InputError(f"line {line}: duplicate column {c!r} in the header")
                    if c not in known and c not in {i.lower() for i in ignored}:
                        raise InputError(f"line {line}: unknown column {c!r} (a pose file has {', '.join(POSE_COLUMNS)} "
                                         f"and optionally {', '.join(RPY_COLUMNS)} or {', '.join(AXIS_COLUMNS)})")
                missing = [c for c in POSE_COLUMNS if c not in header]
                if missing:
                    raise InputError(f"line {line}: missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} in the header")
                for group in (RPY_COLUMNS, AXIS_COLUMNS):
                    have = [c for c in group if c in header]
                    if have and len(have) < 3:
                        raise InputError(f"line {line}: columns {', '.join(have)} without "
                                         f"{', '.join(c for c in group if c not in have)} (give all three or none)")
                if RPY_COLUMNS[0] in header and AXIS_COLUMNS[0] in header:
                    raise InputError(f"line {line}: give roll, pitch, yaw or ax, ay, az, not both (the orientation fixes the axis)")
                continue
            if len(row) != len(header):
                raise InputError(f"line {line}: {len(row)} cells, the header has {len(header)}")
            if max_rows is not None and len(rows) >= max_rows:
                raise InputError(f"more than {max_rows:,} pose rows; the limit is {max_rows:,}")
            rows.append((line, row))
    except csv.Error as exc:
        raise InputError(f"line {reader.line_num}: not CSV: {exc}") from None
    if header is None:
        raise InputError("no header line (the file is empty)")
    if not rows:
        raise InputError("no pose rows")

    def columns(names: tuple[str, ...]) -> np.ndarray:
        idx = [header.index(c) for c in names]
        return np.array([[_cell(row[j], line, c) for j, c in zip(idx, names)] for line, row in rows])

    positions = columns(POSE_COLUMNS)
    rpy = columns(RPY_COLUMNS) if RPY_COLUMNS[0] in header else None
    axes = None
    if AXIS_COLUMNS[0] in header:
        axes = columns(AXIS_COLUMNS)
        norm = np.linalg.norm(axes, axis=1)
        bad = np.flatnonzero(~(norm > 0) | ~np.isfinite(norm))
        if bad.size:
            raise InputError(f"line {rows[int(bad[0])][0]}, columns ax, ay, az: a tool axis is a non-zero direction")
        axes = axes / norm[:, None]
    return PoseTable(positions=positions, rpy=rpy, axes=axes, lines=tuple(line for line, _ in rows))


def read_pose_table(path: str | Path, max_rows: int | None = None, ignored: tuple[str, ...] = ()) -> PoseTable:
    """Read a pose file (:func:`parse_pose_table`); errors name the file."""
    text = read_text_file(path, "the pose file", InputError)
    try:
        return parse_pose_table(text, max_rows, ignored)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None

"""Measured deflections of P for the elastostatic identification: the CSV format, read and validated.

One measurement per row, a header line required, SI units, columns (case and surrounding blanks ignored):

* ``x, y, z`` (required): the commanded pose of P in the base frame {R} (m); for a machine from files
  (``--robot``), the position of its tool frame's origin.
* ``roll, pitch, yaw`` (rad) or ``ax, ay, az`` (optional, a machine from files only): the tool frame's
  orientation (R = Rz(yaw) Ry(pitch) Rx(roll), world axes) or the world direction of the tool axis at that
  pose, all three of a group or none, not both groups (the pose columns of the tool-path reader,
  :mod:`.pose_file`, which reads them; without them the orientation joints stay at their reference values;
  :class:`spr3pin.closedloop.machine.Pose`).
* ``fx, fy, fz, mx, my, mz`` (required): the known external wrench at P in {R} (N, N m).
* ``dx, dy, dz, dthx, dthy, dthz`` (required columns): the measured twist of P under that load, loaded
  minus unloaded at the same commanded pose (so the weight of the machine cancels), in {R} (m, rad). An
  empty or ``nan`` cell means "not measured".
* ``sd_dx`` ... ``sd_dthz`` (optional): the one-sigma noise of each value (> 0); an empty cell or a missing
  column takes the default (``sigma``: one value for translations, one for rotations).
* ``dm_L`` (optional, kg, >= 0, default 0; the built-in 3-SPR only): a known mass added to **each limb**, distributed like the
  limb's own mass (the model's ``mass.m_L`` becomes ``m_L + dm_L`` in the loaded state). This load goes
  through the limbs' gravity load path, which a load at P does not excite (spr3pin/data/docs/identify.md).

The loaded state of a row is (wrench, m_L + dm_L), the unloaded one (no wrench, m_L). A load at any other
point of the platform is a wrench at P (the platform is rigid) and needs no column of its own.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..io import read_text_file, write_text_atomic
from .pose_file import AXIS_COLUMNS, POSE_COLUMNS, RPY_COLUMNS, parse_pose_table, read_pose_table

__all__ = ["ADDED_MASS_COLUMN", "AXIS_COLUMNS", "DEFAULT_SIGMA", "KNOWN_COLUMNS", "POSE_COLUMNS", "REQUIRED_COLUMNS", "RPY_COLUMNS", "SD_COLUMNS", "TWIST_COLUMNS", "WRENCH_COLUMNS", "FloatArray", "Measurements", "default_sd", "measurements_csv", "parse_measurements", "parse_poses", "read_measurements", "read_poses", "write_measurements"]

WRENCH_COLUMNS = ("fx", "fy", "fz", "mx", "my", "mz")
TWIST_COLUMNS = ("dx", "dy", "dz", "dthx", "dthy", "dthz")
SD_COLUMNS = tuple(f"sd_{c}" for c in TWIST_COLUMNS)
ADDED_MASS_COLUMN = "dm_L"
REQUIRED_COLUMNS = POSE_COLUMNS + WRENCH_COLUMNS + TWIST_COLUMNS
KNOWN_COLUMNS = REQUIRED_COLUMNS + SD_COLUMNS + (ADDED_MASS_COLUMN,) + RPY_COLUMNS + AXIS_COLUMNS
#: Default one-sigma noise: translations (m), rotations (rad).
DEFAULT_SIGMA = (1e-6, 2e-6)

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Measurements:
    """N measurements: ``poses`` (N, 3) m, ``wrenches`` (N, 6) N and N m, ``added_mass`` (N,) kg per limb,
    ``values`` (N, 6) m and rad (NaN = not measured), ``sd`` (N, 6) one-sigma noise, and the file
    line number of each row (``lines``, for messages); ``axes`` (N, 3) the unit tool-axis directions, or None
    when the file has no axis columns; ``rpy`` (N, 3) the tool frame's (roll, pitch, yaw) in rad, or None
    when the file has no orientation columns."""

    poses: FloatArray
    wrenches: FloatArray
    added_mass: FloatArray
    values: FloatArray
    sd: FloatArray
    lines: tuple[int, ...]
    axes: FloatArray | None = None
    rpy: FloatArray | None = None

    @property
    def size(self) -> int:
        return len(self.poses)

    @property
    def measured(self) -> npt.NDArray[np.bool_]:
        """(N, 6) True where a value was measured."""
        return np.isfinite(self.values)

    def take(self, rows: npt.ArrayLike) -> Measurements:
        r = np.asarray(rows)
        return Measurements(self.poses[r], self.wrenches[r], self.added_mass[r], self.values[r], self.sd[r],
                            tuple(np.asarray(self.lines)[r].tolist()), None if self.axes is None else self.axes[r],
                            None if self.rpy is None else self.rpy[r])


def default_sd(sigma: Sequence[float] = DEFAULT_SIGMA) -> FloatArray:
    """(6,) one-sigma noise from (translation m, rotation rad)."""
    t, r = (float(s) for s in sigma)
    if not (t > 0 and r > 0 and math.isfinite(t) and math.isfinite(r)):
        raise InputError(f"the noise sigmas must be finite and > 0; got {t:g} m and {r:g} rad")
    return np.array([t, t, t, r, r, r])


def _number(cell: str, line: int, col: str) -> float:
    s = cell.strip()
    if s == "":
        return math.nan
    try:
        return float(s)
    except ValueError:
        raise InputError(f"line {line}, column {col}: not a number: {cell.strip()!r}") from None


def _header(row: list[str]) -> list[str]:
    cols = [c.strip().lower() for c in row]
    known = {c.lower(): c for c in KNOWN_COLUMNS}
    seen: set[str] = set()
    out = []
    for c in cols:
        if c in seen:
            raise InputError(f"duplicate column {c!r} in the header")
        seen.add(c)
        if c not in known:
            raise InputError(f"unknown column {c!r} (known: {', '.join(KNOWN_COLUMNS)})")
        out.append(known[c])
    return out


def _table(text: str, required: Sequence[str]) -> tuple[list[str], list[tuple[int, list[str]]]]:
    text = text.removeprefix("\ufeff")  # the byte-order mark of Excel's "CSV UTF-8"
    reader = csv.reader(io.StringIO(text))
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    for row in reader:
        line = reader.line_num
        if not row or all(c.strip() == "" for c in row) or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = _header(row)
            missing = [c for c in required if c not in header]
            if missing:
                raise InputError(f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} in the header "
                                 f"(a column that was not measured stays, with empty cells)")
            continue
        if len(row) != len(header):
            raise InputError(f"line {line}: {len(row)} cells, the header has {len(header)}")
        rows.append((line, row))
    if header is None:
        raise InputError("no header line (the file is empty)")
    return header, rows


def parse_measurements(text: str, sigma: Sequence[float] = DEFAULT_SIGMA, *, require_values: bool = True) -> Measurements:
    """Measurements from CSV text (module docstring). ``require_values=False`` accepts a plan whose
    measurement cells are all empty (the output of the experiment design)."""
    sd0 = default_sd(sigma)
    header, rows = _table(text, REQUIRED_COLUMNS)
    if len(rows) < 2:
        raise InputError(f"{len(rows)} measurement row{'s' if len(rows) != 1 else ''}: at least 2 are needed")
    idx = {c: header.index(c) for c in header}
    n = len(rows)
    poses, wrenches, values, sd = np.zeros((n, 3)), np.zeros((n, 6)), np.full((n, 6), np.nan), np.tile(sd0, (n, 1))
    added = np.zeros(n)
    for i, (line, row) in enumerate(rows):
        for k, c in enumerate(POSE_COLUMNS + WRENCH_COLUMNS):
            v = _number(row[idx[c]], line, c)
            if not math.isfinite(v):
                raise InputError(f"line {line}, column {c}: the pose and the wrench must be given (finite), got {row[idx[c]].strip()!r}")
            if k < 3:
                poses[i, k] = v
            else:
                wrenches[i, k - 3] = v
        for k, c in enumerate(TWIST_COLUMNS):
            v = _number(row[idx[c]], line, c)
            if math.isinf(v):
                raise InputError(f"line {line}, column {c}: infinite value")
            values[i, k] = v
            sc = SD_COLUMNS[k]
            if sc in idx:
                s = _number(row[idx[sc]], line, sc)
                if not math.isnan(s):
                    if not (s > 0 and math.isfinite(s)):
                        raise InputError(f"line {line}, column {sc}: a noise sigma must be finite and > 0, got {s:g}")
                    sd[i, k] = s
        if ADDED_MASS_COLUMN in idx:
            m = _number(row[idx[ADDED_MASS_COLUMN]], line, ADDED_MASS_COLUMN)
            m = 0.0 if math.isnan(m) else m
            if not (m >= 0 and math.isfinite(m)):
                raise InputError(f"line {line}, column {ADDED_MASS_COLUMN}: an added limb mass must be finite and >= 0 kg, got {m:g}")
            added[i] = m
    orientation = parse_pose_table(text, ignored=KNOWN_COLUMNS)  # the tool-path reader's orientation columns
    if not (np.any(wrenches != 0) or np.any(added != 0)):
        raise InputError("no load on any row: every wrench is zero (and no limb mass is added), so nothing can be identified")
    if require_values and not np.isfinite(values).any():
        raise InputError("no finite measurement: every cell of dx ... dthz is empty or nan")
    return Measurements(poses, wrenches, added, values, sd, tuple(line for line, _ in rows), orientation.axes,
                        orientation.rpy)


def read_measurements(path: str | Path, sigma: Sequence[float] = DEFAULT_SIGMA, *, require_values: bool = True) -> Measurements:
    """Read and validate a measurement file (:func:`parse_measurements`); errors name the file."""
    text = _read(path, "measurement")
    try:
        return parse_measurements(text, sigma, require_values=require_values)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def parse_poses(text: str) -> FloatArray:
    """(M, 3) positions from CSV text with the columns x, y, z (:func:`spr3pin.studies.pose_file.parse_pose_table`;
    the other columns of a measurement file are ignored)."""
    return parse_pose_table(text, ignored=KNOWN_COLUMNS).positions


def read_poses(path: str | Path) -> FloatArray:
    """Read a pose file (:func:`parse_poses`); errors name the file."""
    return read_pose_table(path, ignored=KNOWN_COLUMNS).positions


def _read(path: str | Path, what: str) -> str:
    return read_text_file(path, f"the {what} file", InputError)


def measurements_csv(m: Measurements, *, with_values: bool = True, with_sd: bool = True) -> str:
    """CSV text of ``m`` in the input format (``with_values=False``: measurement cells empty, a plan).
    Written with ``repr`` precision, so that reading it back gives the same numbers."""
    cols = list(REQUIRED_COLUMNS) + (list(SD_COLUMNS) if with_sd else []) + [ADDED_MASS_COLUMN]
    cols += list(AXIS_COLUMNS) if m.axes is not None else []
    cols += list(RPY_COLUMNS) if m.rpy is not None else []
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(cols)

    def cell(v: float) -> str:
        return "" if not math.isfinite(v) else repr(float(v))

    for i in range(m.size):
        vals = m.values[i] if with_values else np.full(6, np.nan)
        row = [cell(v) for v in (*m.poses[i], *m.wrenches[i], *vals)]
        if with_sd:
            row += [cell(v) for v in m.sd[i]]
        row.append(cell(m.added_mass[i]))
        if m.axes is not None:
            row += [cell(v) for v in m.axes[i]]
        if m.rpy is not None:
            row += [cell(v) for v in m.rpy[i]]
        wr.writerow(row)
    return buf.getvalue()


def write_measurements(path: str | Path, m: Measurements, *, with_values: bool = True) -> Path:
    """Write ``m`` atomically in the input format."""
    return write_text_atomic(Path(path), measurements_csv(m, with_values=with_values))

"""``deflect --robot DIR --poses FILE.csv`` (issue 20 item 3): the pose file reader (spr3pin.studies.pose_file)
and the outputs of a tool path: every JSON record is the one-pose command's, the CSV and the text table."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.errors import InputError
from spr3pin.studies.measurements import parse_poses
from spr3pin.studies.pose_file import parse_pose_table, read_pose_table

ROOT = Path(__file__).resolve().parents[2]
HYBRID = ROOT / "machines" / "hybrid5"
WRENCH = ["215", "-10", "-25", "1", "21.5", "0"]
PATH = [(0.0, -0.2226, 1.8786), (0.05, -0.2226, 1.8786), (0.1, -0.21, 1.88)]


def write_path(tmp_path, rows, header="x,y,z", bom=False) -> Path:
    p = tmp_path / "path.csv"
    text = header + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows)
    p.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode())
    return p


def run_json(capsys, *argv):
    assert cli.main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


# ------------------------------------------------------------------------------------------ the reader

def test_reader_positions_orientations_and_bom(tmp_path):
    t = read_pose_table(write_path(tmp_path, [(1, 2, 3, 0.1, 0.2, 0.3)], " X, y ,Z,roll,Pitch,yaw", bom=True))
    assert np.array_equal(t.positions, [[1, 2, 3]]) and np.array_equal(t.rpy, [[0.1, 0.2, 0.3]]) and t.axes is None
    t = parse_pose_table("# a comment\n\nx,y,z,ax,ay,az\n0,0,1,0,0,2\n\n1,1,1,1,0,0\n")
    assert np.array_equal(t.axes, [[0, 0, 1], [1, 0, 0]]) and t.lines == (4, 6) and t.rpy is None
    assert np.array_equal(parse_poses("\ufeffx,y,z,fx\n1,2,3,4\n"), [[1, 2, 3]])  # identify --predict: the same reader


@pytest.mark.parametrize("text, match", [
    ("", "no header line"),
    ("\ufeff", "no header line"),
    ("x,y,z\n", "no pose rows"),
    ("x,y\n1,2\n", r"line 1: missing column z"),
    ("x,y,z,q\n1,2,3,4\n", r"line 1: unknown column 'q'"),
    ("x,y,z,x\n1,2,3,4\n", r"line 1: duplicate column 'x'"),
    ("x,y,z,roll,pitch\n1,2,3,0,0\n", r"line 1: columns roll, pitch without yaw"),
    ("x,y,z,roll,pitch,yaw,ax,ay,az\n1,2,3,0,0,0,0,0,1\n", "not both"),
    ("x,y,z\n1,2,3\n1,a,3\n", r"line 3, column y: not a number: 'a'"),
    ("x,y,z\n1,,3\n", r"line 2, column y: not a number: ''"),
    ("x,y,z\n1,nan,3\n", r"line 2, column y: must be a finite number"),
    ("x,y,z\n1,2,inf\n", r"line 2, column z: must be a finite number"),
    ("x,y,z\n1,2\n", r"line 2: 2 cells, the header has 3"),
    ("x,y,z,ax,ay,az\n1,2,3,0,0,0\n", r"line 2, columns ax, ay, az: a tool axis is a non-zero direction"),
])
def test_reader_refuses_bad_files_in_one_line(text, match):
    with pytest.raises(InputError, match=match) as e:
        parse_pose_table(text)
    assert "\n" not in str(e.value)


def test_reader_names_the_file_and_the_row_limit(tmp_path):
    p = write_path(tmp_path, [(0, 0, 1)] * 4)
    with pytest.raises(InputError, match=rf"^{p}: more than 3 pose rows; the limit is 3$"):
        read_pose_table(p, max_rows=3)
    assert len(read_pose_table(p, max_rows=4)) == 4


# ------------------------------------------------------------------------------------------ the command

def test_poses_json_records_are_the_one_pose_records(tmp_path, capsys):
    p = write_path(tmp_path, PATH)
    rec = run_json(capsys, "deflect", "--robot", str(HYBRID), "--poses", str(p), "--axis", "0", "0", "1", "--wrench", *WRENCH)
    assert list(rec) == ["poses"] and len(rec["poses"]) == len(PATH)
    for r, pose in zip(rec["poses"], PATH):
        one = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", *map(str, pose), "--axis", "0", "0", "1",
                       "--wrench", *WRENCH)
        assert r.keys() == one.keys()
        for k in one:
            if k in ("twist", "groups", "compliance", "actuated", "tool_axis_world", "tool_pose"):
                assert _close(r[k], one[k]), k
            else:
                assert r[k] == one[k], k


def _close(a, b):
    """Nested JSON values equal to 1e-10 of the largest number of b (a record's zero parts at its scale)."""
    def leaves(x):
        if isinstance(x, dict):
            return [v for k in sorted(x) for v in leaves(x[k])]
        if isinstance(x, list):
            return [v for y in x for v in leaves(y)]
        return [x]

    la, lb = np.array(leaves(a), float), np.array(leaves(b), float)
    return la.shape == lb.shape and np.abs(la - lb).max(initial=0.0) <= 1e-10 * np.abs(lb).max(initial=0.0)


def test_poses_with_orientation_columns_and_csv(tmp_path, capsys):
    p = write_path(tmp_path, [(*r, 0.0, 0.0, 1.0) for r in PATH], "x,y,z,ax,ay,az")
    out = tmp_path / "path_out.csv"
    rec = run_json(capsys, "deflect", "--robot", str(HYBRID), "--poses", str(p), "--csv", str(out))
    assert all(np.allclose(r["tool_axis_world"], [0, 0, 1], atol=1e-12) for r in rec["poses"])
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == len(PATH) and list(rows[0])[:6] == ["x", "y", "z", "ax", "ay", "az"]
    for row, r in zip(rows, rec["poses"]):
        assert [float(row[c]) for c in ("total_dx", "total_dy", "total_dz", "total_dthx", "total_dthy", "total_dthz")] == r["twist"]["total"]
        assert float(row["head_a"]) == r["actuated"]["head_a"]
    # the same orientation given on the command line for every row
    p2 = write_path(tmp_path, PATH)
    rec2 = run_json(capsys, "deflect", "--robot", str(HYBRID), "--poses", str(p2), "--axis", "0", "0", "1")
    assert all(_close(a["twist"], b["twist"]) for a, b in zip(rec["poses"], rec2["poses"]))


def test_poses_text_table(tmp_path, capsys):
    p = write_path(tmp_path, PATH)
    assert cli.main(["deflect", "--robot", str(HYBRID), "--poses", str(p), "--axis", "0", "0", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("robot: hybrid5") and "3 poses" in out[0] and len(out) == 2 + len(PATH)
    assert out[2].split()[:4] == ["1", "0.0000", "-0.2226", "1.8786"]


def test_spr3_files_path(tmp_path, capsys):
    d = tmp_path / "spr3"
    d.mkdir()
    assert cli.main(["urdf", "--out", str(d), "--with-springs"]) == 0
    capsys.readouterr()
    p = write_path(tmp_path, [(0.0, -0.2, 1.42), (0.3, -0.4, 1.35)])
    rec = run_json(capsys, "deflect", "--robot", str(d), "--poses", str(p), "--wrench", *WRENCH)
    one = run_json(capsys, "deflect", "--robot", str(d), "--pose", "0.3", "-0.4", "1.35", "--wrench", *WRENCH)
    assert _close(rec["poses"][1]["twist"], one["twist"]) and _close(rec["poses"][1]["compliance"], one["compliance"])

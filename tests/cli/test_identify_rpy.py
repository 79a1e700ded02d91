"""``identify --robot`` reads the pose columns of the tool-path reader (issue 21 item 2): ``roll, pitch, yaw``
as well as ``ax, ay, az``, in --data and in --predict, so that a measurement file is a ``deflect --poses``
file too. On the 6-UPS platform machines/stewart (6 DOF: a full pose is in its mobility)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.closedloop import description as cd
from spr3pin.errors import InputError
from spr3pin.studies import identify_machine as im
from spr3pin.studies.measurements import Measurements, measurements_csv, parse_measurements, read_measurements
from spr3pin.studies.pose_file import read_pose_table

from ..cli_json import nums, run_json

STEWART = Path(__file__).resolve().parents[2] / "machines" / "stewart"
TRUE = {"spring.leg1/axial": 1.3, "spring.leg4/axial": 0.8}
#: tool poses (x, y, z, roll, pitch, yaw) in the workspace, each turned off the reference orientation
POSES = np.array([[0.02, -0.01, 0.95, 0.05, -0.04, 0.1], [-0.03, 0.02, 0.96, -0.06, 0.03, -0.08],
                  [0.0, 0.03, 0.94, 0.02, 0.07, 0.2]])
LOADS = np.array([[1000.0, 0, 0, 0, 0, 0], [0, 1000.0, 0, 0, 0, 0], [0, 0, 1000.0, 0, 0, 100.0]])


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """9 rows (3 full poses x 3 loads) with the model's values at the TRUE scales (noise-free), rpy columns."""
    d = tmp_path_factory.mktemp("idrpy")
    m = cd.load(STEWART)
    prior = im.machine_prior(m, list(TRUE))
    rows = np.repeat(POSES, len(LOADS), axis=0)
    W = np.tile(LOADS, (len(POSES), 1))
    model = im.MachineModel(m, prior, im.poses_of(rows[:, :3], None, rows[:, 3:]))
    y = model.predict(np.log(list(TRUE.values())), W)
    sd = np.tile([1e-6] * 3 + [2e-6] * 3, (len(rows), 1))
    meas = Measurements(rows[:, :3], W, np.zeros(len(rows)), y, sd, tuple(range(2, len(rows) + 2)), rpy=rows[:, 3:])
    (d / "data.csv").write_text(measurements_csv(meas))
    (d / "predict.csv").write_text("x,y,z,roll,pitch,yaw\n" + "\n".join(",".join(nums(p)) for p in POSES[:2]) + "\n")
    return d


def test_the_measurement_file_has_the_pose_readers_columns(data):
    """read_measurements keeps the rpy columns; the tool-path reader reads the same file to the same poses."""
    meas = read_measurements(data / "data.csv")
    table = read_pose_table(data / "data.csv", ignored=tuple(open(data / "data.csv").readline().strip().split(",")))
    assert meas.axes is None and np.array_equal(meas.rpy, np.repeat(POSES[:, 3:], len(LOADS), axis=0))
    assert np.array_equal(table.rpy, meas.rpy) and np.array_equal(table.positions, meas.poses)
    assert np.array_equal(meas.take([1, 4]).rpy, meas.rpy[[1, 4]])


def test_a_row_is_the_deflection_deflect_gives_at_that_full_pose(data, capsys):
    """The model's prediction of row 0 (pose 0, load 0) is deflect --robot's external twist at the same
    --pose --rpy: the orientation columns reach the assembly (and differ from the position-only pose)."""
    m = cd.load(STEWART)
    meas = read_measurements(data / "data.csv")
    prior = im.machine_prior(m, list(TRUE))
    with_rpy = im.MachineModel(m, prior, im.poses_of(meas.poses, meas.axes, meas.rpy)).predict(prior.theta0, meas.wrenches)
    without = im.MachineModel(m, prior, im.poses_of(meas.poses, None)).predict(prior.theta0, meas.wrenches)
    rec = run_json(capsys, "deflect", "--robot", str(STEWART), "--pose", *nums(POSES[0, :3]), "--rpy",
                   *nums(POSES[0, 3:]), "--wrench", *nums(LOADS[0]))
    ext = np.array(rec["twist"]["external"])
    assert np.abs(with_rpy[0] - ext).max() <= 1e-9 * np.abs(ext).max()
    assert np.abs(without[0] - ext).max() > 1e-3 * np.abs(ext).max()


def test_identify_robot_fits_rpy_rows_and_predicts_at_rpy_poses(data, capsys, tmp_path):
    """Noise-free rows at the TRUE scales: the fit lands within 3 posterior sigma of the truth (the prior pulls
    the MAP estimate) with chi2 far below that of the same rows read without their orientation columns."""
    argv = ["identify", "--robot", str(STEWART), "--fit", *TRUE]
    rec = run_json(capsys, *argv, "--data", str(data / "data.csv"), "--predict", str(data / "predict.csv"),
                   "--out", str(tmp_path / "fitted"))
    for r in rec["parameters"]:
        assert abs(np.log(r["fitted"] / TRUE[r["name"]])) < 3 * r["posterior_sd_rel"], r["name"]
    assert len(rec["predictions"]) == 2
    head, *rows = (data / "data.csv").read_text().splitlines()
    keep = [i for i, c in enumerate(head.split(",")) if c not in ("roll", "pitch", "yaw")]
    (tmp_path / "positions.csv").write_text("\n".join(",".join(r.split(",")[i] for i in keep) for r in [head, *rows]) + "\n")
    flat = run_json(capsys, *argv, "--data", str(tmp_path / "positions.csv"), "--out", str(tmp_path / "flat"))
    assert rec["chi2"] < 1e-3 * flat["chi2"]


def test_rpy_columns_need_robot_and_the_reader_checks_them(data, capsys, tmp_path):
    assert cli.main(["identify", "--data", str(data / "data.csv"), "--out", str(tmp_path / "f.toml")]) == 2
    err = capsys.readouterr().err
    assert "roll, pitch, yaw need --robot" in err and len(err.splitlines()) == 1
    text = (data / "data.csv").read_text()
    with pytest.raises(InputError, match="give all three or none"):
        parse_measurements(text.replace(",yaw", ",yawn", 1).replace("yawn", "ax", 1))
    head, *rows = text.splitlines()
    with pytest.raises(InputError, match="not both"):
        parse_measurements("\n".join([head + ",ax,ay,az", *(r + ",0,0,1" for r in rows)]) + "\n")

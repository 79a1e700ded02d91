"""``identify --robot DIR``: design, fit to synthetic data, the fitted machine's folder read by the other
--robot commands, and the refusals of the new options."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.closedloop import description as cd
from spr3pin.studies import identify_machine as im
from spr3pin.studies.measurements import Measurements, measurements_csv, read_measurements

from ..cli_json import run_json

ROOT = Path(__file__).resolve().parents[2]
HYBRID = ROOT / "machines" / "hybrid5"
TRUE = {"spring.head/C_drive": 1.25, "spring.lumped/limb1": 0.85}


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """A 6-row plan of the design with the values of hybrid5 at the TRUE scales (noise 1 um / 2 urad)."""
    d = tmp_path_factory.mktemp("idr")
    assert cli.main(["identify", "--robot", str(HYBRID), "--design", "6", "--fit", *TRUE, "--loads", "fx=1000", "fy=1000",
                     "mz=100", "--out", str(d / "plan.csv")]) == 0
    plan = read_measurements(d / "plan.csv", require_values=False)
    m = cd.load(HYBRID)
    prior = im.machine_prior(m, list(TRUE))
    model = im.MachineModel(m, prior, im.poses_of(plan.poses, plan.axes))
    y = model.predict(np.log(list(TRUE.values())), plan.wrenches) + np.random.default_rng(0).normal(size=plan.values.shape) * plan.sd
    (d / "data.csv").write_text(measurements_csv(Measurements(plan.poses, plan.wrenches, plan.added_mass, y, plan.sd, plan.lines, plan.axes)))
    (d / "predict.csv").write_text("x,y,z,ax,ay,az\n0,-0.2,1.88,0,0,1\n0.2,-0.1,1.9,0.05,0,1\n")
    return d


def test_fit_writes_a_machine_every_command_reads(data, capsys, tmp_path):
    out = tmp_path / "fitted"
    rec = run_json(capsys, "identify", "--robot", str(HYBRID), "--data", str(data / "data.csv"), "--fit", *TRUE,
                   "--predict", str(data / "predict.csv"), "--out", str(out))
    fitted = {r["name"]: r for r in rec["parameters"]}
    for n, v in TRUE.items():
        assert abs(np.log(fitted[n]["fitted"] / v)) < 3 * fitted[n]["posterior_sd_rel"], n
    assert len(rec["predictions"]) == 2 and all(np.all(np.array(p["gravity_sd"]) < np.array(p["gravity_prior_sd"]))
                                               for p in rec["predictions"])
    assert sorted(p.name for p in out.iterdir()) == ["hybrid5.closures.yaml", "hybrid5.springs.toml", "hybrid5.urdf"]
    assert f"spring.head/C_drive = {fitted['spring.head/C_drive']['fitted']!r}" in (out / "hybrid5.springs.toml").read_text()
    a = run_json(capsys, "deflect", "--robot", str(out), "--pose", "0", "-0.2", "1.88", "--wrench", "0", "1000", "0", "0", "0", "0")
    b = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", "0", "-0.2", "1.88", "--wrench", "0", "1000", "0", "0", "0", "0")
    assert a["twist"]["external"] != b["twist"]["external"]
    # the text report
    assert cli.main(["identify", "--robot", str(HYBRID), "--data", str(data / "data.csv"), "--fit", *TRUE, "--out", str(tmp_path / "t")]) == 0
    text = capsys.readouterr().out
    assert "chi2/dof" in text and "identifiability" in text and "worst residuals" in text


def test_design_targets_follow_the_machine(capsys, tmp_path):
    """The design's targets are the mean gravity sag along gravity in the machine's axes and its largest mean
    rotation unless that is round-off: dz alone for the Stewart platform (z-up world; its mean rotations are
    zero by symmetry), dy and dthx for hybrid5 (the paper's {R}, y up)."""
    st = run_json(capsys, "identify", "--robot", str(ROOT / "machines" / "stewart"), "--design", "3", "--out", str(tmp_path / "s.csv"))
    assert list(st["targets"]) == ["mean gravity dz"]
    assert 0 < st["targets"]["mean gravity dz"]["posterior_sd"] < st["targets"]["mean gravity dz"]["prior_sd"]
    h5 = run_json(capsys, "identify", "--robot", str(HYBRID), "--design", "2", "--out", str(tmp_path / "h.csv"))
    assert list(h5["targets"]) == ["mean gravity dy", "mean gravity dthx"]
    m = cd.load(ROOT / "machines" / "stewart")
    assert im.machine_targets(m, np.array([0, 0, -1e-6, 0, 0, 0.0]), 0.1) == [2]
    assert im.machine_targets(m, np.array([0, 0, -1e-6, 0, 2e-5, 1e-6]), 0.1) == [2, 4]  # a real tilt is kept


@pytest.mark.parametrize("extra, match", [
    (["--model", "paper"], "--model"),
    (["--jacobian", "fd"], "--jacobian"),
    (["--params", "x.toml"], "--params"),
    (["--fit", "spring.nosuch"], "closest"),
    (["--prior", "spring.lumped/limb2=10%"], "not fitted"),
])
def test_robot_refusals(data, extra, match, capsys, tmp_path):
    argv = ["identify", "--robot", str(HYBRID), "--data", str(data / "data.csv"), "--fit", *TRUE, "--out", str(tmp_path / "o"), *extra]
    assert cli.main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and match in cap.err and len(cap.err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_axis_columns_need_robot_and_dm_L_needs_the_3spr(data, capsys, tmp_path):
    assert cli.main(["identify", "--data", str(data / "data.csv"), "--out", str(tmp_path / "f.toml")]) == 2
    assert "need --robot" in capsys.readouterr().err
    text = (data / "data.csv").read_text().splitlines()
    head = text[0].split(",")
    i = head.index("dm_L")
    rows = [r.split(",") for r in text[1:]]
    rows[0][i] = "5"
    (tmp_path / "dm.csv").write_text("\n".join([text[0], *(",".join(r) for r in rows)]) + "\n")
    assert cli.main(["identify", "--robot", str(HYBRID), "--data", str(tmp_path / "dm.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "dm_L" in capsys.readouterr().err

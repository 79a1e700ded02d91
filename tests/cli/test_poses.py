"""``--rpy`` and ``--axis`` with ``--robot`` through deflect, compensate and viz (issue 20 items 1-2): the
record reports the assembled tool pose and how the open orientation freedoms were set; a 6-DOF machine (the
6R arm of tests/sixdof.py) takes any of position, position + axis, position + rpy; the 3-SPR's files keep
their numbers."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spr3pin import cli

from .. import sixdof, stewart6

HYBRID = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"


@pytest.fixture(scope="module")
def arm_dir(tmp_path_factory):
    return sixdof.write(tmp_path_factory.mktemp("arm6"))


def nums(v) -> list[str]:
    return [repr(float(x)) for x in v]


def run_json(capsys, *argv):
    assert cli.main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def reference(arm_dir):
    from spr3pin.closedloop.description import load
    from spr3pin.closedloop.machine import tool_placement

    m = load(arm_dir)
    return m, tool_placement(m, pin.neutral(m.model))


def test_deflect_rpy_round_trip_and_tool_pose(arm_dir, capsys):
    _, M0 = reference(arm_dir)
    p = M0.translation + [0.04, -0.03, 0.02]
    rpy = np.array(sixdof.REFERENCE_RPY) + [0.1, -0.25, 0.2]
    rec = run_json(capsys, "deflect", "--robot", str(arm_dir), "--pose", *nums(p), "--rpy", *nums(rpy))
    tp = {k: np.array(v) for k, v in rec["tool_pose"].items()}
    assert np.abs(tp["rpy"] - rpy).max() < 1e-10 and np.abs(np.array(rec["rpy"]) - rpy).max() < 1e-12
    assert np.abs(tp["rotation"] - pin.rpy.rpyToMatrix(rpy)).max() < 1e-10
    assert np.abs(tp["position"] - p).max() < 1e-10
    assert np.abs(tp["axis"] - tp["rotation"][:, 2]).max() < 1e-15 and rec["orientation"] == "orientation: as given"
    assert cli.main(["deflect", "--robot", str(arm_dir), "--pose", *nums(p), "--rpy", *nums(rpy)]) == 0
    out = capsys.readouterr().out
    assert "(roll, pitch, yaw) (" + ", ".join(f"{v:+.6f}" for v in rpy) + ") rad" in out and "orientation: as given" in out


def test_deflect_position_only_and_axis_on_a_6dof_machine(arm_dir, capsys):
    """Position only: the reference orientation, said; --axis (the old square solve: residual 8e+47) works."""
    _, M0 = reference(arm_dir)
    p = M0.translation + [0.05, 0.05, -0.05]
    rec = run_json(capsys, "deflect", "--robot", str(arm_dir), "--pose", *nums(p))
    assert np.abs(np.array(rec["tool_pose"]["rotation"]) - M0.rotation).max() < 1e-10
    assert rec["orientation"].startswith("orientation: 3 rotations not given: held at the reference orientation")
    axis = np.array([0.3, 0.1, 1.0]) / np.linalg.norm([0.3, 0.1, 1.0])
    rec = run_json(capsys, "deflect", "--robot", str(arm_dir), "--pose", *nums(p), "--axis", *nums(axis))
    assert np.abs(np.array(rec["tool_pose"]["axis"]) - axis).max() < 1e-10
    assert "1 rotation not given" in rec["orientation"] and np.all(np.isfinite(rec["twist"]["total"]))


def test_compensate_corrects_six_axes_with_rpy(arm_dir, capsys):
    _, M0 = reference(arm_dir)
    p = M0.translation + [0.02, 0.0, -0.03]
    rpy = np.array(sixdof.REFERENCE_RPY) + [0.05, 0.05, -0.05]
    c = run_json(capsys, "compensate", "--robot", str(arm_dir), "--pose", *nums(p), "--rpy", *nums(rpy))
    assert c["corrected_axes"] == 6 and np.abs(np.array(c["rpy"]) - rpy).max() < 1e-12
    assert np.abs(c["residual_translation"]).max() < 1e-12 and np.abs(c["residual_rotation"]).max() < 1e-12
    assert np.abs(c["rotation_uncompensated"]).max() > 1e-6  # there was something to correct


def test_viz_takes_rpy(arm_dir, tmp_path, capsys):
    _, M0 = reference(arm_dir)
    out = tmp_path / "arm.html"
    argv = ["viz", "--robot", str(arm_dir), "--pose", *nums(M0.translation), "--rpy", *nums(sixdof.REFERENCE_RPY)]
    assert cli.main([*argv, "--html", str(out)]) == 0
    assert out.stat().st_size > 10_000
    from spr3pin.closedloop.machine import as_pose
    from spr3pin.viz.machine import machine_scene

    m, _ = reference(arm_dir)
    scene = machine_scene(m, as_pose(M0.translation, rpy=sixdof.REFERENCE_RPY))
    assert "orientation: as given" in scene.label  # the label drawn in the scene says it


def test_hybrid5_records_say_how_the_orientation_was_set(capsys):
    pose = ["0", "-0.2226", "1.8786"]
    rec = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", *pose)
    assert "head_c, head_a held at their reference values" in rec["orientation"] and rec["rpy"] is None
    rec = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", *pose, "--axis", "0", "0", "1")
    assert "the tool axis as given" in rec["orientation"]
    assert np.abs(np.array(rec["tool_pose"]["axis"]) - [0, 0, 1]).max() < 1e-12


def test_refusals_are_one_line(arm_dir, capsys):
    base = ["deflect", "--robot", str(HYBRID), "--pose", "0", "-0.2", "1.88"]
    for argv, words in (([*base, "--rpy", "nan", "0", "0"], "finite"), ([*base, "--rpy", "0", "0", "0", "--axis", "0", "0", "1"], "not both"),
                        (["deflect", "--pose", "0", "-0.2", "1.42", "--rpy", "0", "0", "0"], "--rpy needs --robot"),
                        ([*base, "--rpy", "0", "0", "0.3"], "out of its mobility"),
                        (["deflect", "--robot", str(arm_dir), "--pose", "1.4", "0", "0.1"], "near a singular configuration")):
        assert cli.main(argv) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and len(cap.err.splitlines()) == 1 and words in cap.err, cap.err


def test_the_issue_20_stewart_command_with_axis(tmp_path, capsys):
    """``deflect --robot stewart --pose 0.1 0 0.8 --axis 0 0 1`` ("residual 8e+47" before) and compensate."""
    d = str(stewart6.write(tmp_path / "stewart6"))
    pose = ["--pose", "0.1", "0", "0.8"]
    rec = run_json(capsys, "deflect", "--robot", d, *pose, "--axis", "0", "0", "1")
    assert np.abs(np.array(rec["tool_pose"]["axis"]) - [0, 0, 1]).max() < 1e-12
    assert np.abs(np.array(rec["tool_pose"]["position"]) - [0.1, 0, 0.8]).max() < 1e-12
    assert "1 rotation not given" in rec["orientation"]
    c = run_json(capsys, "compensate", "--robot", d, *pose, "--rpy", "0.05", "0", "0.1")
    assert c["corrected_axes"] == 6 and np.abs(c["residual_rotation"]).max() < 1e-12
    assert np.abs(c["residual_translation"]).max() < 1e-12 and c["orientation"] == "orientation: as given"
    assert np.abs(np.array(c["target_tool_pose"]["rpy"]) - [0.05, 0, 0.1]).max() < 1e-10

"""The Gough-Stewart platform (machines/stewart) through every command with --robot: deflect (with and
without --axis), check, map, viz (html) and compensate (6 axes). Small grids and few poses, to keep it fast;
the numbers are checked against the library (tests/machines/test_stewart.py checks the library against the
textbook)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from spr3pin import cli
from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm

from ..cli_json import run_json

ROOT = Path(__file__).resolve().parents[2]
STEWART = str(ROOT / "machines" / "stewart")
POSE = ["0.03", "0.02", "0.97"]
WRENCH = ["200", "-150", "-400", "30", "20", "-10"]


def test_deflect_is_the_library_at_the_reference_orientation(capsys):
    rec = run_json(capsys, "deflect", "--robot", STEWART, "--pose", *POSE, "--wrench", *WRENCH)
    d = mm.deflect(cd.load(STEWART), mm.as_pose([float(v) for v in POSE]), [float(v) for v in WRENCH])
    assert set(rec["actuated"]) == {f"leg{i}_p" for i in range(1, 7)} and "gravity/legs" in rec["twist"]
    assert np.abs(np.array(rec["compliance"]) - d.compliance).max() <= 1e-14 * np.abs(d.compliance).max()
    assert np.abs(np.array(rec["twist"]["total"]) - d.parts["total"]).max() <= 1e-14 * np.abs(d.parts["total"]).max()
    assert np.allclose(rec["tool_axis_world"], [0, 0, 1], atol=1e-12)  # the reference orientation: level


def test_axis_assembles_on_a_six_dof_machine(capsys):
    """--axis on a machine without orientation joints (issue 20: diverged with 'residual 8e+47' before)."""
    axis = np.array([0.1, -0.05, 1.0]) / np.linalg.norm([0.1, -0.05, 1.0])
    rec = run_json(capsys, "deflect", "--robot", STEWART, "--pose", "0.05", "0", "0.93", "--axis", "0.1", "-0.05", "1")
    assert np.abs(np.array(rec["tool_axis_world"]) - axis).max() < 1e-12
    assert cli.main(["deflect", "--robot", STEWART, "--pose", "0.05", "0", "0.93", "--axis", "0.1", "-0.05", "1"]) == 0
    assert "tool axis (" + ", ".join(f"{v:+.4f}" for v in axis) + ")" in capsys.readouterr().out


def test_check_map_and_viz(tmp_path, capsys):
    chk = run_json(capsys, "check", "--robot", STEWART, "--poses", "2")
    assert chk["passed"]
    out = tmp_path / "m"
    assert cli.main(["map", "--robot", STEWART, "--grid", "2", "--order", "1", "--no-figures", "--out", str(out)]) == 0
    means = json.loads((out / "means.json").read_text())["volume_means"]
    assert means["gravity"][2] < 0 and abs(means["gravity"][2]) > 10 * abs(means["gravity"][0])  # a level sag, mostly down
    # the text: named columns and axes; the symmetric platform's mean sideways sag and rotations print ~0, not round-off
    text = capsys.readouterr().out.splitlines()
    assert text[0].endswith("axes world") and text[1].split() == ["dx", "dy", "dz", "dthx", "dthy", "dthz"]
    grav = dict((ln.split()[0], ln.split()[1:]) for ln in text[2:] if ln.strip() and not ln.strip().startswith(("(", "wrote")))["gravity"]
    assert grav[:2] == ["~0", "~0"] and float(grav[2]) < 0 and grav[3:] == ["~0"] * 3
    assert abs(means["gravity"][0]) > 0  # means.json keeps the computed value (round-off, not zero)
    html = tmp_path / "s.html"
    assert cli.main(["viz", "--robot", STEWART, "--pose", *POSE, "--html", str(html)]) == 0
    assert html.stat().st_size > 10_000


def test_viz_scene_has_the_legs_and_the_deflection():
    from spr3pin.viz.machine import machine_scene

    s = machine_scene(cd.load(STEWART), mm.as_pose([float(v) for v in POSE]), [float(v) for v in WRENCH])
    names = {g.name for g in s.robot.visual_model.geometryObjects}
    assert all(any(n.startswith(f"leg{i}_upper") for n in names) for i in range(1, 7)) and any(n.startswith("platform") for n in names)
    assert np.abs(s.achieved_twist - s.twist).max() < 0.05 * np.abs(s.twist).max()  # the ghost: the twist to first order


def test_compensate_corrects_six_axes(capsys):
    c = run_json(capsys, "compensate", "--robot", STEWART, "--pose", *POSE, "--wrench", *WRENCH)
    assert c["corrected_axes"] == 6
    assert np.abs(c["residual_translation"]).max() < 1e-12 and np.abs(c["residual_rotation"]).max() < 1e-12
    assert np.abs(c["rotation_uncompensated"]).max() > 1e-7
    c5 = run_json(capsys, "compensate", "--robot", STEWART, "--pose", *POSE, "--axis", "0", "0", "1", "--wrench", *WRENCH)
    assert c5["corrected_axes"] == 5 and c5["residual_off_tool_axis"] < 1e-12
    assert cli.main(["compensate", "--robot", STEWART, "--pose", *POSE]) == 0
    assert "corrects the tool position and orientation (6 axes)" in capsys.readouterr().out


def test_rpy_gives_the_full_pose_and_six_axis_compensation(capsys):
    """--rpy on the Stewart platform: the record's assembled tool pose is the one asked for, the statics
    are the library's there, compensate corrects six axes; --axis with --rpy is refused (one line, exit 2)."""
    rpy = ["0.05", "-0.08", "0.1"]
    rec = run_json(capsys, "deflect", "--robot", STEWART, "--pose", *POSE, "--rpy", *rpy)
    R = mm.rpy_matrix([float(v) for v in rpy])
    assert np.abs(np.array(rec["tool_pose"]["rotation"]) - R).max() < 1e-12
    assert np.abs(np.array(rec["tool_pose"]["position"]) - [float(v) for v in POSE]).max() < 1e-12
    d = mm.deflect(cd.load(STEWART), mm.as_pose([float(v) for v in POSE], rpy=[float(v) for v in rpy]))
    assert np.abs(np.array(rec["compliance"]) - d.compliance).max() <= 1e-14 * np.abs(d.compliance).max()
    c = run_json(capsys, "compensate", "--robot", STEWART, "--pose", *POSE, "--rpy", *rpy, "--wrench", *WRENCH)
    assert c["corrected_axes"] == 6 and np.abs(c["residual_rotation"]).max() < 1e-12
    assert np.abs(c["residual_translation"]).max() < 1e-12
    assert cli.main(["deflect", "--robot", STEWART, "--pose", *POSE, "--rpy", *rpy, "--axis", "0", "0", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spr3pin deflect: error: ")


def test_a_negative_stiffness_names_the_file(tmp_path, capsys):
    """A constant block that is not positive semi-definite is refused in one line naming the springs file."""
    import shutil

    d = tmp_path / "st"
    shutil.copytree(STEWART, d)
    f = d / "stewart.springs.toml"
    f.write_text(f.read_text().replace("        100000000.0,", "        -100000000.0,", 1))
    assert cli.main(["deflect", "--robot", str(d), "--pose", *POSE]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{f}: spring 'leg1/axial': matrix is not positive semi-definite" in err, err

"""``--robot PATH``: a machine from files through deflect, check, map, viz and compensate; errors in the files
as one line naming the file and the key (exit 2)."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli

from ..cli_json import run_json

ROOT = Path(__file__).resolve().parents[2]
HYBRID = ROOT / "machines" / "hybrid5"
WRENCH = ["215", "-10", "-25", "1", "21.5", "0"]


@pytest.fixture(scope="module")
def spr3_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("spr3")
    assert cli.main(["urdf", "--out", str(d), "--with-springs"]) == 0
    names = {p.name for p in d.iterdir()}
    assert {"spr3.urdf", "spr3_lumped.urdf", "spr3_lumped.closures.yaml", "spr3_lumped.springs.toml"} <= names
    return d


def test_deflect_robot_equals_the_pinocchio_route(spr3_dir, capsys):
    pose = ["0.3", "-0.4", "1.35"]
    a = run_json(capsys, "deflect", "--robot", str(spr3_dir), "--pose", *pose, "--wrench", *WRENCH)
    b = run_json(capsys, "deflect", "--pose", *pose, "--wrench", *WRENCH, "--route", "pinocchio")
    assert a["tool_frame"] == "tool" and set(a["actuated"]) == {"limb1_p", "limb2_p", "limb3_p"}
    for ka, kb in (("external", "external"), ("gravity", "gravity"), ("gravity/platform", "gravity_platform"),
                   ("total", "total")):
        x, y = np.array(a["twist"][ka]), np.array(b["twist"][kb])
        assert np.abs(x - y).max() <= 1e-10 * np.abs(y).max(), ka
    C, D = np.array(a["compliance"]), np.array(b["compliance"])
    assert np.abs(C - D).max() <= 1e-10 * np.abs(D).max()
    assert cli.main(["deflect", "--robot", str(spr3_dir / "spr3_lumped.urdf"), "--pose", *pose]) == 0
    assert "gravity/limbs" in capsys.readouterr().out


def test_hybrid_through_every_command(tmp_path, capsys):
    pose = ["0", "-0.2226", "1.8786"]
    rec = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", *pose, "--axis", "0", "0", "1")
    assert np.allclose(rec["tool_axis_world"], [0, 0, 1], atol=1e-12) and "gravity/head" in rec["twist"]
    c = run_json(capsys, "compensate", "--robot", str(HYBRID), "--pose", *pose, "--axis", "0", "0", "1")
    assert c["corrected_axes"] == 5 and c["residual_off_tool_axis"] < 1e-12
    assert np.abs(c["residual_translation"]).max() < 1e-12
    chk = run_json(capsys, "check", "--robot", str(HYBRID), "--poses", "2")
    assert chk["passed"]
    assert cli.main(["map", "--robot", str(HYBRID), "--grid", "3", "--order", "1", "--no-figures", "--out", str(tmp_path / "m")]) == 0
    means = json.loads((tmp_path / "m" / "means.json").read_text())
    assert means["quadrature_order"] == 1 and len(means["volume_means"]["gravity"]) == 6
    assert (tmp_path / "m" / "map.csv").read_text().count("\n") == 1 + 3 * 3 * 8
    assert cli.main(["viz", "--robot", str(HYBRID), "--pose", *pose, "--html", str(tmp_path / "h.html")]) == 0
    assert (tmp_path / "h.html").stat().st_size > 10_000


def test_viz_scene_has_the_head_and_its_deflection():
    from spr3pin.closedloop.description import load
    from spr3pin.closedloop.machine import as_pose
    from spr3pin.viz.machine import machine_scene

    m = load(HYBRID)
    s = machine_scene(m, as_pose([0, -0.2226, 1.8786], [0, 0, 1]))
    names = {g.name for g in s.robot.visual_model.geometryObjects}
    assert any(n.startswith("head_spindle") for n in names) and any(n.startswith("head_c_body") for n in names)
    # the ghost shows the statics' twist to first order (x scale)
    assert np.abs(s.achieved_twist - s.twist).max() < 0.05 * np.abs(s.twist).max()
    assert s.solve.residuals[0] < 1e-9


def broken(src: Path, dst: Path, name: str, old: str, new: str) -> Path:
    shutil.copytree(src, dst)
    p = dst / name
    text = p.read_text()
    assert old in text, old
    p.write_text(text.replace(old, new, 1))
    return dst


CASES = [
    # (file, old text, new text, words the message must contain)
    ("spr3_lumped.springs.toml", '    "limb1_y4",\n', '    "nope",\n', ["spring[0].joints", "nope"]),  # tomli-w: one element a line
    ("spr3_lumped.springs.toml", 'radius = ', 'radius = -', ["workspace.radius", "> 0"]),
    ("spr3_lumped.springs.toml", 'frame = "limb1_fork"', 'frame = "nowhere"', ["spring[0].term[0].frame", "nowhere"]),
    ("spr3_lumped.springs.toml", 'kind = "compliance"', 'kind = "elastic"', ["spring[0].kind", "elastic"]),
    ("spr3_lumped.springs.toml", 'group = "p_joint"', 'grupo = "p_joint"', ["spring[0].term[3].grupo", "unknown key"]),
    ("spr3_lumped.springs.toml", "\n[loads.groups]", "\n[loads.groups", ["not valid TOML"]),  # the table, not the header line
    ("spr3_lumped.springs.toml", "coefficients = [\n    [\n", "coefficients = [\n    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],\n    [\n",
     ["spring[0].term[3].coefficients[0]", "2 x 2 matrix"]),
    ("spr3_lumped.closures.yaml", "closure2_A", "closure9_A", ["closed_loop[0]", "closure9_A"]),
    ("spr3_lumped.closures.yaml", "name_mot: [limb1_p", "name_mot: [limb9_p", ["name_mot", "limb9_p"]),
    ("spr3_lumped.closures.yaml", "gravity: [0, 0, -9.81]", "gravity: [0, -9.81]", ["gravity", "3 finite numbers"]),
    ("spr3_lumped.urdf", "</robot>", "", ["spr3_lumped.urdf", "not a valid URDF"]),
    # a compliance that is negative at the pose (checked per configuration, after the reading): the file still named
    ("spr3_lumped.springs.toml", "        3.045e-09,\n", "        -3.045e-03,\n",
     ["spring 'lumped/limb1'", "not positive semi-definite"]),
]


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}:{c[3][0]}" for c in CASES])
def test_file_errors_are_one_line_naming_file_and_key(spr3_dir, tmp_path, capsys, case):
    name, old, new, words = case
    d = broken(spr3_dir, tmp_path / "m", name, old, new)
    argv = ["deflect", "--robot", str(d), "--pose", "0", "-0.2", "1.42"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spr3pin deflect: error: "), err
    assert name in err and all(w in err for w in words), err


def test_missing_files_and_bad_options(spr3_dir, tmp_path, capsys):
    d = tmp_path / "m"
    shutil.copytree(spr3_dir, d)
    (d / "spr3_lumped.springs.toml").unlink()
    for argv, words in (
        (["deflect", "--robot", str(d), "--pose", "0", "-0.2", "1.42"], ["expected one .urdf file with a springs file"]),
        (["deflect", "--robot", str(d / "spr3_lumped.urdf"), "--pose", "0", "-0.2", "1.42"], ["spr3_lumped.springs.toml", "no such file"]),
        (["deflect", "--robot", str(tmp_path / "nowhere"), "--pose", "0", "0", "1"], ["nowhere", "no such folder"]),
        (["deflect", "--robot", str(spr3_dir), "--pose", "0", "-0.2", "1.42", "--route", "pinocchio"], ["--route"]),
        (["deflect", "--robot", str(spr3_dir), "--pose", "0", "-0.2", "1.42", "--axis", "0", "0", "0"], ["non-zero direction"]),
        (["deflect", "--pose", "0", "-0.2", "1.42", "--axis", "0", "0", "1"], ["--axis needs --robot"]),
        (["deflect", "--robot", str(spr3_dir), "--pose", "9", "9", "9"], ["joint limits"]),
        (["compensate", "--robot", str(spr3_dir)], ["--pose"]),
        (["map", "--robot", str(spr3_dir), "--chunk", "5"], ["--chunk"]),
        (["deflect", "--robot", str(spr3_dir), "--pose", "0", "-0.2", "1.42", "--model", "pinocchio"], ["--model"]),
        (["check", "--robot", str(spr3_dir), "--model", "completed"], ["--model"]),
        (["map", "--robot", str(spr3_dir), "--params", "x.toml"], ["--params"]),
        (["check", "--robot", str(spr3_dir), "--poses", "0"], ["--poses"]),
    ):
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and re.match(r"spr3pin \w+: error: ", err) and all(w in err for w in words), err


def test_file_error_by_subprocess(spr3_dir, tmp_path):
    """The real command: one stderr line naming file and key, exit status 2."""
    import subprocess
    import sys

    d = broken(spr3_dir, tmp_path / "m", "spr3_lumped.springs.toml", 'kind = "compliance"', 'kind = "elastic"')
    p = subprocess.run([sys.executable, "-m", "spr3pin", "deflect", "--robot", str(d), "--pose", "0", "-0.2", "1.42"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and "spr3_lumped.springs.toml: spring[0].kind" in p.stderr


def test_deflect_robot_nonlinear_equals_the_builtin_one(spr3_dir, capsys):
    pose = ["0.2", "-0.3", "1.4"]
    a = run_json(capsys, "deflect", "--robot", str(spr3_dir), "--pose", *pose, "--nonlinear", "--gravity-scale", "10")
    b = run_json(capsys, "deflect", "--pose", *pose, "--route", "pinocchio", "--nonlinear", "--gravity-scale", "10")
    for k in ("total", "linear_total"):
        x, y = np.array(a["nonlinear"][k]), np.array(b["nonlinear"][k])
        assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max(), k
    assert abs(a["nonlinear"]["relative_difference"] / b["nonlinear"]["relative_difference"] - 1) < 1e-4


def test_component_files_through_deflect(spr3_dir, tmp_path, capsys):
    """``urdf --with-springs --segments N`` writes the component machine files in spr3_component/; ``deflect
    --robot`` on them equals the built-in pinocchio-component model (the same generic path) to 1e-10; a broken
    beam key in them is one line naming the file and the key, exit 2, nothing on stdout."""
    d = tmp_path / "m"
    assert cli.main(["urdf", "--out", str(d), "--with-springs", "--segments", "3"]) == 0
    capsys.readouterr()
    comp = d / "spr3_component"
    assert {p.name for p in comp.iterdir()} == {"spr3_component.urdf", "spr3_component.closures.yaml", "spr3_component.springs.toml"}
    pose = ["0.3", "-0.4", "1.35"]
    a = run_json(capsys, "deflect", "--robot", str(comp), "--pose", *pose, "--wrench", *WRENCH)
    b = run_json(capsys, "deflect", "--pose", *pose, "--wrench", *WRENCH, "--route", "pinocchio", "--springs", "component",
                 "--segments", "3")
    for ka, kb in (("external", "external"), ("gravity", "gravity"), ("gravity/platform", "gravity_platform"), ("total", "total")):
        x, y = np.array(a["twist"][ka]), np.array(b["twist"][kb])
        assert np.abs(x - y).max() <= 1e-10 * np.abs(y).max(), ka
    C, D = np.array(a["compliance"]), np.array(b["compliance"])
    assert np.abs(C - D).max() <= 1e-10 * np.abs(D).max()
    springs = comp / "spr3_component.springs.toml"
    text = springs.read_text()
    assert 'along = "limb1_p"' in text
    springs.write_text(text.replace('along = "limb1_p"', 'along = "limb1_s1"', 1))
    assert cli.main(["deflect", "--robot", str(comp), "--pose", *pose]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("spr3pin deflect: error: ") and "beam[0].along" in err, err
    assert "spr3_component.springs.toml" in err and "not prismatic" in err, err
    assert cli.main(["urdf", "--out", str(tmp_path / "n"), "--segments", "3"]) == 2
    assert "--segments needs --with-springs" in capsys.readouterr().err

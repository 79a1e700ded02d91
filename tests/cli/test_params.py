"""``spr3pin params``: the named parameters of a machine from files (and of the built-in 3-SPR), set and
written back as files that every --robot command reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spr3pin import cli

ROOT = Path(__file__).resolve().parents[2]
HYBRID = ROOT / "machines" / "hybrid5"


def run_json(capsys, *argv):
    assert cli.main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_params_robot_lists_names_values_units(capsys):
    rec = run_json(capsys, "params", "--robot", str(HYBRID))
    ps = {p["name"]: p for p in rec["parameters"]}
    assert ps["spring.lumped/limb1"]["value"] == 1.0 and ps["spring.lumped/limb1"]["unit"] == "1"
    assert ps["mass.head_spindle"]["value"] == 65.0 and ps["mass.head_spindle"]["unit"] == "kg"
    assert ps["gravity"]["unit"] == "m/s^2" and rec["written"] == {}
    assert cli.main(["params", "--robot", str(HYBRID)]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"{len(ps)} parameters of hybrid5") and "spring.head/C_drive" in text


def test_params_set_and_out_feeds_every_command(capsys, tmp_path):
    out = tmp_path / "edited"
    rec = run_json(capsys, "params", "--robot", str(HYBRID), "--set", "spring.head/C_drive=1.5", "--set", "mass.head_spindle=70",
                   "--out", str(out))
    ps = {p["name"]: p for p in rec["parameters"]}
    assert ps["spring.head/C_drive"]["value"] == 1.5 and ps["spring.head/C_drive"]["file_value"] == 1.0
    assert set(rec["written"]) == {"urdf", "closures", "springs"}
    again = {p["name"]: p for p in run_json(capsys, "params", "--robot", str(out))["parameters"]}
    assert again["mass.head_spindle"]["value"] == 70.0 and again["spring.head/C_drive"]["value"] == 1.0  # now the file's
    pose = ["0", "-0.2", "1.88"]
    a = run_json(capsys, "deflect", "--robot", str(out), "--pose", *pose)
    b = run_json(capsys, "deflect", "--robot", str(HYBRID), "--pose", *pose)
    assert a["twist"]["gravity"] != b["twist"]["gravity"]


def test_params_builtin_lists_the_dotted_names(capsys):
    rec = run_json(capsys, "params")
    names = [p["name"] for p in rec["parameters"]]
    assert "mass.m_P" in names and "compliance.c_motor" in names


@pytest.mark.parametrize("argv, match", [
    (["--set", "mass.m_P=1"], "need --robot"),
    (["--robot", str(HYBRID), "--set", "spring.head/C_driv=1"], "closest: spring.head/C_drive"),
    (["--robot", str(HYBRID), "--set", "spring.head/C_drive"], "NAME=VALUE"),
    (["--robot", str(HYBRID), "--set", "gravity=fast"], "expected a number"),
    (["--robot", str(HYBRID), "--set", "gravity=nan"], "finite"),
    (["--robot", str(HYBRID), "--out", str(HYBRID)], "own files"),
])
def test_params_refuses(argv, match, capsys):
    assert cli.main(["params", *argv]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and match in cap.err and len(cap.err.splitlines()) == 1

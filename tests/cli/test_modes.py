"""``spr3pin modes``: at a pose (text, JSON), the map, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import as_pose
from spr3pin.closedloop.machine_modes import machine_modes as file_modes
from spr3pin.spr3.components import GROUPS
from spr3pin.spr3.modes import machine_modes
from spr3pin.spr3.params import paper_params

from ..closedloop import stewart_files


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "spr3pin", "modes", *args], capture_output=True, text=True, timeout=300)


def test_json_matches_the_library(capsys):
    assert cli.main(["modes", "--pose", "0.3", "-0.4", "1.35", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    md = machine_modes(paper_params(), np.array([0.3, -0.4, 1.35]))
    assert rec["model"] == "lumped" and len(rec["modes"]) == 6
    for k, m in enumerate(rec["modes"]):
        assert m["frequency_hz"] == pytest.approx(md.frequency[0, k], rel=1e-12)
        assert np.allclose(m["twist"], md.modes.twist[0, :, k])
        assert set(m["energy_share"]) == set(GROUPS)
        assert sum(m["energy_share"].values()) == pytest.approx(1.0, abs=1e-9)
        assert sum(m["spring_energy_share"].values()) == pytest.approx(1.0, abs=1e-9)
    f = [m["frequency_hz"] for m in rec["modes"]]
    assert f == sorted(f)


def test_text_and_component(capsys):
    assert cli.main(["modes", "--pose", "0", "-0.2", "1.42", "--model", "pinocchio-component", "--segments", "4", "--n", "8"]) == 0
    out = capsys.readouterr().out
    assert "component springs, 4 beam segments" in out
    assert len([ln for ln in out.splitlines() if ln.strip().startswith("8 ")]) == 2  # the table row and the twist row


def test_map_writes_its_files(tmp_path, capsys):
    assert cli.main(["modes", "--map", "--grid", "3x8", "--order", "2", "--n", "2", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["poses"] == 3 * 3 * 8 and len(summary["modes"]) == 2
    for name in ("modes.npz", "modes.csv", "modes.json", "params.toml", "fig_modes_f1.png"):
        assert (tmp_path / name).stat().st_size > 0
    data = np.load(tmp_path / "modes.npz")
    assert data["frequency"].shape == (3, 3, 8, 2)
    assert summary["modes"][0]["min_hz"] == pytest.approx(data["frequency"][..., 0].min())


@pytest.mark.parametrize("args, text", [
    (["--pose", "0", "-0.2", "1.42", "--n", "0"], "argument --n: must be an integer from 1 to 100, got 0"),
    (["--pose", "0", "-0.2", "1.42", "--n", "7"], "six modes"),
    ([], "give --pose"),
    (["--map", "--pose", "0", "-0.2", "1.42"], "drop --pose"),
    (["--pose", "0", "-0.2", "1.42", "--model", "pinocchio-component", "--segments", "0"], "argument --segments: must be an integer from 1 to 50, got 0"),
    (["--pose", "0", "-0.2", "1.42", "--model", "paper"], "this command accepts --model pinocchio, pinocchio-component"),
])
def test_bad_input_is_one_line_exit_2(args, text):
    r = run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0] and text in lines[0]
    assert lines[0].startswith("spr3pin modes: error:")


# ------------------------------------------------------------------------------------------ --robot

HYBRID5 = str(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
H5_POSE = ["--pose", "0.1", "-0.3", "1.9", "--axis", "0", "0", "1"]


def test_robot_json_matches_the_library(capsys):
    assert cli.main(["modes", "--robot", HYBRID5, *H5_POSE, "--n", "8", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    m = load(HYBRID5)
    mm = file_modes(m, as_pose([0.1, -0.3, 1.9], [0, 0, 1]), 8)
    assert rec["robot"] == "hybrid5" and len(rec["modes"]) == 8 and rec["axis"] == [0.0, 0.0, 1.0]
    for k, md in enumerate(rec["modes"]):
        assert md["frequency_hz"] == pytest.approx(mm.frequency[0, k], rel=1e-12)
        assert np.allclose(md["twist"], mm.modes.twist[0, :, k])
        assert set(md["energy_share"]) == set(mm.groups)
        assert sum(md["energy_share"].values()) == pytest.approx(1.0, abs=1e-9)
        assert set(md["spring_energy_share"]) == {b.name for b in m.blocks}
        assert sum(md["spring_energy_share"].values()) == pytest.approx(1.0, abs=1e-9)


def test_robot_text_on_a_stewart_platform(tmp_path, capsys):
    folder = stewart_files.write(tmp_path / "stewart")
    pose = stewart_files.HOME + stewart_files.TOOL
    assert cli.main(["modes", "--robot", str(folder), "--pose", *map(str, pose)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("modes of stewart at the tool position") and "legs_a" in out and "legs_b" in out
    assert len([ln for ln in out.splitlines() if ln.strip().startswith("6 ")]) == 2  # the table row and the twist row


def test_robot_map_writes_its_files(tmp_path, capsys):
    assert cli.main(["modes", "--robot", HYBRID5, "--map", "--grid", "2x4", "--order", "1", "--n", "2", "--out", str(tmp_path),
                     "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["machine"] == "hybrid5" and summary["poses"] == 3 * 2 * 4 and len(summary["modes"]) == 2
    for name in ("modes.npz", "modes.csv", "modes.json", "fig_modes_f1.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert not (tmp_path / "params.toml").exists()  # a machine from files has no 3-SPR parameters
    data = np.load(tmp_path / "modes.npz")
    assert data["frequency"].shape == (3, 2, 4, 2)
    assert summary["modes"][0]["min_hz"] == pytest.approx(data["frequency"][..., 0].min())
    # a map node is the pose's modes: the workspace centre (rho = 0, z = 0) against the one-pose record
    m = load(HYBRID5)
    ws = m.workspace
    centre = file_modes(m, as_pose(ws.centre, ws.tool_axis), 2).frequency[0]
    assert np.allclose(data["frequency"][1, 0, 0], centre, rtol=1e-9)
    rows = np.loadtxt(tmp_path / "modes.csv", delimiter=",", skiprows=1)
    assert np.allclose(rows[8 + 0, :3], ws.centre)  # world points in the CSV


@pytest.mark.parametrize("args, text", [
    (["--robot", HYBRID5], "give --pose"),
    (["--robot", HYBRID5, *H5_POSE, "--model", "pinocchio-component"], "options of the built-in 3-SPR"),
    (["--robot", HYBRID5, *H5_POSE, "--params", "x.toml"], "--params is an option of the built-in 3-SPR"),
    (["--robot", HYBRID5, *H5_POSE, "--allow-outside"], "--allow-outside is an option of the built-in 3-SPR"),
    (["--robot", HYBRID5, "--map", *H5_POSE], "drop --pose, --axis and --rpy"),
    (["--robot", HYBRID5, "--map", "--sensitivity"], "--sensitivity is an option of the built-in 3-SPR"),
    (["--pose", "0", "-0.2", "1.42", "--axis", "0", "0", "1"], "--axis needs --robot"),
    (["--robot", HYBRID5, "--pose", "5", "5", "5"], "outside its joint limits"),
])
def test_robot_bad_input_is_one_line_exit_2(args, text):
    r = run(*args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0], lines
    assert lines[0].startswith("spr3pin modes: error:") and r.stdout == ""


def test_robot_full_orientation(capsys):
    """--rpy sets the whole tool orientation; the record gives the assembled tool frame's."""
    stewart = str(Path(__file__).resolve().parents[2] / "machines" / "stewart")
    assert cli.main(["modes", "--robot", stewart, "--pose", "0.01", "0", "0.95", "--rpy", "0.02", "-0.01", "0.05", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert np.allclose(rec["tool"]["rpy"], [0.02, -0.01, 0.05], atol=1e-10)
    assert np.allclose(rec["tool"]["position"], [0.01, 0.0, 0.95], atol=1e-10)
    m = load(stewart)
    mm = file_modes(m, as_pose([0.01, 0, 0.95], rpy=[0.02, -0.01, 0.05]))
    assert [md["frequency_hz"] for md in rec["modes"]] == pytest.approx(list(mm.frequency[0, :6]), rel=1e-12)


def test_robot_repeated_frequencies_are_oriented(capsys):
    """The shipped Stewart platform at its home pose has two pairs of equal frequencies (its 3-fold symmetry).
    Each pair is oriented (spr3pin.closedloop.modes.orient_clusters): the first mode takes all the pair's
    effective mass along x, the second along y; then each mode is mirror symmetric about the x-z plane, as
    the machine is (legs 1-2, 3-6 and 4-5 are mirror images): their strain energy shares are equal. The
    text names the pairs."""
    stewart = str(Path(__file__).resolve().parents[2] / "machines" / "stewart")
    assert cli.main(["modes", "--robot", stewart, "--pose", "0", "0", "1", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["repeated"] == [[1, 2], [4, 5]]
    total = sum(md["effective_mass"][0] for md in rec["modes"])
    for a, b in rec["repeated"]:
        ma, mb = rec["modes"][a - 1]["effective_mass"], rec["modes"][b - 1]["effective_mass"]
        assert abs(ma[1]) < 1e-9 * total and abs(mb[0]) < 1e-9 * total
        assert ma[0] == pytest.approx(mb[1], rel=1e-9)  # the pair shares the x and y masses equally (3-fold)
        for k in (a, b):
            e = rec["modes"][k - 1]["energy_share"]
            for i, j in ((1, 2), (3, 6), (4, 5)):
                assert e[f"leg{i}"] == pytest.approx(e[f"leg{j}"], abs=1e-9), (k, i, j)
    assert cli.main(["modes", "--robot", stewart, "--pose", "0", "0", "1"]) == 0
    assert "repeated frequencies: modes 1=2, 4=5 (a symmetry)" in capsys.readouterr().out

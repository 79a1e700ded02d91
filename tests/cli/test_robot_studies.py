"""``sensitivity``, ``uncertainty`` and ``sweep`` with ``--robot``: the JSON against the library, the files,
and the built-in 3-SPR's options refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import as_pose
from spr3pin.closedloop.parameters import values
from spr3pin.studies.machine_sensitivity import machine_sensitivity
from spr3pin.studies.sweep import Axis, machine_sweep
from spr3pin.studies.uncertainty import Range, machine_uncertainty

MACHINES = Path(__file__).resolve().parents[2] / "machines"
HYBRID5, STEWART = str(MACHINES / "hybrid5"), str(MACHINES / "stewart")


def _json(capsys, *argv: str) -> dict:
    assert cli.main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_sensitivity_json_matches_the_library(capsys):
    rec = _json(capsys, "sensitivity", "--robot", STEWART, "--grid", "2", "4", "1", "--rank-by", "dz", "--top", "4", "--json")
    s = machine_sensitivity(load(STEWART), sizes=(2, 4, 1))
    assert rec["robot"] == "stewart" and rec["method"] == "exact" and len(rec["rows"]) == 4 and rec["axes"] == "world"
    assert rec["rows"][0]["parameter"] == s.ranked(2)[0]
    for row in rec["rows"]:
        assert np.allclose(list(row["derivative"].values()), s.derivative[row["parameter"]], rtol=1e-12)
        assert row["elasticity"]["dx"] is None  # the mean sag of the symmetric platform has no dx: no elasticity
    assert rec["kind_elasticity"]["spring"]["dz"] == pytest.approx(-1.0, rel=1e-9)  # legs: stiffness blocks, degree -1


def test_sensitivity_ranks_by_the_sag_along_gravity_by_default(capsys):
    """Without --rank-by a machine is ranked by its translation along gravity in its axes: dz for the Stewart
    platform (z-up world), dy for hybrid5 (the paper's {R}, y up); a mean that is zero to round-off (the
    symmetric platform's dy) ranks by |p d mean / d p| and says so."""
    rec = _json(capsys, "sensitivity", "--robot", STEWART, "--grid", "2", "6", "1", "--json")
    assert rec["rank_by"] == "dz"
    s = machine_sensitivity(load(STEWART), sizes=(2, 6, 1))  # six angles: the legs' symmetry kept by the rule
    assert [r["parameter"] for r in rec["rows"]] == s.ranked(2)
    assert rec["rows"][0]["parameter"] == "gravity"  # elasticity 1: the whole sag scales with g
    legs = [r["parameter"] for r in rec["rows"] if r["parameter"].startswith("spring.")]
    assert legs == sorted(legs)  # the six equal legs tie: kept in the parameters' order, whatever the round-off
    assert _json(capsys, "sensitivity", "--robot", HYBRID5, "--grid", "1", "4", "1", "--top", "1", "--json")["rank_by"] == "dy"
    assert cli.main(["sensitivity", "--robot", STEWART, "--grid", "2", "6", "1", "--rank-by", "dy"]) == 0
    out = capsys.readouterr().out
    assert "ranked by |derivative per 1 % of p| of mean dy (mean dy is zero to round-off" in out
    d = [float(f"{abs(s.value[k] * s.derivative[k][1]):.9g}") for k in s.ranked(1)]  # ties to 9 digits
    assert d == sorted(d, reverse=True) and d[0] > 0


def test_sensitivity_text(capsys):
    assert cli.main(["sensitivity", "--robot", HYBRID5, "--grid", "1", "4", "1", "--top", "3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("hybrid5: derivatives exact") and "per kind" in out
    assert len([ln for ln in out.splitlines() if ln.strip()[:2] in ("1 ", "2 ", "3 ")]) == 3


def test_uncertainty_text_marks_round_off_and_names_its_axes(capsys):
    """The symmetric platform's sideways and rotational response to its weight is round-off: printed ~0 with a
    footnote, its sag dz printed; the axes named (world for the Stewart platform, paper_R for hybrid5)."""
    assert cli.main(["uncertainty", "--robot", STEWART, "--tol", "gravity=5%", "--pose", "0", "0", "1", "--grid", "2", "6", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "robot stewart: twist at the tool frame, axes world"
    rows = {ln.split()[0]: ln.split()[1:] for ln in lines if ln.strip().startswith(("pose_", "mean_"))}
    for k, v in rows.items():
        if k.endswith("_dz"):
            assert float(v[0]) < 0.0  # the sag, mm
        else:
            assert v == ["~0"] * 7, k
    assert lines[-1].startswith("  (~0: below 1e-06 of the largest component of its twist at the nominal")
    rec = _json(capsys, "uncertainty", "--robot", STEWART, "--tol", "gravity=5%", "--pose", "0", "0", "1", "--grid", "2", "6", "1", "--json")
    assert rec["axes"] == "world" and abs(rec["outputs"]["pose_dx"]["nominal"]) < 1e-12  # the computed value, kept
    rec = _json(capsys, "uncertainty", "--robot", HYBRID5, "--tol", "gravity=5%", "--pose", "0", "-0.2", "1.88",
                "--axis", "0", "0", "1", "--grid", "1", "4", "1", "--json")
    assert rec["axes"] == "paper_R"


def test_uncertainty_json_matches_the_library(capsys):
    rec = _json(capsys, "uncertainty", "--robot", HYBRID5, "--tol", "mass.platform=10%", "--pose", "0", "-0.2", "1.88",
                "--axis", "0", "0", "1", "--grid", "2", "4", "1", "--json")
    m = load(HYBRID5)
    p0 = values(m)["mass.platform"]
    b = machine_uncertainty(m, (Range("mass.platform", rec["ranges"][0]["lo"], rec["ranges"][0]["hi"]),),
                            pose=as_pose([0, -0.2, 1.88], [0, 0, 1]), sizes=(2, 4, 1))
    assert rec["robot"] == "hybrid5" and rec["exact"] is True and rec["scenarios"] == 2
    assert rec["ranges"][0]["lo"] == pytest.approx(0.9 * p0, rel=1e-12)
    for i, k in enumerate(b.keys):
        assert rec["outputs"][k]["lo"] == pytest.approx(b.lo[i], rel=1e-12, abs=1e-18)
        assert rec["outputs"][k]["hi"] == pytest.approx(b.hi[i], rel=1e-12, abs=1e-18)


def test_sweep_writes_its_files(tmp_path, capsys):
    out = tmp_path / "sw"
    rec = _json(capsys, "sweep", "--robot", STEWART, "--param", "spring.leg1/axial=0.5:2:3", "--out", str(out), "--json")
    assert rec["robot"] == "stewart" and rec["parameters"] == ["spring.leg1/axial"] and len(rec["rows"]) == 3
    assert (tmp_path / "sw.csv").stat().st_size > 0 and (tmp_path / "sw.png").stat().st_size > 0
    res = machine_sweep(load(STEWART), (Axis("spring.leg1/axial", (0.5, 1.25, 2.0)),))
    assert np.allclose(np.array(rec["rows"])[:, 1:], res.table, rtol=1e-12, atol=1e-18)


def test_sweep_plots_no_round_off_mean(tmp_path, capsys):
    """The symmetric platform's mean rotations are zero to round-off under its weight: not plotted (said on
    stdout); its sag dz is; hybrid5 plots both of its leading means (dy, dthx)."""
    res = machine_sweep(load(STEWART), (Axis("mass.platform", (20.0, 80.0)),))
    rot = np.abs(res.table[:, 3:6]).max() * load(STEWART).workspace.radius
    assert rot < 1e-9 * np.abs(res.table[:, :3]).max()  # the premise: rotations are round-off here
    assert cli.main(["sweep", "--robot", STEWART, "--param", "mass.platform=20,80", "--out", str(tmp_path / "s"), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[1:4] == ["mean", "dz", "(mm)"] and "dth" not in out.splitlines()[0].replace("dtheta", "")
    assert "mean rotations: zero to round-off at every point (not plotted; in the CSV)" in out
    header = (tmp_path / "s.csv").read_text().splitlines()[0]
    assert "mean_dthx" in header  # the CSV keeps every column
    # a point where everything is exactly zero (no gravity) does not hide the sag of the others
    assert cli.main(["sweep", "--robot", STEWART, "--param", "gravity=0,9.81", "--out", str(tmp_path / "g"), "--workers", "1"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "mean dz (mm)" in first
    assert cli.main(["sweep", "--robot", HYBRID5, "--param", "mass.platform=200,300", "--out", str(tmp_path / "h"), "--workers", "1"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "mean dy (mm)" in first and "mean dthx (1e-4 rad)" in first


@pytest.mark.parametrize("argv, text", [
    (["sensitivity", "--robot", STEWART, "--model", "completed"], "--model is an option of the built-in 3-SPR"),
    (["sensitivity", "--robot", STEWART, "--params", "x.toml"], "--params is an option of the built-in 3-SPR"),
    (["uncertainty", "--robot", STEWART], "give at least one --tol"),
    (["uncertainty", "--robot", STEWART, "--tol", "mass.m_P=5%"], "no parameter 'mass.m_P'"),
    (["uncertainty", "--robot", STEWART, "--tol", "gravity=5%", "--no-readings"], "--no-readings is an option of the built-in 3-SPR"),
    (["uncertainty", "--tol", "mass.m_P=5%", "--grid", "2", "4", "1"], "--grid needs --robot"),
    (["uncertainty", "--tol", "mass.m_P=5%", "--axis", "0", "0", "1"], "--axis needs --robot"),
    (["sweep", "--robot", STEWART, "--param", "spring.leg1/axial=0:1:2", "--out", "{tmp}/s"], "must be > 0"),
])
def test_bad_input_is_one_line(argv, text, tmp_path, capsys):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert cli.main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and text in lines[0] and cap.out == "", lines
    assert list(tmp_path.iterdir()) == []

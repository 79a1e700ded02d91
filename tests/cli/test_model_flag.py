"""One ``--model NAME`` on every command (spr3pin.cli._common.add_model_arg / model_from): each command
runs the model it names, or refuses it with one line naming the models it accepts; unknown names are one
line too."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.fe import opensees as fe
from spr3pin.paper import closedform as paper
from spr3pin.paper import completed
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.registry import (
    completed_form,
    decomposed_names,
    get_decomposed,
    get_model,
    model_names,
)
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.twists import PARTS

P = paper_params()
CONF1 = ["0", "-0.2", "1.42"]
WRENCH = [str(v) for v in CUTTING_WRENCH]
needs_fe = pytest.mark.skipif(not fe.fe_available(), reason="OpenSeesPy is not installed (pip install 'spr3pin[fe]')")

#: Minimal valid argument lists of the commands that take --model.
MINIMAL = {
    "deflect": ["deflect", "--pose", *CONF1],
    "map": ["map", "--no-figures", "--grid", "3", "--order", "1", "--orders", "1", "--symmetry-order", "1"],
    "compensate": ["compensate", "--pose", *CONF1],
    "sensitivity": ["sensitivity", "--grid", "1", "4", "1"],
    "uncertainty": ["uncertainty", "--pose", *CONF1, "--no-readings", "--tol", "compliance.c_motor=1%"],
    "sweep": ["sweep", "--param", "mass.m_P=140:150:2", "--workers", "1"],
    "check": ["check", "--poses", "2"],
    "viz": ["viz", "--pose", *CONF1],
    "identify": ["identify", "--design", "2", "--out", "plan.csv"],
    "modes": ["modes", "--pose", *CONF1],
}


def run_json(capsys, *argv: str) -> dict:
    assert cli.main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def one_line_error(capsys, argv: list[str]) -> str:
    assert cli.main(argv) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"spr3pin {argv[0]}: error: ") and "Traceback" not in err
    return err


def test_registry():
    assert {"paper", "completed", "pinocchio", "pinocchio-component", "fe"} <= set(model_names())
    assert decomposed_names() == ("completed", "paper")
    assert get_decomposed("completed") is completed.deflect and get_decomposed("paper") is paper.deflect
    poses = np.array([[0.0, -0.2, 1.42], [0.5, -0.4, 1.33]])
    assert np.array_equal(get_model("completed")(P, poses, CUTTING_WRENCH), completed.deflect(P, poses, CUTTING_WRENCH).total)


@pytest.mark.parametrize("command", sorted(MINIMAL))
def test_unknown_model_is_one_line_on_every_command(command, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = one_line_error(capsys, [*MINIMAL[command], "--model", "nope", *(["--html", "x.html"] if command == "viz" else [])])
    assert "unknown deflection model 'nope'" in err and "completed" in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv, accepted", [
    (MINIMAL["check"] + ["--model", "paper"], "pinocchio, pinocchio-component, completed"),
    (MINIMAL["check"] + ["--model", "fe"], "pinocchio, pinocchio-component, completed"),
    (MINIMAL["modes"] + ["--model", "paper"], "pinocchio, pinocchio-component"),
])
def test_a_model_a_command_cannot_run_is_refused_naming_the_accepted_ones(argv, accepted, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = one_line_error(capsys, argv)
    assert f"--model {argv[argv.index('--model') + 1]}:" in err and f"accepts --model {accepted}" in err
    assert not any(tmp_path.iterdir())


def test_bad_model_subprocess():
    """The real command line: exit 2, one stderr line, nothing on stdout."""
    p = subprocess.run([sys.executable, "-m", "spr3pin", "modes", "--pose", "0", "-0.2", "1.42", "--model", "paper"], check=False,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == "" and "Traceback" not in p.stderr
    assert p.stderr.strip().startswith("spr3pin modes: error: --model paper:") and len(p.stderr.strip().splitlines()) == 1


# ----------------------------------------------------------------------------------------------- deflect


def test_deflect_model_completed_json(capsys):
    rec = run_json(capsys, "deflect", "--pose", *CONF1, "--wrench", *WRENCH, "--model", "completed", "--json")
    assert rec["model"] == "completed" and rec["route"] == "paper"
    tw = {k: np.array(v) for k, v in rec["twist"].items()}
    assert set(tw) == {"external", "gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed",
                       "total", *completed.TERMS}
    d = completed.deflect(P, np.array([0.0, -0.2, 1.42]), CUTTING_WRENCH)
    for k in completed.COMPLETED_PARTS:
        np.testing.assert_array_equal(tw[k], d.parts[k][0])
    terms = sum(tw[t] for t in completed.TERMS)
    scale = np.abs(tw["total"]).max()
    np.testing.assert_allclose(tw["total"], tw["external"] + tw["gravity"], rtol=0, atol=1e-15 * scale)
    np.testing.assert_allclose(tw["gravity"], tw["gravity_platform"] + tw["gravity_limbs_lumped"]
                               + tw["gravity_limbs_distributed"] + terms, rtol=0, atol=1e-15 * scale)
    plain = run_json(capsys, "deflect", "--pose", *CONF1, "--wrench", *WRENCH, "--json")
    np.testing.assert_allclose(tw["total"], np.array(plain["twist"]["total"]) + terms, rtol=0, atol=1e-15 * scale)
    assert np.array_equal(rec["compliance"], plain["compliance"])  # the terms are gravity-only
    assert "s_joint_x4_row" in rec["notes"]["terms"]


def test_deflect_model_completed_text(capsys):
    assert cli.main(["deflect", "--pose", *CONF1, "--model", "completed"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("model: completed") and all(t in out for t in completed.TERMS) and "note:" in out


@pytest.mark.parametrize("model, alias", [
    ("paper", ["--route", "paper"]),
    ("pinocchio", ["--route", "pinocchio"]),
    ("pinocchio", ["--route", "pinocchio", "--springs", "lumped"]),
])
def test_deflect_route_aliases_equal_model(model, alias, capsys):
    a = run_json(capsys, "deflect", "--pose", *CONF1, "--json", *alias)
    b = run_json(capsys, "deflect", "--pose", *CONF1, "--json", "--model", model)
    assert a == b and a["model"] == model


@pytest.mark.parametrize("extra, fragment", [
    (["--model", "paper", "--route", "pinocchio"], "--route pinocchio contradicts --model paper"),
    (["--model", "completed", "--springs", "lumped"], "--springs lumped contradicts --model completed"),
    (["--route", "paper", "--springs", "component"], "--springs needs --route pinocchio"),
    (["--model", "completed", "--nonlinear"], "--nonlinear needs --route pinocchio"),
])
def test_deflect_contradicting_flags(extra, fragment, capsys):
    assert fragment in one_line_error(capsys, ["deflect", "--pose", *CONF1, *extra])


@needs_fe
def test_deflect_model_fe_json(capsys):
    rec = run_json(capsys, "deflect", "--pose", *CONF1, "--wrench", *WRENCH, "--model", "fe", "--json")
    assert rec["model"] == "fe" and set(rec["twist"]) == {"external", "gravity", "gravity_platform", "gravity_limbs", "total"}
    ours = completed.deflect(P, np.array([0.0, -0.2, 1.42]), CUTTING_WRENCH)
    tot = np.array(rec["twist"]["total"])
    assert np.abs(tot - ours.total[0]).max() <= 1e-6 * np.abs(tot).max()
    C = np.array(rec["compliance"])
    assert np.abs(C - ours.compliance[0]).max() <= 1e-6 * np.abs(C).max()
    assert "one load case" in rec["notes"]["gravity_limbs"]


# ------------------------------------------------------------------------------------------- the studies


def test_map_model_completed(capsys, tmp_path):
    out = {}
    for m in ("paper", "completed"):
        assert cli.main([*MINIMAL["map"], "--out", str(tmp_path / m), "--model", m]) == 0
        assert f"model {m}" in capsys.readouterr().out
        out[m] = json.loads((tmp_path / m / "indices.json").read_text())
    c, p = out["completed"], out["paper"]
    assert c["model"] == "completed" and p["model"] == "paper"
    gi_c, gi_p = c["global_indices"], p["global_indices"]
    assert set(gi_c["parts"]) == set(completed.COMPLETED_PARTS) and set(gi_p["parts"]) == set(PARTS)
    terms = sum(np.array(gi_c["parts"][t]) for t in completed.TERMS)
    np.testing.assert_allclose(gi_c["gravity"], np.array(gi_p["gravity"]) + terms, rtol=0, atol=1e-15)
    by_group = sum(np.array(v) for v in gi_c["gravity_by_group"].values())
    np.testing.assert_allclose(by_group, gi_c["gravity"], rtol=0, atol=1e-15)
    with np.load(tmp_path / "completed" / "maps.npz") as z:
        assert set(completed.TERMS) <= set(z["fields"]) and str(z["model"]) == "completed"


def test_compensate_model_completed(capsys):
    rec = run_json(capsys, *MINIMAL["compensate"], "--model", "completed", "--json")
    assert rec["model"] == "completed"
    np.testing.assert_allclose(rec["twist_uncompensated"], completed_form(P, np.array([[0.0, -0.2, 1.42]]))[0], rtol=1e-12)
    assert np.abs(rec["residual_translation"]).max() < 1e-12
    paper_rec = run_json(capsys, *MINIMAL["compensate"], "--json")
    assert not np.allclose(paper_rec["dq"], rec["dq"], rtol=1e-4)


def test_sensitivity_model_flag(capsys):
    c = run_json(capsys, *MINIMAL["sensitivity"], "--model", "completed", "--json")
    p = run_json(capsys, *MINIMAL["sensitivity"], "--json")
    assert c["model"] == "completed" and c["method"] == "exact" and p["method"] == "exact"
    assert c["mean"]["dthx"] != p["mean"]["dthx"]
    f = run_json(capsys, *MINIMAL["sensitivity"], "--model", "pinocchio", "--json")
    assert f["method"] == "finite differences" and len(f["rows"]) == len(p["rows"])


def test_uncertainty_model_flag(capsys):
    c = run_json(capsys, *MINIMAL["uncertainty"], "--model", "completed", "--json")
    p = run_json(capsys, *MINIMAL["uncertainty"], "--json")
    assert c["model"] == "completed" and p["model"] == "paper"
    key = next(k for k in c["outputs"] if k.endswith("dthx"))
    assert c["outputs"][key]["nominal"] != p["outputs"][key]["nominal"]


def test_sweep_model_flag(capsys, tmp_path):
    res = {m: run_json(capsys, *MINIMAL["sweep"], "--out", str(tmp_path / m), "--model", m, "--json") for m in ("paper", "completed")}
    assert res["completed"]["model"] == "completed"
    assert res["completed"]["rows"] != res["paper"]["rows"] and len(res["completed"]["rows"]) == 2


@needs_fe
def test_check_model_completed_against_fe(capsys):
    rec = run_json(capsys, *MINIMAL["check"], "--model", "completed", "--json")
    assert rec["passed"] and rec["reference"] == "fe"
    assert max(rec["max_relative_difference"].values()) <= fe.COMPLETED_TOL


def test_check_model_pinocchio_is_springs_lumped(capsys):
    a = run_json(capsys, *MINIMAL["check"], "--model", "pinocchio", "--json")
    b = run_json(capsys, *MINIMAL["check"], "--springs", "lumped", "--json")
    assert a == b and set(a["max_relative_difference"]) == {"lumped"}
    assert "contradicts" in one_line_error(capsys, [*MINIMAL["check"], "--model", "pinocchio", "--springs", "component"])


def test_viz_model_completed(capsys, tmp_path):
    from spr3pin.viz.scene import spr3_scene

    scene = spr3_scene(P, [0.0, -0.2, 1.42], CUTTING_WRENCH, model="completed")
    np.testing.assert_array_equal(scene.twist, completed.deflect(P, np.array([0.0, -0.2, 1.42]), CUTTING_WRENCH).total[0])
    assert cli.main([*MINIMAL["viz"], "--model", "completed", "--html", str(tmp_path / "s.html")]) == 0
    assert (tmp_path / "s.html").stat().st_size > 0


def test_paper_table7_has_a_completed_column(capsys):
    """spr3pin paper keeps reproducing the paper (computed = the paper's form) and adds the completed model."""
    res = run_json(capsys, "paper", "--json")
    conf1 = np.array([0.0, -0.2, 1.42])
    c = completed.deflect(P, conf1, CUTTING_WRENCH)
    d = paper.deflect(P, conf1, CUTTING_WRENCH)
    scale = paper.PAPER_SCALE
    for r in res["table7"]:
        i = [k.split(" ")[0] for k in ("dx", "dy", "dz", "dthx", "dthy", "dthz")].index(r["component"].split(" ")[0])
        ours = (c.parts["external"] if r["row"] == "external" else c.gravity)[0, i] * scale[i]
        theirs = (d.parts["external"] if r["row"] == "external" else d.gravity)[0, i] * scale[i]
        assert r["completed"] == pytest.approx(ours, rel=1e-12) and r["computed"] == pytest.approx(theirs, rel=1e-12)
        assert r["completed_relative_error"] == pytest.approx((ours - r["paper"]) / abs(r["paper"]), rel=1e-12)
    assert cli.main(["paper"]) == 0
    assert "completed" in capsys.readouterr().out.splitlines()[3]


def test_deflect_text_prints_c_and_the_rigid_limb_gravity(capsys):
    """The text output has C (its help promises it) and the JSON the rigid-limb gravity twist (what the MuJoCo
    springs twin settles to): gravity_platform + gravity_limbs_lumped."""
    rec = run_json(capsys, "deflect", "--pose", *CONF1, "--json")
    tw = {k: np.array(v) for k, v in rec["twist"].items()}
    np.testing.assert_array_equal(rec["gravity_rigid_limbs"], tw["gravity_platform"] + tw["gravity_limbs_lumped"])
    assert "gravity_rigid_limbs" in rec["units"]
    assert cli.main(["deflect", "--pose", *CONF1]) == 0
    out = capsys.readouterr().out
    rows = out.split("compliance C at P", 1)[1].splitlines()[1:7]
    np.testing.assert_allclose([[float(x) for x in r.split()] for r in rows], rec["compliance"], rtol=1e-4)


def test_deflect_text_of_the_fe_model():
    pytest.importorskip("openseespy")
    assert cli.main(["deflect", "--pose", *CONF1, "--model", "fe"]) == 0

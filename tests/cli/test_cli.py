import json
import subprocess
import sys

import numpy as np
import pytest

from spr3pin import cli
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.spr3.params import paper_params


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "spr3pin", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("command", [None, *cli.COMMANDS])
def test_help_on_every_command(command, capsys):
    argv = ["--help"] if command is None else [command, "--help"]
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_paper_text_and_json(capsys):
    assert cli.main(["paper"]) == 0
    out = capsys.readouterr().out
    assert "Table 7" in out and "configuration (2)" in out and "-0.328" in out
    assert cli.main(["paper", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    rows = {(r["row"], r["component"]): r for r in res["table7"]}
    assert len(rows) == 12
    r = rows[("gravity", "dy (mm)")]
    assert r["paper"] == -0.328 and abs(r["computed"] - (-0.3153)) < 1e-4
    assert np.isclose(r["relative_error"], (r["computed"] - r["paper"]) / 0.328)


def test_deflect_json_schema_and_values(capsys):
    pose = [0.3, -0.4, 1.35]
    assert cli.main(["deflect", "--pose", *map(str, pose), "--wrench", *map(str, CUTTING_WRENCH), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    for key in ("pose", "limb_lengths", "compliance", "twist"):
        assert key in rec
    assert np.shape(rec["compliance"]) == (6, 6)
    d = deflect(paper_params(), pose, CUTTING_WRENCH)
    keys = ("external", "gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed", "total")
    for k in keys:
        assert len(rec["twist"][k]) == 6
    np.testing.assert_allclose(rec["twist"]["total"], d.total[0], rtol=1e-12)
    np.testing.assert_allclose(rec["twist"]["gravity"], d.gravity[0], rtol=1e-12)
    np.testing.assert_allclose(rec["compliance"], d.compliance[0], rtol=1e-12)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["deflect", "--pose", "0", "0", "0"], "cannot be reached"),
        (["deflect", "--pose", "0", "x", "1"], "invalid float"),
        (["deflect", "--pose", "0", "-0.2", "1.4", "--params", "/nonexistent.toml"], "cannot read parameter file"),
        (["deflect", "--pose", "0", "-0.2", "1.4", "--wrench", "1", "2"], "expected 6"),
        (["nosuch"], "invalid choice"),
    ],
)
def test_errors_are_one_line_exit_2(args, fragment):
    p = run(*args)
    assert p.returncode == 2
    err = p.stderr.strip()
    assert fragment in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_params_file_changes_the_result(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text("[mass]\nm_P = 0.0001\nm_L = 0.0001\n")
    assert cli.main(["deflect", "--pose", "0", "-0.2", "1.42", "--params", str(f), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert abs(rec["twist"]["gravity"][1]) < 1e-9
    f.write_text("[mass]\nm_P = -1\n")
    assert cli.main(["deflect", "--pose", "0", "-0.2", "1.42", "--params", str(f)]) == 2
    assert "mass.m_P must be > 0" in capsys.readouterr().err


def test_deflect_nonlinear_json_and_text(capsys):
    """--nonlinear keeps the record's schema and adds the non-linear and linear totals of the same model: at
    gravity x1 the linear total is the record's total; at x S it is external + S x gravity."""
    base = ["deflect", "--pose", "0", "-0.2", "1.42", "--route", "pinocchio", "--wrench", *map(str, CUTTING_WRENCH)]
    assert cli.main([*base, "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert cli.main([*base, "--nonlinear", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert set(plain) <= set(rec) and set(rec) - set(plain) == {"nonlinear"}
    np.testing.assert_allclose(rec["twist"]["total"], plain["twist"]["total"], rtol=1e-12)
    nl = rec["nonlinear"]
    assert nl["gravity_scale"] == 1.0 and nl["load_steps"] == 10 and len(nl["step_iterations"]) == 10
    assert nl["iterations"] == sum(nl["step_iterations"]) and nl["residual"] < 1e-9
    tot = np.array(rec["twist"]["total"])
    np.testing.assert_allclose(nl["linear_total"], tot, rtol=0, atol=1e-12 * np.abs(tot).max())
    np.testing.assert_allclose(nl["difference"], np.subtract(nl["total"], nl["linear_total"]), rtol=0, atol=1e-20)
    gap = np.abs(nl["difference"]).max() / np.abs(nl["linear_total"]).max()
    assert nl["relative_difference"] == pytest.approx(gap, rel=1e-12) and 0 < gap < 1e-3
    assert "nonlinear" in rec["units"]

    assert cli.main([*base, "--nonlinear", "--gravity-scale", "10", "--load-steps", "2", "--json"]) == 0
    nl10 = json.loads(capsys.readouterr().out)["nonlinear"]
    lin10 = np.array(rec["twist"]["external"]) + 10 * np.array(rec["twist"]["gravity"])
    np.testing.assert_allclose(nl10["linear_total"], lin10, rtol=0, atol=1e-12 * np.abs(lin10).max())
    assert nl10["load_steps"] == 2 and nl10["relative_difference"] > nl["relative_difference"]

    assert cli.main([*base, "--nonlinear", "--gravity-scale", "10", "--load-steps", "2"]) == 0
    out = capsys.readouterr().out
    assert "gravity x10, 2 load steps" in out and "total, non-linear" in out and "total, linear" in out
    assert f"relative difference {nl10['relative_difference']:.3e}" in out


@pytest.mark.parametrize("extra, fragment", [
    (["--nonlinear"], "--nonlinear needs --route pinocchio"),
    (["--route", "paper", "--nonlinear"], "--nonlinear needs --route pinocchio"),
    (["--route", "pinocchio", "--gravity-scale", "2"], "need --nonlinear"),
    (["--route", "pinocchio", "--load-steps", "3"], "need --nonlinear"),
    (["--route", "pinocchio", "--nonlinear", "--load-steps", "0"], "argument --load-steps: must be an integer from 1 to 200, got 0"),
    (["--route", "pinocchio", "--nonlinear", "--gravity-scale", "nan"], "argument --gravity-scale: must be a finite number"),
])
def test_deflect_nonlinear_errors_are_one_line_exit_2(extra, fragment, capsys):
    assert cli.main(["deflect", "--pose", "0", "-0.2", "1.42", *extra]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert fragment in err and len(err.splitlines()) == 1 and cap.out == ""


def test_deflect_nonlinear_route_paper_subprocess():
    """The real command line: one line on stderr, exit 2, no traceback."""
    p = run("deflect", "--pose", "0", "-0.2", "1.42", "--route", "paper", "--nonlinear")
    assert p.returncode == 2 and p.stdout == ""
    err = p.stderr.strip()
    assert "--nonlinear needs --route pinocchio" in err and len(err.splitlines()) == 1 and "Traceback" not in err

"""``spr3pin fe --robot``: the FE frame of a machine from files against deflect --robot (same twists to the
FE's round-off), its text, and bad input as one line."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.fe.opensees import fe_available

from ..cli_json import run_json
from .test_hostile import run_main

needs_fe = pytest.mark.skipif(not fe_available(), reason="openseespy (extra [fe]) or the system BLAS is missing")
STEWART = ["--robot", "stewart", "--pose", "0.03", "0.02", "0.97"]
WRENCH = ["--wrench", "200", "-150", "-400", "30", "20", "-10"]


@needs_fe
def test_fe_robot_json_holds_both_engines_and_equals_deflect(capsys):
    rec = run_json(capsys, "fe", *STEWART, *WRENCH)
    d = run_json(capsys, "deflect", *STEWART, *WRENCH)
    assert rec["robot"] == "stewart" and rec["frame"]["closures"] == 5 and rec["frame"]["nodes"] > 0
    for k in ("external", "gravity", "total"):
        np.testing.assert_array_equal(rec["generic"]["twist"][k], d["twist"][k])
        fe, gen = np.array(rec["fe"]["twist"][k]), np.array(d["twist"][k])
        for s in (slice(0, 3), slice(3, 6)):
            assert np.abs(fe[s] - gen[s]).max() <= 1e-8 * np.abs(gen[s]).max(), k
    np.testing.assert_array_equal(rec["generic"]["compliance"], d["compliance"])
    assert set(rec["gap"]) == {"compliance", "external", "gravity", "total"} and max(rec["gap"].values()) <= 1e-8


@needs_fe
def test_fe_robot_text(capsys):
    code = run_main(["fe", "--robot", "machines/hybrid5", "--pose", "0", "-0.2226", "1.8786", "--axis", "0", "0", "1"])
    assert code[0] == 0, code[2]
    out = code[1]
    assert "FE frame (OpenSees)" in out and "3 coupled blocks" in out and "gap FE - generic statics" in out
    rows = [line.split() for line in out.splitlines()]
    fe = {r[0]: np.array(r[2:], float) for r in rows if len(r) == 8 and r[1] == "FE"}
    generic = [np.array(r[1:], float) for r in rows if len(r) == 7 and r[0] == "generic"]
    assert list(fe) == ["external", "gravity", "total"] and len(generic) == 3
    assert np.abs(fe["gravity"] - generic[1]).max() <= 1e-4 * np.abs(generic[1]).max()  # 5 printed digits


@pytest.mark.parametrize(("argv", "message"), [
    (["--robot", "nope", "--pose", "0", "0", "1"], "nope"),
    ([*STEWART, "--params", "x.toml"], "--params is an option of the built-in 3-SPR"),
    ([*STEWART, "--elements", "3", "3"], "--elements is an option of the built-in 3-SPR"),
    ([*STEWART, "--rigid-factor", "100"], "--rigid-factor must be at least 1000"),
    ([*STEWART, "--rigid-factor", "nan"], "rigid-factor"),
    (["--pose", "0", "-0.2", "1.42", "--rigid-factor", "1e5"], "--rigid-factor needs --robot"),
    (["--pose", "0", "-0.2", "1.42", "--axis", "0", "0", "1"], "--axis needs --robot"),
    (["--robot", "stewart", "--pose", "0", "0", "5"], "outside its joint limits"),
])
def test_fe_robot_bad_input_is_one_line(argv, message):
    code, out, err = run_main(["fe", *argv])
    assert code == 2 and out == "" and err.startswith("spr3pin fe: error:") and err.count("\n") == 1, err
    assert message in err

"""Hostile input, round 2 (issue 25): measurement and pose files, poses outside the stroke (CLI and library),
sizes named in the message, exit 2 for every bad input (huge TOML integers, deep arrays, options that belong to
another mode, duplicated keys), foreign exceptions of the Python API turned into InputErrors, a UTF-8 BOM."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin.errors import InputError, StrokeError
from spr3pin.registry import closed_form, get_model
from spr3pin.spr3.params import paper_params
from spr3pin.studies.measurements import measurements_csv, parse_poses, read_measurements, read_poses

from ..studies.test_identify import P0, plan, predict_measurements, with_values_of
from .test_hostile import BASE, POSE, assert_refused, run_main

FAR = ["--pose", "5", "5", "5"]


def _refused(command: str, argv: list[str], word: str = "") -> str:
    code, out, err = run_main(argv)
    assert_refused(command, argv, Path("."), code, out, err)
    assert out == ""
    assert word.lower() in err.lower(), err
    return err


@pytest.fixture
def data(tmp_path) -> Path:
    m0 = plan(3, 2)
    p = tmp_path / "m.csv"
    p.write_text(measurements_csv(with_values_of(m0, predict_measurements(closed_form, P0, m0))))
    return p


# --------------------------------------------------------------------------------- poses outside the stroke


def test_every_pose_a_command_reads_is_held_to_the_stroke(data, tmp_path):
    far = tmp_path / "far.csv"
    far.write_text("x,y,z\n0,-0.2,1.42\n5,5,5\n")
    out = str(tmp_path / "f.toml")
    _refused("identify", ["identify", "--data", str(data), "--predict", str(far), "--out", out], "stroke")
    text = data.read_text().splitlines()
    cells = text[1].split(",")
    cells[:3] = ["5", "5", "5"]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join([text[0], ",".join(cells), *text[2:]]) + "\n")
    _refused("identify", ["identify", "--data", str(bad), "--out", out], "stroke")
    _refused("urdf", ["urdf", "--with-springs", *FAR, "--out", str(tmp_path / "u")], "stroke")
    assert not (tmp_path / "u").exists() and not Path(out).exists()


def test_the_library_refuses_a_pose_outside_the_stroke_unless_allowed():
    from spr3pin.paper import deflect

    p = paper_params()
    with pytest.raises(InputError, match="outside the stroke"):
        deflect(p, [5.0, 5.0, 5.0])
    with pytest.raises(StrokeError):
        deflect(p, [[0.0, -0.2, 1.42], [0.0, -0.2, 2.2]])
    np.testing.assert_array_equal(deflect(p, [0.0, -0.2, 2.2], allow_outside=True).total,
                                  deflect(p, [0.0, -0.2, 2.2], allow_outside=True).total)
    assert deflect(p, [0.0, -0.2, 1.42]).total.shape == (1, 6)


@pytest.mark.parametrize("name", ["paper", "completed", "pinocchio"])
def test_registry_models_refuse_boolean_poses(name):
    for poses in ([True, 0.0, 1.4], [[0.0, -0.2, 1.42], [False, 0.0, 1.4]], np.array([[True, False, True]])):
        with pytest.raises(InputError, match="boolean"):
            get_model(name)(paper_params(), poses)


# ------------------------------------------------------------------------------------------------ sizes


@pytest.mark.parametrize("argv, word", [
    (["map", "--robot", "machines/hybrid5", "--grid", "1001x4001", "--out", "{tmp}/m"], "limit"),
    (["map", "--robot", "machines/hybrid5", "--order", "79", "--out", "{tmp}/m"], "limit"),
    (["modes", "--map", "--model", "pinocchio-component", "--grid", "31", "--out", "{tmp}/m"], "segments"),
    (["modes", "--map", "--model", "pinocchio-component", "--segments", "50", "--out", "{tmp}/m"], "segments"),
])
def test_sizes_beyond_the_limits_are_refused_naming_the_limit(argv, word, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    _refused(argv[0], argv, word)
    assert list(tmp_path.iterdir()) == []


def test_measurement_and_pose_files_are_bounded_in_rows(data, tmp_path, monkeypatch):
    from spr3pin.cli import _common

    monkeypatch.setitem(_common.LIMITS, "measurement_rows", 3)
    monkeypatch.setitem(_common.LIMITS, "predict_poses", 1)
    out = str(tmp_path / "f.toml")
    err = _refused("identify", ["identify", "--data", str(data), "--out", out], "limit is 3")
    assert "--data" in err
    monkeypatch.setitem(_common.LIMITS, "measurement_rows", 20_000)
    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z\n0,-0.2,1.42\n0,-0.2,1.45\n")
    assert "--predict" in _refused("identify", ["identify", "--data", str(data), "--predict", str(poses), "--out", out], "limit is 1")


# ------------------------------------------------------------------------------------- exit 2, not 70


PARAM_COMMANDS = sorted(BASE)


@pytest.mark.parametrize("content, word", [
    ("[mass]\nm_P = 1" + "0" * 400 + "\n", "64 bits"),
    ("[mass]\nm_P = " + "[" * 5000 + "]" * 5000 + "\n", "deep"),
    ("[mass]\nm_P = " + "[" * 40 + "1" + "]" * 40 + "\n", "deep"),
])
@pytest.mark.parametrize("command", PARAM_COMMANDS)
def test_every_params_command_refuses_huge_integers_and_deep_arrays(command, content, word, tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(content)
    argv = [a.replace("{out}", str(tmp_path / "o")) for a in BASE[command]] + ["--params", str(f)]
    (tmp_path / "o").mkdir()
    _refused(command, argv, word)


def test_modes_options_that_belong_to_another_mode_are_refused():
    _refused("modes", ["modes", *POSE, "--n", "100", "--model", "pinocchio-component", "--segments", "2"], "--n 100")
    _refused("modes", ["modes", *POSE, "--sensitivity"], "--map")
    _refused("modes", ["modes", *POSE, "--out", "x"], "--map")
    _refused("modes", ["modes", *POSE, "--n", "7"], "six modes")


def test_a_load_case_key_given_twice_is_refused(tmp_path):
    _refused("identify", ["identify", "--design", "3", "--loads", "fx=1,fx=2", "--out", str(tmp_path / "p.csv")], "twice")


def test_the_api_raises_input_errors_not_foreign_exceptions():
    import spr3pin
    from spr3pin.closedloop.description import load as load_machine
    from spr3pin.spr3 import model as model_mod

    for bad in ("paper", 3, {"mass": {}}):
        with pytest.raises(InputError):
            spr3pin.load(params=bad)
    for bad in (None, 3.5, ["machines/hybrid5"]):
        with pytest.raises(InputError):
            load_machine(bad)  # type: ignore[arg-type]
    m = model_mod.build(paper_params())
    with pytest.raises(InputError) as exc:
        model_mod.tool_placement(m, np.zeros(m.model.nq + 2))
    assert "\n" not in str(exc.value)


# ------------------------------------------------------------------------------------------- the BOM


def test_a_csv_with_a_utf8_byte_order_mark_is_read(data, tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_text(data.read_text(), encoding="utf-8-sig")
    a, b = read_measurements(data), read_measurements(bom)
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(parse_poses("\ufeffx,y,z\n0,-0.2,1.42\n"), [[0.0, -0.2, 1.42]])
    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z\n0,-0.2,1.42\n", encoding="utf-8-sig")
    np.testing.assert_array_equal(read_poses(poses), [[0.0, -0.2, 1.42]])
    code, out, err = run_main(["identify", "--data", str(bom), "--predict", str(poses), "--out", str(tmp_path / "f.toml")])
    assert code == 0 and "(+0.000, -0.200, +1.420)" in out, err


def test_the_readme_states_the_round_2_limits():
    from spr3pin.cli._common import LIMITS
    from spr3pin.closedloop import urdfload

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for key in ("measurement_rows", "predict_poses", "machine_poses"):
        assert f"{LIMITS[key]:,}" in readme, key
    assert f"at most {urdfload.MAX_LINKS:,} links" in readme and f"(0, {urdfload.MAX_MASS:g}] kg" in readme
    limits = (Path(__file__).resolve().parents[2] / "docs" / "limits.md").read_text()
    for key in ("measurement_rows", "predict_poses", "machine_poses", "mode_pose_segments"):
        assert f"`{key}` | {LIMITS[key]:,}" in limits, key
    assert f"`closedloop.urdfload.MAX_LINKS` = {urdfload.MAX_LINKS:,}" in limits


def test_a_wrong_size_configuration_is_one_input_error_line():
    from spr3pin.closedloop import constraints as C
    from spr3pin.closedloop.description import load

    m = load(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
    for q in (np.zeros(3), np.zeros(m.model.nq + 1), ["a"] * m.model.nq, [np.nan] * m.model.nq):
        for call in (lambda: C.frame_placement(m.model, q, m.tool_id), lambda: C.frame_jacobian(m.model, m.data, q, m.tool_id),
                     lambda: C.closure_residual(m.model, m.data, q, m.constraints)):
            with pytest.raises(InputError) as exc:
                call()
            assert "\n" not in str(exc.value)
    np.testing.assert_array_equal(C.frame_placement(m.model, np.zeros(m.model.nq), m.tool_id).translation,
                                  C.frame_placement(m.model, [0] * m.model.nq, m.tool_id).translation)


def test_the_machine_api_turns_foreign_exceptions_into_input_errors():
    from spr3pin.closedloop import machine as M
    from spr3pin.closedloop.description import load

    m = load(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
    pose = M.as_pose([0.0, -0.2, 1.42])
    for call in (lambda: M.as_pose("abc"), lambda: M.as_pose([True, 0.0, 1.4]), lambda: M.as_pose([0, 0, 1], "xyz"),
                 lambda: M.deflect(m, pose, wrench="x"), lambda: M.deflect(m, "abc"), lambda: M.deflect(m, pose, [[1, 2], [3]])):
        with pytest.raises(InputError):
            call()
    np.testing.assert_array_equal(M.deflect(m, [0.0, -0.2, 1.42]).parts["total"], M.deflect(m, pose).parts["total"])

"""The closures file for other tools: a format version (files without it are format 1), the JSON Schema shipped
in spr3pin/data/closures.schema.json (every shipped file valid, bad ones refused by both the schema and the
loaders), and the keys of Gepetto's YAML loader (example-parallel-robots' completeRobotLoader)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

import spr3pin
from spr3pin import robots
from spr3pin.closedloop import description
from spr3pin.errors import InputError

jsonschema = pytest.importorskip("jsonschema")

SCHEMA = json.loads((robots.data_directory() / "closures.schema.json").read_text(encoding="utf-8"))
FILES = [robots.machine_path(n) / f"{n}.closures.yaml" for n in spr3pin.machines()]
#: the keys example-parallel-robots' loader_tools.completeRobotLoader reads (Gepetto/toolbox-parallel-robots
#: history, example-parallel-robots/src/example_parallel_robots/loader_tools.py before 79de9ee)
GEPETTO_KEYS = ("closed_loop", "type", "name_mot", "joint_name", "joint_type")


def _spec(path: Path) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def test_schema_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_shipped_files_are_valid_and_have_the_gepetto_keys(path):
    spec = _spec(path)
    jsonschema.validate(spec, SCHEMA)
    assert spec["format"] == 1
    for key in GEPETTO_KEYS:
        assert key in spec


def _copy(tmp_path: Path, edit) -> Path:
    src = robots.machine_path("stewart")
    for p in src.glob("stewart.*"):
        shutil.copy(p, tmp_path / p.name)
    c = tmp_path / "stewart.closures.yaml"
    spec = _spec(c)
    edit(spec)
    c.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return tmp_path


def test_files_without_format_are_format_1(tmp_path):
    def drop(spec):
        for key in ("format", "joint_name", "joint_type"):
            del spec[key]

    folder = _copy(tmp_path, drop)
    jsonschema.validate(_spec(folder / "stewart.closures.yaml"), SCHEMA)
    assert description.load(folder).name == "stewart"


@pytest.mark.parametrize(("edit", "message"), [
    (lambda s: s.update(format=2), "stewart.closures.yaml: format: this spr3pin reads closures format 1, not 2"),
    (lambda s: s.update(format=True), "format: this spr3pin reads closures format 1, not True"),
    (lambda s: s.update(joint_name=["leg1_u1"], joint_type=["SPHERICAL"]), "joint_name: joint conversions"),
    (lambda s: s.update(colour="red"), "colour: unknown key"),
])
def test_schema_and_loader_refuse_the_same_files(tmp_path, edit, message):
    folder = _copy(tmp_path, edit)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_spec(folder / "stewart.closures.yaml"), SCHEMA)
    with pytest.raises(InputError, match=message):
        description.load(folder)


def test_the_3spr_loader_refuses_a_newer_format(tmp_path):
    from spr3pin.spr3 import description as D
    from spr3pin.spr3.model import load

    c = tmp_path / "spr3.closures.yaml"
    spec = _spec(D.path("closures"))
    spec["format"] = 2
    c.write_text(yaml.safe_dump(spec), encoding="utf-8")
    with pytest.raises(InputError, match="format: this spr3pin reads closures format 1, not 2"):
        load(D.path("urdf"), c)


def test_gepetto_loader_reads_a_shipped_machine():
    """completeRobotLoader (example-parallel-robots) builds the model and its closures from the shipped files
    (in a subprocess: the loader was written for Pinocchio 3)."""
    import importlib.util
    import subprocess
    import sys

    if importlib.util.find_spec("example_parallel_robots") is None:
        pytest.skip("example-parallel-robots (Gepetto's YAML loader, split out of toolbox-parallel-robots, whose PyPI "
                    "release has no loader) is not on PyPI: put its source on PYTHONPATH to run this test")
    folder = robots.machine_path("stewart")
    code = ("import sys; from example_parallel_robots.loader_tools import completeRobotLoader as L\n"
            f"m, c, a, v, col = L({str(folder)!r}, name_urdf='stewart.urdf', name_yaml='stewart.closures.yaml')\n"
            "print(m.nq, len(c))")
    res = subprocess.run([sys.executable, "-X", "faulthandler", "-c", code], capture_output=True, text=True, timeout=300)
    if res.returncode < 0 and "freezeJoints" in res.stderr + res.stdout:
        pytest.xfail("the loader read the file and built its closures, then crashed in its own simplifyModel/"
                     "freezeJoints (Pinocchio 3 code) on this Pinocchio")
    assert res.returncode == 0, res.stderr[-2000:]
    ours = spr3pin.load("stewart")
    assert res.stdout.split() == [str(ours.model.nq), str(len(ours.constraint_models))]

"""examples/: every script runs (outputs into a temporary folder, from that folder) and opens with one
sentence saying what it demonstrates; the notebook executes. They run as a wheel user runs them:
``python -m spr3pin.examples NAME ARGS`` from a folder outside the checkout, with the package imported from the
files of the wheel (``pip wheel``, unpacked; the checkout where no build backend can be fetched)."""

from __future__ import annotations

import ast
import base64
import html
import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


def _run(script: Path, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(script), *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The package's files as the wheel installs them: ``pip wheel`` (isolated build), unpacked."""
    out = tmp_path_factory.mktemp("wheel")
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                         capture_output=True, text=True, timeout=600)
    if res.returncode != 0 and "No matching distribution found for setuptools" in res.stdout + res.stderr:
        return ROOT  # no package index for the build backend: the checkout (spr3pin/data/examples links examples/)
    assert res.returncode == 0, res.stderr[-2000:]
    (wheel,) = out.glob("spr3pin-*.whl")
    zipfile.ZipFile(wheel).extractall(out / "site")
    return out / "site"


def _module(site: Path, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "spr3pin.examples", *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


def test_the_package_is_the_wheels(site, tmp_path):
    """The runs below import spr3pin from the unpacked wheel, not from the checkout or the editable install."""
    env = {**os.environ, "PYTHONPATH": str(site)}
    res = subprocess.run([sys.executable, "-c", "import spr3pin.examples as e; print(e.__file__); print(e.examples_directory())"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=60)
    assert res.returncode == 0, res.stderr
    module, folder = res.stdout.splitlines()
    assert Path(module).is_relative_to(site) and Path(folder).is_relative_to(site)
    assert not tmp_path.is_relative_to(ROOT)


def test_list_names_every_example_with_what_it_demonstrates(site, tmp_path):
    res = _module(site, [], tmp_path)
    assert res.returncode == 0 and not res.stderr, res.stderr
    rows = {ln.split()[0]: ln for ln in res.stdout.splitlines()[: len(SCRIPTS) + 1]}
    assert set(rows) == {s.stem for s in SCRIPTS} | {"quickstart"}
    assert all(" Demonstrates " in rows[s.stem] for s in SCRIPTS) and "demonstrates" in rows["quickstart"]


def test_print_shows_the_source(site, tmp_path):
    res = _module(site, ["--print", "compliance_at_pose"], tmp_path)
    assert res.returncode == 0
    assert res.stdout == (EXAMPLES / "compliance_at_pose.py").read_text(encoding="utf-8")


def test_copy_writes_the_examples_and_the_identification_files(site, tmp_path):
    res = _module(site, ["--copy", "ex"], tmp_path)
    assert res.returncode == 0, res.stderr
    for p in [*SCRIPTS, EXAMPLES / "quickstart.ipynb"]:
        assert (tmp_path / "ex" / p.name).read_bytes() == p.read_bytes()
    src = ROOT / "docs" / "identify_example"
    assert sorted(p.name for p in (tmp_path / "ex" / "identify_example").iterdir()) == sorted(p.name for p in src.iterdir())
    assert (tmp_path / "ex" / "identify_example" / "measurements.csv").read_bytes() == (src / "measurements.csv").read_bytes()


@pytest.mark.parametrize("args", [["no_such_example"], ["--print", "nope"], ["--bogus"], ["--print", "other_tools", "--copy", "x"]])
def test_bad_input_is_one_line_exit_2(site, tmp_path, args):
    res = _module(site, args, tmp_path)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.startswith("spr3pin examples: error: ") and res.stderr.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_the_repository_path_runs_too(tmp_path):
    """``python examples/NAME.py`` (the repository's path) still runs, from another folder."""
    res = _run(EXAMPLES / "compliance_at_pose.py", ["0.75", "-0.2", "1.42"], tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Cartesian compliance C" in res.stdout


def test_there_are_five_scripts():
    assert {s.stem for s in SCRIPTS} == {"load_meshcat", "compliance_at_pose", "workspace_map", "mujoco_sag", "other_tools"}


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_script_opens_with_what_it_demonstrates(script):
    doc = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8")))
    assert doc and doc.startswith("Demonstrates ") and "." in doc.split("\n\n")[0]


ARGS = {
    "load_meshcat": (["--out", "robot.html"], "robot.html"),
    "compliance_at_pose": (["0.75", "-0.2", "1.42"], None),
    "workspace_map": (["--out", "map.png", "--grid", "6"], "map.png"),
    "mujoco_sag": (["--out", "files"], "files/spr3_lumped.xml"),
    "other_tools": ([], None),
}


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_script_runs(site, tmp_path, script):
    if script.stem == "mujoco_sag":
        pytest.importorskip("mujoco", reason="MuJoCo is not installed (the test extra)")
    args, out = ARGS[script.stem]
    res = _module(site, [script.stem, *args], tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip()
    if out:
        assert (tmp_path / out).stat().st_size > 0
    if script.stem == "mujoco_sag":
        lines = [ln for ln in res.stdout.splitlines() if "difference" in ln]
        assert len(lines) == 2 and all(abs(float(ln.split("difference")[1].strip().rstrip("%"))) < 1.0 for ln in lines)
    if script.stem == "other_tools" and "pybullet:" in res.stdout:
        assert "'No inertial data' warnings: 0" in res.stdout


def test_notebook_executes_with_an_inline_meshcat_view(site, tmp_path):
    """The notebook runs headless (nbclient, the ``notebook`` extra) from the wheel; its outputs hold the map's
    figure and the MeshCat view inlined: a static MeshCat page in an iframe whose scene commands draw the
    nominal and the deflected assembly (meshcat's msgpack commands, base64 in the page)."""
    pytest.importorskip("nbformat", reason="nbformat is not installed (the test and notebook extras)")
    pytest.importorskip("nbclient", reason="nbclient is not installed (the test and notebook extras)")
    pytest.importorskip("ipykernel", reason="ipykernel is not installed (the test and notebook extras)")
    pytest.importorskip("meshcat", reason="meshcat is not installed")
    res = _module(site, ["quickstart"], tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    nb = json.loads((tmp_path / "quickstart.ipynb").read_text(encoding="utf-8"))  # written, executed, here
    outputs = [o for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]
    assert outputs and not [o for o in outputs if o.get("output_type") == "error"]
    assert any(o.get("output_type") == "display_data" and "image/png" in o.get("data", {}) for o in outputs)
    pages = ["".join(o["data"]["text/html"]) for o in outputs if "text/html" in o.get("data", {})]
    views = [html.unescape(m) for p in pages for m in re.findall(r'<iframe srcdoc="(.*?)"', p, flags=re.DOTALL)]
    assert len(views) == 1 and "<title>MeshCat</title>" in views[0]
    commands = [base64.b64decode(b) for b in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", views[0])]
    for root in (b"/meshcat/nominal/", b"/meshcat/deflected/"):
        assert sum(root in c for c in commands) >= 3, root  # the assembly's bodies (set_object, set_transform)

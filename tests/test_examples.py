"""examples/: every script runs (outputs into a temporary folder, from that folder) and opens with one
sentence saying what it demonstrates; the notebook executes."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


def _run(script: Path, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(script), *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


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
def test_script_runs(tmp_path, script):
    if script.stem == "mujoco_sag":
        pytest.importorskip("mujoco", reason="MuJoCo is not installed (the test extra)")
    args, out = ARGS[script.stem]
    res = _run(script, args, tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip()
    if out:
        assert (tmp_path / out).stat().st_size > 0
    if script.stem == "mujoco_sag":
        lines = [ln for ln in res.stdout.splitlines() if "difference" in ln]
        assert len(lines) == 2 and all(abs(float(ln.split("difference")[1].strip().rstrip("%"))) < 1.0 for ln in lines)
    if script.stem == "other_tools" and "pybullet:" in res.stdout:
        assert "'No inertial data' warnings: 0" in res.stdout


def test_notebook_executes(tmp_path):
    nbformat = pytest.importorskip("nbformat", reason="nbformat is not installed (the test extra)")
    nbclient = pytest.importorskip("nbclient", reason="nbclient is not installed (the test extra)")
    pytest.importorskip("ipykernel", reason="ipykernel is not installed (the test extra)")
    nb = nbformat.read(EXAMPLES / "quickstart.ipynb", as_version=4)
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = str(ROOT) + (os.pathsep + old if old else "")
    try:
        nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH")
        else:
            os.environ["PYTHONPATH"] = old
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert any(o.get("output_type") == "display_data" and "image/png" in o.get("data", {}) for o in outputs)

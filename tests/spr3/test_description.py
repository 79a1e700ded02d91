"""spr3pin.description: the installed files (package data, identical to the generator), spr3pin.load(), and the
wheel that ships them with the licence."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import spr3pin
from spr3pin.errors import InputError
from spr3pin.spr3 import description as D
from spr3pin.spr3 import robot as U
from spr3pin.spr3.params import paper_params

from ..generated import same_numbers

ROOT = Path(__file__).resolve().parents[2]


def test_installed_files_are_the_generated_ones():
    texts = U.files(paper_params())
    for kind, name in D.FILES.items():
        assert D.path(kind).name == name
        msg = same_numbers(texts[name], D.path(kind).read_text(encoding="utf-8"), D.path(kind))  # as numbers: CPU
        assert msg is None, msg
    assert (ROOT / "urdf").resolve() == D.directory().resolve()  # the repository's urdf/ is the package data


def test_bad_kind():
    with pytest.raises(InputError, match="kind must be one of urdf, closures, mjcf"):
        D.path("sdf")


def test_package_exports_load_and_description():
    from spr3pin import robots

    assert spr3pin.description is D and spr3pin.load is robots.load
    from spr3pin import load  # noqa: F401  (PEP 562 lazy attribute)

    with pytest.raises(AttributeError):
        spr3pin.nothing_here  # noqa: B018


def test_load_is_ready_for_meshcat():
    r = spr3pin.load()
    assert r.model.nq == 15 and len(r.constraint_models) == 2
    assert r.visual_model.ngeoms == r.collision_model.ngeoms == 41
    np.testing.assert_allclose(r.model.gravity.linear, [0.0, 0.0, -9.81])  # z up (REP-103), Pinocchio's default
    np.testing.assert_allclose(r.robot.model.gravity.linear, [0.0, -9.81, 0.0], atol=1e-14)  # {R}: y up (R^T g, R from the URDF's rpy to the double)
    data = r.data
    pin.framesForwardKinematics(r.model, data, r.q0)
    tool = data.oMf[r.model.getFrameId(U.TOOL_FRAME)]
    np.testing.assert_allclose(tool.translation, [1.42, 0.0, -0.2], atol=1e-9)  # world (x, y, z) = {R} (z, x, y)
    paper = data.oMf[r.model.getFrameId(U.PAPER_FRAME)]
    np.testing.assert_allclose(paper.actInv(tool).translation, [0.0, -0.2, 1.42], atol=1e-9)  # in the paper's {R}
    for cm in r.constraint_models:  # the loops are closed at q0
        cd = cm.createData()
        pin.computeJointJacobians(r.model, data, r.q0)
        cm.calc(r.model, data, cd)
        assert np.abs(np.asarray(cd.constraint_position_error)).max() < 1e-9
    from pinocchio.visualize import MeshcatVisualizer

    MeshcatVisualizer(r.model, r.collision_model, r.visual_model)  # accepts them (no viewer started)


def test_load_with_params_builds_in_memory():
    p = paper_params().replace(mass__m_P=100.0)
    r = D.load(p)
    base = D.load()
    assert pin.computeTotalMass(r.model) == pytest.approx(pin.computeTotalMass(base.model) - 44.5, rel=1e-12)


def test_wheel_ships_the_description_and_the_licence(tmp_path):
    """``pip wheel`` (isolated build, as ``pip install`` does) puts the data files, py.typed and LICENSE in."""
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
                         capture_output=True, text=True, timeout=600)
    if res.returncode != 0 and "No matching distribution found for setuptools" in res.stdout + res.stderr:
        pytest.skip("no package index reachable to fetch the build backend (setuptools)")
    assert res.returncode == 0, res.stderr[-2000:]
    (wheel,) = tmp_path.glob("spr3pin-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for name in D.FILES.values():
        assert f"spr3pin/data/{name}" in names
    assert any(n.endswith(".dist-info/LICENSE") or "/licenses/LICENSE" in n for n in names), names
    assert "spr3pin/py.typed" in names
    for name in ("hybrid5/hybrid5.urdf", "stewart/stewart.springs.toml", "spr3_lumped/spr3_lumped.closures.yaml"):
        assert f"spr3pin/data/machines/{name}" in names  # copies of machines/ (the link's files)
    assert "spr3pin/data/docs/fe.md" in names and "spr3pin/data/closures.schema.json" in names

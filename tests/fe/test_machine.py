"""spr3pin.fe.machine: the OpenSees frame of a machine from files against the generic statics
(closedloop.machine_path.deflect_path): two independent engines on the same files and assembled pose."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spr3pin.closedloop import description as cd
from spr3pin.closedloop.machine import as_pose
from spr3pin.errors import InputError
from spr3pin.fe import machine as fm
from spr3pin.fe import opensees as fe
from spr3pin.io import toml_text

ROOT = Path(__file__).resolve().parents[2]
needs_fe = pytest.mark.skipif(not fe.fe_available(), reason="openseespy (extra [fe]) or the system BLAS is missing")
WRENCH = [200.0, -150.0, -400.0, 30.0, 20.0, -10.0]
#: The FE's round-off floor after the penalty's extrapolation (docs/fe.md: measured 2e-11 to 8.4e-9 at the
#: default factor 1e4 with three levels, round-off growing as the factor; hybrid5's springs span four decades
#: and its round-off is the largest).
TOL = 3e-8
POSES = {
    "stewart": [([0.03, 0.02, 0.97], None), ([-0.05, 0.04, 0.93], None)],
    "hybrid5": [([0.0, -0.2226, 1.8786], [0.0, 0.0, 1.0]), ([0.2, -0.3, 1.85], [0.1, 0.0, 1.0])],
    "spr3_lumped": [([0.0, -0.2, 1.42], None), ([0.3, -0.4, 1.35], None)],
}


@pytest.fixture(scope="module")
def machines():
    return {name: cd.load(ROOT / "machines" / name) for name in POSES}


@needs_fe
@pytest.mark.parametrize("name", sorted(POSES))
def test_fe_frame_equals_the_generic_statics(machines, name):
    """Compliance, external and gravity twists (gravity rests included on the 3-SPR's files) to TOL."""
    m = machines[name]
    for position, axis in POSES[name]:
        rec = fm.compare(m, as_pose(position, axis), WRENCH)
        assert max(rec["gaps"].values()) <= TOL, (position, rec["gaps"])
        assert np.abs(rec["fe"].parts["gravity"]).max() > 0 and np.abs(rec["fe"].parts["external"]).max() > 0


@needs_fe
def test_the_gap_without_extrapolation_is_the_penalty():
    """With one penalty level the gap falls as 1 / rigid_factor (the penalty of the rigid directions), so what
    the extrapolation removes is the penalty and not a modelling difference."""
    m = cd.load(ROOT / "machines" / "stewart")
    pose = as_pose([0.03, 0.02, 0.97])
    g = [fm.compare(m, pose, WRENCH, rigid_factor=k, levels=1)["gaps"]["compliance"] for k in (1e3, 1e4, 1e5)]
    assert 8.0 < g[0] / g[1] < 12.0 and 8.0 < g[1] / g[2] < 12.0, g
    assert fm.compare(m, pose, WRENCH, rigid_factor=1e4)["gaps"]["compliance"] < g[1] / 1e4


def _stewart_with(tmp_path: Path, extra: str) -> Path:
    d = tmp_path / "stewart"
    shutil.copytree(ROOT / "machines" / "stewart", d)
    springs = d / "stewart.springs.toml"
    springs.write_text(springs.read_text() + extra)
    return d


COUPLED_S = '\n[[spring]]\nname = "leg1/s"\njoints = ["leg1_s1", "leg1_s2"]\nkind = "compliance"\ngroup = "s"\nmatrix = [[2e-6, 5e-7], [5e-7, 1e-6]]\n'


@needs_fe
def test_a_coupled_block_of_revolute_joints_at_one_point(tmp_path):
    """A coupled compliance over two revolute joints of one S joint (a massless body between them): one
    zero-length element with the rotational stiffness (A C A^T)^+, its third direction rigid."""
    m = cd.load(_stewart_with(tmp_path, COUPLED_S))
    rec = fm.compare(m, as_pose([0.03, 0.02, 0.97]), WRENCH)
    assert rec["fe"].elements["coupled blocks"] == 1
    assert max(rec["gaps"].values()) <= TOL, rec["gaps"]


@pytest.mark.parametrize(("joints", "why"), [
    (["leg1_u2", "leg1_p"], "has a mass"),
    (["leg1_p", "leg2_p"], "do not follow one another"),
])
def test_a_coupled_block_the_frame_cannot_hold_is_one_line(tmp_path, joints, why):
    doc = tomllib.loads((ROOT / "machines" / "stewart" / "stewart.springs.toml").read_text())
    drop = [j for j in joints if j.endswith("_p")]  # a leg's axial joint already has a block: drop it
    assert all(any(s["joints"] == [j] for s in doc["spring"]) for j in drop)
    doc["spring"] = [s for s in doc["spring"] if s["joints"] not in ([j] for j in drop)]
    doc["spring"].append({"name": "odd", "joints": list(joints), "kind": "compliance", "group": "odd",
                          "matrix": [[2e-6, 5e-7], [5e-7, 1e-6]]})
    d = _stewart_with(tmp_path, "")
    (d / "stewart.springs.toml").write_text(toml_text(doc))
    m = cd.load(d)
    with pytest.raises(InputError, match=why) as err:
        fm.build(m, np.zeros(m.model.nq))
    assert "\n" not in str(err.value) and "'odd'" in str(err.value)


def test_a_bad_rigid_factor_is_an_input_error():
    m = cd.load(ROOT / "machines" / "stewart")
    for k in (0.5, float("nan"), float("inf")):
        with pytest.raises(InputError, match="rigid factor"):
            fm.build(m, np.zeros(m.model.nq), k)
    with pytest.raises(InputError, match="rigid factor"):  # k / 100 would fall below 10
        fm.fe_deflect(m, np.zeros(m.model.nq), rigid_factor=500.0)
    with pytest.raises(InputError, match="levels"):
        fm.fe_deflect(m, np.zeros(m.model.nq), levels=0)


@needs_fe
@pytest.mark.parametrize("n", [1, 3, 8])
def test_a_beam_is_an_elastic_beam_column(tmp_path, n):
    """A [[beam]] becomes Euler-Bernoulli elements between its clamp, its segment midpoints and its end: the
    FE gives the beam's P L^3 / (3 EI), F L / EA and L / EI exactly, the generic statics on the file's midpoint
    springs P L^3 / (3 EI) (1 - 1 / (4 N^2)): their gap is that discretisation and nothing else."""
    from ..closedloop.test_description import cantilever

    L, EI, EA = 1.2, 3.0e4, 2.0e8
    m = cantilever(tmp_path, n, L, EI, EA)
    q = np.zeros(m.model.nq)
    w = [10.0, 0.0, -100.0, 0.0, 0.0, 0.0]
    f = fm.fe_deflect(m, q, w)
    assert f.elements["beams"] == 1 and f.elements["beam elements"] == n + 1 and f.elements["joint elements"] == 0
    assert np.isclose(f.parts["external"][2], -100 * L**3 / (3 * EI), rtol=1e-9, atol=0)
    assert np.isclose(f.parts["external"][0], 10 * L / EA, rtol=1e-9, atol=0)
    assert np.isclose(f.compliance[4, 4], L / EI, rtol=1e-9, atol=0)
    rec = fm.compare(m, wrench=w, q=q)
    assert np.isclose(rec["generic"]["external"][2] / rec["fe"].parts["external"][2], 1 - 1 / (4 * n**2), rtol=1e-9)


def test_a_beam_bent_at_the_pose_is_one_line(tmp_path):
    from ..closedloop.test_description import cantilever

    m = cantilever(tmp_path, 3, 1.2, 3.0e4, 2.0e8)
    q = np.zeros(m.model.nq)
    q[m.v_index("b2")] = 0.01  # the third midpoint leaves the line of the first two
    with pytest.raises(InputError, match="not on a straight line") as err:
        fm.build(m, q)
    assert "'beam'" in str(err.value) and "\n" not in str(err.value)


@needs_fe
def test_docs_fe_machines_block_is_what_the_script_prints():
    """docs/fe.md's fe_machines block is scripts/fe_machines.py's output (gaps below 1e-5 as that bound)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "fe_machines.py"), "--check", str(ROOT / "docs" / "fe.md")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr


@needs_fe
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(r=st.floats(0.0, 1.0), phi=st.floats(-np.pi, np.pi), h=st.floats(-0.5, 0.5),
       w=st.lists(st.floats(-500.0, 500.0), min_size=6, max_size=6))
def test_fe_equals_the_generic_statics_over_the_stewart_workspace(machines, r, phi, h, w):
    """Any pose of the Stewart platform's workspace cylinder and any wrench: the two engines agree to TOL."""
    m = machines["stewart"]
    ws = m.workspace
    p = ws.centre + np.array([ws.radius * np.sqrt(r) * np.cos(phi), ws.radius * np.sqrt(r) * np.sin(phi), h * ws.height])
    rec = fm.compare(m, as_pose(list(p)), w)
    assert rec["gaps"]["compliance"] <= TOL and rec["gaps"]["gravity"] <= TOL
    assert rec["gaps"]["total"] <= TOL or np.abs(rec["generic"]["total"]).max() == 0.0


def test_one_joint_machine_against_its_closed_form(tmp_path):
    """The smallest machine (nv = 1: Pinocchio's Jacobians come as (6,) arrays) in the FE frame: its gravity
    sag dtheta_y = M g L / K, dz = -L dtheta_y (tests/closedloop/one_joint.py), and the compliance about y, 1/K."""
    from tests.closedloop import one_joint

    m = cd.load(one_joint.write(tmp_path))
    r = fm.fe_deflect(m, np.zeros(1))
    th = one_joint.M * 9.81 * one_joint.L / one_joint.K
    np.testing.assert_allclose(r.parts["gravity"], [0.0, 0.0, -one_joint.L * th, 0.0, th, 0.0], atol=1e-9 * th, rtol=1e-7)
    assert r.compliance[4, 4] == pytest.approx(1.0 / one_joint.K, rel=1e-7)

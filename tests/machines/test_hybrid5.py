"""The 5-axis hybrid robot (machines/hybrid5: the 3-SPR plus an A/C head), through the generic path alone,
against an independent composition: the 3-SPR's platform compliance (the built-in lumped route) transported
to the tool tip plus the head's serial compliance J C_h J^T from the head data (screws written by hand)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import tomllib

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies.machine_compensate import compensate

ROOT = Path(__file__).resolve().parents[2]
DIR = ROOT / "machines" / "hybrid5"
HEAD = tomllib.loads((DIR / "head.toml").read_text())
E = np.eye(3)


def script():
    spec = importlib.util.spec_from_file_location("make_hybrid5", ROOT / "scripts" / "make_hybrid5.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def hybrid():
    return cd.load(DIR)


def test_files_are_those_the_script_writes():
    mod = script()
    for name, text in mod.files(paper_params(), HEAD).items():
        assert (DIR / name).read_text(encoding="utf-8") == text, f"{name}: rerun python scripts/make_hybrid5.py"
    for name, text in mod.component_files(paper_params(), HEAD).items():
        assert (DIR / "component_conf1" / name).read_text(encoding="utf-8") == text, name


def composition(m, q):
    """(tip, C_tip, gravity twist at the tip) composed from the 3-SPR's lumped route at P and the head data."""
    pin.framesForwardKinematics(m.model, m.data, q)
    P = np.array(m.data.oMf[m.model.getFrameId("tool")].translation)
    c, a = q[m.v_index("head_c")], q[m.v_index("head_a")]  # the head's joint values: pose data
    params = paper_params()
    d3 = pinocchio_deflect(params, P[None], None, springs="lumped")
    h = script().head_geometry(params, HEAD, P, c, a)  # the platform's axes from the closed form, then the head data
    RP, RC, RA, Apt, tip = h["R_P"], h["R_C"], h["R_A"], h["A"], h["tip"]
    ms, cp = HEAD["mass"], HEAD["compliance"]
    # head springs: (kind, unit axis, point, compliance, bodies it carries)
    bodies = {"C": (ms["m_C"], P + RC @ ms["com_C"]), "A": (ms["m_A"], Apt + RA @ ms["com_A"])}
    springs = [("P", RP[:, k], P, cp["c_bearing_C"][k], "CA") for k in range(3)]
    springs += [("R", RP[:, k], P, cp["c_tilt_C"][k], "CA") for k in range(2)]
    springs += [("R", RP[:, 2], P, cp["c_drive_C"], "CA")]
    springs += [("P", RC[:, k], Apt, cp["c_bearing_A"][k], "A") for k in range(3)]
    springs += [("R", RC[:, k], Apt, cp["c_tilt_A"][k - 1], "A") for k in (1, 2)]
    springs += [("R", RC[:, 0], Apt, cp["c_drive_A"], "A")]

    def screw(kind, u, point, at):
        return np.concatenate([u, np.zeros(3)]) if kind == "P" else np.concatenate([np.cross(u, at - point), u])

    J = np.stack([screw(k, u, p, tip) for k, u, p, _, _ in springs], axis=1)
    Ch = np.diag([s[3] for s in springs])
    r = tip - P
    T = np.block([[E, -pin.skew(r)], [np.zeros((3, 3)), E]])
    C_tip = T @ d3.compliance[0] @ T.T + J @ Ch @ J.T
    gvec = np.array(m.model.gravity.linear)
    W = sum(np.concatenate([mass * gvec, np.cross(com - P, mass * gvec)]) for mass, com in bodies.values())
    f = np.array([sum(screw(k, u, p, bodies[b][1]) @ np.concatenate([bodies[b][0] * gvec, np.zeros(3)])
                      for b in carried) for k, u, p, _, carried in springs])
    t_grav = T @ (d3.gravity[0] + d3.compliance[0] @ W) + J @ Ch @ f
    return tip, C_tip, t_grav


@pytest.mark.parametrize("pose", [((0.0, -0.2, 1.88), (0.0, 0.0, 1.0)), ((0.45, -0.6, 1.95), (0.1, -0.2, 1.0)),
                                  ((-0.5, 0.2, 1.8), None)])
def test_tip_compliance_and_gravity_against_the_composition(hybrid, pose):
    """Issue 15 step 3: C at the tool tip = T C_P T^T + J C_h J^T to 1e-10; the gravity sag likewise."""
    target = mm.as_pose(*pose)
    d = mm.deflect(hybrid, target)
    tip, C, tg = composition(hybrid, d.q)
    assert np.abs(d.placement[:3, 3] - target.position).max() < 1e-12
    assert np.abs(tip - target.position).max() < 1e-10
    if target.axis is not None:
        assert np.abs(d.placement[:3, :3] @ hybrid.tool_axis - target.axis).max() < 1e-12
    assert np.abs(d.compliance - C).max() < 1e-10 * np.abs(C).max()
    assert np.abs(d.parts["gravity"] - tg).max() < 1e-10 * np.abs(tg).max()


def test_five_axis_compensation_leaves_only_the_rotation_about_the_tool_axis(hybrid):
    """Three limbs and two head axes put the deflected tip on target with the tool axis on target."""
    d = mm.deflect(hybrid, mm.as_pose([0.0, -0.2, 1.88], [0, 0, 1]))
    c = compensate(hybrid, mm.as_pose(d.placement[:3, 3], [0, 0, 1]))
    assert np.abs(c.residual_translation).max() < 1e-12
    assert c.residual_off_axis < 1e-12
    assert abs(c.residual_about_axis) < 0.1 * np.linalg.norm(c.rotation_uncompensated)
    held = compensate(hybrid, mm.as_pose(d.placement[:3, 3]))  # the head held: the limbs alone
    assert np.abs(held.residual_translation).max() < 1e-12
    assert held.residual_off_axis > 0.1 * np.linalg.norm(held.rotation_uncompensated)

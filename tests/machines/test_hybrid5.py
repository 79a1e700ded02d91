"""The 5-axis hybrid robot (machines/hybrid5: the 3-SPR plus an A/C head), through the generic path alone,
against an independent composition: the 3-SPR's platform compliance (the built-in lumped route) transported
to the tool tip plus the head's serial compliance J C_h J^T from the head data (screws written by hand)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.spr3.params import paper_params
from spr3pin.studies.machine_compensate import compensate

from ..generated import make_hybrid5, same_numbers

ROOT = Path(__file__).resolve().parents[2]
DIR = ROOT / "machines" / "hybrid5"
HEAD = tomllib.loads((DIR / "head.toml").read_text())


def script():
    return make_hybrid5()


@pytest.fixture(scope="module")
def hybrid():
    return cd.load(DIR)


def test_files_are_those_the_script_writes():
    """Compared as numbers (tests/generated.py): the last digits of the floats depend on the CPU."""
    mod = script()
    for sub, texts in (("", mod.files(paper_params(), HEAD)), ("component_conf1", mod.component_files(paper_params(), HEAD))):
        assert texts
        for name, text in texts.items():
            path = DIR / sub / name
            msg = same_numbers(text, path.read_text(encoding="utf-8"), path)
            assert msg is None, msg


@pytest.mark.parametrize("pose", [((0.0, -0.2, 1.88), (0.0, 0.0, 1.0)), ((0.45, -0.6, 1.95), (0.1, -0.2, 1.0)),
                                  ((-0.5, 0.2, 1.8), None)])
def test_tip_compliance_and_gravity_against_the_composition(hybrid, pose):
    """Issue 15 step 3: C at the tool tip = T C_P T^T + J C_h J^T to 1e-10; the gravity sag likewise."""
    target = mm.as_pose(*pose)
    d = mm.deflect(hybrid, target)
    tip, C, tg = script().composition(paper_params(), HEAD, hybrid, d.q)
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


@settings(max_examples=20, deadline=None)
@given(x=st.floats(-0.5, 0.5), y=st.floats(-0.6, 0.2), z=st.floats(1.78, 1.98),
       ax=st.floats(-0.25, 0.25), ay=st.floats(-0.25, 0.25))
def test_composition_holds_over_the_workspace(x, y, z, ax, ay):
    """The same 1e-10 agreement for random tip positions and tool axes in the workspace (hypothesis)."""
    m = cd.load(DIR)
    d = mm.deflect(m, mm.as_pose([x, y, z], [ax, ay, 1.0]))
    _, C, tg = script().composition(paper_params(), HEAD, m, d.q)
    assert np.abs(d.compliance - C).max() < 1e-10 * np.abs(C).max()
    assert np.abs(d.parts["gravity"] - tg).max() < 1e-10 * np.abs(tg).max()


def test_spr3_component_files_equal_the_component_route(tmp_path):
    """The 3-SPR part of the component files (what the FE check of the hybrid stands on) against the built-in
    component route at configuration (1), N = 20: C, the external and gravity twists to 1e-10."""
    from spr3pin.paper.closedform import CUTTING_WRENCH
    from spr3pin.spr3.robot import reference_pose
    from spr3pin.spr3.routes.dispatch import pinocchio_deflect

    params = paper_params()
    for name, text in script().component_files(params, None).items():
        (tmp_path / name).write_text(text)
    m = cd.load(tmp_path)
    P = reference_pose(params)
    d = mm.deflect(m, mm.as_pose(P), wrench=CUTTING_WRENCH)
    assert np.abs(d.placement[:3, 3] - P).max() < 1e-12
    ref = pinocchio_deflect(params, P[None], CUTTING_WRENCH, springs="component", segments=20)
    rel = lambda a, b: np.abs(a - b).max() / np.abs(b).max()  # noqa: E731
    assert rel(d.compliance, ref.compliance[0]) < 1e-10
    assert rel(d.parts["external"], ref.parts["external"][0]) < 1e-10
    assert rel(d.parts["gravity"], ref.gravity[0]) < 1e-10
    assert rel(d.parts["gravity/platform"], ref.parts["gravity_platform"][0]) < 1e-10
    for g, parts in ref.group_parts.items():
        grav = parts["gravity_platform"][0] + parts["gravity_limbs_lumped"][0] + parts["gravity_limbs_distributed"][0]
        assert rel(d.group_shares[g]["gravity"], grav) < 1e-10, g


def test_the_package_does_not_know_the_hybrid():
    """Issue 15 step 3: the hybrid runs through the generic path alone; no module of spr3pin names it."""
    pkg = ROOT / "spr3pin"
    hits = [p.relative_to(ROOT) for p in pkg.rglob("*.py") if any(w in p.read_text(encoding="utf-8") for w in ("hybrid5", "head_c", "head_a"))]
    assert not hits

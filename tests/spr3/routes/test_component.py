"""The component springs on the URDF model (spr3pin.spr3.routes.component) against the in-code route (spr3pin.spr3.routes.dispatch)."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.closedloop import constraints
from spr3pin.paper import closedform
from spr3pin.spr3 import components, twists
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import component, oracle

from .test_dispatch import rel

POSES = np.array([[0.0, -0.2, 1.42], [0.5, -0.1, 1.35], [-0.3, -0.4, 1.5]])


@pytest.mark.parametrize("reading, segments", [("settled", 4), ("r4", 2)])
def test_urdf_component_route_equals_the_in_code_one(reading: str, segments: int) -> None:
    """Every output (C, all parts incl. the self-weight $t,GL'', group and spring shares) to 1e-10 relative;
    the URDF's 12-digit numbers set the level (measured ~2e-11)."""
    p = paper_params().replace(readings__s_joint_frames=reading)
    kin = inverse_kinematics(p, POSES)
    w = closedform.CUTTING_WRENCH
    e = component.deflect(p, POSES, w, segments=segments, kin=kin)
    o = oracle.in_code_deflect(p, POSES, w, springs="component", segments=segments, kin=kin)
    assert rel(e.compliance, o.compliance) < 1e-10
    assert rel(e.wrench_limbs, o.wrench_limbs) < 1e-10
    assert set(e.spring_parts) == set(o.spring_parts)
    for part in twists.PARTS:
        scale = np.abs(o.parts[part]).max()
        assert rel(e.parts[part], o.parts[part]) < 1e-10, part
        for g in components.GROUPS:
            assert np.abs(e.group_parts[g][part] - o.group_parts[g][part]).max() < 1e-10 * scale, (g, part)
        for b in o.spring_parts:
            assert np.abs(e.spring_parts[b][part] - o.spring_parts[b][part]).max() < 1e-10 * scale, (b, part)


def test_model_is_the_urdf_tree_with_massless_spring_links() -> None:
    """The model is assembled at the pose (closures closed), carries exactly m_P + 3 m_L, and every spring
    sits on a virtual joint or the actuator."""

    p = paper_params()
    kin = inverse_kinematics(p, POSES[1])
    sm = component.pose_model(p, kin, 0, segments=3)
    m = sm.model
    assert abs(sum(m.inertias[j].mass for j in range(1, m.njoints)) - (p.mass.m_P + 3 * p.mass.m_L)) < 1e-9
    data = m.createData()
    assert np.abs(constraints.closure_residual(m, data, sm.q0, sm.constraints)).max() < 1e-12
    names = {m.names[j] for j in range(1, m.njoints)}
    assert {"limb2_S3_tz", "limb3_bend3", "limb1_R_rx", "limb1_body_axial", "limb2_y4"} <= names
    assert len(sm.springs.blocks) == 3 * (3 + 2 + 1 + 3 + 3)

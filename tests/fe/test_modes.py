"""OpenSees ``eigen`` on the FE frame with the component model's masses against the Pinocchio modes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.fe.modes import fe_modes, inertia_points
from spr3pin.fe.opensees import fe_available
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.modes import machine_modes
from spr3pin.spr3.params import paper_params

from ..strategies import WORKSPACE

needs_fe = pytest.mark.skipif(not fe_available(), reason="openseespy is not installed (extra [fe])")
PARAMS = paper_params()


@given(st.floats(0.1, 100.0), st.lists(st.floats(0.01, 10.0), min_size=3, max_size=3),
       st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
@settings(max_examples=30, deadline=None)
def test_inertia_points_have_the_body_mass_centre_and_inertia(m, moments, quat):
    q = np.asarray(quat) + np.array([1e-3, 0, 0, 0])
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    a, b, c = sorted(moments)
    c = min(c, a + b)  # a physical inertia: the triangle inequality
    I = R @ np.diag([a, b, c]) @ R.T
    com = np.array([0.3, -0.2, 1.1])
    pts, ms = inertia_points(m, com, I)
    assert ms.sum() == pytest.approx(m)
    assert np.allclose(ms @ pts / m, com)
    r = pts - com
    I_pts = sum(mk * (rk @ rk * np.eye(3) - np.outer(rk, rk)) for mk, rk in zip(ms, r))
    assert np.allclose(I_pts, I, atol=1e-9 * max(c, 1e-12))


@needs_fe
@pytest.mark.parametrize("pose", [np.array([0.0, -0.2, 1.42]), np.array([0.75, -0.2, 1.42]),
                                  *random_workspace_poses(WORKSPACE, 2, 23)])
def test_first_six_frequencies_agree_with_opensees(pose):
    f = fe_modes(PARAMS, pose, 6)
    assert f.mass == pytest.approx(PARAMS.mass.m_P + 3 * PARAMS.mass.m_L, rel=1e-12)
    c = machine_modes(PARAMS, pose, 6, springs="component").frequency[0]
    assert np.abs(f.frequency / c - 1).max() < 1e-2


@needs_fe
def test_layout_options_keep_the_compliance_under_the_external_wrench():
    """p_joint_x4 = rigid moves nothing the wrench loads (x4 at B carries no force: to round-off);
    lbody_axial / lbody_bending = at_b move the limb body's compliance along the limb to B and leave the beam
    a penalty (compliance c_min / rigid_factor in series): the compliance at P changes by that penalty only,
    below 1e-4 of it at the default factor, and in proportion to 1 / rigid_factor for the axial one."""
    from spr3pin.fe.opensees import FEOptions, fe_compliance

    pose = np.array([0.3, -0.4, 1.35])
    C0 = fe_compliance(PARAMS, pose)

    def gap(**kw) -> float:
        rf = kw.get("rigid_factor", 1e3)
        ref = C0 if rf == 1e3 else fe_compliance(PARAMS, pose, FEOptions(rigid_factor=rf))
        return float(np.abs(fe_compliance(PARAMS, pose, FEOptions(**kw)) - ref).max() / np.abs(ref).max())

    assert gap(p_joint_x4="rigid") < 1e-9
    assert gap(lbody_axial="at_b") < 1e-4 and gap(lbody_bending="at_b") < 1e-4
    assert gap(lbody_axial="at_b") / gap(lbody_axial="at_b", rigid_factor=1e4) > 5


def test_bad_layout_options_are_refused():
    from spr3pin.errors import InputError
    from spr3pin.fe.opensees import FEOptions

    for kw in ({"p_joint_x4": "soft"}, {"lbody_axial": "x"}, {"lbody_bending": "x"}):
        with pytest.raises(InputError):
            FEOptions(**kw)
    with pytest.raises(InputError):
        fe_modes(PARAMS, [0.0, -0.2, 1.42], 6, springs="oracle")

"""Tests of the speed-ups in spr3pin.paper: the projected S-joint compliance and the contributions."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.kinematics import cylinder_points, inverse_kinematics
from spr3pin.paper import CUTTING_WRENCH, GROUPS, PARTS, deflect, s_joint_compliance_limb, s_joint_compliance_r4
from spr3pin.params import paper_params


def _poses(n: int = 64) -> np.ndarray:
    ws = paper_params().workspace
    rng = np.random.default_rng(5)
    return cylinder_points(ws, ws.R * np.sqrt(rng.random(n)), rng.uniform(-np.pi, np.pi, n), rng.uniform(ws.H, ws.H + ws.h, n))


@pytest.mark.parametrize("frames", ["settled", "r4"])
def test_s_joint_projection_equals_full_matrix(frames: str) -> None:
    p = paper_params().replace(readings__s_joint_frames=frames)
    kin = inverse_kinematics(p, _poses())
    full = s_joint_compliance_r4(p, kin)
    lc = s_joint_compliance_limb(p, kin)
    scale = np.abs(full).max()
    np.testing.assert_allclose(lc.caa, full[..., 2, 2], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(lc.ccc, full[..., 1, 1], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(lc.cac, full[..., 1, 2], rtol=0, atol=1e-13 * scale)


def test_contributions_sum_to_parts_and_match_the_matrix_form() -> None:
    d = deflect(paper_params(), _poses(), CUTTING_WRENCH)
    con = d.contributions()
    jt = np.swapaxes(d.Jinv, -1, -2)
    for part in PARTS:
        total = sum(con[g][part] for g in GROUPS)
        np.testing.assert_allclose(total, d.parts[part], rtol=0, atol=1e-12 * np.abs(d.parts[part]).max())
    for g in GROUPS:  # J^-1 Cbar_k J^-T $w, formed as a matrix
        ck = d.Jinv @ d.cbar_groups[g] @ jt
        ref = np.einsum("nij,nj->ni", ck, d.wrench["gravity_platform"])
        np.testing.assert_allclose(con[g]["gravity_platform"], ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_configuration_1_values() -> None:
    """The foundation's quoted numbers at configuration (1) survive the speed-ups."""
    d = deflect(paper_params(), np.array([0.0, -0.2, 1.42]), CUTTING_WRENCH)
    assert d.parts["external"][0, 0] * 1e3 == pytest.approx(0.01723, abs=5e-6)
    assert d.parts["external"][0, 4] * 1e4 == pytest.approx(0.1179, abs=5e-5)
    assert d.gravity[0, 1] * 1e3 == pytest.approx(-0.3153, abs=5e-5)
    assert d.gravity[0, 3] * 1e4 == pytest.approx(1.2895, abs=5e-5)

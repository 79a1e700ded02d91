"""Compensation (spr3pin.studies.compensate): round-off on the linear model, first-order check, CLI."""

import json

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.registry import closed_form
from spr3pin.spr3.kinematics import inverse_kinematics, jacobian
from spr3pin.spr3.params import paper_params
from spr3pin.studies.compensate import compensate, linear_correction, motion_twist
from spr3pin.studies.quadrature import cylinder_grid

P = paper_params()
CONF1 = np.array([0.0, -0.2, 1.42])


def test_compensation_reaches_round_off_over_the_workspace():
    """The deflected P lands on the target to round-off (the coordinates are ~1.5 m, eps ~ 2.2e-16)."""
    grid = cylinder_grid(P.workspace, 3, 8, 3)
    c = compensate(P, grid)
    before = np.linalg.norm(c.twist_uncompensated[:, :3], axis=1)
    after = np.linalg.norm(c.residual_translation, axis=1)
    assert before.min() > 1e-4  # there is a sag of the order of 0.3 mm to remove
    assert after.max() <= 8 * np.finfo(float).eps * np.abs(grid).max()
    # the residual is recomputed independently: deflect at the command, add, compare
    tw = closed_form(P, c.command)
    np.testing.assert_array_equal(c.command + tw[:, :3] - grid, c.residual_translation)


def test_compensation_with_external_wrench():
    c = compensate(P, CONF1, CUTTING_WRENCH)
    assert np.linalg.norm(c.residual_translation) <= 8 * np.finfo(float).eps * 1.5
    assert c.iterations < 20


def test_corrected_lengths_are_ik_of_the_command():
    c = compensate(P, CONF1)
    np.testing.assert_allclose(c.q_command, inverse_kinematics(P, c.command).q, rtol=0, atol=0)
    np.testing.assert_allclose(c.dq, c.q_command - inverse_kinematics(P, CONF1).q)


def test_uncompensated_rotation_is_the_deflection_rotation():
    c = compensate(P, CONF1)
    np.testing.assert_allclose(c.rotation_uncompensated, c.twist_uncompensated[:, 3:], rtol=1e-9, atol=1e-16)


def test_motion_twist_is_a_rigid_motion():
    """Jc T = 0 and the rigid twist equals the finite difference of the IK (orientation via Eqs. 5-6)."""
    v = np.array([1e-6, -2e-6, 0.5e-6])
    T = motion_twist(P, CONF1, v)
    kin = inverse_kinematics(P, CONF1)
    J = jacobian(kin)
    np.testing.assert_allclose(J[:, 3:] @ T[0], 0.0, atol=1e-18)
    k2 = inverse_kinematics(P, CONF1 + v)
    k1 = inverse_kinematics(P, CONF1 - v)
    dR = k2.R[0] @ k1.R[0].T
    w_fd = 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / 2
    np.testing.assert_allclose(T[0, 3:], w_fd, rtol=1e-6)
    np.testing.assert_allclose(J[0, :3] @ T[0], (k2.q[0] - k1.q[0]) / 2, rtol=1e-6)


@pytest.mark.parametrize("eps", [1e-1, 1e-2])
def test_iterated_correction_tends_to_first_order(eps):
    """Scale the deflection by eps: the exact correction / eps approaches the first-order one at rate eps."""

    def scaled(params, poses, wrench=None):
        return eps * closed_form(params, poses, wrench)

    c = compensate(P, CONF1, model=scaled)
    dq_lin, rot_lin = linear_correction(P, CONF1, closed_form(P, CONF1[None]))
    err = np.abs(c.dq / eps - dq_lin).max() / np.abs(dq_lin).max()
    # second-order remainder: |dp| / (a limb length) ~ eps * 3e-4 m / 1 m, with a factor 10 of room
    assert err < 10 * eps * 3e-4
    np.testing.assert_allclose(c.residual_rotation / eps, rot_lin, rtol=0, atol=10 * eps * 3e-4 * np.abs(rot_lin).max())


def test_cli_compensate_json(capsys):
    assert main(["compensate", "--pose", "0", "-0.2", "1.42", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert np.linalg.norm(rec["residual_translation"]) < 1e-14
    assert len(rec["q_command"]) == 3


def test_cli_compensate_map(tmp_path, capsys):
    out = tmp_path / "map"
    assert main(["compensate", "--map", "--out", str(out), "--grid", "3", "6", "2"]) == 0
    assert (tmp_path / "map.png").stat().st_size > 1000
    lines = (tmp_path / "map.csv").read_text().splitlines()
    assert len(lines) == 1 + 1 * 2 + 2 * 6 * 2


@pytest.mark.parametrize("argv", [
    ["compensate", "--pose", "0", "0", "-1"],
    ["compensate", "--pose", "0", "0"],
    ["compensate", "--pose", "0", "-0.2", "1.42", "--model", "nope"],
    ["compensate"],
])
def test_cli_bad_input_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        rc = main(argv)
        raise SystemExit(rc)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().count("\n") == 0


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st


@settings(max_examples=25, deadline=None)
@given(rho=st.floats(0.0, 0.75), theta=st.floats(-np.pi, np.pi), z=st.floats(1.3, 1.54),
       m_P=st.floats(20.0, 400.0), scale=st.floats(0.2, 5.0))
def test_round_off_for_any_pose_and_load(rho, theta, z, m_P, scale):
    """Invariant: wherever P is in the workspace and however heavy the platform or soft the motor, the deflected P
    lands on the target to round-off, and the corrected lengths differ from the nominal ones."""
    p = P.replace(mass__m_P=m_P, compliance__c_motor=scale * P.compliance.c_motor)
    target = np.array([rho * np.cos(theta), -0.2 + rho * np.sin(theta), z])
    c = compensate(p, target)
    assert np.abs(c.residual_translation).max() <= 8 * np.finfo(float).eps * 1.6
    assert np.abs(c.dq).max() > 1e-6

"""closedloop.elements.matrix_rpy / matrix_quat (Pinocchio's matrixToRpy and Quaternion underneath) choose one
representation where two are equally valid, whatever the sign of a round-off: an angle at the +-pi branch is +pi,
a half-turn's quaternion has its first component that is not a round-off >= 0, and at gimbal lock roll is 0."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop.elements import matrix_quat, matrix_rpy, rpy_matrix

TINY = (-1e-16, 0.0, 1e-16)


@pytest.mark.parametrize("eps", TINY)
@pytest.mark.parametrize("axis", range(3))
def test_half_turn_quaternion_is_one_of_two(axis: int, eps: float) -> None:
    u = np.eye(3)[axis]
    R = pin.exp3((math.pi + eps) * u)
    q = np.array(matrix_quat(R))
    np.testing.assert_allclose(q, np.r_[0.0, u], atol=1e-15)
    assert q[1 + axis] > 0


@pytest.mark.parametrize("eps", TINY)
def test_pi_branch_is_plus_pi(eps: float) -> None:
    for rpy in ((math.pi + eps, 0.2, 0.3), (0.1, 0.2, -math.pi + eps), (-math.pi + eps, -0.4, -math.pi - eps)):
        r, p, y = matrix_rpy(rpy_matrix(rpy))
        assert r > -math.pi + 1e-12 and y > -math.pi + 1e-12
        np.testing.assert_allclose(rpy_matrix((r, p, y)), rpy_matrix(rpy), atol=1e-14)


def test_gimbal_lock_puts_the_turn_in_yaw() -> None:
    R = rpy_matrix((0.3, math.pi / 2, 0.7))
    r, p, y = matrix_rpy(R)
    assert r == 0.0 and p == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(rpy_matrix((r, p, y)), R, atol=1e-12)

"""Tests of the speed-ups in spr3pin.kinematics: the cheap condition screen and the cross product."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.errors import ReachError
from spr3pin.kinematics import MAX_JACOBIAN_CONDITION, check_condition, cross, cylinder_points, inverse_kinematics, jacobian
from spr3pin.params import paper_params


def test_cross_is_bitwise_np_cross() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(50, 3, 3)), rng.normal(size=(50, 3, 3))
    assert np.array_equal(cross(a, b), np.cross(a, b))
    assert np.array_equal(cross(a, np.array([0.0, 1.0, 0.0])), np.cross(a, [0.0, 1.0, 0.0]))


def _matrices_with_condition(conds: np.ndarray, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = []
    for c in conds:
        u, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        v, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        out.append(u @ np.diag(np.geomspace(1.0, 1.0 / c, 6)) @ v.T)
    return np.array(out)


@pytest.mark.parametrize("cond", [10.0, 3e5, 0.9 * MAX_JACOBIAN_CONDITION])
def test_check_condition_accepts_below_limit(cond: float) -> None:
    J = _matrices_with_condition(np.array([2.0, cond, 5.0]))
    assert np.all(np.linalg.cond(J) < MAX_JACOBIAN_CONDITION)
    check_condition(np.zeros((3, 3)), J)  # must not raise, even where the Frobenius bound is inconclusive


@pytest.mark.parametrize("cond", [1.1 * MAX_JACOBIAN_CONDITION, 1e9])
def test_check_condition_names_the_bad_pose(cond: float) -> None:
    J = _matrices_with_condition(np.array([2.0, 5.0, cond]))
    with pytest.raises(ReachError, match="pose 2 "):
        check_condition(np.zeros((3, 3)), J)


def test_check_condition_exactly_singular() -> None:
    J = _matrices_with_condition(np.array([2.0, 5.0]))
    J[1, 3] = 0.0
    J[1, :, 3] = 0.0
    with pytest.raises(ReachError, match="pose 1 .*cond"):
        check_condition(np.zeros((2, 3)), J)


def test_workspace_poses_pass_the_screen_without_svd() -> None:
    p = paper_params()
    ws = p.workspace
    g = np.linspace(-np.pi, np.pi, 9)
    poses = cylinder_points(ws, np.full_like(g, ws.R), g, np.full_like(g, ws.H)).reshape(-1, 3)
    J = jacobian(inverse_kinematics(p, poses))
    Jinv = np.linalg.inv(J)
    bound = np.linalg.norm(J, axis=(1, 2)) * np.linalg.norm(Jinv, axis=(1, 2))
    assert np.all(bound >= np.linalg.cond(J) * (1 - 1e-12))  # it is an upper bound
    assert np.all(bound < MAX_JACOBIAN_CONDITION)

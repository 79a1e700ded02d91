"""Hostile input to the Python API (issue 13): public functions raise the project's InputError with a
message naming the argument, never a foreign exception from deep inside numpy or Pinocchio."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.errors import InputError
from spr3pin.paper.closedform import deflect
from spr3pin.spr3 import model as spr3_model
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies.compensate import compensate
from spr3pin.studies.sensitivity import mean_sensitivity

POSE = [0.0, -0.2, 1.42]
BAD_POSES = ["0 -0.2 1.42", [0.0, "-0.2", 1.42], [[0.0, -0.2], [1.42]], [0.0, -0.2j, 1.42], [0.0, -0.2], [[[0.0, -0.2, 1.42]]],
             [np.nan, 0.0, 1.0], None, {"x": 0.0}]
BAD_WRENCHES = [["a"] * 6, [1.0] * 5, [1j] * 6, [np.inf] + [0.0] * 5, "215 -10 -25 1 21.5 0", [[1.0] * 6] * 3]
BAD_PARAMS = [None, {}, {"mass": {"m_P": 1.0}}, "paper", 3.0]

POSE_FUNCTIONS = {
    "inverse_kinematics": lambda pose: inverse_kinematics(paper_params(), pose),
    "deflect": lambda pose: deflect(paper_params(), pose),
    "pinocchio_deflect": lambda pose: pinocchio_deflect(paper_params(), pose),
    "compensate": lambda pose: compensate(paper_params(), pose),
}
WRENCH_FUNCTIONS = {
    "deflect": lambda w: deflect(paper_params(), POSE, w),
    "pinocchio_deflect": lambda w: pinocchio_deflect(paper_params(), POSE, w),
    "compensate": lambda w: compensate(paper_params(), POSE, w),
}
PARAMS_FUNCTIONS = {
    "inverse_kinematics": lambda p: inverse_kinematics(p, POSE),
    "deflect": lambda p: deflect(p, POSE),
    "pinocchio_deflect": lambda p: pinocchio_deflect(p, POSE),
    "compensate": lambda p: compensate(p, POSE),
}


@pytest.mark.parametrize("name", POSE_FUNCTIONS)
@pytest.mark.parametrize("pose", BAD_POSES, ids=repr)
def test_bad_poses(name, pose):
    with pytest.raises(InputError, match="pose"):
        POSE_FUNCTIONS[name](pose)


@pytest.mark.parametrize("name", WRENCH_FUNCTIONS)
@pytest.mark.parametrize("wrench", BAD_WRENCHES, ids=repr)
def test_bad_wrenches(name, wrench):
    with pytest.raises(InputError, match="wrench"):
        WRENCH_FUNCTIONS[name](wrench)


@pytest.mark.parametrize("name", PARAMS_FUNCTIONS)
@pytest.mark.parametrize("params", BAD_PARAMS, ids=repr)
def test_bad_params(name, params):
    with pytest.raises(InputError, match="^params must be a spr3pin.spr3.params.Params"):
        PARAMS_FUNCTIONS[name](params)


def test_mean_sensitivity_checks_its_wrench():
    with pytest.raises(InputError, match="wrench"):
        mean_sensitivity(paper_params(), ["x"] * 6)


@pytest.fixture(scope="module")
def spr3():
    return spr3_model.build()


@pytest.mark.parametrize("fn", ["closure_residual", "closure_jacobian", "tool_placement", "limb_lengths", "velocity_map",
                                "frame_jacobian", "platform_jacobian", "static_equilibrium"])
@pytest.mark.parametrize("q", [np.zeros(3), np.zeros(16), [[0.0] * 15], ["0"] * 15, [np.nan] * 15, None], ids=repr)
def test_bad_configurations(spr3, fn, q):
    with pytest.raises(InputError, match="configuration q"):
        getattr(spr3_model, fn)(spr3, q)


def test_bad_pose_to_assemble(spr3):
    with pytest.raises(InputError, match="pose"):
        spr3_model.assemble(spr3, "abc")

"""closedloop.writers: names with XML's special characters (``&``, ``<``, ``>``, quotes, ``--``) give well-formed
URDF and MJCF whose names read back as themselves, through ElementTree, Pinocchio's URDF parser and MuJoCo."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop.elements import Description, Inertial, Joint, Link, Visual, se3
from spr3pin.closedloop.writers import mjcf_text, urdf_text

ROBOT = 'r&<"x">--y'
LINK = 'arm & <"bar">'
JOINT = "j<&>'1'"
FRAME_A = 'A_&"a"'
FRAME_B = "B<b>--"
MATERIAL = 'steel & "blue"'


def odd_robot() -> Description:
    """base -> LINK (a revolute JOINT) -> the fixed frame FRAME_A; base -> FRAME_B; one closure (FRAME_A, FRAME_B)."""
    I3 = np.eye(3)
    box = Visual("box", (0.1, 0.02, 0.02), se3(I3, np.array([0.05, 0.0, 0.0])), MATERIAL)
    links = {"base": Link("base"), LINK: Link(LINK, Inertial(1.0, np.zeros(3), 1e-3 * I3), [box]),
             FRAME_A: Link(FRAME_A), FRAME_B: Link(FRAME_B)}
    joints = [Joint(JOINT, "revolute", "base", LINK, np.eye(4), lower=-1.0, upper=1.0),
              Joint("fa", "fixed", LINK, FRAME_A, se3(I3, np.array([0.1, 0.0, 0.0]))),
              Joint("fb", "fixed", "base", FRAME_B, se3(I3, np.array([0.1, 0.0, 0.0])))]
    return Description(ROBOT, links, joints, [(FRAME_A, FRAME_B)], [JOINT], np.zeros(3), np.zeros(1),
                       np.array([0.0, 0.0, -9.81]), tool_frame=FRAME_A, materials={MATERIAL: (0.1, 0.2, 0.3, 1.0)})


def test_urdf_names_round_trip() -> None:
    text = urdf_text(odd_robot())
    root = ET.fromstring(text)
    assert root.get("name") == ROBOT
    assert [e.get("name") for e in root.iter("link")] == ["base", LINK, FRAME_A, FRAME_B]
    assert [e.get("name") for e in root.iter("joint")] == [JOINT, "fa", "fb"]
    assert {e.get("link") for e in root.iter("parent")} == {"base", LINK}
    assert {e.get("name") for e in root.iter("material")} == {MATERIAL}
    model = pin.buildModelFromXML(text)
    assert model.name == ROBOT
    assert list(model.names)[1:] == [JOINT]
    assert {f.name for f in model.frames} >= {LINK, FRAME_A, FRAME_B}


def test_mjcf_names_round_trip() -> None:
    text = mjcf_text(odd_robot())
    root = ET.fromstring(text)
    assert root.get("model") == ROBOT
    assert [e.get("name") for e in root.iter("body")] == ["base", LINK]
    assert [e.get("name") for e in root.iter("site")] == [FRAME_A, FRAME_B]
    (weld,) = root.iter("weld")
    assert (weld.get("body1"), weld.get("body2")) == ("base", LINK)
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(text)
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, 0) == JOINT
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, 0) == JOINT
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, 2) == LINK
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MATERIAL, 0) == MATERIAL

"""closedloop.writers: names with XML's special characters (``&``, ``<``, ``>``, quotes, ``--``) give well-formed
URDF and MJCF whose names read back as themselves, through ElementTree, Pinocchio's URDF parser and MuJoCo;
names YAML would read as another type or as syntax (``yes``, ``1.5``, ``a: b``, ``#x``, ``[y]``) give a closures file
that yaml.safe_load reads back with those names."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import yaml

from spr3pin.closedloop.elements import Description, Inertial, Joint, Link, Visual, se3
from spr3pin.closedloop.writers import closures_text, mjcf_text, urdf_text

ROBOT = 'r&<"x">--y'
LINK = 'arm & <"bar">'
JOINT = "j<&>'1'"
FRAME_A = 'A_&"a"'
FRAME_B = "B<b>--"
MATERIAL = 'steel & "blue"'


def odd_robot(joint: str = JOINT, frame_a: str = FRAME_A, frame_b: str = FRAME_B) -> Description:
    """base -> LINK (a revolute ``joint``) -> the fixed frame ``frame_a``; base -> ``frame_b``; one closure
    (frame_a, frame_b)."""
    I3 = np.eye(3)
    box = Visual("box", (0.1, 0.02, 0.02), se3(I3, np.array([0.05, 0.0, 0.0])), MATERIAL)
    links = {"base": Link("base"), LINK: Link(LINK, Inertial(1.0, np.zeros(3), 1e-3 * I3), [box]),
             frame_a: Link(frame_a), frame_b: Link(frame_b)}
    joints = [Joint(joint, "revolute", "base", LINK, np.eye(4), lower=-1.0, upper=1.0, virtual=True),
              Joint("fa", "fixed", LINK, frame_a, se3(I3, np.array([0.1, 0.0, 0.0]))),
              Joint("fb", "fixed", "base", frame_b, se3(I3, np.array([0.1, 0.0, 0.0])))]
    return Description(ROBOT, links, joints, [(frame_a, frame_b)], [joint], np.zeros(3), np.zeros(1),
                       np.array([0.0, 0.0, -9.81]), tool_frame=frame_a, materials={MATERIAL: (0.1, 0.2, 0.3, 1.0)})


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


@pytest.mark.parametrize("joint, frame_a, frame_b", [("yes", "a: b", "#x"), ("1.5", "[y]", "{z}"), ("null", "x, y", "'q'"),
                                                     (JOINT, FRAME_A, FRAME_B)])
def test_closures_names_round_trip(joint: str, frame_a: str, frame_b: str) -> None:
    doc = yaml.safe_load(closures_text(odd_robot(joint, frame_a, frame_b)))
    assert doc["closed_loop"] == [[frame_a, frame_b]]
    assert doc["name_mot"] == [joint]
    assert doc["name_virtual"] == [joint]
    assert doc["tool_frame"] == frame_a
    assert doc["type"] == ["6d"]
    assert doc["gravity"] == [0.0, 0.0, -9.81]

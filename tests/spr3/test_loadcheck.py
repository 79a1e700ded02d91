"""The loader checks the URDF and closure files it loads (issue 13): each broken file is one InputError or
ParameterError naming the file and what is wrong, never a foreign exception or a silently different robot."""

from __future__ import annotations

import re

import pytest

from spr3pin.errors import InputError, ParameterError, Spr3pinError
from spr3pin.spr3 import robot
from spr3pin.spr3.model import load
from spr3pin.spr3.params import paper_params


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("robot")
    robot.write(paper_params(), d)
    return d


def _copy(files, tmp_path, urdf=None, closures=None):
    u = (files / "spr3.urdf").read_text()
    c = (files / "spr3.closures.yaml").read_text()
    (tmp_path / "spr3.urdf").write_text(urdf(u) if urdf else u)
    (tmp_path / "spr3.closures.yaml").write_text(closures(c) if closures else c)
    return tmp_path / "spr3.urdf"


def test_the_generated_files_load(files):
    m = load(files / "spr3.urdf")
    assert m.model.nv > 0


def _platform_mass(u, value):
    return re.sub(r'(<link name="platform">.*?<mass value=")[^"]*(")', rf"\g<1>{value}\g<2>", u, count=1, flags=re.S)


@pytest.mark.parametrize("value", ["nan", "inf", "-1.0", "0", "heavy", ""])
def test_a_bad_platform_mass_is_refused(files, tmp_path, value):
    path = _copy(files, tmp_path, urdf=lambda u: _platform_mass(u, value))
    with pytest.raises(InputError, match="link platform: the mass must be a finite number > 0"):
        load(path)


def test_a_non_psd_inertia_and_a_nan_origin_are_refused(files, tmp_path):
    path = _copy(files, tmp_path, urdf=lambda u: u.replace('ixx="1e-06"', 'ixx="-1.0"', 1))
    with pytest.raises(InputError, match="not positive semi-definite"):
        load(path)
    path = _copy(files, tmp_path, urdf=lambda u: u.replace('xyz="0 -0.57 0"', 'xyz="0 nan 0"', 1))
    with pytest.raises(InputError, match="three finite numbers"):
        load(path)


@pytest.mark.parametrize("old, new, what", [
    ('xyz="0 -0.57 0"', 'xyz="0 -0.58 0"', "joint limb1_s1 is placed differently"),  # a base joint moved
    ('<origin xyz="0 0.22 0.477" rpy="0 0 0" />', '<origin xyz="0 0.22 0.5" rpy="0 0 0" />', "frame tool_joint is placed differently"),  # the tool moved
])
def test_a_moved_joint_or_tool_is_refused(files, tmp_path, old, new, what):
    path = _copy(files, tmp_path, urdf=lambda u: u.replace(old, new, 1))
    with pytest.raises(ParameterError, match=what):
        load(path)


@pytest.mark.parametrize("edit, what", [
    (lambda c: "just a string\n", "must be a mapping"),
    (lambda c: "- a\n- list\n", "must be a mapping"),
    (lambda c: re.sub(r"closed_loop:.*\n", "", c), "closed_loop must be"),
    (lambda c: re.sub(r"closed_loop:.*\n", "closed_loop: 3\n", c), "closed_loop must be"),
    (lambda c: re.sub(r"closed_loop:.*\n", "closed_loop: [[closure2_A]]\n", c), "closed_loop must be"),
    (lambda c: re.sub(r"closed_loop:.*\n", "closed_loop: [[closure2_A, nowhere], [closure3_A, closure3_B]]\n", c), "frame 'nowhere'"),
    (lambda c: re.sub(r"\ntype:.*\n", "\ntype: [6d]\n", c), "type has 1 entries"),
    (lambda c: re.sub(r"name_mot:.*\n", "name_mot: [limb1_p, nope, limb3_p]\n", c), "joint 'nope'"),
    (lambda c: re.sub(r"name_mot:.*\n", "name_mot: limb1_p\n", c), "name_mot must be"),
    (lambda c: re.sub(r"name_virtual:.*\n", "name_virtual: 7\n", c), "name_virtual must be"),
    (lambda c: re.sub(r"tool_frame:.*\n", "tool_frame: hand\n", c), "tool_frame 'hand'"),
    (lambda c: re.sub(r"gravity:.*\n", "gravity: [0, -9.81]\n", c), "gravity must be a list of 3"),
    (lambda c: re.sub(r"gravity:.*\n", "gravity: [0, .nan, 0]\n", c), "gravity must be a list of 3"),
    (lambda c: re.sub(r"reference_pose:.*\n", "reference_pose: [a, b, c]\n", c), "reference_pose must be"),
    (lambda c: re.sub(r"reference_lengths:.*\n", "", c), "reference_lengths must be"),
    (lambda c: c + "  : [unbalanced\n", "cannot load"),
])
def test_a_broken_closure_file_is_one_error(files, tmp_path, edit, what):
    path = _copy(files, tmp_path, closures=edit)
    with pytest.raises(Spr3pinError, match=re.escape(what)):
        load(path)



def test_massless_frame_links_load(files, tmp_path):
    """The generated URDF declares its frame links (tool, closure frames) with an all-zero inertial, so that
    no tool defaults one; the loader accepts exactly that, and refuses a zero mass with a non-zero inertia."""
    text = (files / "spr3.urdf").read_text()
    assert re.search(r'<link name="tool">\s*<inertial>\s*<origin[^>]*/>\s*<mass value="0" />', text)
    assert load(files / "spr3.urdf").model.nq == 15
    bad = _copy(files, tmp_path, urdf=lambda u: re.sub(r'(<link name="tool">\s*<inertial>\s*<origin[^>]*/>\s*<mass value="0" />\s*<inertia ixx=")0(")',
                                                       r"\g<1>1e-3\g<2>", u, count=1))
    assert bad.read_text() != text
    with pytest.raises(InputError, match="link tool: the mass must be a finite number > 0"):
        load(bad)

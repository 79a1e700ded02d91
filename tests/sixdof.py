"""A small 6-DOF machine written in the tests: a 6R arm (shoulder yaw and pitch, elbow, spherical wrist
z-y-z) with a torsion spring at every joint, as URDF + closures YAML + springs TOML for ``--robot``. Its
zero joint values are a regular configuration (elbow bent, wrist off its z-z alignment); the arm is
singular stretched straight (reach 0.3 + 0.4 + 0.35 + 0.1 m from the shoulder) and when the wrist's
first and last axes align (``j5`` = -0.6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

LINKS = [("j1", "0 0 1", "0 0 0.1", "0 0 0"), ("j2", "0 1 0", "0 0 0.2", "0 0 0"), ("j3", "0 1 0", "0 0 0.4", "0 1.0 0"),
         ("j4", "0 0 1", "0 0 0.35", "0 0 0"), ("j5", "0 1 0", "0 0 0.0", "0 0.6 0"), ("j6", "0 0 1", "0 0 0.0", "0 0 0")]
STIFFNESS = [2e5, 3e5, 1.5e5, 5e4, 5e4, 2e4]  # N m / rad
WRIST_SINGULAR_J5 = -0.6
#: the tool frame's orientation at zero joint values (roll, pitch, yaw): a generic one, far from pitch = +-pi/2
REFERENCE_RPY = (0.2, 0.15, 0.1)


def _tool_origin_rpy() -> str:
    """The fixed tool joint's rpy that puts the tool frame at REFERENCE_RPY (the chain turns it by Ry(1.6))."""
    R = np.array(pin.exp3(np.array([0.0, -1.6, 0.0]))) @ np.array(pin.rpy.rpyToMatrix(np.array(REFERENCE_RPY)))
    return " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(R))


def urdf() -> str:
    inertial = '<inertial><origin xyz="0 0 0.05"/><mass value="{m}"/><inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>'
    out = ['<robot name="arm6">', f'  <link name="base">{inertial.format(m=10)}</link>']
    parent = "base"
    for k, (name, axis, xyz, rpy) in enumerate(LINKS):
        child = f"link{k + 1}"
        out.append(f'  <link name="{child}">{inertial.format(m=4 - 0.5 * k)}</link>')
        out.append(f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                   f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/><limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>')
        parent = child
    out.append('  <link name="tool"/>')
    out.append(f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="tool"/><origin xyz="0 0 0.1" rpy="{_tool_origin_rpy()}"/></joint>')
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write_files(folder: Path, name: str, urdf_text: str, closures: str, springs: list[str]) -> Path:
    """NAME.urdf, NAME.closures.yaml and NAME.springs.toml in ``folder`` (returned)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.urdf").write_text(urdf_text)
    (folder / f"{name}.closures.yaml").write_text(closures)
    (folder / f"{name}.springs.toml").write_text("\n".join(['format = "spr3pin-springs/1"', "", *springs]))
    return folder


def spring(name: str, joint: str, k: float, group: str) -> list[str]:
    """A one-joint stiffness block of a springs file."""
    return ["[[spring]]", f'name = "{name}"', f'joints = ["{joint}"]', 'kind = "stiffness"', f'group = "{group}"',
            f"matrix = [[{k}]]", ""]


def write(folder: Path) -> Path:
    """The three files of the arm in ``folder`` (returned)."""
    names = ", ".join(n for n, *_ in LINKS)
    springs = ["[tool]", 'frame = "tool"', "axis = [0.0, 0.0, 1.0]", "", "[workspace]", 'shape = "cylinder"',
               "centre = [0.4, 0.0, 0.6]", "axis = [0.0, 0.0, 1.0]", "radius = 0.1", "height = 0.1", ""]
    for (n, *_), k in zip(LINKS, STIFFNESS):
        springs += spring(n, n, k, n)
    return write_files(folder, "arm6", urdf(), f"closed_loop: []\nname_mot: [{names}]\ntool_frame: tool\ngravity: [0, 0, -9.81]\n",
                       springs)

"""A small 6-UPS Gough-Stewart platform written in the tests (a closed-loop 6-DOF machine): per leg a
universal joint at the base (x then y), an actuated prismatic joint along the leg with a spring, a
spherical joint (three revolutes) at the platform; leg 1 carries the platform in the tree, legs 2-6 close on
it (6d closures). Base anchors on a 0.5 m circle, platform anchors on a 0.3 m circle, the platform 0.8 m up
at zero joint values; the tool 0.05 m above the platform's centre."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from .sixdof import spring, write_files

BASE_R, PLATFORM_R, HEIGHT, TOOL = 0.5, 0.3, 0.8, 0.05
LEG_K = 2e7  # N/m, each leg's axial stiffness
STROKE = 0.3  # m, each leg's stroke either side of its reference length


def anchors() -> tuple[np.ndarray, np.ndarray]:
    """(6, 3) base anchors b_i and (6, 3) platform anchors p_i (platform frame, world-aligned at reference)."""
    tb = np.radians([-15, 15, 105, 135, 225, 255])
    tp = np.radians([-45, 45, 75, 165, 195, 285])
    b = np.stack([BASE_R * np.cos(tb), BASE_R * np.sin(tb), np.zeros(6)], axis=1)
    p = np.stack([PLATFORM_R * np.cos(tp), PLATFORM_R * np.sin(tp), np.zeros(6)], axis=1)
    return b, p


def _rpy(R: np.ndarray) -> str:
    return " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(R))


def _xyz(v) -> str:
    return " ".join(f"{x:.17g}" for x in v)


def urdf() -> str:
    b, p = anchors()
    P = np.array([0.0, 0.0, HEIGHT])
    inert = '<inertial><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
    out = ['<robot name="stewart6">', f'  <link name="base">{inert.format(m=50, i=1)}</link>']
    lim = '<limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>'
    for i in range(6):
        d = P + p[i] - b[i]
        L = float(np.linalg.norm(d))
        z = d / L
        x = np.cross([0.0, 1.0, 0.0], z)
        x /= np.linalg.norm(x)
        R = np.stack([x, np.cross(z, x), z], axis=1)
        n = f"leg{i + 1}"
        chain = [(f"{n}_ux", "revolute", "base", f"{n}_u1", _xyz(b[i]), _rpy(R), "1 0 0", lim),
                 (f"{n}_uy", "revolute", f"{n}_u1", f"{n}_rod", "0 0 0", "0 0 0", "0 1 0", lim),
                 (f"{n}_p", "prismatic", f"{n}_rod", f"{n}_top", "0 0 0", "0 0 0", "0 0 1",
                  f'<limit lower="{-STROKE}" upper="{STROKE}" effort="1" velocity="1"/>'),
                 (f"{n}_sx", "revolute", f"{n}_top", f"{n}_s1", f"0 0 {L:.17g}", "0 0 0", "1 0 0", lim),
                 (f"{n}_sy", "revolute", f"{n}_s1", f"{n}_s2", "0 0 0", "0 0 0", "0 1 0", lim),
                 (f"{n}_sz", "revolute", f"{n}_s2", f"{n}_end", "0 0 0", "0 0 0", "0 0 1", lim)]
        for name, kind, parent, child, xyz, rpy, axis, limit in chain:
            mass = {"rod": 2.0, "top": 1.0}.get(child.split("_")[-1], 0.05)
            out.append(f'  <link name="{child}">{inert.format(m=mass, i=0.01)}</link>')
            out.append(f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                       f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>')
        if i == 0:  # the platform in the tree, on leg 1's end: world (I, P) = leg1_end (R, P + p_1) x (R^T, -R^T p_1)
            out.append(f'  <link name="platform">{inert.format(m=20, i=0.3)}</link>')
            out.append(f'  <joint name="platform_joint" type="fixed"><parent link="leg1_end"/><child link="platform"/>'
                       f'<origin xyz="{_xyz(-R.T @ p[0])}" rpy="{_rpy(R.T)}"/></joint>')
            out.append('  <link name="tool"/>')
            out.append(f'  <joint name="tool_joint" type="fixed"><parent link="platform"/><child link="tool"/>'
                       f'<origin xyz="0 0 {TOOL}"/></joint>')
        else:
            out.append(f'  <link name="anchor{i + 1}"/>')
            out.append(f'  <joint name="anchor{i + 1}_joint" type="fixed"><parent link="platform"/><child link="anchor{i + 1}"/>'
                       f'<origin xyz="{_xyz(p[i])}" rpy="{_rpy(R)}"/></joint>')
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write(folder: Path) -> Path:
    """The three files of the platform in ``folder`` (returned)."""
    pairs = ", ".join(f"[leg{i}_end, anchor{i}]" for i in range(2, 7))
    legs = ", ".join(f"leg{i}_p" for i in range(1, 7))
    closures = (f"closed_loop: [{pairs}]\ntype: [{', '.join(['6d'] * 5)}]\nname_mot: [{legs}]\ntool_frame: tool\n"
                "gravity: [0, 0, -9.81]\n")
    springs = ["[tool]", 'frame = "tool"', "axis = [0.0, 0.0, 1.0]", ""]
    for i in range(1, 7):
        springs += spring(f"leg{i}", f"leg{i}_p", LEG_K, "legs")
    return write_files(folder, "stewart6", urdf(), closures, springs)

"""A small 6-UPS Gough-Stewart platform as machine files (URDF, closures, springs) for the tests, with its
geometry returned so that a test can compute what it expects without the package.

Legs: a universal joint at the base anchor a_i (two revolutes about the leg frame's x and y, the leg
frame's z along the leg), a prismatic joint along the leg (the actuator and the leg's spring), a
spherical joint (three revolutes) at the platform anchor b_i. The legs are massless; the platform is a
rigid body of mass ``MASS`` with its centre of mass ``COM`` and inertia ``INERTIA`` (about the centre,
platform axes). The platform hangs on leg 1; legs 2-6 close on it (6d closures). The zero joint values
are the home pose: platform frame at ``HOME`` (axes = world axes), tool frame at ``HOME + TOOL``.
Legs 1-3 are compliance blocks 1/k_i, legs 4-6 stiffness blocks k_i (both kinds of block).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spr3pin.closedloop.elements import Description, Inertial, Joint, Link, se3, se3_inv
from spr3pin.closedloop.writers import closures_text, urdf_text

HOME = np.array([0.0, 0.0, 0.8])
TOOL = np.array([0.05, -0.02, 0.15])  # tool point in the platform frame
MASS = 40.0
COM = np.array([0.02, 0.01, 0.04])  # platform frame
INERTIA = np.array([[1.6, 0.05, -0.03], [0.05, 1.4, 0.02], [-0.03, 0.02, 2.2]])  # kg m^2 about COM
K = np.array([2.0e7, 2.3e7, 1.8e7, 2.1e7, 2.6e7, 1.9e7])  # N/m
GRAVITY = np.array([0.0, 0.0, -9.81])


def anchors() -> tuple[np.ndarray, np.ndarray]:
    """(a, b): (6, 3) base anchors (world) and platform anchors (platform frame), a slightly irregular hexapod."""
    ta = np.deg2rad([-12.0, 12.0, 108.0, 132.0, 228.0, 252.0])
    tb = np.deg2rad([-50.0, 48.0, 70.0, 170.0, 190.0, 290.0])
    a = np.stack([0.55 * np.cos(ta), 0.5 * np.sin(ta), np.zeros(6)], axis=1)
    b = np.stack([0.3 * np.cos(tb), 0.32 * np.sin(tb), -0.05 * np.ones(6)], axis=1)
    return a, b


def _frame_along(u: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector u."""
    x = np.cross([0.0, 1.0, 0.0], u)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(u, x), u], axis=1)


def write(folder: Path, name: str = "stewart", with_workspace: bool = True) -> Path:
    """Write NAME.urdf, NAME.closures.yaml and NAME.springs.toml into ``folder``; returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    a, b_local = anchors()
    b = HOME + b_local
    links = {"base": Link("base")}
    joints = []
    closures = []
    I3 = np.eye(3)
    T_platform = se3(I3, HOME)
    for i in range(6):
        n = f"leg{i + 1}"
        d = b[i] - a[i]
        ell = float(np.linalg.norm(d))
        R = _frame_along(d / ell)
        for link in ("u1", "cyl", "rod", "s1", "s2", "end"):
            links[f"{n}_{link}"] = Link(f"{n}_{link}")
        joints += [
            Joint(f"{n}_ux", "revolute", "base", f"{n}_u1", se3(R, a[i]), np.array([1.0, 0, 0]), -np.pi, np.pi),
            Joint(f"{n}_uy", "revolute", f"{n}_u1", f"{n}_cyl", np.eye(4), np.array([0, 1.0, 0]), -np.pi, np.pi),
            Joint(f"{n}_p", "prismatic", f"{n}_cyl", f"{n}_rod", np.eye(4), np.array([0, 0, 1.0]), -0.3, 0.3),
            Joint(f"{n}_sx", "revolute", f"{n}_rod", f"{n}_s1", se3(I3, np.array([0, 0, ell])), np.array([1.0, 0, 0]), -np.pi, np.pi),
            Joint(f"{n}_sy", "revolute", f"{n}_s1", f"{n}_s2", np.eye(4), np.array([0, 1.0, 0]), -np.pi, np.pi),
            Joint(f"{n}_sz", "revolute", f"{n}_s2", f"{n}_end", np.eye(4), np.array([0, 0, 1.0]), -np.pi, np.pi),
        ]
        T_end = se3(R, b[i])
        if i == 0:
            links["platform"] = Link("platform", Inertial(MASS, COM, INERTIA))
            joints.append(Joint("platform_fix", "fixed", f"{n}_end", "platform", se3_inv(T_end) @ T_platform))
        else:
            links[f"anchor{i + 1}"] = Link(f"anchor{i + 1}")
            joints.append(Joint(f"anchor{i + 1}_fix", "fixed", "platform", f"anchor{i + 1}", se3_inv(T_platform) @ T_end))
            closures.append((f"{n}_end", f"anchor{i + 1}"))
    links["tool"] = Link("tool")
    joints.append(Joint("tool_fix", "fixed", "platform", "tool", se3(I3, TOOL)))
    desc = Description(name=name, links=links, joints=joints, closures=closures, actuated=[f"leg{i + 1}_p" for i in range(6)],
                       reference_pose=HOME + TOOL, reference_lengths=np.linalg.norm(b - a, axis=1), gravity=GRAVITY,
                       tool_frame="tool")
    (folder / f"{name}.urdf").write_text(urdf_text(desc))
    (folder / f"{name}.closures.yaml").write_text(closures_text(desc))
    lines = ['format = "spr3pin-springs/1"', ""]
    if with_workspace:
        c = HOME + TOOL
        lines += ["[workspace]", 'shape = "cylinder"', f"centre = [{float(c[0])!r}, {float(c[1])!r}, {float(c[2])!r}]", "axis = [0.0, 0.0, 1.0]",
                  "radius = 0.04", "height = 0.04", ""]
    for i in range(6):
        kind, value, group = ("compliance", 1.0 / K[i], "legs_a") if i < 3 else ("stiffness", K[i], "legs_b")
        lines += ["[[spring]]", f'name = "leg{i + 1}"', f'joints = ["leg{i + 1}_p"]', f'kind = "{kind}"', f'group = "{group}"',
                  f"matrix = [[{float(value)!r}]]", ""]
    (folder / f"{name}.springs.toml").write_text("\n".join(lines))
    return folder


def leg_jacobian(p_platform: np.ndarray, R: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """(6, 6) J with dl = J [v; w]: the leg length rates of the tool point's velocity v and the platform's
    angular velocity w (world axes), dl_i = u_i . (v + w x (b_i - tool)), u_i the unit leg vector."""
    a, b_local = anchors()
    b = p_platform + b_local @ R.T
    u = (b - a) / np.linalg.norm(b - a, axis=1)[:, None]
    return np.hstack([u, np.cross(b - tool, u)])


def rigid_mass(R: np.ndarray, com: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """(6, 6) the platform's mass matrix in [v; w] at the tool point: T = 1/2 m |v + w x (c - tool)|^2 +
    1/2 w^T I_c w, I_c = R INERTIA R^T; with v_c = A [v; w], A = [I, -[r]x], r = c - tool:
    M = m A^T A + diag(0, I_c)."""
    r = com - tool
    rx = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    A = np.hstack([np.eye(3), -rx])
    M = MASS * A.T @ A
    M[3:, 3:] += R @ INERTIA @ R.T
    return M

"""Write the 6-UPS Gough-Stewart platform's files into machines/stewart/ from machines/stewart/geometry.toml.

    python scripts/make_stewart.py [--geometry FILE] [--out DIR]

The files are read by the generic layer alone (spr3pin.closedloop.description): nothing in spr3pin knows
this machine. Six legs i = 1..6, each a chain from the base (the geometry file's docstring gives A_i, B_i):

    base -> leg<i>_u1 (revolute about the leg frame's x, at A_i) -> leg<i>_cross (massless)
         -> leg<i>_u2 (revolute about y)  -> leg<i>_lower (the cylinder: m_lower at leg_lower_com from A_i)
         -> leg<i>_p (prismatic along the leg, actuated; its spring is the leg's axial stiffness)
         -> leg<i>_upper (the rod: m_upper at leg_upper_com from B_i)
         -> leg<i>_s1, leg<i>_s2, leg<i>_s3 (revolutes about world x, y, z at the reference, at B_i: the S joint)
         -> leg<i>_s3_link (massless)

The leg frame at the reference has z along the leg (A_i -> B_i) and x horizontal. The platform (frame at
O, world axes at the reference) hangs on leg 1's S joint by the fixed joint ``platform_joint``; legs 2..6
close on it: closure<i>_A (on leg<i>_s3_link, at B_i) = closure<i>_B (on the platform, at B_i), both with
world axes at zero joint values, so each pair coincides there. The tool frame ``tool`` is ``tool_offset``
above O along the platform's z. Every number comes from the geometry file (all its values are assumed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from spr3pin.closedloop.elements import Description, Inertial, Joint, Link, Visual, se3
from spr3pin.closedloop.writers import closures_text, urdf_text
from spr3pin.io import toml_text, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
GEOMETRY = ROOT / "machines" / "stewart" / "geometry.toml"
NAME = "stewart"
LEGS = range(1, 7)


def attachment_angles(g: dict) -> tuple[np.ndarray, np.ndarray]:
    """(a_i, b_i) in rad: the base and platform joint angles of legs 1..6 (geometry.toml's header)."""
    ab, bp = np.radians(g["base_half_angle_deg"]), np.radians(g["platform_half_angle_deg"])
    a, b = [], []
    for k in range(3):
        c = np.radians(120.0 * k)
        a += [c - ab, c + ab]
        b += [c - np.radians(60.0) + bp, c + np.radians(60.0) - bp]
    return np.array(a), np.array(b)


def joint_points(data: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A (6, 3), B (6, 3), O (3,)): base and platform joint centres and the platform origin at the reference."""
    g = data["geometry"]
    a, b = attachment_angles(g)
    o_ref = np.array([0.0, 0.0, g["home_height"]])
    A = g["base_radius"] * np.stack([np.cos(a), np.sin(a), np.zeros(6)], axis=1)
    B = o_ref + g["platform_radius"] * np.stack([np.cos(b), np.sin(b), np.zeros(6)], axis=1)
    return A, B, o_ref


def leg_frame(u: np.ndarray) -> np.ndarray:
    """The leg frame's axes: z = u (the leg's unit vector), x horizontal, y = z x x."""
    x = np.cross([0.0, 0.0, 1.0], u)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(u, x), u], axis=1)


def cylinder_inertia(m: float, r: float, h: float) -> np.ndarray:
    return m * np.diag([(3 * r**2 + h**2) / 12, (3 * r**2 + h**2) / 12, r**2 / 2])


def robot(data: dict) -> Description:
    """The tree, its closures and reference data (the module docstring)."""
    ms, lim = data["mass"], data["limits"]
    A, B, o_ref = joint_points(data)
    I3, I4 = np.eye(3), np.eye(4)
    ru, rs, stroke = np.radians(lim["u_joint_deg"]), np.radians(lim["s_joint_deg"]), float(lim["stroke"])
    links: dict[str, Link] = {"base": Link("base", None, [Visual("cylinder", (0.6, 0.04), se3(I3, np.array([0, 0, -0.02])), "base")])}
    joints: list[Joint] = []
    lengths = np.linalg.norm(B - A, axis=1)
    for i in LEGS:
        L, u = lengths[i - 1], (B[i - 1] - A[i - 1]) / lengths[i - 1]
        R = leg_frame(u)
        pre = f"leg{i}"
        d1, d2 = ms["leg_lower_com"], ms["leg_upper_com"]
        links[f"{pre}_cross"] = Link(f"{pre}_cross", None, [Visual("sphere", (0.035,), I4, "joint")])
        links[f"{pre}_lower"] = Link(
            f"{pre}_lower", Inertial(ms["leg_lower"], np.array([0.0, 0.0, d1]), cylinder_inertia(ms["leg_lower"], 0.04, 2 * d1)),
            [Visual("cylinder", (0.04, 2 * d1), se3(I3, np.array([0.0, 0.0, d1])), "cylinder")])
        links[f"{pre}_upper"] = Link(
            f"{pre}_upper", Inertial(ms["leg_upper"], np.array([0.0, 0.0, L - d2]), cylinder_inertia(ms["leg_upper"], 0.02, 2 * d2)),
            [Visual("cylinder", (0.02, 2 * d2 + stroke), se3(I3, np.array([0.0, 0.0, L - d2 - stroke / 2])), "rod")])  # into the cylinder
        for s in ("s1", "s2"):
            links[f"{pre}_{s}_link"] = Link(f"{pre}_{s}_link")
        links[f"{pre}_s3_link"] = Link(f"{pre}_s3_link", None, [Visual("sphere", (0.03,), I4, "joint")])
        joints += [
            Joint(f"{pre}_u1", "revolute", "base", f"{pre}_cross", se3(R, A[i - 1]), np.array([1.0, 0, 0]), -ru, ru),
            Joint(f"{pre}_u2", "revolute", f"{pre}_cross", f"{pre}_lower", I4, np.array([0, 1.0, 0]), -ru, ru),
            Joint(f"{pre}_p", "prismatic", f"{pre}_lower", f"{pre}_upper", I4, np.array([0, 0, 1.0]), -stroke, stroke),
            Joint(f"{pre}_s1", "revolute", f"{pre}_upper", f"{pre}_s1_link", se3(R.T, np.array([0.0, 0.0, L])),
                  np.array([1.0, 0, 0]), -rs, rs),
            Joint(f"{pre}_s2", "revolute", f"{pre}_s1_link", f"{pre}_s2_link", I4, np.array([0, 1.0, 0]), -rs, rs),
            Joint(f"{pre}_s3", "revolute", f"{pre}_s2_link", f"{pre}_s3_link", I4, np.array([0, 0, 1.0]), -rs, rs),
        ]
    k = float(ms["platform_radius_of_gyration"])
    links["platform"] = Link(
        "platform", Inertial(ms["platform"], np.array(ms["platform_com"], float), ms["platform"] * k**2 * I3),
        [Visual("cylinder", (data["geometry"]["platform_radius"] + 0.05, 0.04), se3(I3, np.array([0, 0, 0.02])), "platform")])
    joints.append(Joint("platform_joint", "fixed", "leg1_s3_link", "platform", se3(I3, o_ref - B[0])))
    closures = []
    for i in LEGS[1:]:
        links[f"closure{i}_A"], links[f"closure{i}_B"] = Link(f"closure{i}_A"), Link(f"closure{i}_B")
        joints.append(Joint(f"closure{i}_A_joint", "fixed", f"leg{i}_s3_link", f"closure{i}_A", I4))
        joints.append(Joint(f"closure{i}_B_joint", "fixed", "platform", f"closure{i}_B", se3(I3, B[i - 1] - o_ref)))
        closures.append((f"closure{i}_A", f"closure{i}_B"))
    tool = np.array([0.0, 0.0, data["geometry"]["tool_offset"]])
    links["tool"] = Link("tool", None, [Visual("cylinder", (0.03, tool[2]), se3(I3, -tool / 2), "tool")])
    joints.append(Joint("tool_joint", "fixed", "platform", "tool", se3(I3, tool)))
    return Description(
        name=NAME, links=links, joints=joints, closures=closures, actuated=[f"leg{i}_p" for i in LEGS],
        reference_pose=o_ref + tool, reference_lengths=lengths, gravity=np.array(data["gravity"]["vector"], float),
        tool_frame="tool",
        materials={"base": (0.35, 0.35, 0.4, 1.0), "platform": (0.3, 0.5, 0.75, 1.0), "cylinder": (0.6, 0.6, 0.62, 1.0),
                   "rod": (0.85, 0.85, 0.88, 1.0), "joint": (0.8, 0.4, 0.2, 1.0), "tool": (0.9, 0.8, 0.2, 1.0)})


def springs_text(data: dict) -> str:
    """The springs file: one axial stiffness per leg on its prismatic joint, the tool, the workspace, the
    load groups (the platform: the bodies of leg1_s3, i.e. its massless link and the platform merged into it
    by the fixed joint; the legs: the bodies of the u2 and p joints, the cylinders and the rods)."""
    _, _, o_ref = joint_points(data)
    centre = o_ref + np.array([0.0, 0.0, data["geometry"]["tool_offset"]])
    ws, k = data["workspace"], float(data["stiffness"]["leg_axial"])
    header = [
        "Springs of stewart.urdf: one axial spring per leg on its actuated prismatic joint (the leg's",
        "stiffness, actuator included), SI units, generated by scripts/make_stewart.py from",
        "machines/stewart/geometry.toml. The values are ASSUMED (no particular machine): see geometry.toml.",
        "The U and S joints are in no spring block: free passive joints.",
        "[workspace]: a cylinder about the tool's reference position, axis z."]
    doc = {
        "format": "spr3pin-springs/1",
        "tool": {"frame": "tool", "axis": [0.0, 0.0, 1.0]},
        "workspace": {"shape": "cylinder", "centre": [float(v) for v in centre], "axis": [0.0, 0.0, 1.0],
                      "radius": float(ws["radius"]), "height": float(ws["height"])},
        "loads": {"groups": {"platform": ["leg1_s3"], "legs": [f"leg{i}_{j}" for i in LEGS for j in ("u2", "p")]}},
        "spring": [{"name": f"leg{i}/axial", "joints": [f"leg{i}_p"], "kind": "stiffness", "group": f"leg{i}", "matrix": [[k]]}
                   for i in LEGS],
    }
    return toml_text(doc, header)


def read_geometry(path: str | Path = GEOMETRY) -> dict:
    return tomllib.loads(Path(path).read_text(encoding="utf-8"))


def files(data: dict) -> dict[str, str]:
    """{file name: text} of the three machine files."""
    r = robot(data)
    return {f"{NAME}.urdf": urdf_text(r), f"{NAME}.closures.yaml": closures_text(r), f"{NAME}.springs.toml": springs_text(data)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--geometry", default=str(GEOMETRY), help="the platform's data (TOML, SI units, angles in degrees)")
    ap.add_argument("--out", default=str(GEOMETRY.parent), help="output folder")
    a = ap.parse_args()
    for name, text in files(read_geometry(a.geometry)).items():
        print(write_text_atomic(Path(a.out) / name, text))


if __name__ == "__main__":
    main()

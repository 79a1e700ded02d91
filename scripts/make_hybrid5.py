"""Write the 5-axis hybrid robot's files into machines/hybrid5/: the 3-SPR (its URDF with the lumped route's
virtual y_4 joints and its lumped springs) plus the 2-DOF A/C spindle head of machines/hybrid5/head.toml.

    python scripts/make_hybrid5.py [--head FILE] [--params FILE] [--out DIR]

The files are read by the generic layer alone (spr3pin.closedloop.description): nothing in spr3pin knows
this machine. The head is, from the platform at P (platform axes {R'} = [u v w]):

    platform -> C bearing (prismatic x, y, z; revolute x, y: virtual spring joints at P)
             -> head_c (revolute about w, actuated) -> head_c_body (m_C)
             -> A bearing at a_offset along w (prismatic x, y, z; revolute y, z) -> head_a (revolute about x,
                actuated) -> head_spindle (m_A) -> fixed frame ``tip`` at tool_length along z (the tool axis).
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np
import pinocchio as pin
import tomllib
from scipy.spatial.transform import Rotation

from spr3pin.closedloop.elements import Inertial, Joint, Link, Visual, se3
from spr3pin.closedloop.writers import closures_text, urdf_text
from spr3pin.io import toml_text, write_text_atomic
from spr3pin.spr3 import params as params_mod
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.machine_files import LUMPED_NOTES, REPORT, REPORT_NOTE, lumped_robot, lumped_springs
from spr3pin.spr3.robot import LIMBS, TOOL_FRAME, joint_name, reference_pose
from spr3pin.spr3.routes import component
from spr3pin.spr3.routes.dispatch import pinocchio_deflect

ROOT = Path(__file__).resolve().parents[1]
HEAD = ROOT / "machines" / "hybrid5" / "head.toml"
NAME = "hybrid5"
BEARING_C = (("bx", "prismatic", (1, 0, 0)), ("by", "prismatic", (0, 1, 0)), ("bz", "prismatic", (0, 0, 1)),
             ("tx", "revolute", (1, 0, 0)), ("ty", "revolute", (0, 1, 0)))
BEARING_A = (("bx", "prismatic", (1, 0, 0)), ("by", "prismatic", (0, 1, 0)), ("bz", "prismatic", (0, 0, 1)),
             ("ty", "revolute", (0, 1, 0)), ("tz", "revolute", (0, 0, 1)))


def cylinder_inertia(m: float, r: float, h: float) -> np.ndarray:
    return m * np.diag([(3 * r**2 + h**2) / 12, (3 * r**2 + h**2) / 12, r**2 / 2])


def head_robot(params, head: dict, base=None, name: str = NAME):
    """The 3-SPR Description (default: with the lumped route's y_4 joints) with the head attached (see the
    module docstring)."""
    robot = copy.deepcopy(lumped_robot(params) if base is None else base)
    g, m = head["geometry"], head["mass"]
    robot.name = name
    # the 3-SPR's own spindle stub is replaced by the head
    robot.links["platform"].visuals = [v for v in robot.links["platform"].visuals if v.material != "spindle"]
    p_P = robot.joint(f"{TOOL_FRAME}_joint").origin[:3, 3]  # P in the platform link frame
    robot.materials.update({"head": (0.55, 0.35, 0.65, 1.0), "tool": (0.9, 0.8, 0.2, 1.0)})
    I4 = np.eye(4)

    def chain(prefix: str, parent: str, origin: np.ndarray, bearing, drive_axis, body: str) -> str:
        for k, (suffix, kind, axis) in enumerate(bearing):
            child = f"{prefix}_{suffix}_link"
            robot.links[child] = Link(child)
            robot.joints.append(Joint(f"{prefix}_{suffix}", kind, parent, child, origin if k == 0 else I4,
                                      np.array(axis, float), -0.1, 0.1, virtual=True))
            parent = child
        robot.joints.append(Joint(prefix, "revolute", parent, body, I4, np.array(drive_axis, float), -np.pi, np.pi))
        return body

    c_body = chain("head_c", "platform", se3(np.eye(3), p_P), BEARING_C, (0, 0, 1), "head_c_body")
    robot.links[c_body] = Link(c_body, Inertial(m["m_C"], np.array(m["com_C"], float), cylinder_inertia(m["m_C"], 0.13, 0.2)),
                               [Visual("cylinder", (0.13, 0.2), se3(np.eye(3), np.array([0, 0, 0.1])), "head")])
    chain("head_a", c_body, se3(np.eye(3), np.array([0.0, 0.0, g["a_offset"]])), BEARING_A, (1, 0, 0), "head_spindle")
    Ry = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # cylinder along x
    L = g["tool_length"]
    robot.links["head_spindle"] = Link(
        "head_spindle", Inertial(m["m_A"], np.array(m["com_A"], float), cylinder_inertia(m["m_A"], 0.08, L)),
        [Visual("cylinder", (0.07, 0.26), se3(Ry, np.zeros(3)), "head"),
         Visual("cylinder", (0.08, L - 0.1), se3(np.eye(3), np.array([0, 0, (L - 0.1) / 2])), "spindle"),
         Visual("cylinder", (0.012, 0.1), se3(np.eye(3), np.array([0, 0, L - 0.05])), "tool")])
    robot.links["tip"] = Link("tip")
    robot.joints.append(Joint("tip_joint", "fixed", "head_spindle", "tip", se3(np.eye(3), np.array([0.0, 0.0, L]))))
    robot.actuated = robot.actuated + ["head_c", "head_a"]
    robot.tool_frame = "tip"
    robot.reference_pose = robot.world_frames()["tip"][:3, 3]  # reference_pose: the tool frame (tip) at zero joint values
    return robot


def head_springs(head: dict) -> list[dict]:
    """The head's [[spring]] tables: per axis a 5x5 bearing block and the 1x1 drive."""
    c = head["compliance"]
    springs: list[dict] = []
    for axis, bearing in (("C", BEARING_C), ("A", BEARING_A)):
        pre = f"head_{axis.lower()}"
        diag = [float(v) for v in (*c[f"c_bearing_{axis}"], *c[f"c_tilt_{axis}"])]
        springs += [{"name": f"head/{axis}_bearing", "joints": [f"{pre}_{s}" for s, _, _ in bearing], "kind": "compliance",
                     "group": f"{axis}_bearing", "matrix": np.diag(diag).tolist()},
                    {"name": f"head/{axis}_drive", "joints": [pre], "kind": "compliance", "group": f"{axis}_drive",
                     "matrix": [[float(c[f"c_drive_{axis}"])]]}]
    return springs


TOOL = {"frame": "tip", "axis": [0.0, 0.0, 1.0], "orientation_joints": ["head_c", "head_a"]}


def springs_text(params, head: dict) -> str:
    w = params.workspace
    L = head["geometry"]["a_offset"] + head["geometry"]["tool_length"]
    header = [
        "Springs of hybrid5.urdf: the 3-SPR's lumped springs (Wang et al. 2015) and the A/C head's drive and",
        "bearing compliances, SI units, generated by scripts/make_hybrid5.py from machines/hybrid5/head.toml.",
        "The head's values are ASSUMED (no published data): see head.toml.",
        REPORT_NOTE,
        "[workspace]: the 3-SPR's task workspace (Table 1) shifted by the head's length along z; tool axis along z.",
        *LUMPED_NOTES]
    doc = {
        "format": "spr3pin-springs/1",
        "report": dict(REPORT),
        "tool": dict(TOOL),
        "workspace": {"shape": "cylinder", "centre": [0.0, float(-w.f), float(w.H + w.h / 2 + L)], "axis": [0.0, 0.0, 1.0],
                      "radius": float(w.R), "height": float(w.h), "tool_axis": [0.0, 0.0, 1.0]},
        "loads": {"groups": {"platform": [joint_name(i, "r") for i in LIMBS], "limbs": [joint_name(i, "p") for i in LIMBS],
                             "head": ["head_c", "head_a"]}},
        "spring": head_springs(head) + lumped_springs(params),
    }
    return toml_text(doc, header)


def component_springs(params, segments: int = 20) -> tuple[object, list[dict]]:
    """(the 3-SPR tree with its component springs' joints, its [[spring]] tables) at configuration (1)
    (spr3pin.spr3.routes.component: S-joint 3x3 blocks, P and R joint springs, limb bodies as beams of
    ``segments`` pieces carrying their weight; the beam pieces depend on the limb lengths, so the files are
    laid out for configuration (1) only)."""
    kin = inverse_kinematics(params, reference_pose(params))
    sm = component.pose_model(params, kin, 0, segments)
    names = {int(sm.model.idx_vs[j]): sm.model.names[j] for j in range(1, sm.model.njoints)}
    springs: list[dict] = []
    for b in sm.springs.blocks:
        (group,) = sm.block_groups[b.name]
        springs.append({"name": b.name, "joints": [str(names[i]) for i in b.idx], "kind": "compliance", "group": group,
                        "matrix": np.atleast_2d(np.asarray(b.matrix, float)).tolist()})
    return component.robot(params, kin, 0, segments), springs


def component_files(params, head: dict | None, segments: int = 20) -> dict[str, str]:
    """The hybrid on the 3-SPR's component springs plus the head (``hybrid5c.*``), or with ``head=None`` the
    3-SPR alone (``spr3c.*``, for the check against the built-in component route); configuration (1) only."""
    base, springs = component_springs(params, segments)
    name = f"{NAME}c" if head is not None else "spr3c"
    what = "and the\nA/C head's ASSUMED drive and bearing compliances (head.toml)" if head is not None else "(the 3-SPR alone)"
    header = [f"Springs of {name}.urdf: the 3-SPR's component springs at configuration (1) (limb beams of {segments}",
              *("pieces laid out for its limb lengths: valid at P = (0, -f, H + h/2) only, with any head angles) " + what + ".").split("\n"),
              "Generated by scripts/make_hybrid5.py.", REPORT_NOTE]
    doc: dict = {"format": "spr3pin-springs/1", "report": dict(REPORT)}
    if head is not None:
        robot = head_robot(params, head, base, name=name)
        doc |= {"tool": dict(TOOL), "loads": {"groups": {"head": ["head_c", "head_a"]}}, "spring": springs + head_springs(head)}
    else:
        robot = copy.deepcopy(base)
        robot.name = name
        doc |= {"loads": {"groups": {"platform": [joint_name(i, "r") for i in LIMBS]}}, "spring": springs}
    return {f"{name}.urdf": urdf_text(robot), f"{name}.closures.yaml": closures_text(robot),
            f"{name}.springs.toml": toml_text(doc, header)}


def head_geometry(params, head: dict, P: np.ndarray, c: float, a: float) -> dict[str, np.ndarray]:
    """The head in the world, written from the data (independent of the URDF): the platform axes R_P of the
    closed-form kinematics at P, R_C = R_P Rz(c), R_A = R_C Rx(a), the A-axis point and the tip."""
    g = head["geometry"]
    R_P = inverse_kinematics(params, np.asarray(P, float)).R[0]
    R_C = R_P @ Rotation.from_rotvec([0.0, 0.0, c]).as_matrix()
    R_A = R_C @ Rotation.from_rotvec([a, 0.0, 0.0]).as_matrix()
    A = np.asarray(P, float) + g["a_offset"] * R_C[:, 2]
    return {"P": np.asarray(P, float), "R_P": R_P, "R_C": R_C, "R_A": R_A, "A": A, "tip": A + g["tool_length"] * R_A[:, 2]}


def composition(params, head: dict, m, q: np.ndarray):
    """(tip, C_tip, gravity twist at the tip) of the hybrid at configuration q of its model ``m`` (read for P
    and the two head angles only), composed independently of the generic path: the 3-SPR's built-in lumped
    route at P (compliance C_P, gravity twist) transported to the tip, T = [I -[r]x; 0 I], r = tip - P, plus
    the head's serial compliance J C_h J^T (screws of its ten bearing and two drive springs written from the
    head data) and, for gravity, C_P times the head's weight at P and J C_h f_head (the loads each head
    spring carries)."""
    pin.framesForwardKinematics(m.model, m.data, q)
    P = np.array(m.data.oMf[m.model.getFrameId("tool")].translation)
    c, a = q[m.v_index("head_c")], q[m.v_index("head_a")]  # the head's joint values: pose data
    d3 = pinocchio_deflect(params, P[None], None, springs="lumped")
    h = head_geometry(params, head, P, c, a)  # the platform's axes from the closed form, then the head data
    RP, RC, RA, Apt, tip = h["R_P"], h["R_C"], h["R_A"], h["A"], h["tip"]
    ms, cp = head["mass"], head["compliance"]
    # head springs: (kind, unit axis, point, compliance, bodies it carries)
    bodies = {"C": (ms["m_C"], P + RC @ ms["com_C"]), "A": (ms["m_A"], Apt + RA @ ms["com_A"])}
    springs = [("P", RP[:, k], P, cp["c_bearing_C"][k], "CA") for k in range(3)]
    springs += [("R", RP[:, k], P, cp["c_tilt_C"][k], "CA") for k in range(2)]
    springs += [("R", RP[:, 2], P, cp["c_drive_C"], "CA")]
    springs += [("P", RC[:, k], Apt, cp["c_bearing_A"][k], "A") for k in range(3)]
    springs += [("R", RC[:, k], Apt, cp["c_tilt_A"][k - 1], "A") for k in (1, 2)]
    springs += [("R", RC[:, 0], Apt, cp["c_drive_A"], "A")]

    def screw(kind, u, point, at):
        return np.concatenate([u, np.zeros(3)]) if kind == "P" else np.concatenate([np.cross(u, at - point), u])

    J = np.stack([screw(k, u, p, tip) for k, u, p, _, _ in springs], axis=1)
    Ch = np.diag([s[3] for s in springs])
    r = tip - P
    T = np.block([[np.eye(3), -pin.skew(r)], [np.zeros((3, 3)), np.eye(3)]])
    C_tip = T @ d3.compliance[0] @ T.T + J @ Ch @ J.T
    gvec = np.array(m.model.gravity.linear)
    W = sum(np.concatenate([mass * gvec, np.cross(com - P, mass * gvec)]) for mass, com in bodies.values())
    f = np.array([sum(screw(k, u, p, bodies[b][1]) @ np.concatenate([bodies[b][0] * gvec, np.zeros(3)])
                      for b in carried) for k, u, p, _, carried in springs])
    t_grav = T @ (d3.gravity[0] + d3.compliance[0] @ W) + J @ Ch @ f
    return tip, C_tip, t_grav


def fe_head(params, head: dict, P: np.ndarray, c: float, a: float) -> list:
    """The head for spr3pin.fe.serial: the C body on a bushing at P (bearing and C drive), the A body on a
    bushing at the A axis (bearing and A drive), rigid bodies with their masses, the tip on the A body."""
    from spr3pin.fe.serial import SerialBody

    h, ms, cp = head_geometry(params, head, P, c, a), head["mass"], head["compliance"]

    def k(R, comp):
        return R @ np.diag(1.0 / np.asarray(comp, float)) @ R.T

    return [SerialBody("C", h["P"], k(h["R_P"], cp["c_bearing_C"]), k(h["R_P"], list(cp["c_tilt_C"]) + [cp["c_drive_C"]]),
                       ms["m_C"], h["P"] + h["R_C"] @ ms["com_C"]),
            SerialBody("A", h["A"], k(h["R_C"], cp["c_bearing_A"]), k(h["R_C"], [cp["c_drive_A"]] + list(cp["c_tilt_A"])),
                       ms["m_A"], h["A"] + h["R_A"] @ ms["com_A"], {"tip": h["tip"]})]


def fe_gravity_at_tip(params, head: dict, c: float, a: float) -> np.ndarray:
    """(6,) the FE gravity sag at the tip at configuration (1) with head angles (c, a): spr3pin.fe's 3-SPR
    frame with the head attached at P (platform and limb weights, head weight)."""
    from spr3pin.fe.opensees import build_model, load_cases, solve_frame
    from spr3pin.fe.serial import attach, weight_case

    P = reference_pose(params)
    fm = build_model(params, P)
    bodies = fe_head(params, head, P, c, a)
    frame, labels, coms = attach(fm.frame, fm.P, bodies)
    cases = {k: v for k, v in load_cases(params, fm).items() if k != "external"}
    cases["head"] = weight_case(bodies, coms, np.array([0.0, -params.mass.g, 0.0]))
    return sum(s.disp[labels["tip"]] for s in solve_frame(frame, cases).values())


def files(params, head: dict) -> dict[str, str]:
    robot = head_robot(params, head)
    return {f"{NAME}.urdf": urdf_text(robot), f"{NAME}.closures.yaml": closures_text(robot),
            f"{NAME}.springs.toml": springs_text(params, head)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--head", default=str(HEAD), help="head data (TOML, SI units)")
    ap.add_argument("--params", default=None, help="3-SPR parameter file (default: the paper's)")
    ap.add_argument("--out", default=str(HEAD.parent), help="output folder")
    a = ap.parse_args()
    head = tomllib.loads(Path(a.head).read_text(encoding="utf-8"))
    params = params_mod.load(a.params) if a.params else params_mod.paper_params()
    for name, text in files(params, head).items():
        print(write_text_atomic(Path(a.out) / name, text))
    for name, text in component_files(params, head).items():
        print(write_text_atomic(Path(a.out) / "component_conf1" / name, text))


if __name__ == "__main__":
    main()

"""URDF, closures-YAML and MJCF text of a :class:`~spr3pin.closedloop.elements.Description`. Generic.

The URDF and the MJCF are built as element trees and written by :mod:`xml.etree.ElementTree` (escaping,
indentation); the closures file through ``yaml.safe_dump`` (:func:`_yaml_flow`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np
import yaml

from ..errors import InputError
from .elements import Description, Inertial, Joint, Link, matrix_quat, matrix_rpy, se3_inv

__all__ = ["CLOSURES_FORMAT", "MJCF_ROOT", "MJCF_TIMESTEP", "MUJOCO_GRAVITY", "SERVO_KI", "SERVO_KP", "SERVO_KV", "WELD_SOLIMP", "WELD_SOLREF", "closures_text", "mjcf_text", "urdf_text"]

#: MJCF twin: time step (s), weld softness (MuJoCo's solref = (time constant, damping ratio) and solimp),
#: PID position servos on the actuated joints (MuJoCo's mujoco.pid actuator plugin; N/m, N/(m s), N s/m): see
#: :func:`mjcf_text`. The integral gain removes the static error kp alone leaves under gravity (F / kp, 0.155 mm
#: at P for the 3-SPR); its time constant kp / ki = 0.01 s.
MJCF_TIMESTEP = 2.5e-4
WELD_SOLREF = (2 * MJCF_TIMESTEP, 0.6)
WELD_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
SERVO_KP = 1e8
SERVO_KI = 1e10
SERVO_KV = 3e5
#: MuJoCo's default gravity (m/s^2): an MJCF twin whose world gravity is this one writes no ``gravity`` option
MUJOCO_GRAVITY = (0.0, 0.0, -9.81)
#: the MJCF twin's top-level body (at the world's origin) when the description has a ``world_frame``
MJCF_ROOT = "root"


#: numbers to the double (``repr``) instead of 12 digits: set by :func:`_numbers` for a writer's ``exact=True``
_EXACT: ContextVar[bool] = ContextVar("exact", default=False)


@contextmanager
def _numbers(exact: bool) -> Iterator[None]:
    """The numbers written inside to the double (``exact``) or to 12 digits."""
    token = _EXACT.set(exact)
    try:
        yield
    finally:
        _EXACT.reset(token)


def _f(v: float) -> str:
    """A number in the files: 12 significant digits (platform-independent text; ``repr``, the double, in an
    ``exact`` writer's call), -0 and round-off -> 0."""
    v = float(v)
    if abs(v) < 1e-13:
        return "0"
    return repr(v) if _EXACT.get() else f"{v:.12g}"


def _c(text: str) -> str:
    """Text inside an XML comment, where ``--`` may not occur."""
    text = str(text)
    while "--" in text:
        text = text.replace("--", "- -")
    return text


def _fs(vs: Iterable[float]) -> str:
    return " ".join(_f(v) for v in vs)


def _exact(vs: Iterable[float]) -> str:
    """Numbers to the double (``repr``), round-off -> 0: the world joint's rpy, where a right angle of 12 digits
    (1.57079632679) would tilt the machine's frame, and the gravity in it, by 5e-12 rad."""
    return " ".join("0" if abs(float(v)) < 1e-13 else repr(float(v)) for v in vs)


def _world_parts(robot: Description) -> tuple[list[Link], list[Joint]]:
    """The links and fixed joints that place the base link's frame in the z-up world (``world_frame``): none when
    the base link is the world."""
    if robot.world_frame is None:
        return [], []
    name, M = robot.world_frame
    return ([Link("world"), Link(name)],
            [Joint(f"world_to_{name}", "fixed", "world", name, np.asarray(M, float)),
             Joint(f"{name}_to_base", "fixed", name, "base", np.eye(4))])


def _inertia6(inertia: np.ndarray) -> tuple[float, ...]:
    return tuple(float(inertia[i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)))


def _document(root: ET.Element, comments: Iterable[str]) -> str:
    """The XML document of ``root``, written by ElementTree: the declaration, the ``comments`` first in the root
    element, two-space indentation. ElementTree escapes every attribute value (``&``, ``<``, ``>``, quotes), so
    that any link, joint, material or robot name gives well-formed XML and reads back as itself."""
    for k, text in enumerate(comments):
        root.insert(k, ET.Comment(f" {_c(text)} "))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _origin(parent: ET.Element, T: np.ndarray) -> ET.Element:
    """A URDF ``<origin xyz rpy>`` of the (4, 4) placement ``T``."""
    return ET.SubElement(parent, "origin", xyz=_fs(T[:3, 3]), rpy=_fs(matrix_rpy(T[:3, :3])))


def urdf_text(robot: Description, *, exact: bool = False) -> str:
    """The URDF of the tree: per link an ``<inertial>`` (mass 0 for frames and massless links, so that
    pybullet and others default none), the visual primitives and the same primitives as ``<collision>``.
    ``exact``: every number to the double (``repr``), not to 12 digits: a model whose closures a closed form
    computed from the same numbers satisfies to round-off (not to the 12th digit), for a file not committed."""
    with _numbers(exact):
        return _urdf_text(robot)


def _urdf_text(robot: Description) -> str:
    root = ET.Element("robot", name=str(robot.name))
    for name, rgba in robot.materials.items():
        ET.SubElement(ET.SubElement(root, "material", name=str(name)), "color", rgba=_fs(rgba))
    world_links, world_joints = _world_parts(robot)
    for link in [*world_links, *robot.links.values()]:
        el = ET.SubElement(root, "link", name=str(link.name))
        # every link gets an <inertial> (mass 0 for frames and massless links), so that no tool defaults one
        it = link.inertial if link.inertial is not None and link.inertial.mass > 0 else Inertial.point(0.0, inertia=0.0)
        ixx, ixy, ixz, iyy, iyz, izz = _inertia6(it.inertia)
        inertial = ET.SubElement(el, "inertial")
        ET.SubElement(inertial, "origin", xyz=_fs(it.com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_f(it.mass))
        ET.SubElement(inertial, "inertia", ixx=_f(ixx), ixy=_f(ixy), ixz=_f(ixz), iyy=_f(iyy), iyz=_f(iyz), izz=_f(izz))
        for tag in ("visual", "collision"):  # the collision geometry: the same primitives
            for v in link.visuals:
                part = ET.SubElement(el, tag)
                _origin(part, v.origin)
                geometry = ET.SubElement(part, "geometry")
                if v.shape == "box":
                    ET.SubElement(geometry, "box", size=_fs(v.size))
                elif v.shape == "cylinder":
                    ET.SubElement(geometry, "cylinder", radius=_f(v.size[0]), length=_f(v.size[1]))
                else:
                    ET.SubElement(geometry, "sphere", radius=_f(v.size[0]))
                if tag == "visual":
                    ET.SubElement(part, "material", name=str(v.material))
    for j in [*world_joints, *robot.joints]:
        el = ET.SubElement(root, "joint", name=str(j.name), type=j.kind)
        ET.SubElement(el, "parent", link=str(j.parent))
        ET.SubElement(el, "child", link=str(j.child))
        if any(j is w for w in world_joints):  # the world joint's rotation to the double
            ET.SubElement(el, "origin", xyz=_fs(j.origin[:3, 3]), rpy=_exact(matrix_rpy(j.origin[:3, :3])))
        else:
            _origin(el, j.origin)
        if j.kind != "fixed":
            ET.SubElement(el, "axis", xyz=_fs(j.axis))
            effort, vel = (2.0e4, 0.5) if j.name in robot.actuated else (1.0e4, 10.0)
            ET.SubElement(el, "limit", lower=_f(j.lower), upper=_f(j.upper), effort=_f(effort), velocity=_f(vel))
    return _document(root, ["Generated by spr3pin from the parameters; do not edit. Zero joint values = the reference configuration.",
                            f"Loop closures, actuated joints and reference data: {robot.name}.closures.yaml."])


def _yaml_flow(value: str | list) -> str:
    """A string or a (nested) list of strings as one line of YAML flow text, through ``yaml.safe_dump``: a name
    YAML would read as something else (``yes``, ``1.5``, ``a: b``, ``#x``, ``[y]``) comes out quoted."""
    text = yaml.safe_dump(value, default_flow_style=True, width=float("inf"), allow_unicode=True)
    return text.removesuffix("\n...\n").rstrip("\n")


def _one_line(text: str) -> str:
    """Text for a ``#`` comment line: no line break."""
    return " ".join(str(text).splitlines())


#: the version of the closures file :func:`closures_text` writes
CLOSURES_FORMAT = 1


def closures_text(robot: Description, *, exact: bool = False) -> str:
    """The loop-closure declaration (YAML, extended-URDF keys plus the reference data); ``exact`` as
    :func:`urdf_text`'s."""
    with _numbers(exact):
        return _closures_text(robot)


def _closures_text(robot: Description) -> str:
    virtual = [j.name for j in robot.joints if j.virtual]

    def lst(xs: Iterable[str] | Iterable[tuple[str, str]]) -> str:
        return _yaml_flow([list(x) if isinstance(x, tuple) else x for x in xs])

    def nums(vs: Iterable[float]) -> str:
        return "[" + ", ".join(_f(v) for v in vs) + "]"

    lines = [
        f"# Loop closures of {_one_line(robot.name)}.urdf (Gepetto's extended-URDF keys), generated by spr3pin; do not edit.",
        "# the keys and their meaning: spr3pin/data/closures.schema.json (JSON Schema); format 1 (files without it are format 1)",
        f"format: {CLOSURES_FORMAT}",
        "# closed_loop: frame pairs (limb side, platform side) that coincide in every assembled configuration.",
        "closed_loop: " + lst(robot.closures),
        "type: " + lst("6d" for _ in robot.closures),
        "# actuated joints; actuator length q_i = reference_lengths[i] + joint value",
        "name_mot: " + lst(robot.actuated),
        "# extra (virtual) joints, held at their value by the kinematics",
        "name_virtual: " + lst(virtual),
        "# joints the Gepetto loader (example-parallel-robots' completeRobotLoader) would convert: none (the spherical",
        "# joints are already three revolute joints in the URDF)",
        "joint_name: []",
        "joint_type: []",
        "tool_frame: " + _yaml_flow(robot.tool_frame),
        "# zero joint values = this position of the tool frame in the base frame (the reference configuration), m",
        "reference_pose: " + nums(robot.reference_pose),
        "reference_lengths: " + nums(robot.reference_lengths),
        "# m/s^2, in the URDF's world axes",
        "gravity: " + nums(robot.world_gravity()),
    ]
    return "\n".join(lines) + "\n"


def mjcf_text(robot: Description, *, actuators: bool = True, qpos: Mapping[str, float] | None = None) -> str:
    """The MJCF twin: the same bodies, joints and inertias; fixed frames become sites; the loops are
    closed by ``<weld>`` equalities with the relative pose of the reference configuration (body1 the
    platform side, so that the weld's anchor sits on the heavy body), stiffened by :data:`WELD_SOLREF` and
    :data:`WELD_SOLIMP`: time constant tc = 2 timesteps (the smallest MuJoCo accepts), damping ratio
    zeta = 0.6, impedance d = 0.9999 (the largest). At rest a weld is off by about (1 - d) A f tc^2 zeta^2
    (A f: the inverse inertia times the weld's force in constraint space), so the violation falls as
    (dt zeta)^2; MuJoCo's constraint reference is explicit, k dt^2 = 1 / (4 zeta^2 d^2) must stay near
    or below 1, hence zeta >= 0.5. ``scripts/mujoco_twin.py`` measures it on the 3-SPR under gravity.

    ``actuators``: a PID position servo on each actuated joint (MuJoCo's first-party ``mujoco.pid`` actuator
    plugin, bundled with the ``mujoco`` wheel: ``kp`` :data:`SERVO_KP`, ``ki`` :data:`SERVO_KI`, ``kd``
    :data:`SERVO_KV`; one activation, the error's integral; ``ctrl`` = the joint value to hold, 0 = the
    reference configuration). Joints with a
    ``stiffness``/``damping`` get MuJoCo's joint spring and damper. ``qpos``: {joint: value} of a keyframe
    ``pose`` (other joints 0), e.g. an assembled configuration away from the reference."""
    children: dict[str, list[Joint]] = {}
    for j in robot.joints:
        children.setdefault(j.parent, []).append(j)
    Wall = robot.world_frames()
    root = ET.Element("mujoco", model=str(robot.name))
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    g = robot.world_gravity()
    gravity = {} if np.array_equal(g, MUJOCO_GRAVITY) else {"gravity": _fs(g)}  # MuJoCo's default: not written
    ET.SubElement(root, "option", {**gravity, "timestep": _f(MJCF_TIMESTEP), "integrator": "implicitfast"})
    ET.SubElement(ET.SubElement(root, "default"), "geom", contype="0", conaffinity="0", group="1")
    servos = [a for a in robot.actuated if a in {j.name for j in robot.joints}] if actuators else []
    if servos:
        plugin = ET.SubElement(ET.SubElement(root, "extension"), "plugin", plugin="mujoco.pid")
        for a in servos:
            instance = ET.SubElement(plugin, "instance", name=f"pid_{a}")
            for key, value in (("kp", SERVO_KP), ("ki", SERVO_KI), ("kd", SERVO_KV)):
                ET.SubElement(instance, "config", key=key, value=_f(value))
    asset = ET.SubElement(root, "asset")
    for name, rgba in robot.materials.items():
        ET.SubElement(asset, "material", name=str(name), rgba=_fs(rgba))
    worldbody = ET.SubElement(root, "worldbody")
    order: list[str] = []  # joints in MuJoCo's qpos order

    def pose_attr(T: np.ndarray) -> dict[str, str]:
        return {"pos": _fs(T[:3, 3]), "quat": _fs(matrix_quat(T[:3, :3]))}

    def body(parent: ET.Element, link: str, joint: Joint | None, T: np.ndarray) -> None:
        el = ET.SubElement(parent, "body", {"name": str(link), **pose_attr(T)})
        if joint is not None:
            attrs = {"name": str(joint.name), "type": "hinge" if joint.kind == "revolute" else "slide", "axis": _fs(joint.axis),
                     "range": f"{_f(joint.lower)} {_f(joint.upper)}"}
            if joint.stiffness:
                attrs.update(stiffness=_f(joint.stiffness), springref=_f(joint.springref))
            if joint.damping:
                attrs["damping"] = _f(joint.damping)
            ET.SubElement(el, "joint", attrs)
            order.append(joint.name)
        lk = robot.links[link]
        if lk.inertial is not None and lk.inertial.mass > 0:
            ixx, ixy, ixz, iyy, iyz, izz = _inertia6(lk.inertial.inertia)
            ET.SubElement(el, "inertial", pos=_fs(lk.inertial.com), mass=_f(lk.inertial.mass),
                          fullinertia=_fs((ixx, iyy, izz, ixy, ixz, iyz)))
        for v in lk.visuals:
            if v.shape == "box":
                size = _fs(0.5 * np.asarray(v.size))
            elif v.shape == "cylinder":
                size = _fs((v.size[0], 0.5 * v.size[1]))
            else:
                size = _f(v.size[0])
            ET.SubElement(el, "geom", {"type": v.shape, "size": size, **pose_attr(v.origin), "material": str(v.material)})
        for cj in children.get(link, []):
            if cj.kind == "fixed":
                ET.SubElement(el, "site", {"name": str(cj.child), **pose_attr(cj.origin), "size": "0.005"})
            else:
                body(el, cj.child, cj, cj.origin)

    if robot.world_frame is None:
        body(worldbody, "base", None, np.eye(4))
    else:  # the frame of the description's numbers: a static body in the world, the base in it; inside a root body
        # at the identity, since Pinocchio's MJCF parser (4.1) drops the pose of a top-level body
        name, M = robot.world_frame
        massless = {"pos": "0 0 0", "mass": "0", "diaginertia": "0 0 0"}  # frames (Pinocchio's parser needs one)
        top = ET.SubElement(worldbody, "body", name=MJCF_ROOT, pos="0 0 0", quat="1 0 0 0")
        ET.SubElement(top, "inertial", massless)
        frame = ET.SubElement(top, "body", {"name": str(name), **pose_attr(np.asarray(M, float))})
        ET.SubElement(frame, "inertial", massless)
        body(frame, "base", None, np.eye(4))
    equality = ET.SubElement(root, "equality")
    site_parent = {j.child: j.parent for j in robot.joints if j.kind == "fixed"}
    for a, b in robot.closures:
        b1, b2 = site_parent[b], site_parent[a]
        rel = se3_inv(Wall[b1]) @ Wall[b2]
        ET.SubElement(equality, "weld", name=a.replace("_A", ""), body1=str(b1), body2=str(b2),
                      relpose=f"{_fs(rel[:3, 3])} {_fs(matrix_quat(rel[:3, :3]))}", solref=_fs(WELD_SOLREF), solimp=_fs(WELD_SOLIMP))
    if servos:
        actuator = ET.SubElement(root, "actuator")
        for a in servos:
            ET.SubElement(actuator, "plugin", name=a, joint=a, plugin="mujoco.pid", instance=f"pid_{a}", actdim="1")
    if qpos is not None:
        unknown = set(qpos) - set(order)
        if unknown:
            raise InputError(f"keyframe: no joint named {min(unknown)!r} in the robot")
        ET.SubElement(ET.SubElement(root, "keyframe"), "key", name="pose", qpos=_fs(float(qpos.get(n, 0.0)) for n in order))
    return _document(root, [f"Generated by spr3pin, the MJCF twin of {robot.name}.urdf; do not edit. qpos0 = the reference configuration."])

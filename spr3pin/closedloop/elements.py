"""A robot description as plain data: one dataclass per URDF element, the tree with its loop closures,
and the insertion of extra (virtual, spring) joints into a chain. Generic: knows no machine.

Inserting extra joints (:func:`insert_joints`) at a location given by an existing joint ``J`` and a side:

* ``"after"`` J: the new joints sit in J's joint frame, i.e. the frame of the link J moves; they require
  zero offsets, so that the moved link keeps its frame.
* ``"before"`` J: the axes of J's parent link at J's origin; offsets (``xyz``, ``rpy``) are allowed.

New links carry ``spec.inertial`` (default: ``AUX_MASS`` at the new joint's origin). Every original link
keeps its frame at the reference configuration, so the extra joints at zero leave the tree's geometry as it
was. The new joints are marked ``virtual``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from ..errors import InputError

__all__ = ["AUX_INERTIA", "AUX_MASS", "Description", "ExtraJoint", "Inertial", "Joint", "JointKind", "Link", "Visual", "insert_joints", "matrix_quat", "matrix_rpy", "rpy_matrix", "se3", "se3_inv"]

AUX_MASS = 1e-3  # kg: the default mass of auxiliary links, so that the mass matrix is regular
AUX_INERTIA = 1e-6  # kg m^2
JointKind = Literal["revolute", "prismatic", "fixed"]


@dataclass
class Inertial:
    """Mass (kg), centre of mass (m) and inertia about it (kg m^2), both in the link frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @staticmethod
    def point(mass: float, com: Sequence[float] = (0.0, 0.0, 0.0), inertia: float = AUX_INERTIA) -> Inertial:
        return Inertial(float(mass), np.asarray(com, float), inertia * np.eye(3))


@dataclass
class Visual:
    """A primitive in the link frame: box (size = full extents), cylinder (radius, length; along z) or
    sphere (radius); ``origin`` is its 4x4 placement in the link frame."""

    shape: Literal["box", "cylinder", "sphere"]
    size: tuple[float, ...]
    origin: np.ndarray
    material: str


@dataclass
class Link:
    name: str
    inertial: Inertial | None = None
    visuals: list[Visual] = field(default_factory=list)


@dataclass
class Joint:
    """A joint of the tree. ``origin``: 4x4 placement of the joint frame in the parent link frame (at
    zero joint value the child link frame is the joint frame); ``axis`` in the joint frame."""

    name: str
    kind: JointKind
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    lower: float = 0.0
    upper: float = 0.0
    virtual: bool = False
    stiffness: float = 0.0  # MJCF only: a spring -stiffness (q - springref) (N/m or N m/rad)
    damping: float = 0.0  # MJCF only: -damping dq/dt (N s/m or N m s/rad)
    springref: float = 0.0  # MJCF only: the spring's rest value (m or rad)


@dataclass
class Description:
    """The tree, its loop closures and the reference data; serialised by
    :func:`spr3pin.closedloop.writers.urdf_text`, ``mjcf_text`` and ``closures_text``."""

    name: str
    links: dict[str, Link]
    joints: list[Joint]
    closures: list[tuple[str, str]]  # (limb-side frame, platform-side frame), 6D
    actuated: list[str]
    reference_pose: np.ndarray
    reference_lengths: np.ndarray
    gravity: np.ndarray
    tool_frame: str = "tool"
    materials: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)  # name -> rgba
    #: the frame of the description's numbers (the base link's axes: placements, reference pose, gravity) as a
    #: named frame of the files' z-up world: (name, 4x4 placement in the world); the files then hold a link
    #: ``world`` -> fixed joint ``world_to_<name>`` -> link ``<name>`` -> fixed joint ``<name>_to_base`` -> ``base``
    #: and the gravity in world axes (:mod:`spr3pin.closedloop.writers`). None: the base link is the world.
    world_frame: tuple[str, np.ndarray] | None = None

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise InputError(f"no joint named {name!r} in the robot")

    def world_gravity(self) -> np.ndarray:
        """The gravity in the files' world axes: R g (R the rotation of :attr:`world_frame`), else ``gravity``."""
        g = np.asarray(self.gravity, float)
        return g if self.world_frame is None else np.asarray(self.world_frame[1], float)[:3, :3] @ g

    def world_frames(self) -> dict[str, np.ndarray]:
        """4x4 placement in the base link's frame ({R} of the 3-SPR) of every link frame at zero joint values (the
        reference pose)."""
        out = {"base": np.eye(4)}
        pending = list(self.joints)
        while pending:
            rest = []
            for j in pending:
                if j.parent in out:
                    out[j.child] = out[j.parent] @ j.origin
                else:
                    rest.append(j)
            if len(rest) == len(pending):
                raise InputError("the joints do not form a tree rooted at 'base'")
            pending = rest
        return out


@dataclass(frozen=True)
class ExtraJoint:
    """An extra (e.g. virtual spring) joint to insert into a limb's chain (see the module docstring).

    ``axis``, ``xyz`` and ``rpy`` are in the location frame; ``limit`` is the symmetric joint range;
    ``inertial`` is the new link's (default: ``AUX_MASS`` at the joint origin)."""

    name: str
    kind: Literal["revolute", "prismatic"]
    axis: tuple[float, float, float]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    limit: float = 0.1
    inertial: Inertial | None = None


def se3(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.zeros(np.broadcast_shapes(R.shape[:-2], p.shape[:-1]) + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def se3_inv(T: np.ndarray) -> np.ndarray:
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    return se3(R, -np.einsum("...ij,...j->...i", R, T[..., :3, 3]))


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll) (Pinocchio's ``pin.rpy.rpyToMatrix``)."""
    r, p, y = (float(v) for v in rpy)
    return np.array(pin.rpy.rpyToMatrix(r, p, y))


#: |angle + pi| below which :func:`matrix_rpy` returns +pi, and |w| below which :func:`matrix_quat` takes the
#: sign from x, y, z: round-off of an orthonormal matrix's entries is ~1e-16, a real angle or component this
#: close to the branch is not written differently by the files' 12 digits
BRANCH_TOL = 1e-12


def _angle(a: float) -> float:
    """An atan2 angle in (-pi, pi]: -pi (a round-off's sign away from +pi) is returned as +pi."""
    return math.pi if a < -math.pi + BRANCH_TOL else a


def matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_matrix` (pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi]: an angle at the
    +-pi branch is +pi whatever the sign of a round-off, so that the text written is the same on every CPU).
    Pinocchio's ``pin.rpy.matrixToRpy``, except at gimbal lock (cos(pitch) < 1e-9), where roll and yaw are not
    unique: there everything is put in yaw (roll 0), the files' convention (Pinocchio may give (pi, pi/2, pi)
    for the rotation written (0, pi/2, 0))."""
    R = np.asarray(R, float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.cos(pitch) < 1e-9:  # gimbal lock: put everything in yaw
        return 0.0, pitch, _angle(math.atan2(-R[0, 1], R[1, 1]))
    r, p, y = (float(v) for v in pin.rpy.matrixToRpy(R))
    return _angle(r), p, _angle(y)


def matrix_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Pinocchio's ``pin.Quaternion``), w >= 0; for a
    half-turn (|w| a round-off) the first of x, y, z that is not a round-off is >= 0 instead, so that q and -q,
    the same rotation, are not chosen by the sign of a round-off."""
    quat = pin.Quaternion(np.asarray(R, float)).normalized()
    q = np.array([quat.w, quat.x, quat.y, quat.z])
    lead = next((c for c in q if abs(c) > BRANCH_TOL), q[0])
    if lead < 0:
        q = -q
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])


def insert_joints(
    robot: Description,
    at: str,
    side: Literal["before", "after"],
    specs: Sequence[ExtraJoint],
    *,
    aux_mass: float = AUX_MASS,
    aux_inertia: float = AUX_INERTIA,
) -> Description:
    """A copy of ``robot`` with the joints ``specs`` inserted before or after joint ``at`` (in order,
    the first next to ``at``'s parent side); every existing link keeps its frame. Location frame: ``"after"``: the joint frame
    of ``at`` (= its child link's frame); ``"before"``: the axes of ``at``'s parent link at ``at``'s
    origin. New link ``<spec.name>_link`` per joint (and ``<first.name>_parent`` for ``"after"``)."""
    if side not in ("before", "after"):
        raise InputError(f"side must be 'before' or 'after', got {side!r}")
    robot = copy.deepcopy(robot)
    target = robot.joint(at)
    if target.kind == "fixed":
        raise InputError(f"cannot insert joints at the fixed joint {at!r}")
    names = {j.name for j in robot.joints} | set(robot.links)
    for s in specs:
        if s.name in names or f"{s.name}_link" in names:
            raise InputError(f"joint or link name {s.name!r} exists already")
        if s.kind not in ("revolute", "prismatic"):
            raise InputError(f"extra joint {s.name!r}: kind must be revolute or prismatic")
        if side == "after" and (any(s.xyz) or any(s.rpy)):
            raise InputError(f"extra joint {s.name!r}: joints inserted 'after' {at} cannot have an offset")
        if not np.linalg.norm(s.axis) > 0:
            raise InputError(f"extra joint {s.name!r}: zero axis")
        names |= {s.name, f"{s.name}_link"}
    Wall = robot.world_frames()
    W_joint = Wall[target.parent] @ target.origin  # the joint frame of `at` at zero
    # location frame: "after": the joint frame; "before": the parent link's axes at the joint origin
    W_loc = W_joint if side == "after" else Wall[target.parent] @ se3(np.eye(3), target.origin[:3, 3])
    offs = [se3(rpy_matrix(s.rpy), np.asarray(s.xyz, float)) for s in specs]
    new_joints: list[Joint] = []
    if side == "before":
        parent, W_parent = target.parent, Wall[target.parent]
        for s, off in zip(specs, offs):
            W_new = W_loc @ off
            lname = f"{s.name}_link"
            new_joints.append(_extra_joint(s, parent, lname, se3_inv(W_parent) @ W_new))
            robot.links[lname] = Link(lname, copy.deepcopy(s.inertial) or Inertial.point(aux_mass, inertia=aux_inertia))
            parent, W_parent = lname, W_new
        target.origin = se3_inv(W_parent) @ W_joint
        target.parent = parent
        k = robot.joints.index(target)
        robot.joints[k:k] = new_joints
    else:
        child = target.child
        links = [f"{specs[0].name}_parent"] + [f"{sp.name}_link" for sp in specs[:-1]] + [child] if specs else [child]
        if specs and links[0] in names:
            raise InputError(f"link name {links[0]!r} exists already")
        for n_, sp in enumerate(specs):
            new_joints.append(_extra_joint(sp, links[n_], links[n_ + 1], np.eye(4)))
        for n_, lname in enumerate(links[:-1]):
            src = specs[n_ - 1].inertial if n_ > 0 else None
            robot.links[lname] = Link(lname, copy.deepcopy(src) or Inertial.point(aux_mass, inertia=aux_inertia))
        target.child = links[0]
        k = robot.joints.index(target)
        robot.joints[k + 1:k + 1] = new_joints
    return robot


def _extra_joint(s: ExtraJoint, parent: str, child: str, origin: np.ndarray) -> Joint:
    ax = np.asarray(s.axis, float)
    return Joint(s.name, s.kind, parent, child, origin, ax / np.linalg.norm(ax), -s.limit, s.limit, virtual=True)

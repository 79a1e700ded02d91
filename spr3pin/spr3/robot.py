"""The 3-SPR as a URDF tree plus loop closures, and its MJCF twin, generated from the parameters.

The tree is a :class:`spr3pin.closedloop.elements.Description`; the text is written by
:mod:`spr3pin.closedloop.writers`.

Files (``write(params, out_dir)``): ``spr3.urdf`` (the kinematic tree), ``spr3.closures.yaml`` (the loop
closures in the keys of Gepetto's "extended URDF": ``closed_loop``, ``type``, ``name_mot``, plus the
reference pose) and ``spr3.xml`` (an MJCF twin whose loops are closed by ``<weld>`` equalities).

Reference configuration
    The tree is written at configuration (1), r = (0, -f, H + h/2), which is also the centre of the
    task workspace's axis at mid-height. **All joint values are zero there**: the zero configuration of
    every tool (Pinocchio's ``neutral``, yourdfpy's zero, MuJoCo's ``qpos0``) is the assembled
    mechanism at configuration (1). A limb length is ``q_i = q_ref,i + q[p_i]`` (``q_ref`` in the
    closure file, ``reference_lengths``).

Tree (per limb i = 1, 2, 3; every frame at the reference pose is the closed form's, Eqs. 2-8)
    ``world`` (z up, gravity -z: REP-103) -> fixed ``world_to_paper_R`` -> ``paper_R`` (the paper's {R}, y up:
    :data:`PAPER_FRAME`, :data:`PAPER_IN_WORLD`) -> fixed ``paper_R_to_base`` -> ``base`` (the base frame {R})
    -> ``limb<i>_s1`` revolute about s1 (fixed in the base) -> ``limb<i>_fork`` (frame {R1,i} at B_i)
    -> ``limb<i>_s2`` revolute about s2 -> ``limb<i>_block`` (frame {R2,i} at B_i)
    -> ``limb<i>_s3`` revolute about s3 = s4 -> ``limb<i>_carriage`` (frame {R3,i} = {R4,i} at B_i)
    -> ``limb<i>_p`` prismatic along s4 (actuated) -> ``limb<i>_body`` (frame {R5,i}: axes of {R4,i}, origin A_i)
    -> ``limb<i>_r`` revolute about s5 -> ``platform`` (limb 1; frame at A_1, axes of {R'} = [u v w])
    or ``limb<i>_tip`` (limbs 2, 3; frame at A_i, axes of {R'}).
    The S joint's body frames {R_j,i} are those of :func:`spr3pin.spr3.components.s_joint_frames` in the settled
    reading (x1 = s1, y1 = s2; y2 = s2, z2 = s3; {R3} = {R4} = [n, s5, s4]), so the revolute axes are
    x, y, z of their joint frames. Since each joint frame is attached to the link it moves, the frames
    stay equal to the paper's {R_j,i} at *every* assembled pose (s1 fixed in the base, s2 on the fork,
    s3 = s4 on the carriage); the tests check this over the workspace. (The ``"r4"`` reading, all three
    frames = {R4}, is not body-fixed and is not used for the tree.)
    Fixed frames: ``closure<k>_A`` on ``limb<k>_tip`` and ``closure<k>_B`` on ``platform`` (k = 2, 3;
    they coincide in every assembled configuration: 6D closures), ``tool`` at P and
    ``platform_centre`` at O' (axes of {R'}).

Masses (Table 6)
    ``limb<i>_body``: m_L at G_i = A_i - l_L s4 + t n_i. Inertia (not in the paper, statics does not
    depend on it): a thin-walled tube of radius t and length 2 l_L centred at G_i (the length over
    which the self-weight reading spreads the limb's weight): I_xx = I_yy = m_L (t^2/2 + (2 l_L)^2/12),
    I_zz = m_L t^2 in the limb axes [n, s5, s4], times ``params.inertia.limb``.
    ``platform``: m_P at G0 (r_G0 in {R'}); inertia of a solid cylinder of radius a1 and height e along w,
    I_uu = I_vv = m (3 a1^2 + e^2) / 12, I_ww = m a1^2 / 2, times ``params.inertia.platform``.
    Only the modes (:mod:`spr3pin.spr3.modes`) depend on these inertias.
    Auxiliary links (fork, block, carriage and the R-joint tips of limbs 2 and 3) are solid steel parts
    sized from Tables 1 and 6 (:func:`aux_inertials`: 2.2 kg cubes for fork and block, the 9.1 kg nut
    housing, 5.8 kg R-joint housings for the tips), so that every tool gets a well-conditioned mass
    matrix (MuJoCo's welds need real inertias on the bodies they hold). ``aux_mass=<kg>`` gives point
    masses instead (``aux_inertia`` on the diagonal; 0: massless). *Effect on gravity: none.* The fork,
    block and carriage have their centre of mass at B_i, which no motion of the mechanism moves, so their
    weight does no virtual work; the two tips are welded to the platform, and the platform carries m_P
    minus the tips with its centre of mass shifted so that platform and tips together weigh exactly m_P
    at G0. The generalized gravity of the closed loop (actuator forces, reactions at B_i) is therefore
    that of the paper's masses, for any auxiliary masses; ``tests/spr3/test_model.py`` checks it against
    aux_mass = 0.

MJCF twin (:func:`spr3pin.closedloop.writers.mjcf_text`)
    The same bodies, joints and inertias, loops closed by stiff ``<weld>`` equalities (body1 the
    platform), PID position servos (``mujoco.pid``) on the three actuators; ``scripts/mujoco_twin.py`` measures the welds
    under gravity. :mod:`spr3pin.spr3.springtwin` writes the twin with the lumped springs instead of servos.

Inserting extra (virtual, spring) joints
    Build the tree with :func:`build_robot`, then call :func:`insert_joints` (or pass ``extra=`` to
    :func:`build_robot`, :func:`files`, :func:`write` or :func:`spr3pin.spr3.model.build`) with a list of
    :class:`ExtraJoint` at a location given by an existing joint and a side::

        X = ExtraJoint
        extra = [("limb2_s1", "after", [X("k2_s1_x", "prismatic", (1, 0, 0)), X("k2_s1_y", "prismatic", (0, 1, 0))]),
                 ("limb2_r", "before", [X("k2_r_ax", "revolute", (1, 0, 0))])]
        robot = build_robot(params, extra=extra)

    Location frame (the spec's ``axis``, ``xyz`` and ``rpy`` are in it), at the reference pose:

    * ``"after"`` joint J: J's joint frame, i.e. the frame of the link J moves. ``after limb<i>_s1``,
      ``_s2``, ``_s3``: {R1,i}, {R2,i}, {R3,i} = {R4,i} at B_i (the S joint's body frames, where Table 3's
      compliances live); ``after limb<i>_p``: {R5,i} at A_i, between the actuator and the limb body
      (the limb body's mass is carried after the new joints); ``after limb<i>_r``: axes of {R'} at A_i,
      between the R joint and the platform (limb 1) or the tip (limbs 2, 3).
    * ``"before"`` joint J: the axes of J's parent link at J's origin. ``before limb<i>_s1``: the base
      axes at B_i; ``before limb<i>_r``: {R5,i} at A_i (on the limb body); ``before limb<i>_p``: {R4,i}
      axes at A_i on the carriage. ``"before"`` allows offsets, e.g. ``before limb<i>_r`` with
      ``xyz=(0, 0, -x)`` puts the joint x from A_i towards B_i (a joint inside the limb body).
      ``"after"`` requires zero offsets (so that the moved link keeps its frame).

    New links carry ``spec.inertial`` (default: ``AUX_MASS`` at the new joint's origin: its weight is
    part of the loads the new joints carry; away from B_i it also loads the actuators). Every original
    link keeps its frame at the reference pose, so :func:`joint_values` (the closed-form seed) holds with the extra joints at zero.
    The extra joints are listed under ``name_virtual`` in the closure file (:mod:`spr3pin.spr3.model` holds
    them at their values when it assembles a pose and reports their generalized forces in the statics).
    Links and inertials of a :class:`Description` are plain dataclasses: a caller may also edit them (e.g.
    split the limb body's mass over segments) before :func:`urdf_text` / :func:`mjcf_text`.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from ..closedloop.elements import (
    AUX_INERTIA,
    AUX_MASS,
    Description,
    ExtraJoint,
    Inertial,
    Joint,
    JointKind,
    Link,
    Visual,
    insert_joints,
    se3,
    se3_inv,
)
from ..closedloop.writers import closures_text, mjcf_text, urdf_text
from ..errors import InputError
from ..io import write_text_atomic
from .components import s_joint_frames
from .kinematics import Kinematics, inverse_kinematics, platform_points
from .params import Params, paper_params

__all__ = ["CLOSURES_NAME", "LIMBS", "LIMB_JOINTS", "MATERIALS", "MJCF_NAME", "PAPER_FRAME", "PAPER_IN_WORLD", "REVOLUTE_RANGE", "STEEL_DENSITY", "TOOL_FRAME", "URDF_NAME", "aux_inertials", "build_robot", "closure_frames", "files", "joint_name", "joint_values", "link_frames", "reference_pose", "write"]

URDF_NAME = "spr3.urdf"
CLOSURES_NAME = "spr3.closures.yaml"
MJCF_NAME = "spr3.xml"

LIMBS = (1, 2, 3)
#: The five joints of a limb, base to platform.
LIMB_JOINTS = ("s1", "s2", "s3", "p", "r")
TOOL_FRAME = "tool"
#: the paper's base frame {R} (y up) as a named frame of the files' z-up world (REP-103: gravity -z): the
#: cyclic relabelling world (x, y, z) = {R} (z, x, y) (a rotation of 120 deg about (1, 1, 1), rpy (pi/2, 0, pi/2)):
#: {R}'s y (up) is the world's z, the tool's direction z_R (from the base towards the workspace) the world's x
#: (REP-103's "forward"), and every coordinate keeps its sign; the origin is O of {R}
PAPER_FRAME = "paper_R"
PAPER_IN_WORLD = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
REVOLUTE_RANGE = math.pi  # joint limits of the passive revolute joints about the reference (rad)
STEEL_DENSITY = 7850.0  # kg/m^3, the auxiliary parts of :func:`aux_inertials`


def joint_name(limb: int, joint: str) -> str:
    """Name of joint ``joint`` (one of :data:`LIMB_JOINTS`) of limb ``limb`` (1-3), e.g. ``limb2_s1``."""
    return f"limb{limb}_{joint}"


def closure_frames(limb: int) -> tuple[str, str]:
    """Names of the two frames of the loop closed at limb ``limb`` (2 or 3): (limb side, platform side)."""
    return f"closure{limb}_A", f"closure{limb}_B"


def reference_pose(params: Params) -> np.ndarray:
    """The pose at which the tree is written: configuration (1), r = (0, -f, H + h/2) (m)."""
    w = params.workspace
    return np.array([0.0, -w.f, w.H + w.h / 2])


# -------------------------------------------------------------------------------------------- maths


def _frame_from_z(z: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``z`` (for cylinders)."""
    z = z / np.linalg.norm(z)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=-1)


def _frame_from_x(x: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    x = x / np.linalg.norm(x)
    y = np.cross(z_hint, x)
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=-1)


# ------------------------------------------------------------------------------ frames of the links


def link_frames(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """(N, 4, 4) placements in {R} of the original link frames at the closed-form poses ``kin``.

    Fork/block/carriage: {R1,i}, {R2,i}, {R3,i} = {R4,i} at B_i (settled reading of
    :func:`spr3pin.spr3.components.s_joint_frames`); limb body: axes of {R4,i} at A_i; platform: axes of {R'} at
    A_1; tips: axes of {R'} at A_i.
    """
    settled = params if params.readings.s_joint_frames == "settled" else params.replace(readings__s_joint_frames="settled")
    F = s_joint_frames(settled, kin)  # (N, limb, j, 3, 3)
    n = kin.size
    B = np.broadcast_to(kin.b, (n, 3, 3))
    A = kin.A
    out = {"base": np.broadcast_to(np.eye(4), (n, 4, 4)).copy()}
    for k, i in enumerate(LIMBS):
        out[f"limb{i}_fork"] = se3(F[:, k, 0], B[:, k])
        out[f"limb{i}_block"] = se3(F[:, k, 1], B[:, k])
        out[f"limb{i}_carriage"] = se3(F[:, k, 2], B[:, k])
        out[f"limb{i}_body"] = se3(kin.frame4[:, k], A[:, k])
        out["platform" if i == 1 else f"limb{i}_tip"] = se3(kin.R, A[:, k])
    return out


def _chain(i: int) -> list[tuple[str, str, str, JointKind]]:
    """(joint, parent link, child link, kind) of limb i's original chain."""
    last = "platform" if i == 1 else f"limb{i}_tip"
    return [
        (joint_name(i, "s1"), "base", f"limb{i}_fork", "revolute"),
        (joint_name(i, "s2"), f"limb{i}_fork", f"limb{i}_block", "revolute"),
        (joint_name(i, "s3"), f"limb{i}_block", f"limb{i}_carriage", "revolute"),
        (joint_name(i, "p"), f"limb{i}_carriage", f"limb{i}_body", "prismatic"),
        (joint_name(i, "r"), f"limb{i}_body", last, "revolute"),
    ]


def _joint_axes_world(kin: Kinematics) -> dict[str, np.ndarray]:
    """(N, 3) world axis of every original moving joint at the poses ``kin``."""
    out = {}
    for k, i in enumerate(LIMBS):
        for name, ax in zip(LIMB_JOINTS, (kin.s1, kin.s2, kin.s3, kin.s4, kin.s5)):
            out[joint_name(i, name)] = ax[:, k]
    return out


@functools.lru_cache(maxsize=16)
def _joint_origins(params: Params) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """joint -> (origin O_j in the parent link frame, axis in the child frame) of the tree's original
    joints, from the reference pose (cached per parameter set; read only)."""
    ref = inverse_kinematics(params, reference_pose(params))
    W0 = {k: v[0] for k, v in link_frames(params, ref).items()}
    axes0 = _joint_axes_world(ref)
    return {jname: (se3_inv(W0[parent]) @ W0[child], W0[child][:3, :3].T @ axes0[jname][0])
            for i in LIMBS for jname, parent, child, _ in _chain(i)}


def joint_values(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """(N,) value of every original joint of the tree at the closed-form poses ``kin`` (the seed of the
    model's Newton): W_child = W_parent O_j exp(theta axis) with O_j the joint origin of the tree.
    Extra joints inserted by :func:`insert_joints` are zero at these values."""
    origins = _joint_origins(params)
    W = link_frames(params, kin)
    out = {}
    for i in LIMBS:
        for jname, parent, child, kind in _chain(i):
            origin, a = origins[jname]
            rel = se3_inv(W[parent] @ origin) @ W[child]
            if kind == "prismatic":
                out[jname] = rel[:, :3, 3] @ a
            else:
                Rr = rel[:, :3, :3]
                vee = 0.5 * np.stack([Rr[:, 2, 1] - Rr[:, 1, 2], Rr[:, 0, 2] - Rr[:, 2, 0], Rr[:, 1, 0] - Rr[:, 0, 1]], axis=-1)
                out[jname] = np.arctan2(vee @ a, 0.5 * (np.trace(Rr, axis1=1, axis2=2) - 1.0))
    return out


# ------------------------------------------------------------------------------------------ visuals

MATERIALS = {
    "base": (0.45, 0.47, 0.50, 1.0),
    "fork": (0.85, 0.55, 0.15, 1.0),
    "block": (0.95, 0.75, 0.25, 1.0),
    "carriage": (0.25, 0.40, 0.70, 1.0),
    "limb": (0.70, 0.72, 0.75, 1.0),
    "motor": (0.15, 0.15, 0.18, 1.0),
    "rjoint": (0.85, 0.30, 0.20, 1.0),
    "platform": (0.30, 0.60, 0.35, 1.0),
    "spindle": (0.80, 0.80, 0.85, 1.0),
}


def _sizes(params: Params) -> dict[str, float]:
    """Visual dimensions, all proportional to Table 1/6 data (m)."""
    g, m = params.geometry, params.mass
    return {
        "tube_r": 0.5 * m.t,  # limb tube radius
        "housing_r": 0.8 * m.t,  # carriage (nut housing) radius
        "housing_len": 0.5 * g.a2,
        "joint_r": 0.35 * m.t,  # pins of the S and R joints
        "block": 0.9 * m.t,  # S joint block edge
        "fork_gap": 0.7 * m.t,  # half distance between the fork prongs
        "beam": 0.1 * g.b2,  # base beam width
        "plate": 0.25 * g.a2,  # platform beam width
        "spindle_r": 0.15 * g.a2,
    }


def _visuals(params: Params, W: dict[str, np.ndarray], kin: Kinematics) -> dict[str, list[Visual]]:
    s, g, m = _sizes(params), params.geometry, params.mass
    I3 = np.eye(3)
    out: dict[str, list[Visual]] = {name: [] for name in W}

    def put(link: str, shape: Literal["box", "cylinder", "sphere"], size: tuple[float, ...], R_world: np.ndarray,
            p_world: np.ndarray, mat: str) -> None:
        T = se3_inv(W[link]) @ se3(R_world, p_world)
        out[link].append(Visual(shape, tuple(float(v) for v in size), T, mat))

    zhat = I3[:, 2]
    for k, i in enumerate(LIMBS):
        B = kin.b[k]
        s1, s4 = kin.s1[0, k], kin.s4[0, k]
        # base: a beam from O to B_i, behind the base plane, and the canted seat normal to s1
        arm = B.copy()
        put("base", "box", (float(np.linalg.norm(arm)), s["beam"], 0.5 * s["beam"]), _frame_from_x(arm, zhat), 0.5 * arm - 0.75 * s["beam"] * zhat, "base")
        seat = _frame_from_x(s1, zhat if abs(s1 @ zhat) < 0.9 else I3[:, 1])
        put("base", "box", (0.5 * s["beam"], 2.4 * s["fork_gap"], 2.4 * s["fork_gap"]), seat, B - (s["fork_gap"] + 0.75 * s["beam"]) * s1, "base")
        # fork: bearing along s1, two prongs at +-y1 carrying the s2 pin
        Wf = W[f"limb{i}_fork"]
        Rf = Wf[:3, :3]
        put(f"limb{i}_fork", "cylinder", (s["joint_r"], 0.5 * s["beam"]), Rf @ _frame_from_z(I3[:, 0]), B - (s["fork_gap"] + 0.25 * s["beam"]) * s1, "fork")
        for sign in (1.0, -1.0):
            put(f"limb{i}_fork", "box", (s["fork_gap"] + 0.5 * s["joint_r"], 0.4 * s["joint_r"], 1.2 * s["joint_r"]), Rf,
                B + Rf @ np.array([-0.5 * s["fork_gap"], sign * s["fork_gap"], 0.0]), "fork")
        # block: a cube at B with the s2 pin through it
        Rb = W[f"limb{i}_block"][:3, :3]
        put(f"limb{i}_block", "box", (s["block"],) * 3, Rb, B, "block")
        put(f"limb{i}_block", "cylinder", (0.5 * s["joint_r"], 2 * s["fork_gap"]), Rb @ _frame_from_z(I3[:, 1]), B, "block")
        # carriage: the nut housing along s4, centred at B
        Rc = W[f"limb{i}_carriage"][:3, :3]
        put(f"limb{i}_carriage", "cylinder", (s["housing_r"], s["housing_len"]), Rc, B, "carriage")
        # limb body: tube from A back 2 l_L along -s4, motor at its end, offset t along n
        Wl = W[f"limb{i}_body"]
        Rl, A = Wl[:3, :3], Wl[:3, 3]
        put(f"limb{i}_body", "cylinder", (s["tube_r"], 2 * m.l_L), Rl, A - m.l_L * s4, "limb")
        put(f"limb{i}_body", "cylinder", (s["housing_r"], 0.2 * m.l_L), Rl, A - 2 * m.l_L * s4 + m.t * Rl[:, 0], "motor")
        # R joint: pin along s5 at A (on the limb body), and the platform's clevis
        s5 = kin.s5[0, k]
        put(f"limb{i}_body", "cylinder", (s["joint_r"], 2.2 * s["joint_r"] + s["tube_r"]), _frame_from_z(s5), A, "rjoint")
        last = "platform" if i == 1 else f"limb{i}_tip"
        put(last, "sphere", (1.1 * s["joint_r"],), I3, A, "rjoint")
    # platform: three beams A_i A_j and the spindle stub from O' to P along w
    A = kin.A[0]
    w = kin.R[0][:, 2]
    for a, b in ((0, 1), (1, 2), (2, 0)):
        e = A[b] - A[a]
        put("platform", "box", (float(np.linalg.norm(e)), s["plate"], 0.4 * s["plate"]), _frame_from_x(e, w), 0.5 * (A[a] + A[b]), "platform")
    v = kin.R[0][:, 1]
    Op = kin.r[0] + g.d * v - g.e * w  # O' = P + d v - e w (Eq. 3)
    put("platform", "cylinder", (s["spindle_r"], g.e), kin.R[0], Op - g.d * v + 0.5 * g.e * w, "spindle")
    put("platform", "cylinder", (0.3 * s["spindle_r"], 0.1 * g.e), kin.R[0], kin.r[0] - 0.05 * g.e * w, "spindle")
    return out


# ----------------------------------------------------------------------------------------- the tree


def _solid_cylinder(mass: float, radius: float, length: float, axis: np.ndarray) -> np.ndarray:
    """Inertia about the centre of a solid cylinder along the unit vector ``axis`` (kg m^2)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    i_ax, i_perp = mass * radius**2 / 2, mass * (3 * radius**2 + length**2) / 12
    return i_perp * (np.eye(3) - np.outer(a, a)) + i_ax * np.outer(a, a)


def aux_inertials(params: Params, kin: Kinematics | None = None) -> dict[str, Inertial]:
    """The auxiliary links as solid steel parts (:data:`STEEL_DENSITY`) sized from Tables 1 and 6, in the link
    frames (the frames of :func:`link_frames` at the reference pose):

    * ``limb<i>_fork`` and ``limb<i>_block``: a cube of edge 0.9 t centred at B_i (I = m a^2 / 6);
    * ``limb<i>_carriage``: the nut housing, a cylinder of radius 0.8 t and length a2 / 2 along s4, at B_i;
    * ``limb<i>_tip`` (i = 2, 3): the platform half of the R joint, a cylinder of radius 0.7 t and length
      1.27 t (the pin's, 2.2 x 0.35 t + 0.5 t) along s5, centred at A_i.

    Their weight does no work (module docstring): the S-joint parts have their centre at B_i, the tips are
    taken off the platform's mass."""
    kin = kin if kin is not None else inverse_kinematics(params, reference_pose(params))
    s = _sizes(params)
    rho = STEEL_DENSITY
    a = s["block"]
    m_cube = rho * a**3
    r_h, l_h = s["housing_r"], s["housing_len"]
    m_h = rho * math.pi * r_h**2 * l_h
    r_t, l_t = 2 * s["joint_r"], 2.2 * s["joint_r"] + s["tube_r"]
    m_t = rho * math.pi * r_t**2 * l_t
    out = {}
    for k, i in enumerate(LIMBS):
        out[f"limb{i}_fork"] = Inertial(m_cube, np.zeros(3), m_cube * a**2 / 6 * np.eye(3))
        out[f"limb{i}_block"] = Inertial(m_cube, np.zeros(3), m_cube * a**2 / 6 * np.eye(3))
        out[f"limb{i}_carriage"] = Inertial(m_h, np.zeros(3), _solid_cylinder(m_h, r_h, l_h, np.array([0.0, 0.0, 1.0])))
        if i != 1:
            s5 = kin.R[0].T @ kin.s5[0, k]  # s5 in the tip frame (axes of {R'})
            out[f"limb{i}_tip"] = Inertial(m_t, np.zeros(3), _solid_cylinder(m_t, r_t, l_t, s5))
    return out


def build_robot(
    params: Params | None = None,
    *,
    aux_mass: float | None = None,
    aux_inertia: float = AUX_INERTIA,
    extra: Iterable[tuple[str, Literal["before", "after"], Sequence[ExtraJoint]]] = (),
) -> Description:
    """The tree at the reference pose (configuration (1)), with ``extra`` = [(joint, "before"|"after",
    [ExtraJoint, ...]), ...] inserted (see :func:`insert_joints`).

    Auxiliary links (fork, block, carriage, tips): ``aux_mass=None`` (default, the written files) the solid
    parts of :func:`aux_inertials`; a number: point masses of ``aux_mass`` kg with ``aux_inertia`` on the
    diagonal (0: massless, as the component route uses). Inserted links default to a point mass of
    ``aux_mass`` (``AUX_MASS`` when None)."""
    params = params or paper_params()
    if not ((aux_mass is None or aux_mass >= 0) and aux_inertia >= 0):
        raise InputError("aux_mass and aux_inertia must be >= 0")
    m, g = params.mass, params.geometry
    pose = reference_pose(params)
    kin = inverse_kinematics(params, pose)
    W = {k: v[0] for k, v in link_frames(params, kin).items()}
    axes = {k: v[0] for k, v in _joint_axes_world(kin).items()}
    vis = _visuals(params, W, kin)
    a0 = platform_points(g)  # a_0i in {R'}
    q_ref = kin.q[0]

    if aux_mass is None:
        aux = aux_inertials(params, kin)
    else:
        aux = {name: Inertial.point(aux_mass, inertia=aux_inertia) for name in W if name not in ("base", "platform") and not name.endswith("_body")}
    base_mass = AUX_MASS if aux_mass is None else max(aux_mass, AUX_MASS)
    links: dict[str, Link] = {"base": Link("base", Inertial.point(base_mass), vis["base"])}  # fixed; MJCF parsers need one
    joints: list[Joint] = []
    # limb body: tube of radius t, length 2 l_L, centred at G_i = A_i - l_L s4 + t n (limb axes [n, s5, s4])
    L = 2 * m.l_L
    I_lb = params.inertia.limb * m.m_L * np.diag([m.t**2 / 2 + L**2 / 12, m.t**2 / 2 + L**2 / 12, m.t**2])
    # platform: solid cylinder radius a1, height e along w; carries m_P minus the tips with the COM shifted so
    # that platform + tips weigh m_P at G0 (tips at A_2, A_3)
    rG0 = np.asarray(m.r_G0) - a0[0]  # G0 in the platform link frame (axes {R'}, origin A_1)
    tips = [aux[f"limb{i}_tip"] for i in (2, 3)]
    m_plat = m.m_P - sum(t.mass for t in tips)
    if m_plat <= 0:
        raise InputError(f"the R-joint tips ({sum(t.mass for t in tips)} kg) are too heavy for the platform mass {m.m_P} kg")
    com_plat = (m.m_P * rG0 - sum(t.mass * (a0[i] - a0[0] + t.com) for t, i in zip(tips, (1, 2)))) / m_plat
    r, h = g.a1, g.e
    I_p = params.inertia.platform * m_plat * np.diag([(3 * r**2 + h**2) / 12, (3 * r**2 + h**2) / 12, r**2 / 2])
    for i in LIMBS:
        for jname, parent, child, kind in _chain(i):
            origin = se3_inv(W[parent]) @ W[child]
            axis = W[child][:3, :3].T @ axes[jname]
            axis = np.where(np.abs(axis) < 1e-14, 0.0, axis)
            if kind == "prismatic":
                lo, hi = params.compliance.L0 - q_ref[i - 1], 2 * m.l_L - q_ref[i - 1]
            else:
                lo, hi = -REVOLUTE_RANGE, REVOLUTE_RANGE
            joints.append(Joint(jname, kind, parent, child, origin, axis, lo, hi))
            if child.endswith("_body"):
                inert = Inertial(m.m_L, np.array([m.t, 0.0, -m.l_L]), I_lb)
            elif child == "platform":
                inert = Inertial(m_plat, com_plat, I_p)
            else:
                inert = copy.deepcopy(aux[child])
            links[child] = Link(child, inert, vis[child])
    # fixed frames
    def fixed(name: str, parent: str, p: np.ndarray) -> None:
        links[name] = Link(name)
        joints.append(Joint(f"{name}_joint", "fixed", parent, name, se3(np.eye(3), p)))

    closures = []
    for i in (2, 3):
        fa, fb = closure_frames(i)
        fixed(fa, f"limb{i}_tip", np.zeros(3))
        fixed(fb, "platform", a0[i - 1] - a0[0])
        closures.append((fa, fb))
    fixed(TOOL_FRAME, "platform", np.array([0.0, -g.d, g.e]) - a0[0])
    fixed("platform_centre", "platform", -a0[0])
    robot = Description(
        name="spr3",
        links=links,
        joints=joints,
        closures=closures,
        actuated=[joint_name(i, "p") for i in LIMBS],
        reference_pose=pose,
        reference_lengths=q_ref.copy(),
        gravity=np.array([0.0, -m.g, 0.0]),
        tool_frame=TOOL_FRAME,
        materials=dict(MATERIALS),
        world_frame=(PAPER_FRAME, PAPER_IN_WORLD.copy()),
    )
    for at, side, specs in extra:
        robot = insert_joints(robot, at, side, specs, aux_mass=AUX_MASS if aux_mass is None else aux_mass, aux_inertia=aux_inertia)
    return robot


def files(params: Params | None = None, **kw) -> dict[str, str]:
    """{file name: text} of the three files (keyword arguments as for :func:`build_robot`)."""
    robot = build_robot(params, **kw)
    return {URDF_NAME: urdf_text(robot), CLOSURES_NAME: closures_text(robot), MJCF_NAME: mjcf_text(robot)}


def write(params: Params | None, out_dir: str | Path, **kw) -> dict[str, Path]:
    """Write ``spr3.urdf``, ``spr3.closures.yaml`` and ``spr3.xml`` into ``out_dir`` (atomically)."""
    out_dir = Path(out_dir)
    return {name: write_text_atomic(out_dir / name, text) for name, text in files(params, **kw).items()}

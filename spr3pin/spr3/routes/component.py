"""The component springs on the URDF model: virtual joints inserted by :mod:`spr3pin.spr3.robot`, one model per pose.

The springs are those of :mod:`spr3pin.spr3.routes.dispatch` (``"component"``, see its docstring), here as extra joints
of the URDF tree (:func:`spr3pin.spr3.robot.build_robot` with ``extra=``), all on massless links
(``aux_mass = 0``: the platform then carries m_P at G0 and no auxiliary mass loads a spring):

* S joint: after each revolute ``limb<i>_s<j>``, three prismatic joints along the axes of {R_j,i} at B_i
  (Tables 3-4; location frame = {R_j,i} itself in the settled reading, the axes of ``readings.s_joint_frames``
  otherwise);
* P joint and limb body: before ``limb<i>_p``, at B_i in the {R4,i} axes, prismatic along y_4 (c_y4y4,P)
  and along z_4 (the limb body's axial c_z4z4,L_body); the actuated joint carries Eq. (32);
* R joint: before ``limb<i>_r``, at A_i in {R5,i}: prismatic along y_5, z_5 and revolute about x_5;
* limb body: a beam of N revolutes about n_i at (k - 1/2) q / N from A_i, inserted before the R joint's
  springs, with the limb mass spread uniformly over [0, 2 l_L] from A_i (offset t n_i; the part beyond
  B_i on the limb body link). The pieces depend on the limb length q of the pose, so the tree is
  generated per pose (the rest of it is the same at every pose).

Each pose is assembled by :func:`spr3pin.spr3.model.assemble` from the closed-form seed (virtual joints at 0);
the statics is that of the in-code route (:func:`spr3pin.spr3.routes.result.pose_statics`), which is the test oracle.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ...closedloop import elements
from ...closedloop import statics as cp
from ...errors import InputError
from .. import model as pm
from .. import robot as robot_mod
from ..components import lbody_compliance, p_joint_axial, s_joint_frames
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import as_wrench
from .result import PinDeflection, PoseSpringModel, collect, pose_statics

_MASSLESS = elements.Inertial.point(0.0, inertia=0.0)
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _prismatic(name: str, axis, xyz=(0.0, 0.0, 0.0)) -> elements.ExtraJoint:
    return elements.ExtraJoint(name, "prismatic", tuple(float(a) for a in axis), xyz=tuple(float(v) for v in xyz), inertial=_MASSLESS)


def spring_joints(params: Params, kin: Kinematics | None = None, idx: int = 0) -> list:
    """The ``extra`` argument of :func:`spr3pin.spr3.robot.build_robot` for the S, P and R joints' springs (module
    docstring). Pose independent in the settled reading (``kin`` unused); with another reading of
    ``readings.s_joint_frames`` the S springs' axes in the link frames are those of pose ``idx`` of ``kin``."""
    q_ref = inverse_kinematics(params, robot_mod.reference_pose(params)).q[0]
    settled = params.readings.s_joint_frames == "settled"
    if not settled:
        Fr = s_joint_frames(params, kin)[idx]  # (limb, j, 3, 3)
        Fs = s_joint_frames(params.replace(readings__s_joint_frames="settled"), kin)[idx]
    out = []
    for k, i in enumerate(robot_mod.LIMBS):
        for j in range(3):
            axes = np.eye(3) if settled else Fs[k, j].T @ Fr[k, j]  # the reading's axes in the link frame {R_j,i}
            out.append((robot_mod.joint_name(i, f"s{j + 1}"), "after",
                        [_prismatic(f"limb{i}_S{j + 1}_t{a}", axes[:, n]) for n, a in enumerate("xyz")]))
        at_b = (0.0, 0.0, -float(q_ref[k]))
        out.append((robot_mod.joint_name(i, "p"), "before",
                    [_prismatic(f"limb{i}_y4", _AXES["y"], at_b), _prismatic(f"limb{i}_body_axial", _AXES["z"], at_b)]))
        out.append((robot_mod.joint_name(i, "r"), "before",
                    [_prismatic(f"limb{i}_R_ty", _AXES["y"]), _prismatic(f"limb{i}_R_tz", _AXES["z"]),
                     elements.ExtraJoint(f"limb{i}_R_rx", "revolute", _AXES["x"], inertial=_MASSLESS)]))
    return out


def beam_joints(params: Params, limb: int, q: float, segments: int) -> list[elements.ExtraJoint]:
    """The N bending revolutes of limb ``limb`` (length q) with their pieces of the limb mass, B end first,
    to insert before ``limb<i>_R_ty`` (location frame {R5,i} at A_i; joint k at xyz = (0, 0, -xi_k))."""
    m = params.mass
    rho = m.m_L / (2.0 * m.l_L)
    xi = (np.arange(segments, 0, -1) - 0.5) * q / segments  # from the B end towards A
    out = []
    for n in range(segments):
        a, b = (xi[n + 1] if n + 1 < segments else 0.0), xi[n]
        com = (m.t, 0.0, -(0.5 * (a + b) - xi[n]))  # in the hinge's frame ({R5} axes at A - xi s4)
        out.append(elements.ExtraJoint(f"limb{limb}_bend{n + 1}", "revolute", _AXES["x"], xyz=(0.0, 0.0, -float(xi[n])),
                                   inertial=elements.Inertial.point(rho * (b - a), com, 1e-6)))
    return out


@lru_cache(maxsize=8)
def _spring_robot(params: Params) -> elements.Description:
    """The tree with the S, P and R springs' joints (settled reading), cached; never modified in place."""
    return robot_mod.build_robot(params, aux_mass=0.0, extra=spring_joints(params))


def robot(params: Params, kin: Kinematics, idx: int, segments: int) -> elements.Description:
    """The tree of pose ``idx``: the spring joints, the beams of its limb lengths and the limb bodies'
    B-end pieces of mass."""
    if params.readings.s_joint_frames == "settled":
        r = _spring_robot(params)
    else:
        r = robot_mod.build_robot(params, aux_mass=0.0, extra=spring_joints(params, kin, idx))
    q = kin.q[idx]
    for k, i in enumerate(robot_mod.LIMBS):
        r = elements.insert_joints(r, f"limb{i}_R_ty", "before", beam_joints(params, i, float(q[k]), segments), aux_mass=0.0)
    for k, i in enumerate(robot_mod.LIMBS):
        r.links[f"limb{i}_body"].inertial = _limb_body_inertial(params, float(q[k]), segments)  # r is a copy
    return r


def _limb_body_inertial(params: Params, q: float, segments: int) -> elements.Inertial:
    """The B-end piece [xi_1, max(2 l_L, q)] of the uniform limb mass, in the limb body frame ({R5} at A)."""
    m = params.mass
    L = 2.0 * m.l_L
    lo = (segments - 0.5) * q / segments
    hi = max(L, q)
    return elements.Inertial.point(m.m_L / L * (hi - lo), (m.t, 0.0, -0.5 * (lo + hi)), 1e-6)


def pose_model(params: Params, kin: Kinematics, idx: int = 0, segments: int = 20) -> PoseSpringModel:
    """The URDF model of pose ``idx`` with the component springs, assembled (q0), as a
    :class:`spr3pin.spr3.routes.result.PoseSpringModel` (the same block names and groups as the in-code route)."""
    if segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")
    m = pm.from_robot(robot(params, kin, idx, segments), params)
    q = kin.q[idx]
    model = m.model
    q0 = pm.assemble(m, kin.r[idx], pm.seed(m, kin, idx))
    c = params.compliance
    cyy = lbody_compliance(params, kin.q)[0][idx]
    EI = q**3 / (3.0 * cyy)
    blocks: list[cp.SpringBlock] = []
    groups: dict[str, dict[str, np.ndarray]] = {}

    def spring(name: str, joints: list[str], C: np.ndarray, group: str) -> None:
        C = np.atleast_2d(np.asarray(C, float))
        blocks.append(cp.SpringBlock(tuple(m.idx_v(j) for j in joints), C, "compliance", name))
        groups[name] = {group: C}

    for k, i in enumerate(robot_mod.LIMBS):
        for j in range(3):
            spring(f"s_joint/limb{i}/R{j + 1}", [f"limb{i}_S{j + 1}_t{a}" for a in "xyz"], c.s_joint[j], "s_joint")
        spring(f"p_joint/limb{i}/axial", [robot_mod.joint_name(i, "p")], p_joint_axial(params, q[k]), "p_joint")
        spring(f"p_joint/limb{i}/lateral", [f"limb{i}_y4"], c.c_y4y4_pjoint, "p_joint")
        spring(f"limb_body/limb{i}/axial", [f"limb{i}_body_axial"], c.c_z4z4_lbody, "limb_body")
        for n in range(segments):
            spring(f"limb_body/limb{i}/bend{n + 1}", [f"limb{i}_bend{n + 1}"], q[k] / segments / EI[k], "limb_body")
        spring(f"r_joint/limb{i}/y5", [f"limb{i}_R_ty"], c.c_y5y5_rjoint, "r_joint")
        spring(f"r_joint/limb{i}/z5", [f"limb{i}_R_tz"], c.c_z5z5_rjoint, "r_joint")
        spring(f"r_joint/limb{i}/x5", [f"limb{i}_R_rx"], c.c_x5a5_rjoint, "r_joint")
    lumped_idx = [m.idx_v(n) for i in robot_mod.LIMBS for n in (robot_mod.joint_name(i, "p"), f"limb{i}_y4")]
    return PoseSpringModel(model=model, q0=q0, constraints=m.constraints, springs=cp.Springs(tuple(blocks)),
                           block_groups=groups, platform_joint=model.getJointId(robot_mod.joint_name(1, "r")),
                           lumped_idx=lumped_idx, frame=robot_mod.TOOL_FRAME, data=m.data)


def deflect(params: Params, poses: object = None, wrench: object = None, *, segments: int = 20,
            kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The component route at N poses (see :func:`spr3pin.spr3.routes.dispatch.pinocchio_deflect`)."""
    if kin is None:
        kin = inverse_kinematics(params, poses)
    wE = as_wrench(wrench, kin.size)
    it = range(kin.size)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="pinocchio (component)", unit="pose", leave=False)
    return collect(kin, "component", [pose_statics(pose_model(params, kin, k, segments), wE[k]) for k in it])

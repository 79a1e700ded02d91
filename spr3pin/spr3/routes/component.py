"""The component springs on the URDF tree: the joints, the blocks and their values, and the per-pose URDF oracle.

The springs are those of :mod:`spr3pin.spr3.routes.oracle` (``"component"``, see its docstring), here as extra joints
of the URDF tree (:func:`spr3pin.spr3.robot.build_robot` with ``extra=``), all on massless links
(``aux_mass = 0``: the platform then carries m_P at G0 and no auxiliary mass loads a spring):

* S joint: after each revolute ``limb<i>_s<j>``, three prismatic joints along the axes of the link frame
  {R_j,i} of the settled reading at B_i carrying the 3x3 compliance C_j of Tables 3-4 expressed in those
  axes (another reading of ``readings.s_joint_frames``: R C_j R^T with R the reading's axes in the link
  frame, a spring value);
* P joint and limb body at B_i, before ``limb<i>_p``, in the {R4,i} axes: prismatic along y_4 (c_y4y4,P);
  then the limb body's coupled spring [[a, c], [c, b]] on prismatic joints along y_4 and z_4
  (``limb<i>_body_y``, ``limb<i>_body_axial``; c = c_y4z4,L_body(q), the split of
  :func:`spr3pin.spr3.components.lbody_split`, the same as the FE model's); the actuated joint carries Eq. (32);
* limb body: a beam of N pieces from B to A: at xi_k = (k - 1/2) q / N from A a bending revolute about n_i
  (compliance (q/N) / EI, EI = q^3 / (3 (c_y4y4,L_body - a))) and an axial prismatic along s_4
  (compliance (q/N) (c_z4z4,L_body - b) / q), the limb mass uniform over [0, 2 l_L] from A (offset t n_i)
  on the pieces between them (the part beyond B on the limb body link);
* R joint: before ``limb<i>_r``, at A_i in {R5,i}: prismatic along y_5, z_5 and revolute about x_5.

What the FE frame (:mod:`spr3pin.fe.opensees`) has and this model leaves out, both immaterial to first order (the
limb is pinned at B and at A about s_5, so neither moves a platform point; measured by
``scripts/compare_routes.py`` with ``extras`` of :func:`spr3pin.spr3.routes.oracle.pose_model`): the beam's bending about s_5 and the
P joint's x_4 spring.

Only the beam depends on the pose (its pieces follow the limb length q). The ``pinocchio-component`` model is
these springs on the generic machine path: the 3-SPR's component machine files
(:func:`spr3pin.spr3.machine_files.component_files`: this module's tree with the beams as a ``[[beam]]`` along
each P joint, laid out per pose by the loader, :mod:`spr3pin.closedloop.beam_layout`) solved by
:func:`spr3pin.spr3.routes.generic.component_deflect`. What stays here is the tree, the blocks' layout and values
and their test oracle: :func:`pose_model` writes the URDF of one pose and :func:`oracle_deflect` solves it per
pose (:func:`spr3pin.spr3.routes.result.pose_statics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from ...closedloop import elements
from ...closedloop import statics as cp
from ...errors import InputError
from ...io import progress as progress_bar
from .. import model as pm
from .. import robot as robot_mod
from ..components import check_screw_length, lbody_split, p_joint_axial, s_joint_frames
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import as_wrench
from .result import PinDeflection, PoseSpringModel, collect, pose_statics

__all__ = ["LEFT_OUT", "PIECE_INERTIA", "Layout", "beam_joints", "check_segments", "layout", "left_out", "oracle_deflect", "pose_model",
           "robot", "s_spring_compliance", "spring_joints", "spring_values"]

_MASSLESS = elements.Inertial.point(0.0, inertia=0.0)
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
#: The rotational inertia of each beam piece (kg m^2; irrelevant to statics, keeps the URDF valid).
PIECE_INERTIA = 1e-6
#: What the component route leaves out by design (printed by the CLI, in its JSON).
LEFT_OUT: dict[str, str] = {
    "beam_bending_about_s5": "the limb body's bending about s5 and the P joint's x4 spring (the FE model has "
    "both): immaterial to first order, the limb being pinned about s5 at A and B (measured in "
    "docs/compliance.md)",
    "beam_discretisation": "the limb body is N rigid pieces with midpoint hinges (error ~1/N^2 against the "
    "continuous beam of the FE model)",
}


def left_out(params: Params) -> dict[str, str]:
    """What the component route leaves out by design, in words (:data:`LEFT_OUT`, and the self-weight reading
    when it is not the uniform load the beam carries)."""
    out = dict(LEFT_OUT)
    if params.readings.self_weight != "uniform":
        out["self_weight_reading"] = (f"readings.self_weight is {params.readings.self_weight!r}, but the beam carries "
                                      "the limb mass uniformly over [0, 2 l_L] (the settled reading)")
    return out


def _prismatic(name: str, axis, xyz=(0.0, 0.0, 0.0)) -> elements.ExtraJoint:
    ax, at = [float(a) for a in axis], [float(v) for v in xyz]
    return elements.ExtraJoint(name, "prismatic", (ax[0], ax[1], ax[2]), xyz=(at[0], at[1], at[2]), inertial=_MASSLESS)


def spring_joints(params: Params) -> list:
    """The ``extra`` argument of :func:`spr3pin.spr3.robot.build_robot` for the S, P, limb-body coupling and R
    joints' springs (module docstring); pose independent."""
    q_ref = inverse_kinematics(params, robot_mod.reference_pose(params)).q[0]
    out = []
    for k, i in enumerate(robot_mod.LIMBS):
        for j in range(3):
            out.append((robot_mod.joint_name(i, f"s{j + 1}"), "after",
                        [_prismatic(f"limb{i}_S{j + 1}_t{a}", _AXES[a]) for a in "xyz"]))
        at_b = (0.0, 0.0, -float(q_ref[k]))
        out.append((robot_mod.joint_name(i, "p"), "before",
                    [_prismatic(f"limb{i}_y4", _AXES["y"], at_b), _prismatic(f"limb{i}_body_y", _AXES["y"], at_b),
                     _prismatic(f"limb{i}_body_axial", _AXES["z"], at_b)]))
        out.append((robot_mod.joint_name(i, "r"), "before",
                    [_prismatic(f"limb{i}_R_ty", _AXES["y"]), _prismatic(f"limb{i}_R_tz", _AXES["z"]),
                     elements.ExtraJoint(f"limb{i}_R_rx", "revolute", _AXES["x"], inertial=_MASSLESS)]))
    return out


def s_spring_compliance(params: Params, kin: Kinematics | None = None) -> np.ndarray:
    """(N, 3, 3, 3, 3) [pose, limb, j]: C_j of Tables 3-4 in the axes of the settled link frame {R_j,i}
    (the frame of the model's S springs): C_j itself in the settled reading, R C_j R^T with R = F_settled^T
    F_reading otherwise (``kin`` needed then)."""
    Cj = np.asarray(params.compliance.s_joint)
    if params.readings.s_joint_frames == "settled":
        n = 1 if kin is None else kin.size
        return np.broadcast_to(Cj, (n, 3, 3, 3, 3)).copy()
    if kin is None:
        raise InputError("the S springs of a non-settled reading depend on the pose: pass kin")
    Fr = s_joint_frames(params, kin)
    Fs = s_joint_frames(params.replace(readings__s_joint_frames="settled"), kin)
    R = np.einsum("nkjab,nkjac->nkjbc", Fs, Fr)  # the reading's axes in the link frame
    return np.einsum("nkjab,jbc,nkjdc->nkjad", R, Cj, R)


def _pieces(params: Params, q: float, segments: int) -> tuple[np.ndarray, float, float, tuple[float, float]]:
    """(xi (N,) hinge positions from A, B end first; mass of a middle piece; mass of the A-end piece;
    (mass, z of the centre) of the B-end piece [xi_1, max(2 l_L, q)] in the limb body frame)."""
    m = params.mass
    L = 2.0 * m.l_L
    rho = m.m_L / L
    h = q / segments
    xi = (np.arange(segments, 0, -1) - 0.5) * h
    lo, hi = xi[0], max(L, q)
    return xi, rho * h, rho * 0.5 * h, (float(rho * (hi - lo)), float(-0.5 * (lo + hi)))


def beam_joints(params: Params, limb: int, q: float, segments: int) -> list[elements.ExtraJoint]:
    """The N bending revolutes and axial prismatics of limb ``limb`` (length q), B end first, the pieces of
    the limb mass on the axial joints' links, to insert before ``limb<i>_R_ty`` (location frame {R5,i} at
    A_i; hinge k at xyz = (0, 0, -xi_k))."""
    m = params.mass
    xi, mid, end, _ = _pieces(params, q, segments)
    out = []
    for n in range(segments):
        piece = mid if n + 1 < segments else end
        half = 0.5 * (xi[n] - (xi[n + 1] if n + 1 < segments else 0.0))  # the piece [xi_n+1, xi_n], centre above the hinge
        at = (0.0, 0.0, -float(xi[n]))
        out.append(elements.ExtraJoint(f"limb{limb}_bend{n + 1}", "revolute", _AXES["x"], xyz=at, inertial=_MASSLESS))
        out.append(elements.ExtraJoint(f"limb{limb}_axial{n + 1}", "prismatic", _AXES["z"], xyz=at,
                                   inertial=elements.Inertial.point(piece, (m.t, 0.0, half), PIECE_INERTIA)))
    return out


@lru_cache(maxsize=8)
def _spring_robot(params: Params) -> elements.Description:
    """The tree with the S, P, coupling and R springs' joints, cached; never modified in place."""
    return robot_mod.build_robot(params, aux_mass=0.0, extra=spring_joints(params))


def robot(params: Params, kin: Kinematics, idx: int, segments: int) -> elements.Description:
    """The tree of pose ``idx``: the spring joints, the beams of its limb lengths and the limb bodies'
    B-end pieces of mass."""
    r = _spring_robot(params)
    q = kin.q[idx]
    for k, i in enumerate(robot_mod.LIMBS):
        r = elements.insert_joints(r, f"limb{i}_R_ty", "before", beam_joints(params, i, float(q[k]), segments), aux_mass=0.0)
    for k, i in enumerate(robot_mod.LIMBS):
        mass, z = _pieces(params, float(q[k]), segments)[3]
        r.links[f"limb{i}_body"].inertial = elements.Inertial.point(mass, (params.mass.t, 0.0, z), PIECE_INERTIA)  # a copy
    return r


def check_segments(segments: int) -> None:
    """InputError unless ``segments`` is a whole number >= 1."""
    if int(segments) != segments or segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")


@dataclass(frozen=True)
class Layout:
    """The spring blocks of the component model: names, groups and velocity indices, in model order."""

    names: tuple[str, ...]
    groups: tuple[str, ...]
    idx: tuple[tuple[int, ...], ...]  # velocity indices of each block

    @property
    def flat(self) -> tuple[int, ...]:
        return tuple(v for b in self.idx for v in b)


def layout(m: pm.Spr3Model, segments: int) -> Layout:
    """The blocks of :func:`spring_values` on the model ``m`` (the URDF tree with the component joints)."""
    names, groups, idx = [], [], []

    def add(name: str, joints: list[str], group: str) -> None:
        names.append(name)
        groups.append(group)
        idx.append(tuple(m.idx_v(j) for j in joints))

    for i in robot_mod.LIMBS:
        for j in range(3):
            add(f"s_joint/limb{i}/R{j + 1}", [f"limb{i}_S{j + 1}_t{a}" for a in "xyz"], "s_joint")
        add(f"p_joint/limb{i}/axial", [robot_mod.joint_name(i, "p")], "p_joint")
        add(f"p_joint/limb{i}/lateral", [f"limb{i}_y4"], "p_joint")
        add(f"limb_body/limb{i}/coupling", [f"limb{i}_body_y", f"limb{i}_body_axial"], "limb_body")
        for n in range(segments):
            add(f"limb_body/limb{i}/bend{n + 1}", [f"limb{i}_bend{n + 1}"], "limb_body")
            add(f"limb_body/limb{i}/axial{n + 1}", [f"limb{i}_axial{n + 1}"], "limb_body")
        add(f"r_joint/limb{i}/y5", [f"limb{i}_R_ty"], "r_joint")
        add(f"r_joint/limb{i}/z5", [f"limb{i}_R_tz"], "r_joint")
        add(f"r_joint/limb{i}/x5", [f"limb{i}_R_rx"], "r_joint")
    return Layout(names=tuple(names), groups=tuple(groups), idx=tuple(idx))


def spring_values(params: Params, kin: Kinematics, segments: int) -> list[np.ndarray]:
    """The compliance of each block of :func:`layout` at the N poses of ``kin``: a list of (N, k, k)."""
    c = params.compliance
    n = kin.size
    S = s_spring_compliance(params, kin if params.readings.s_joint_frames != "settled" else None)
    S = np.broadcast_to(S, (n,) + S.shape[1:])
    coup, c_yy, c_zz, _ = lbody_split(params, kin.q)
    h = kin.q / segments
    bend = h / (kin.q**3 / (3.0 * c_yy))
    axial = h * c_zz / kin.q
    check_screw_length(params, kin.q)
    paxial = p_joint_axial(params, kin.q)

    def const(v: float) -> np.ndarray:
        return np.full((n, 1, 1), float(v))

    out = []
    for k in range(3):
        out += [S[:, k, j] for j in range(3)]
        out += [paxial[:, k, None, None], const(c.c_y4y4_pjoint), coup[:, k]]
        for _ in range(segments):
            out += [bend[:, k, None, None], axial[:, k, None, None]]
        out += [const(c.c_y5y5_rjoint), const(c.c_z5z5_rjoint), const(c.c_x5a5_rjoint)]
    return out


def pose_model(params: Params, kin: Kinematics, idx: int = 0, segments: int = 20) -> PoseSpringModel:
    """The URDF model of pose ``idx`` (the tree written for that pose) with the component springs, assembled
    (q0), as a :class:`spr3pin.spr3.routes.result.PoseSpringModel` (the same block names and groups as the in-code
    route): the per-pose oracle of the generic path on the component files."""
    check_segments(segments)
    m = pm.from_robot(robot(params, kin, idx, segments), params)
    model = m.model
    q0 = pm.assemble(m, kin.r[idx], pm.seed(m, kin, idx))
    lay = layout(m, segments)
    values = spring_values(params, kin.take(idx), segments)
    blocks = tuple(cp.SpringBlock(ix, C[0], "compliance", name) for name, ix, C in zip(lay.names, lay.idx, values))
    groups = {name: {g: C[0]} for name, g, C in zip(lay.names, lay.groups, values)}
    lumped_idx = [m.idx_v(n) for i in robot_mod.LIMBS for n in (robot_mod.joint_name(i, "p"), f"limb{i}_y4")]
    return PoseSpringModel(model=model, q0=q0, constraints=m.constraints, springs=cp.Springs(blocks),
                           block_groups=groups, platform_joint=model.getJointId(robot_mod.joint_name(1, "r")),
                           lumped_idx=lumped_idx, frame=robot_mod.TOOL_FRAME, data=m.data)


def oracle_deflect(params: Params, poses: ArrayLike | None = None, wrench: ArrayLike | None = None, *, segments: int = 20,
                   kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The component route with a URDF written and solved per pose (:func:`pose_model`,
    :func:`spr3pin.spr3.routes.result.pose_statics`): the test oracle of
    :func:`spr3pin.spr3.routes.generic.component_deflect` (several hundred times slower: docs/compliance.md)."""
    check_segments(segments)
    if kin is None:
        kin = inverse_kinematics(params, poses)
    wE = as_wrench(wrench, kin.size)
    it = range(kin.size)
    it = progress_bar(it, desc="pinocchio (component, per-pose URDF)", unit="pose", enabled=progress)
    d = collect(kin, "component", [pose_statics(pose_model(params, kin, k, segments), wE[k]) for k in it])
    return PinDeflection(**{**d.__dict__, "left_out": left_out(params)})

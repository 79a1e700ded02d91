"""The component springs on the URDF model: one model per parameter set, updated in place per pose (fast).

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

Only the beam depends on the pose (its pieces follow the limb length q), so the model is loaded once per
parameter set and segment count (:func:`fast_model`); per pose the beam's joint placements and piece
inertias are set in place, the configuration is assembled from the closed-form seed
(:func:`spr3pin.spr3.model.assemble_linearised`: it is assembled to the URDF's rounding, so no Newton step),
and the statics of all poses is batched (:func:`spr3pin.closedloop.statics.coordinate_map`: the spring joints are independent coordinates of the
closed-loop mobility, the S and R revolutes passive). :func:`pose_model` writes the URDF of one pose and
:func:`oracle_deflect` solves it per pose (:func:`spr3pin.spr3.routes.result.pose_statics`): the test oracle.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ...closedloop import elements
from ...closedloop import statics as cp
from ...errors import InputError
from ...io import progress as progress_bar
from .. import model as pm
from .. import robot as robot_mod
from ..components import GROUPS, check_screw_length, lbody_split, p_joint_axial, s_joint_frames
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import PARTS, as_wrench
from .result import PinDeflection, PoseSpringModel, collect, pose_statics

__all__ = ["ASSEMBLY_TOL", "CHUNK", "LEFT_OUT", "PIECE_INERTIA", "FastModel", "Layout", "beam_joints", "check_segments", "clear_cache", "deflect", "fast_model", "layout", "left_out", "oracle_deflect", "pose_model", "robot", "s_spring_compliance", "set_pose", "spring_joints", "spring_values"]

_MASSLESS = elements.Inertial.point(0.0, inertia=0.0)
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
#: The rotational inertia of each beam piece (kg m^2; irrelevant to statics, keeps the URDF valid).
PIECE_INERTIA = 1e-6
#: Poses per batch of the statics (memory: G is (chunk, nv, k) doubles).
CHUNK = 64
#: Closure residual (m, rad) below which the closed-form seed counts as assembled: the seed is exact for the
#: parameters, its residual on the URDF model is the URDF's 12-digit rounding (~1e-12), so no Newton step.
ASSEMBLY_TOL = 1e-10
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
    route): the per-pose oracle of the fast route."""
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
    :func:`spr3pin.spr3.routes.result.pose_statics`): the test oracle of :func:`deflect` (several hundred times slower: docs/compliance.md)."""
    check_segments(segments)
    if kin is None:
        kin = inverse_kinematics(params, poses)
    wE = as_wrench(wrench, kin.size)
    it = range(kin.size)
    it = progress_bar(it, desc="pinocchio (component, per-pose URDF)", unit="pose", enabled=progress)
    d = collect(kin, "component", [pose_statics(pose_model(params, kin, k, segments), wE[k]) for k in it])
    return PinDeflection(**{**d.__dict__, "left_out": left_out(params)})


# ------------------------------------------------------------------------------------------ the fast route


@dataclass
class FastModel:
    """The component URDF model loaded once, with what :func:`deflect` updates in place per pose."""

    robot: pm.Spr3Model
    segments: int
    layout: Layout
    beam: tuple[tuple[int, ...], ...]  # per limb the joint ids: bend1, axial1, ..., bendN, axialN, R_ty
    body: tuple[int, ...]  # per limb the joint id of limb<i>_p (its body: the B-end piece)
    platform: int  # joint id of limb1_r (the platform body)
    lumped_cols: tuple[int, ...]  # positions in layout.flat of [p1, y1, p2, y2, p3, y3]


def fast_model(params: Params, segments: int = 20) -> FastModel:
    """The model of :func:`deflect`, cached per parameter set, segment count and thread (its ``pin.Model``
    and ``pin.Data`` are work space, changed in place)."""
    check_segments(segments)
    return _fast_model(params, int(segments), threading.get_ident())


def clear_cache() -> None:
    """Forget the cached models (e.g. to time a fresh build)."""
    _fast_model.cache_clear()


@lru_cache(maxsize=4)
def _fast_model(params: Params, segments: int, thread: int) -> FastModel:
    ref = inverse_kinematics(params, robot_mod.reference_pose(params))
    m = pm.from_robot(robot(params, ref, 0, segments), params)
    model = m.model
    jid = model.getJointId
    beam = tuple(tuple(jid(f"limb{i}_{kind}{n + 1}") for n in range(segments) for kind in ("bend", "axial"))
                 + (jid(f"limb{i}_R_ty"),) for i in robot_mod.LIMBS)
    lay = layout(m, segments)
    pos = {v: k for k, v in enumerate(lay.flat)}
    lumped = tuple(pos[m.idx_v(n)] for i in robot_mod.LIMBS for n in (robot_mod.joint_name(i, "p"), f"limb{i}_y4"))
    return FastModel(robot=m, segments=segments, layout=lay, beam=beam,
                     body=tuple(jid(robot_mod.joint_name(i, "p")) for i in robot_mod.LIMBS),
                     platform=jid(robot_mod.joint_name(1, "r")), lumped_cols=lumped)


def set_pose(fm: FastModel, params: Params, q: np.ndarray) -> None:
    """Set the beams of the limb lengths q (3,) in the model: hinge placements and piece inertias (those of
    :func:`beam_joints` and :func:`robot`: hinges h = q/N apart from xi_1 = (N - 1/2) h to xi_N = h/2)."""
    model, t, N = fm.robot.model, params.mass.t, fm.segments
    L = 2.0 * params.mass.l_L
    rho = params.mass.m_L / L
    M = pin.SE3.Identity()
    I_piece = PIECE_INERTIA * np.eye(3)
    for k in range(3):
        qk = float(q[k])
        h = qk / N
        x1, hi = (N - 0.5) * h, max(L, qk)
        ids = fm.beam[k]
        M.translation = np.array([0.0, 0.0, -x1])
        model.jointPlacements[ids[0]] = M
        M.translation = np.array([0.0, 0.0, h])
        for n in range(1, N):
            model.jointPlacements[ids[2 * n]] = M
        M.translation = np.array([0.0, 0.0, 0.5 * h])
        model.jointPlacements[ids[-1]] = M
        mid_i = pin.Inertia(rho * h, np.array([t, 0.0, 0.5 * h]), I_piece)
        for n in range(N - 1):
            model.inertias[ids[2 * n + 1]] = mid_i
        model.inertias[ids[2 * N - 1]] = pin.Inertia(0.5 * rho * h, np.array([t, 0.0, 0.25 * h]), I_piece)
        model.inertias[fm.body[k]] = pin.Inertia(rho * (hi - x1), np.array([t, 0.0, -0.5 * (x1 + hi)]), I_piece)


@dataclass(frozen=True)
class _Lin:
    Jc: np.ndarray  # (n, 12, nv)
    Jf: np.ndarray  # (n, 6, nv)
    g_platform: np.ndarray  # (n, nv)
    g_limbs: np.ndarray  # (n, nv)


def _linearise(fm: FastModel, params: Params, kin: Kinematics, rows: range) -> _Lin:
    """Pinocchio at the poses ``rows`` of ``kin``: closure and tool Jacobians, generalised gravity of the
    platform (from the Jacobian of its centre of mass) and of the rest (the limbs)."""
    m = fm.robot
    model, data = m.model, m.data
    seeds = pm.seeds(m, kin.take(slice(rows.start, rows.stop)))
    n, nv = len(rows), model.nv
    Jc, Jf = np.empty((n, 6 * len(m.constraints), nv)), np.empty((n, 6, nv))
    gp, gl = np.empty((n, nv)), np.empty((n, nv))
    gvec = np.array(model.gravity.linear)
    mP = model.inertias[fm.platform].mass
    lever = np.array(model.inertias[fm.platform].lever)
    for r, k in enumerate(rows):
        set_pose(fm, params, kin.q[k])
        qk, Jc[r], Jf[r] = pm.assemble_linearised(m, kin.r[k], seeds[r], tol=ASSEMBLY_TOL)
        J = np.array(pin.getJointJacobian(model, data, fm.platform, pin.LOCAL_WORLD_ALIGNED))
        arm = data.oMi[fm.platform].rotation @ lever
        g = np.array(pin.computeGeneralizedGravity(model, data, qk))
        skew = np.array([[0.0, -arm[2], arm[1]], [arm[2], 0.0, -arm[0]], [-arm[1], arm[0], 0.0]])
        Jcom = J[:3] - skew @ J[3:]  # v_com = v_o + omega x arm
        gp[r] = -mP * (Jcom.T @ gvec)
        gl[r] = g - gp[r]
    return _Lin(Jc=Jc, Jf=Jf, g_platform=gp, g_limbs=gl)


@dataclass(frozen=True)
class _BlockCompliance:
    """The block-diagonal spring compliance of N poses, kept compact: the 1x1 blocks as a diagonal (N, k) and
    the larger ones (S joints, limb-body coupling) as (start, (N, s, s))."""

    diag: np.ndarray
    dense: tuple[tuple[int, np.ndarray], ...]

    def times(self, f: np.ndarray) -> np.ndarray:
        """(N, k) C f."""
        u = self.diag * f
        for o, v in self.dense:
            s = v.shape[1]
            u[:, o:o + s] = np.matmul(v, f[:, o:o + s, None])[..., 0]
        return u

    def congruence(self, Jp: np.ndarray) -> np.ndarray:
        """(N, 6, 6) J_p C J_p^T (symmetrised)."""
        Cx = np.matmul(Jp * self.diag[:, None, :], np.swapaxes(Jp, 1, 2))
        for o, v in self.dense:
            Jb = Jp[:, :, o:o + v.shape[1]]
            Cx += Jb @ v @ np.swapaxes(Jb, 1, 2)
        return 0.5 * (Cx + np.swapaxes(Cx, 1, 2))


def _compact(values: list[np.ndarray], n: int) -> _BlockCompliance:
    k = sum(v.shape[1] for v in values)
    diag = np.zeros((n, k))
    pos, col, dense = [], [], []
    o = 0
    for v in values:
        s = v.shape[1]
        if s == 1:
            pos.append(o)
            col.append(np.broadcast_to(v[:, 0, 0], (n,)))
        else:
            dense.append((o, np.broadcast_to(v, (n, s, s))))
        o += s
    diag[:, pos] = np.stack(col, -1)
    return _BlockCompliance(diag=diag, dense=tuple(dense))


def _wrench_forces(Jp: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(N, k) spring forces J_p^T w of wrenches w (N, 6) at the frame."""
    return np.matmul(w[:, None, :], Jp)[:, 0]


def deflect(params: Params, poses: ArrayLike | None = None, wrench: ArrayLike | None = None, *, segments: int = 20,
            kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The component route at N poses (see :func:`spr3pin.spr3.routes.dispatch.pinocchio_deflect`): the model of
    :func:`fast_model` updated in place per pose, the statics batched (module docstring). Equal to
    :func:`oracle_deflect` to round-off (tested to 1e-10)."""
    check_segments(segments)
    if kin is None:
        kin = inverse_kinematics(params, poses)
    fm = fast_model(params, segments)
    lay = fm.layout
    wE = as_wrench(wrench, kin.size)
    sizes = [len(b) for b in lay.idx]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    chunks = [range(s, min(s + CHUNK, kin.size)) for s in range(0, kin.size, CHUNK)]
    chunks = progress_bar(chunks, desc="pinocchio (component)", unit="chunk", enabled=progress)
    acc: dict[str, list] = {"C": [], "w": [], "parts": [], "blocks": []}
    for rows in chunks:
        sub = kin.take(slice(rows.start, rows.stop))
        lin = _linearise(fm, params, kin, rows)
        C = _compact(spring_values(params, sub, segments), len(rows))
        cm = cp.coordinate_map(lin.Jc, lin.Jf, lay.flat)
        Jp = cm.Jp
        f_gl = cm.forces(-lin.g_limbs)
        lc = list(fm.lumped_cols)
        w_gl = np.linalg.solve(np.swapaxes(Jp[:, :, lc], 1, 2), f_gl[:, lc, None])[..., 0]

        f = {"external": _wrench_forces(Jp, wE[rows.start:rows.stop]), "gravity_platform": cm.forces(-lin.g_platform),
             "gravity_limbs_lumped": _wrench_forces(Jp, w_gl), "gravity_limbs": f_gl}
        # per-coordinate shares J_p[:, :, c] (C f)_c, summed per block (the unit-load method, exact)
        per = {k: np.add.reduceat(Jp * C.times(v)[:, None, :], starts, axis=2) for k, v in f.items()}
        per["gravity_limbs_distributed"] = per.pop("gravity_limbs") - per["gravity_limbs_lumped"]
        acc["C"].append(C.congruence(Jp))
        acc["w"].append(w_gl)
        acc["blocks"].append(per)
    blocks = {p: np.concatenate([b[p] for b in acc["blocks"]]) for p in PARTS}  # part -> (N, 6, blocks)
    parts = {p: blocks[p].sum(axis=2) for p in PARTS}
    spring_parts = {name: {p: blocks[p][:, :, b] for p in PARTS} for b, name in enumerate(lay.names)}
    group_parts = {}
    for g in GROUPS:
        sel = [b for b, gg in enumerate(lay.groups) if gg == g]
        group_parts[g] = {p: blocks[p][:, :, sel].sum(axis=2) for p in PARTS}
    return PinDeflection(kin=kin, springs="component", compliance=np.concatenate(acc["C"]), parts=parts,
                         wrench_limbs=np.concatenate(acc["w"]), group_parts=group_parts, spring_parts=spring_parts,
                         left_out=left_out(params))

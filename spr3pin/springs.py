"""The two spring specifications of the 3-SPR on a Pinocchio model, and the batched Pinocchio route.

:func:`pinocchio_deflect` runs the springs on the URDF model (linear statics, batched): the lumped ones on
the model built once (:mod:`spr3pin.lumped`), the component ones with the virtual joints and the per-pose
beam inserted by the URDF generator (:mod:`spr3pin.component`). :func:`nonlinear_deflect` solves the
geometrically non-linear equilibrium of one pose on the same URDF models (:func:`pose_model`). This module
also builds the same models *in code* (:func:`build`, :func:`in_code_deflect`: the independent oracle of
both): the model of one pose from ``pin.Model.addJoint`` (:class:`PoseSpringModel`) with the assembled
geometry of that pose, so that q0 = 0 is the assembled configuration: world frame {R}, gravity -g y (the
paper's y points up).
Per limb i the chain runs base -> S joint at B_i (revolutes about s1, s2, s3 with the body frames
{R_j,i} of ``paper.s_joint_frames``) -> spring joints at B_i -> limb body -> R joint at A_i (about s5).
Limb 1 carries the platform (mass m_P at G0, frame ``"P"`` at the tool point with the platform
orientation); limbs 2 and 3 are closed on it by 6D frame anchors at A_2, A_3.

Springs (``kind``):

* ``"lumped"`` (the paper's model, Eqs. 18-20): per limb the actuated prismatic joint along z_4 and a
  virtual prismatic joint along y_4 at B_i, one 2x2 compliance block [c_aa c_ac; c_ac c_cc] = sum over the
  groups of ``paper.joint_compliance``; the limb body is rigid, its mass m_L at G_i.
* ``"component"``: a spring at each component in its own frame: the S joint's three revolutes, each with
  three virtual prismatic joints along the axes of {R_j,i} and the 3x3 compliance of Tables 3-4; the P
  joint's lead screw, nut, bearing and motor on the actuated joint (Eq. 32) and c_y4y4,P on a virtual
  prismatic along y_4; Table 2's limb body as a coupled spring [[a, c], [c, b]] at B on virtual prismatics
  along y_4 and z_4 plus a straight beam (the split of :func:`spr3pin.limbbody.lbody_split`, the FE
  model's): N rigid pieces joined at (k - 1/2) q / N from A by a bending revolute about n_i of stiffness
  EI / (q / N), EI = q^3 / (3 (c_y4y4,L_body(q) - a)), and an axial prismatic of compliance
  (q / N) (c_z4z4,L_body - b) / q, carrying the limb mass spread uniformly over [0, 2 l_L] from A (offset t
  along n_i; the part beyond B rides on the B-end piece); the R joint's linear y_5, z_5 and angular x_5
  compliances (virtual joints at A_i). Not modelled: the beam's bending about s_5 and the P joint's x_4
  spring (the limb is pinned about s_5 at A and B: they move no platform point to first order).

The self-weight term of the component route comes out of Pinocchio's gravity on the beam pieces; no rho''
formula is used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from . import compliance as cp
from . import selfweight
from .errors import InputError
from .kinematics import Kinematics, inverse_kinematics
from .limbbody import lbody_split
from .paper import GROUPS, PARTS, TwistSums, _as_wrench, joint_compliance, p_joint_axial, s_joint_frames
from .params import Params

SpringKind = Literal["lumped", "component"]
SPRING_KINDS: tuple[str, ...] = ("lumped", "component")
_TINY = pin.Inertia(0.0, np.zeros(3), np.zeros((3, 3)))


@dataclass
class PoseSpringModel:
    """The Pinocchio model of one pose with its closures and springs (q0 = 0 is the assembly)."""

    model: pin.Model
    q0: np.ndarray
    constraints: list
    springs: cp.Springs
    block_groups: dict[str, dict[str, np.ndarray]]  # block -> group -> its part of the block compliance
    platform_joint: int
    lumped_idx: list[int]  # velocity indices of [P joint, y_4 joint] of each limb (6)
    frame: str = "P"
    data: pin.Data | None = None  # a Data of the model to reuse (creating one costs ~10-30 ms at nv ~ 120)
    rest_groups: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # block -> group -> its part of the gravity rest


class _Chain:
    """Adds joints to a model by their world placement at q = 0 (joint frames then coincide)."""

    def __init__(self, model: pin.Model, parent: int = 0, M: pin.SE3 | None = None) -> None:
        self.model, self.joint, self.M = model, parent, (pin.SE3.Identity() if M is None else M)

    def add(self, joint: pin.JointModel, R: np.ndarray, p: np.ndarray, name: str) -> int:
        Mw = pin.SE3(np.asarray(R, float), np.asarray(p, float))
        self.joint = self.model.addJoint(self.joint, joint, self.M.inverse() * Mw, name)
        self.M = Mw
        return self.joint

    def mass(self, m: float, com_world: np.ndarray) -> None:
        """A point mass (with a small rotational inertia, irrelevant to statics) on the current body."""
        if m <= 0:
            return
        c = self.M.inverse().act(np.asarray(com_world, float))
        self.model.appendBodyToJoint(self.joint, pin.Inertia(m, c, 1e-6 * np.eye(3)), pin.SE3.Identity())

    def v(self) -> int:
        return self.model.joints[self.joint].idx_v


_AXES = {"x": (pin.JointModelPX, pin.JointModelRX), "y": (pin.JointModelPY, pin.JointModelRY), "z": (pin.JointModelPZ, pin.JointModelRZ)}


def build(params: Params, kin: Kinematics, idx: int = 0, kind: SpringKind = "lumped", segments: int = 20) -> PoseSpringModel:
    """The model of pose ``idx`` of ``kin`` with the ``kind`` springs (see the module docstring)."""
    if kind not in SPRING_KINDS:
        raise InputError(f"springs are one of {', '.join(SPRING_KINDS)}, not {kind!r}")
    if segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")
    m, c = params.mass, params.compliance
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, -m.g, 0.0, 0.0, 0.0, 0.0]))
    frames = s_joint_frames(params, kin)[idx]  # (limb, j, 3, 3)
    jc = joint_compliance(params, kin)
    q = kin.q[idx]
    B, A = kin.b, kin.A[idx]
    n, s4 = kin.n[idx], kin.s4[idx]
    F4 = kin.frame4[idx]
    coup, beam_yy, beam_zz, _ = (v[idx] for v in lbody_split(params, kin.q))  # the limb body: beam + spring at B
    blocks: list[cp.SpringBlock] = []
    groups: dict[str, dict[str, np.ndarray]] = {}
    lumped_idx: list[int] = []
    ends: list[tuple[int, pin.SE3]] = []

    rest_groups: dict[str, dict[str, np.ndarray]] = {}
    rests = selfweight.lumped_blocks(params, kin, idx) if kind == "lumped" else None

    def spring(name: str, vidx: list[int], C: np.ndarray, parts: dict[str, np.ndarray],
               rest: tuple[np.ndarray, dict[str, np.ndarray]] | None = None) -> None:
        blocks.append(cp.SpringBlock(tuple(vidx), C, "compliance", name, None if rest is None else rest[0]))
        groups[name] = parts
        if rest is not None:
            rest_groups[name] = rest[1]

    for i in range(3):
        ch = _Chain(model)
        Fs = frames[i]
        axes_s = ("x", "y", "z")  # s1 = x1, s2 = y2, s3 = z3
        for j in range(3):
            ch.add(_AXES[axes_s[j]][1](), Fs[j], B[i], f"limb{i + 1}_S{j + 1}")
            if kind == "component":
                v = []
                for ax in "xyz":
                    ch.add(_AXES[ax][0](), Fs[j], B[i], f"limb{i + 1}_S{j + 1}_t{ax}")
                    v.append(ch.v())
                Cj = np.asarray(c.s_joint[j])
                spring(f"s_joint/limb{i + 1}/R{j + 1}", v, Cj, {"s_joint": Cj})
        # P joint (actuated, along z_4) and the virtual joint along y_4, at B
        ch.add(pin.JointModelPZ(), F4[i], B[i], f"limb{i + 1}_P")
        vp = ch.v()
        ch.add(pin.JointModelPY(), F4[i], B[i], f"limb{i + 1}_y4")
        vy = ch.v()
        lumped_idx += [vp, vy]
        if kind == "lumped":
            parts = {g: np.array([[jc[g].caa[idx, i], jc[g].cac[idx, i]], [jc[g].cac[idx, i], jc[g].ccc[idx, i]]]) for g in GROUPS}
            spring(f"lumped/limb{i + 1}", [vp, vy], sum(parts.values()), parts, rests[i])  # + the limb's self-weight sag
            ch.mass(m.m_L, A[i] - m.l_L * s4[i] + m.t * n[i])  # the rigid limb, its mass at G_i (Eq. 9)
        else:
            cz = np.array([[p_joint_axial(params, q[i])]])
            spring(f"p_joint/limb{i + 1}/axial", [vp], cz, {"p_joint": cz})
            cy = np.array([[c.c_y4y4_pjoint]])
            spring(f"p_joint/limb{i + 1}/lateral", [vy], cy, {"p_joint": cy})
            ch.add(pin.JointModelPY(), F4[i], B[i], f"limb{i + 1}_body_y")
            vby = ch.v()
            ch.add(pin.JointModelPZ(), F4[i], B[i], f"limb{i + 1}_body_axial")
            spring(f"limb_body/limb{i + 1}/coupling", [vby, ch.v()], coup[i], {"limb_body": coup[i]})
            _beam(ch, spring, params, i, q[i], A[i], n[i], s4[i], F4[i], beam_yy[i], beam_zz[i], segments)
            for ax, cc, grp in (("y", c.c_y5y5_rjoint, "y5"), ("z", c.c_z5z5_rjoint, "z5")):
                ch.add(_AXES[ax][0](), F4[i], A[i], f"limb{i + 1}_R_t{ax}")
                spring(f"r_joint/limb{i + 1}/{grp}", [ch.v()], np.array([[cc]]), {"r_joint": np.array([[cc]])})
            ch.add(pin.JointModelRX(), F4[i], A[i], f"limb{i + 1}_R_rx")
            cr = np.array([[c.c_x5a5_rjoint]])
            spring(f"r_joint/limb{i + 1}/x5", [ch.v()], cr, {"r_joint": cr})
        ch.add(pin.JointModelRY(), F4[i], A[i], f"limb{i + 1}_R")  # the R joint, about s_5 = y_4
        ends.append((ch.joint, ch.M))
        if i == 0:
            platform_joint = ch.joint
            Rp = kin.R[idx]
            r = kin.r[idx]
            rP0 = np.array([0.0, -params.geometry.d, params.geometry.e])
            ch.mass(m.m_P, r + Rp @ (np.asarray(m.r_G0) - rP0))
            model.addFrame(pin.Frame("P", platform_joint, ch.M.inverse() * pin.SE3(Rp, r), pin.FrameType.OP_FRAME))
    cons = []
    j1, M1 = ends[0]
    for i in (1, 2):
        ji, Mi = ends[i]
        anchor = pin.SE3(F4[i], A[i])
        cons.append(pin.FrameAnchorConstraintModel(model, ji, Mi.inverse() * anchor, j1, M1.inverse() * anchor))
    return PoseSpringModel(model=model, q0=pin.neutral(model), constraints=cons, springs=cp.Springs(tuple(blocks)),
                     block_groups=groups, platform_joint=platform_joint, lumped_idx=lumped_idx, rest_groups=rest_groups)


def _beam(ch: _Chain, spring, params: Params, i: int, q: float, A: np.ndarray, n: np.ndarray, s4: np.ndarray,
          F4: np.ndarray, c_yy: float, c_zz: float, segments: int) -> None:
    """The limb body from B to A: at xi_k = (k - 1/2) q/N from A a bending revolute about n, stiffness
    EI/(q/N), EI = q^3/(3 c_yy), and an axial prismatic along s4, compliance (q/N) c_zz / q (c_yy, c_zz: the
    beam's tip compliances, :func:`spr3pin.limbbody.lbody_split`); mass m_L uniform over [0, 2 l_L] from A
    (offset t n)."""
    m = params.mass
    L = 2.0 * m.l_L
    rho = m.m_L / L
    h = q / segments
    EI = q**3 / (3.0 * c_yy)
    xi = (np.arange(segments, 0, -1) - 0.5) * h  # from the B end towards A
    lo = xi[0]  # the B-end piece covers [xi_N, L] (the part beyond B rides on it)

    def piece(a: float, b: float) -> None:
        ch.mass(rho * (b - a), A - 0.5 * (a + b) * s4 + m.t * n)

    piece(lo, max(L, q))
    for k, x in enumerate(xi):
        ch.add(pin.JointModelRX(), F4, A - x * s4, f"limb{i + 1}_bend{k + 1}")
        cb = np.array([[h / EI]])
        spring(f"limb_body/limb{i + 1}/bend{k + 1}", [ch.v()], cb, {"limb_body": cb})
        ch.add(pin.JointModelPZ(), F4, A - x * s4, f"limb{i + 1}_axial{k + 1}")
        cz = np.array([[h * c_zz / q]])
        spring(f"limb_body/limb{i + 1}/axial{k + 1}", [ch.v()], cz, {"limb_body": cz})
        nxt = xi[k + 1] if k + 1 < len(xi) else 0.0
        piece(nxt, x)


@dataclass(frozen=True)
class PinDeflection(TwistSums):
    """The Pinocchio-route deflection of N poses, with the closed form's part names (twists (N, 6))."""

    kin: Kinematics
    springs: str
    compliance: np.ndarray  # (N, 6, 6)
    parts: dict[str, np.ndarray]  # PARTS -> (N, 6)
    wrench_limbs: np.ndarray  # (N, 6) the limbs' weight as the equivalent wrench at P (rigid limbs)
    group_parts: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # group -> part -> (N, 6)
    spring_parts: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # block -> part -> (N, 6)
    left_out: dict[str, str] = field(default_factory=dict)  # what the route leaves out by design: name -> words

    def contributions(self) -> dict[str, dict[str, np.ndarray]]:
        """group -> part -> (N, 6), as ``paper.Deflection.contributions``."""
        return self.group_parts


def equivalent_wrench(sm: PoseSpringModel, ls: cp.LinearStatics, tau: np.ndarray) -> np.ndarray:
    """The wrench at P that loads the rigid-limb mechanism as the generalised load tau does:
    w = (J_f G)^-T G^T tau, G the velocity map from the six lumped coordinates (P joint, y_4 joint of each
    limb; all other springs locked) to all joints under the closures."""
    nv = sm.model.nv
    others = [k for b in sm.springs.blocks for k in b.idx if k not in sm.lumped_idx]
    E = np.zeros((len(others), nv))
    E[np.arange(len(others)), others] = 1.0
    Jcl = ls.Jc[: ls.n_closure_rows]
    Z = cp.null_space(np.vstack([Jcl, E]), nv)
    G = Z @ np.linalg.inv(Z[sm.lumped_idx])
    Jp = ls.Jf @ G
    return np.linalg.solve(Jp.T, G.T @ tau)


def _platform_gravity(sm: PoseSpringModel, data: pin.Data | None = None) -> np.ndarray:
    return cp.partial_gravity(sm.model, sm.q0, [sm.platform_joint], data)


def deflect_one(params: Params, kin: Kinematics, idx: int, wrench: np.ndarray, kind: SpringKind = "lumped",
                segments: int = 20) -> dict:
    """All parts, the compliance and the per-spring shares of pose ``idx`` (see :func:`pinocchio_deflect`)."""
    return pose_statics(build(params, kin, idx, kind, segments), wrench)


def pose_statics(sm: PoseSpringModel, wrench: np.ndarray) -> dict:
    """All parts, the compliance and the per-spring shares of the model of one pose under gravity and the
    wrench at P (linear constrained statics, :func:`spr3pin.compliance.prepare`)."""
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, data=sm.data)
    g_all = -ls.gravity_load()
    g_p = _platform_gravity(sm, ls.data)
    tau_gl = -(g_all - g_p)
    w_gl = equivalent_wrench(sm, ls, tau_gl)
    units = ls.unit_solutions()
    sols = {
        "external": ls.solve(ls.wrench_load(wrench)),
        "gravity_platform": ls.solve(-g_p),
        "gravity_limbs_lumped": ls.solve(ls.wrench_load(w_gl)),
        "gravity_limbs": ls.solve(tau_gl, rest_scale=1.0),  # with the springs' gravity rest deflections
    }
    shares = {k: ls.contributions(s, units) for k, s in sols.items()}
    parts = {k: sols[k].twist for k in ("external", "gravity_platform", "gravity_limbs_lumped")}
    parts["gravity_limbs_distributed"] = sols["gravity_limbs"].twist - parts["gravity_limbs_lumped"]
    spring_parts: dict[str, dict[str, np.ndarray]] = {}
    group_parts = {g: {p: np.zeros(6) for p in PARTS} for g in GROUPS}
    for name, bgroups in sm.block_groups.items():
        sp = {k: shares[k][name] for k in ("external", "gravity_platform", "gravity_limbs_lumped")}
        sp["gravity_limbs_distributed"] = shares["gravity_limbs"][name] - sp["gravity_limbs_lumped"]
        spring_parts[name] = sp
        for g, Cg in bgroups.items():
            # the unit-load share of group g within the block: f_unit^T C_g f
            fu = [u.spring_forces[name] for u in units]
            for p, s in (("external", sols["external"]), ("gravity_platform", sols["gravity_platform"]),
                         ("gravity_limbs_lumped", sols["gravity_limbs_lumped"])):
                group_parts[g][p] += np.array([f @ Cg @ s.spring_forces[name] for f in fu])
            rg = sm.rest_groups.get(name, {}).get(g)
            full = np.array([f @ (Cg @ sols["gravity_limbs"].spring_forces[name] + (0.0 if rg is None else rg)) for f in fu])
            lump = np.array([f @ Cg @ sols["gravity_limbs_lumped"].spring_forces[name] for f in fu])
            group_parts[g]["gravity_limbs_distributed"] += full - lump
    return {"compliance": ls.compliance, "parts": parts, "wrench_limbs": w_gl, "group_parts": group_parts,
            "spring_parts": spring_parts}


def pinocchio_deflect(params: Params, poses: object, wrench: object = None, *, springs: SpringKind = "lumped",
                      segments: int = 20, kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The Pinocchio route (batched entry point): deflection of P at one pose (3,) or N poses (N, 3) under
    gravity and an external wrench at P in {R} (6,) or (N, 6), with the ``springs`` specification.

    ``"lumped"``: the URDF model built once (:mod:`spr3pin.lumped`, fast); ``"component"``: the URDF
    model with the component springs' virtual joints and, per pose, the limb-body beam pieces
    (:mod:`spr3pin.component`; they depend on the limb length). :func:`in_code_deflect` is the
    independent route on models built in code.
    Parts named as in :func:`spr3pin.paper.deflect`: $t,E, $t,GP, $t,GL' (the response to the limbs'
    weight as the equivalent wrench at P) and $t,GL'' (the rest of the limbs' weight response: zero for
    ``lumped``, the distributed self-weight effect for ``component``).
    """
    if springs not in SPRING_KINDS:
        raise InputError(f"springs are one of {', '.join(SPRING_KINDS)}, not {springs!r}")
    if segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")
    # deferred imports: both modules build on this one's PoseSpringModel / PinDeflection
    if springs == "lumped":
        from . import lumped

        return lumped.deflect(params, poses, wrench, kin=kin, progress=progress)
    from . import component

    return component.deflect(params, poses, wrench, segments=segments, kin=kin, progress=progress)


def in_code_deflect(params: Params, poses: object, wrench: object = None, *, springs: SpringKind = "lumped",
                    segments: int = 20, kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The Pinocchio route on the per-pose models built in code (:func:`build`), one linear constrained
    statics per pose (:func:`spr3pin.compliance.prepare`): the independent oracle of :mod:`spr3pin.lumped`
    (about 40 times slower) and of :mod:`spr3pin.component`."""
    if kin is None:
        kin = inverse_kinematics(params, poses)
    n = kin.size
    wE = _as_wrench(wrench, n)
    it = range(n)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"pinocchio ({springs})", unit="pose", leave=False)
    return collect(kin, springs, [deflect_one(params, kin, k, wE[k], springs, segments) for k in it])


def collect(kin: Kinematics, springs: str, recs: list[dict]) -> PinDeflection:
    """The :class:`PinDeflection` of the per-pose records of :func:`pose_statics`."""
    parts = {p: np.array([r["parts"][p] for r in recs]) for p in PARTS}
    group_parts = {g: {p: np.array([r["group_parts"][g][p] for r in recs]) for p in PARTS} for g in GROUPS}
    spring_parts = {b: {p: np.array([r["spring_parts"][b][p] for r in recs]) for p in PARTS} for b in recs[0]["spring_parts"]}
    return PinDeflection(kin=kin, springs=springs, compliance=np.array([r["compliance"] for r in recs]), parts=parts,
                         wrench_limbs=np.array([r["wrench_limbs"] for r in recs]), group_parts=group_parts,
                         spring_parts=spring_parts)


@dataclass(frozen=True)
class NonlinearDeflection:
    """The geometrically non-linear equilibrium of one pose next to the linear statics of the same model.

    ``twist``: [p - p0; log3(R R0^T)] of the tool frame at the non-linear equilibrium, relative to the
    nominal (rigid) assembly at the pose, {R} axes; ``linear``: J_f dq of the linear statics of the same
    model and loads (the paper's small-deflection model, $t of Eq. 21 for these springs).
    """

    pose: np.ndarray  # (3,) the nominal position of P (m)
    springs: str
    segments: int | None  # beam segments per limb body (component springs), else None
    gravity_scale: float
    wrench: np.ndarray  # (6,) the external wrench at P, {R} (N, N m)
    twist: np.ndarray  # (6,) non-linear total twist (m, rad)
    linear: np.ndarray  # (6,) linear total twist of the same model (m, rad)
    steps: int  # load steps
    iterations: int  # Newton iterations over all the steps
    step_iterations: tuple[int, ...]  # Newton iterations of each load step
    residual: float  # final max |force residual| (N, N m) and |closure residual| (m, rad)
    q0: np.ndarray  # (nq,) the nominal assembly (springs at rest)
    q: np.ndarray  # (nq,) the non-linear equilibrium configuration

    @property
    def difference(self) -> np.ndarray:
        """(6,) non-linear minus linear twist."""
        return self.twist - self.linear

    @property
    def relative_gap(self) -> float:
        """max |t_nl - t_lin| / max |t_lin| over the six components (m and rad together, as in
        docs/compliance_tables.md); 0 when both vanish."""
        d, s = np.abs(self.difference).max(), np.abs(self.linear).max()
        return float(d / s) if s > 0 else (0.0 if d == 0 else float("inf"))


def pose_model(params: Params, kin: Kinematics, idx: int = 0, springs: SpringKind = "lumped",
               segments: int = 20) -> PoseSpringModel:
    """The URDF model of pose ``idx`` with the ``springs`` specification, assembled (q0):
    :func:`spr3pin.lumped.pose_model` or :func:`spr3pin.component.build`."""
    if springs not in SPRING_KINDS:
        raise InputError(f"springs are one of {', '.join(SPRING_KINDS)}, not {springs!r}")
    if int(segments) != segments or segments < 1:
        raise InputError(f"the limb beam needs at least one segment, not {segments}")
    if springs == "lumped":
        from . import lumped

        return lumped.pose_model(params, kin, idx)
    from . import component

    return component.build(params, kin, idx, int(segments))


def nonlinear_deflect(params: Params, pose: object, wrench: object = None, *, springs: SpringKind = "lumped",
                      segments: int = 20, gravity_scale: float = 1.0, steps: int = 10,
                      kin: Kinematics | None = None) -> NonlinearDeflection:
    """The geometrically non-linear equilibrium of P at one pose (3,) on the URDF spring model
    (:func:`pose_model`) under ``gravity_scale`` x gravity and the wrench at P (6,), world-fixed (dead loads),
    by load stepping (``steps`` equal increments) with Newton on the full Pinocchio geometry
    (:func:`spr3pin.compliance.nonlinear_statics`: K (q ⊖ q0) + s g(q) - s J_f(q)^T w + Jc(q)^T lam = 0,
    closures r(q) = 0), with the linear statics of the same model (:func:`spr3pin.compliance.prepare`:
    K dq = -g(q0) + J_f(q0)^T w projected on the closures, the paper's model) for comparison.
    MechanismError if a load step does not converge (too large a load for the steps)."""
    g = float(gravity_scale)
    if not np.isfinite(g):
        raise InputError(f"the gravity scale must be finite, not {gravity_scale}")
    if int(steps) != steps or steps < 1:
        raise InputError(f"the load needs at least one step, not {steps}")
    if kin is None:
        kin = inverse_kinematics(params, pose)
    if kin.size != 1:
        raise InputError(f"the non-linear equilibrium is computed at one pose, not {kin.size}")
    w = _as_wrench(wrench, 1)[0]
    sm = pose_model(params, kin, 0, springs, segments)
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, data=sm.data)
    lin = ls.respond(w, g).twist
    nl = cp.nonlinear_statics(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, wrench=w, gravity=g,
                              steps=int(steps))
    return NonlinearDeflection(pose=np.array(kin.r[0]), springs=springs,
                               segments=int(segments) if springs == "component" else None, gravity_scale=g,
                               wrench=w, twist=nl.twist, linear=lin, steps=int(steps), iterations=nl.iterations,
                               step_iterations=nl.step_iterations, residual=nl.residual,
                               q0=np.array(sm.q0), q=np.array(nl.q))

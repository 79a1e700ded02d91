"""The independent oracle of the Pinocchio routes: the two spring specifications of the 3-SPR on a Pinocchio model, and the batched Pinocchio route.

:func:`pinocchio_deflect` runs the springs on the URDF model (linear statics, batched): the lumped ones on
the model built once (:mod:`spr3pin.spr3.routes.lumped`), the component ones with the virtual joints and the per-pose
beam inserted by the URDF generator (:mod:`spr3pin.spr3.routes.component`). :func:`nonlinear_deflect` solves the
geometrically non-linear equilibrium of one pose on the same URDF models (:func:`pose_model`). This module
also builds the same models *in code* (:func:`pose_model`, :func:`in_code_deflect`: the independent oracle of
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
  along y_4 and z_4 plus a straight beam (the split of :func:`spr3pin.spr3.components.lbody_split`, the FE
  model's): N rigid pieces joined at (k - 1/2) q / N from A by a bending revolute about n_i of stiffness
  EI / (q / N), EI = q^3 / (3 (c_y4y4,L_body(q) - a)), and an axial prismatic of compliance
  (q / N) (c_z4z4,L_body - b) / q, carrying the limb mass spread uniformly over [0, 2 l_L] from A (offset t
  along n_i; the part beyond B rides on the B-end piece); the R joint's linear y_5, z_5 and angular x_5
  compliances (virtual joints at A_i). Not modelled: the beam's bending about s_5 and the P joint's x_4
  spring (the limb is pinned about s_5 at A and B: they move no platform point to first order).
  The lumped springs carry the limbs' self-weight sag as the y_4 springs' gravity rest deflection
  (:func:`spr3pin.spr3.routes.selfweight.lumped_blocks`).

The self-weight term of the component route comes out of Pinocchio's gravity on the beam pieces; no rho''
formula is used.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ...closedloop import statics as cp
from ...errors import InputError
from ...io import progress as progress_bar
from ..components import (
    GROUPS,
    check_screw_length,
    joint_compliance,
    lbody_split,
    p_joint_axial,
    s_joint_frames,
)
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import as_wrench
from . import selfweight
from .result import (
    PinDeflection,
    PoseSpringModel,
    SpringKind,
    check_springs,
    collect,
    pose_statics,
)

__all__ = ["EXTRAS", "deflect_one", "in_code_deflect", "pose_model"]

_TINY = pin.Inertia(0.0, np.zeros(3), np.zeros((3, 3)))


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


#: Optional joints of the component model that the FE frame has and the route leaves out (immaterial to first
#: order; ``extras`` of :func:`pose_model`, for measuring that): the beam's bending about s_5 at every hinge
#: (stiffness EI / (q/N), the same EI as about n) and the P joint's x_4 spring (c_y4y4,P, as the FE's).
EXTRAS: tuple[str, ...] = ("bend_s5", "p_x4")


def pose_model(params: Params, kin: Kinematics, idx: int = 0, kind: SpringKind = "lumped", segments: int = 20,
               extras: tuple[str, ...] = ()) -> PoseSpringModel:
    """The model of pose ``idx`` of ``kin`` with the ``kind`` springs (see the module docstring); ``extras``
    (component springs only) adds joints of :data:`EXTRAS`."""
    segments = check_springs(kind, segments)
    if set(extras) - set(EXTRAS) or (extras and kind != "component"):
        raise InputError(f"extras are some of {', '.join(EXTRAS)} with component springs, not {list(extras)}")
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
            spring(f"lumped/limb{i + 1}", [vp, vy], cast(np.ndarray, sum(parts.values())), parts, None if rests is None else rests[i])  # + the limb's self-weight sag
            ch.mass(m.m_L, A[i] - m.l_L * s4[i] + m.t * n[i])  # the rigid limb, its mass at G_i (Eq. 9)
        else:
            check_screw_length(params, q[i])
            cz = np.array([[p_joint_axial(params, q[i])]])
            spring(f"p_joint/limb{i + 1}/axial", [vp], cz, {"p_joint": cz})
            cy = np.array([[c.c_y4y4_pjoint]])
            spring(f"p_joint/limb{i + 1}/lateral", [vy], cy, {"p_joint": cy})
            if "p_x4" in extras:
                ch.add(pin.JointModelPX(), F4[i], B[i], f"limb{i + 1}_x4")
                spring(f"p_joint/limb{i + 1}/x4", [ch.v()], cy, {"p_joint": cy})
            ch.add(pin.JointModelPY(), F4[i], B[i], f"limb{i + 1}_body_y")
            vby = ch.v()
            ch.add(pin.JointModelPZ(), F4[i], B[i], f"limb{i + 1}_body_axial")
            spring(f"limb_body/limb{i + 1}/coupling", [vby, ch.v()], coup[i], {"limb_body": coup[i]})
            _beam(ch, spring, params, i, q[i], A[i], n[i], s4[i], F4[i], beam_yy[i], beam_zz[i], segments,
                  "bend_s5" in extras)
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
          F4: np.ndarray, c_yy: float, c_zz: float, segments: int, bend_s5: bool = False) -> None:
    """The limb body from B to A: at xi_k = (k - 1/2) q/N from A a bending revolute about n, stiffness
    EI/(q/N), EI = q^3/(3 c_yy), and an axial prismatic along s4, compliance (q/N) c_zz / q (c_yy, c_zz: the
    beam's tip compliances, :func:`spr3pin.spr3.components.lbody_split`); mass m_L uniform over [0, 2 l_L]
    from A (offset t n)."""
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
        if bend_s5:  # about s5 = y4, same EI
            ch.add(pin.JointModelRY(), F4, A - x * s4, f"limb{i + 1}_bend_s5_{k + 1}")
            spring(f"limb_body/limb{i + 1}/bend_s5_{k + 1}", [ch.v()], cb, {"limb_body": cb})
        ch.add(pin.JointModelPZ(), F4, A - x * s4, f"limb{i + 1}_axial{k + 1}")
        cz = np.array([[h * c_zz / q]])
        spring(f"limb_body/limb{i + 1}/axial{k + 1}", [ch.v()], cz, {"limb_body": cz})
        nxt = xi[k + 1] if k + 1 < len(xi) else 0.0
        piece(nxt, x)


def deflect_one(params: Params, kin: Kinematics, idx: int, wrench: np.ndarray, kind: SpringKind = "lumped",
                segments: int = 20) -> dict:
    """All parts, the compliance and the per-spring shares of pose ``idx`` (see :func:`pinocchio_deflect`)."""
    return pose_statics(pose_model(params, kin, idx, kind, segments), wrench)


def in_code_deflect(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, springs: SpringKind = "lumped",
                    segments: int = 20, kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The Pinocchio route on the per-pose models built in code (:func:`pose_model`), one linear constrained
    statics per pose (:func:`spr3pin.closedloop.statics.prepare`): the independent oracle of :mod:`spr3pin.spr3.routes.lumped`
    (about 40 times slower) and of :mod:`spr3pin.spr3.routes.component`."""
    if kin is None:
        kin = inverse_kinematics(params, poses)
    n = kin.size
    wE = as_wrench(wrench, n)
    it = range(n)
    it = progress_bar(it, desc=f"pinocchio ({springs})", unit="pose", enabled=progress)
    return collect(kin, springs, [deflect_one(params, kin, k, wE[k], springs, segments) for k in it])

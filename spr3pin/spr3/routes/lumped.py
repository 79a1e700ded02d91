"""The 3-SPR's URDF model with the paper's lumped springs, built once: the model of the lumped modes
(:mod:`spr3pin.spr3.modes`), of one pose's statics and of the non-linear statics (:func:`pose_model`). The
batched lumped statics (the ``pinocchio`` model) is the generic machine path on the 3-SPR's machine files,
:mod:`.generic`; the same model in files (:mod:`spr3pin.spr3.machine_files`) takes its y_4 joints from
:func:`y4_joints`.

Model. The URDF tree of :mod:`spr3pin.spr3.robot` with one virtual prismatic joint ``limb<i>_y4`` per limb,
along y_4 (= s_5) with its origin at B_i, inserted before the actuated joint ``limb<i>_p`` (location
frame: the carriage's axes {R4,i}; offset -q_ref,i along z_4 from A_i to B_i; massless link), loaded by
:func:`spr3pin.spr3.model.build` with its two 6D closures. nv = 18: per limb s1, s2, s3, y4, p, r.

Springs (Eqs. 18-20): per limb the 2x2 compliance [c_aa c_ac; c_ac c_cc] of the sum over the groups of
:func:`spr3pin.spr3.components.joint_compliance` on (p, y4); the S and R joints are free passive joints. These six
spring joints are independent coordinates of the closed loop, so the statics is
:func:`spr3pin.closedloop.statics.coordinate_statics` (G = velocity map, J_p = J_f G = J^-1 of the paper).

Per pose: :func:`spr3pin.spr3.model.assemble` from the closed-form seed (:func:`spr3pin.spr3.robot.joint_values`,
virtual joints at 0; the model is built from a URDF text with every number to the double, ``exact``, as
:mod:`.generic`'s files, so the seed satisfies the closures to round-off), then the closure Jacobian
(12 x 18), the tool Jacobian (6 x 18, LOCAL_WORLD_ALIGNED at P) and the generalised gravity of the
platform bodies and of the limb bodies. All the linear algebra is batched over the poses in numpy.

Masses. The loads are the generalised gravity of two body groups of the URDF model:
*platform*: the bodies of the ``limb<i>_r`` joints, i.e. the platform (m_P - 2 aux_mass, centre shifted)
and the tips of limbs 2, 3 (aux_mass at A_2, A_3): welded by the closures, they move as one rigid body
of mass m_P at G0 (Table 6), exactly. *limbs*: the bodies of the ``limb<i>_p`` joints, m_L at G_i.
The S-joint links (aux_mass at B_i on s1, s2, s3) are in neither: B_i is fixed and these links only
rotate about it, so their generalised gravity is zero (to round-off: checked in the tests, with the
full model's g; on the generic path their part ``gravity/other`` is round-off, tests/spr3/routes/test_lumped.py).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
import pinocchio as pin

from ...closedloop import elements
from ...closedloop import statics as cp
from ...io import progress as progress_bar
from .. import model as pm
from .. import robot as robot_mod
from ..components import GROUPS, joint_compliance
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from . import selfweight

__all__ = ["Linearisation", "LumpedModel", "clear_cache", "linearise", "lumped_model", "pose_model", "seeds", "spring_blocks", "y4_joints"]


def y4_joints(params: Params) -> list[tuple[str, Literal["before", "after"], list[elements.ExtraJoint]]]:
    """The ``extra`` argument of :func:`spr3pin.spr3.robot.build_robot`: ``limb<i>_y4`` before ``limb<i>_p``,
    prismatic along y_4 with its origin at B_i (the location frame is {R4,i} axes at A_i of the
    reference pose, so the offset is -q_ref,i along z_4), on a massless link."""
    q_ref = inverse_kinematics(params, robot_mod.reference_pose(params)).q[0]
    return [(robot_mod.joint_name(i, "p"), "before",
             [elements.ExtraJoint(f"limb{i}_y4", "prismatic", (0.0, 1.0, 0.0), xyz=(0.0, 0.0, -float(q_ref[i - 1])),
                              inertial=elements.Inertial.point(0.0, inertia=0.0))])
            for i in robot_mod.LIMBS]


@dataclass
class LumpedModel:
    """The URDF model with the y_4 joints, its body-group copies and the spring coordinates."""

    robot: pm.Spr3Model
    platform: tuple[pin.Model, pin.Data]  # only the platform bodies keep their inertia
    limbs: tuple[pin.Model, pin.Data]  # only the limb bodies keep their inertia
    spring_idx: tuple[int, ...]  # v indices [p1, y1, p2, y2, p3, y3]


def lumped_model(params: Params, aux_mass: float = elements.AUX_MASS) -> LumpedModel:
    """The model of the module docstring, cached per parameter set (build once, use for many poses) and
    per thread (its ``pin.Data`` are work space: threads of one process must not share them)."""
    return _build(params, float(aux_mass), threading.get_ident())


def clear_cache() -> None:
    """Forget the cached models (e.g. to time a fresh build)."""
    _build.cache_clear()


@lru_cache(maxsize=8)
def _build(params: Params, aux_mass: float, thread: int) -> LumpedModel:
    robot = pm.build(params, aux_mass=aux_mass, extra=y4_joints(params), exact=True)  # as generic's files
    model = robot.model

    def group(joint: str) -> tuple[pin.Model, pin.Data]:
        m = cp.partial_model(model, [model.getJointId(robot_mod.joint_name(i, joint)) for i in robot_mod.LIMBS])
        return m, m.createData()

    idx = tuple(robot.idx_v(f"limb{i}_{j}") for i in robot_mod.LIMBS for j in ("p", "y4"))
    return LumpedModel(robot=robot, platform=group("r"), limbs=group("p"), spring_idx=idx)


def seeds(lm: LumpedModel, kin: Kinematics) -> np.ndarray:
    """(N, nq) closed-form configurations (:func:`spr3pin.spr3.robot.joint_values`, batched; virtual joints 0)."""
    return pm.seeds(lm.robot, kin)


@dataclass(frozen=True)
class Linearisation:
    """Pinocchio's kinematics and gravity at N assembled poses."""

    q: np.ndarray  # (N, nq) assembled configurations
    Jc: np.ndarray  # (N, 12, nv) closure Jacobians
    Jf: np.ndarray  # (N, 6, nv) tool frame Jacobian, LOCAL_WORLD_ALIGNED at P
    g_platform: np.ndarray  # (N, nv) generalised gravity of the platform bodies
    g_limbs: np.ndarray  # (N, nv) generalised gravity of the limb bodies


def linearise(lm: LumpedModel, kin: Kinematics, progress: bool = False) -> Linearisation:
    """Assemble every pose of ``kin`` from its closed-form seed and evaluate Jc, J_f and the gravity."""
    m = lm.robot
    n, nv = kin.size, m.nv
    Q0 = seeds(lm, kin)
    q = np.empty_like(Q0)
    nc = 6 * len(m.constraints)
    Jc, Jf = np.empty((n, nc, nv)), np.empty((n, 6, nv))
    gp, gl = np.empty((n, nv)), np.empty((n, nv))
    (mp, dp), (ml, dl) = lm.platform, lm.limbs
    it = range(n)
    it = progress_bar(it, desc="pinocchio (lumped)", unit="pose", enabled=progress)
    for k in it:
        qk, Jc[k], Jf[k] = pm.assemble_linearised(m, kin.r[k], Q0[k])
        q[k] = qk
        gp[k] = pin.computeGeneralizedGravity(mp, dp, qk)
        gl[k] = pin.computeGeneralizedGravity(ml, dl, qk)
    return Linearisation(q=q, Jc=Jc, Jf=Jf, g_platform=gp, g_limbs=gl)


def spring_blocks(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """group -> (N, 3, 2, 2): the lumped compliance [c_aa c_ac; c_ac c_cc] of each limb (Eq. 18) per group."""
    jc = joint_compliance(params, kin)
    out = {}
    for g in GROUPS:
        c = jc[g]
        out[g] = np.stack([np.stack([c.caa, c.cac], -1), np.stack([c.cac, c.ccc], -1)], -2)
    return out


def pose_model(params: Params, kin: Kinematics, idx: int = 0, aux_mass: float = elements.AUX_MASS):
    """The URDF model (:func:`lumped_model`) assembled at pose ``idx`` of ``kin`` with the lumped springs as
    :class:`spr3pin.closedloop.statics.Springs` (one 2x2 compliance block ``lumped/limb<i>`` on (p, y4), Eq. 18),
    as a :class:`spr3pin.spr3.routes.result.PoseSpringModel` for the per-pose solvers of :mod:`spr3pin.closedloop.statics`
    (:func:`~spr3pin.closedloop.statics.prepare`, :func:`~spr3pin.closedloop.statics.nonlinear_statics`). The model is
    the cached one (do not modify it); ``data`` is left None (the solvers make their own)."""
    from .result import PoseSpringModel

    lm = lumped_model(params, aux_mass)
    m = lm.robot
    k = kin.take(idx)
    q0 = pm.assemble(m, k.r[0], seeds(lm, k)[0])
    parts = {g: b[0] for g, b in spring_blocks(params, k).items()}  # group -> (3, 2, 2)
    rests = selfweight.lumped_blocks(params, k, 0)
    blocks, groups, rest_groups = [], {}, {}
    for i in range(3):
        name = f"lumped/limb{i + 1}"
        groups[name] = {g: parts[g][i] for g in GROUPS}
        rest_groups[name] = rests[i][1]
        block = np.sum([groups[name][g] for g in GROUPS], axis=0)  # the groups in order (as sum() adds them)
        blocks.append(cp.SpringBlock(lm.spring_idx[2 * i:2 * i + 2], block, "compliance", name, rests[i][0]))
    return PoseSpringModel(model=m.model, q0=q0, constraints=m.constraints, springs=cp.Springs(tuple(blocks)),
                           block_groups=groups, platform_joint=m.model.getJointId(robot_mod.joint_name(1, "r")),
                           lumped_idx=list(lm.spring_idx), frame=robot_mod.TOOL_FRAME, rest_groups=rest_groups)

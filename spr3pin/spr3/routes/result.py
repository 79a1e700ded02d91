"""What every Pinocchio route of the 3-SPR shares: the per-pose model, the statics of one pose split into
the paper's parts (Eqs. 21-22) and per spring/group, and the batched result type."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ...closedloop import statics as cp
from ..components import GROUPS
from ..kinematics import Kinematics
from ..twists import PARTS, TwistSums
from .kinds import SPRING_KINDS, SpringKind, check_springs

__all__ = ["SPRING_KINDS", "PinDeflection", "PoseSpringModel", "SpringKind", "check_springs", "collect", "equivalent_wrench", "platform_gravity", "pose_statics"]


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


def platform_gravity(sm: PoseSpringModel, data: pin.Data | None = None) -> np.ndarray:
    return cp.partial_gravity(sm.model, sm.q0, [sm.platform_joint], data)


def pose_statics(sm: PoseSpringModel, wrench: np.ndarray) -> dict:
    """All parts, the compliance and the per-spring shares of the model of one pose under gravity and the
    wrench at P (linear constrained statics, :func:`spr3pin.closedloop.statics.prepare`)."""
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, data=sm.data)
    g_all = -ls.gravity_load()
    g_p = platform_gravity(sm, ls.data)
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


def collect(kin: Kinematics, springs: str, recs: list[dict]) -> PinDeflection:
    """The :class:`PinDeflection` of the per-pose records of :func:`pose_statics`."""
    parts = {p: np.array([r["parts"][p] for r in recs]) for p in PARTS}
    group_parts = {g: {p: np.array([r["group_parts"][g][p] for r in recs]) for p in PARTS} for g in GROUPS}
    spring_parts = {b: {p: np.array([r["spring_parts"][b][p] for r in recs]) for p in PARTS} for b in recs[0]["spring_parts"]}
    return PinDeflection(kin=kin, springs=springs, compliance=np.array([r["compliance"] for r in recs]), parts=parts,
                         wrench_limbs=np.array([r["wrench_limbs"] for r in recs]), group_parts=group_parts,
                         spring_parts=spring_parts)

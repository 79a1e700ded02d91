"""The 3-SPR's component data in joint space, read by every route (closed form, Pinocchio, FE).

The S joint's body frames {R_j,i} and its compliance in {R4} (Eqs. 29-31), Table 2's limb-body compliance
in q, the P joint's axial compliance (Eq. 32) and the per-group joint-space compliances of Eqs. (26)-(32).
These are data of the machine, not a route's equations: the closed form sums them as Eq. (20) does, the
Pinocchio routes put them on springs, the FE model on bushings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ReachError
from .kinematics import Kinematics, cross, limb_length_range
from .params import Params

__all__ = ["GROUPS", "Y_HAT", "LimbCompliance", "joint_compliance", "lbody_compliance", "lbody_split", "p_joint_axial", "s_joint_compliance_limb", "s_joint_compliance_r4", "s_joint_frames", "s_joint_r4_entries"]

Y_HAT = np.array([0.0, 1.0, 0.0])  # against gravity (the paper's y-hat)
#: The component groups of Section 3.4 (Fig. 12).
GROUPS: tuple[str, ...] = ("s_joint", "p_joint", "limb_body", "r_joint")


@dataclass(frozen=True)
class LimbCompliance:
    """Joint-space compliances of one component group, per limb (Eq. 18): (N, 3) arrays, m/N."""

    caa: np.ndarray  # along z_4 (actuation)
    ccc: np.ndarray  # along y_4 (constraint)
    cac: np.ndarray  # coupling z_4 - y_4

    def matrix(self) -> np.ndarray:
        """(N, 6, 6) Cbar = [diag(caa) diag(cac); diag(cac) diag(ccc)] (Eqs. 19-20)."""
        n = self.caa.shape[0]
        out = np.zeros((n, 6, 6))
        i = np.arange(3)
        out[:, i, i] = self.caa
        out[:, i + 3, i + 3] = self.ccc
        out[:, i, i + 3] = self.cac
        out[:, i + 3, i] = self.cac
        return out

    def __add__(self, other: LimbCompliance) -> LimbCompliance:
        return LimbCompliance(self.caa + other.caa, self.ccc + other.ccc, self.cac + other.cac)


def _s_joint_frame_columns(params: Params, kin: Kinematics) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """The columns (x_j, y_j, z_j), each (N, 3, 3), of the three S-joint frames {R_j,i} (see :func:`s_joint_frames`)."""
    f4 = (kin.n, kin.s5, kin.s4)
    if params.readings.s_joint_frames == "r4":
        return (f4, f4, f4)
    s1, s2, s3 = kin.s1, kin.s2, kin.s3
    return ((s1, s2, cross(s1, s2)), (cross(s2, s3), s2, s3), f4)


def s_joint_frames(params: Params, kin: Kinematics) -> np.ndarray:
    """(N, 3, 3, 3, 3) body frames {R_j,i} of the S joint's revolute joints, [pose, limb, j, 3x3 columns].

    Settled reading (Fig. 3 is missing): frame 1 on the fork, x1 = s1, y1 = s2; frame 2 on the block,
    y2 = s2, z2 = s3; frame 3 = {R4} = [n, s5, s4]. Reading ``"r4"`` takes all three as {R4}.
    """
    return np.stack([np.stack(cols, axis=-1) for cols in _s_joint_frame_columns(params, kin)], axis=2)


def s_joint_compliance_r4(params: Params, kin: Kinematics) -> np.ndarray:
    """(N, 3, 3, 3) linear compliance of the S joint at B in {R4}: sum_j R_4j C_j R_4j^T (Eqs. 29-31)."""
    frames = s_joint_frames(params, kin)
    R4j = np.einsum("nkab,nkjac->nkjbc", kin.frame4, frames)  # R4^T R_j
    Cj = np.asarray(params.compliance.s_joint)  # (3, 3, 3): j, rows, cols
    return np.einsum("nkjab,jbc,nkjdc->nkad", R4j, Cj, R4j, optimize=True)


def s_joint_r4_entries(params: Params, kin: Kinematics, pairs: tuple[tuple[int, int], ...]) -> list[np.ndarray]:
    """Entries (a, b) of the S joint's compliance in {R4}, sum_j R_4j C_j R_4j^T (Eqs. 29-31), each (N, 3).

    Axes a, b index {R4} = [x4 = n, y4 = s5, z4 = s4] (0, 1, 2). The same quantity as
    :func:`s_joint_compliance_r4` without the full 3x3: with p_j = R_j^T e_a and r_j = R_j^T e_b (rows of
    R_4^T R_j), the entry is sum_j p_j^T C_j r_j, elementwise over (N, 3) arrays (fast).
    """
    Cj = np.asarray(params.compliance.s_joint)

    def dot(a: list | np.ndarray, b: list | np.ndarray) -> np.ndarray:  # over 3 components, elementwise (fast for (N, 3) arrays)
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    axes = [np.moveaxis(e, -1, 0) for e in (kin.n, kin.s5, kin.s4)]
    used = sorted({k for pair in pairs for k in pair})
    out: list = [0.0] * len(pairs)
    for j, cols in enumerate(_s_joint_frame_columns(params, kin)):
        cols0 = [np.moveaxis(col, -1, 0) for col in cols]
        proj = {k: [dot(col, axes[k]) for col in cols0] for k in used}  # R_j^T e_k
        applied = {b: [dot(Cj[j][row], proj[b]) for row in range(3)] for b in {b for _, b in pairs}}  # C_j R_j^T e_b
        for m, (a, b) in enumerate(pairs):
            out[m] = out[m] + dot(proj[a], applied[b])
    return out


def s_joint_compliance_limb(params: Params, kin: Kinematics) -> LimbCompliance:
    """The S joint's entries of Cbar (Eqs. 29-31): (z4, z4), (y4, y4), (y4, z4) of sum_j R_4j C_j R_4j^T
    (:func:`s_joint_r4_entries`)."""
    caa, ccc, cac = s_joint_r4_entries(params, kin, ((2, 2), (1, 1), (1, 2)))
    return LimbCompliance(caa, ccc, cac)


def lbody_compliance(params: Params, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Table 2's limb-body compliances c_y4y4,L_body(q) and c_y4z4,L_body(q) at B (m/N).

    ``readings.lbody_q_rule = "linear"``: linear in q between (q_min, value_min) and (q_max, value_max),
    q_min/q_max the extreme limb lengths over the task workspace (computed, 0.7751 / 1.5300 m with the
    paper's data); ``"min"``/``"max"``: the end value everywhere.
    """
    c = params.compliance
    rule = params.readings.lbody_q_rule
    if rule == "min":
        return np.full_like(q, c.c_y4y4_lbody_min), np.full_like(q, c.c_y4z4_lbody_min)
    if rule == "max":
        return np.full_like(q, c.c_y4y4_lbody_max), np.full_like(q, c.c_y4z4_lbody_max)
    qmin, qmax = limb_length_range(params)
    s = (q - qmin) / (qmax - qmin)
    return (
        c.c_y4y4_lbody_min + s * (c.c_y4y4_lbody_max - c.c_y4y4_lbody_min),
        c.c_y4z4_lbody_min + s * (c.c_y4z4_lbody_max - c.c_y4z4_lbody_min),
    )


def check_screw_length(params: Params, q: np.ndarray) -> None:
    """:class:`ReachError` if a limb is not longer than L0 (Eq. 32): the screw length q - L0 would be negative,
    which flips the sign of its compliance and of the sag. Every route checks the limb lengths of its poses here
    (the closed form and the lumped routes through :func:`joint_compliance`)."""
    L0 = params.compliance.L0
    if np.any(np.asarray(q) <= L0):
        raise ReachError(f"a limb ({float(np.min(q)):.4f} m) is shorter than L0 = {L0} m (Eq. 32)")


def p_joint_axial(params: Params, q: np.ndarray) -> np.ndarray:
    """c_z4z4,P_joint = (q - L0)/EA + c_nut + c_bearing + (l_b / 2 pi)^2 c_motor, Eq. (32) (m/N); the limb
    lengths of a pose are checked by :func:`check_screw_length` first."""
    c = params.compliance
    return (q - c.L0) / c.EA + c.c_nut + c.c_bearing + (c.lead / (2 * np.pi)) ** 2 * c.c_motor


def joint_compliance(params: Params, kin: Kinematics) -> dict[str, LimbCompliance]:
    """Per-group joint-space compliances (Eqs. 26-32): S joint, P joint, limb body, R joint."""
    c = params.compliance
    q = kin.q
    check_screw_length(params, q)
    zero = np.zeros_like(q)
    cyy_lb, cyz_lb = lbody_compliance(params, q)
    return {
        "s_joint": s_joint_compliance_limb(params, kin),  # Eqs. (29)-(31)
        "p_joint": LimbCompliance(p_joint_axial(params, q), np.full_like(q, c.c_y4y4_pjoint), zero),  # Eqs. (28), (32)
        "limb_body": LimbCompliance(np.full_like(q, c.c_z4z4_lbody), cyy_lb, cyz_lb),  # Eq. (27)
        "r_joint": LimbCompliance(np.full_like(q, c.c_z5z5_rjoint), c.c_y5y5_rjoint + q**2 * c.c_x5a5_rjoint, zero),  # Eq. (27)
    }


def lbody_split(params: Params, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Table 2's limb body at B (c_y4y4,L_body, c_y4z4,L_body, c_z4z4,L_body; Eq. 27) as a straight beam
    plus a coupled spring at B: (spring (..., 2, 2) [[a, c], [c, b]] in (y4, z4), beam tip compliance along
    y4 c_y4y4 - a, beam axial compliance c_z4z4 - b, c), with b = c_z4z4 / 2 and a = 2 c^2 / b when c != 0
    (a = b = 0 otherwise): the beam has no coupling, the sum at B is Table 2's exactly. The FE model
    (:mod:`spr3pin.fe.opensees`) and the component route use this same split."""
    cyy, cyz = lbody_compliance(params, np.asarray(q, float))
    czz = params.compliance.c_z4z4_lbody
    coupled = cyz != 0.0
    b = np.where(coupled, 0.5 * czz, 0.0)
    a = np.where(coupled, 2.0 * cyz**2 / np.where(coupled, b, 1.0), 0.0)
    spring = np.stack([np.stack([a, cyz], -1), np.stack([cyz, b], -1)], -2)
    return spring, cyy - a, czz - b, cyz

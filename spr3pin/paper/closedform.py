"""The paper's semi-analytic compliance model, Eqs. (9)-(34), batched over poses.

Statics (Section 3.1). With rho_w = [f_z4,1..3; f_y4,1..3] the forces of the limbs *on the base* at B_i
along s_4,i and s_5,i, Eq. (12) reads $w = J^T rho_w with $w = $w,E + $w,GP + $w,GL; the component along
n_i is known from Eq. (11). J is square (the mechanism is statically determinate in the directions
that carry load), so rho_w = J^-T $w.

Deflection (Sections 3.2-3.3). J $t = rho_t = rho'_t + rho''_t, rho'_t = Cbar rho_w (Eqs. 15-19), so
$t = C $w + J^-1 rho''_t, C = (J^T Cbar^-1 J)^-1 = J^-1 Cbar J^-T (Eq. 20), split as
$t = $t,E + $t,GP + $t,GL' + $t,GL'' (Eqs. 21-22).

Joint-space compliance (Section 3.4, Eqs. 26-32). Cbar = sum over the component groups (S joint,
P joint, limb body, R joint) of diagonal 3x3 blocks [caa cac; cac ccc]. Because rho_w does not depend on
any compliance, $t is linear in the component compliances and in rho'': the twist splits *exactly* into
per-group contributions (the paper's Fig. 12).

rho'' (Section 3.5, Eqs. 33-34). Only rho''_tc (along y_4) is kept, as in the paper. Eq. (34) as printed
is the sag of the limb's B end under the limb's own weight with B released; compatibility at B gives
J $t = Cbar rho_w - u_g, so by default (``readings.rho2_sign = "minus"``) rho''_tc = -(Eq. 34). The
limb-body term, which the paper takes from an FEA interpolation it does not give, is modelled as a
cantilever clamped at A with EI = q^3 / (3 c_y4y4,L_body(q)) carrying the limb weight (see
:func:`limb_self_weight_sag`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from ..spr3.components import GROUPS, Y_HAT, joint_compliance, lbody_compliance
from ..spr3.kinematics import (
    Kinematics,
    check_condition,
    cross,
    inverse_kinematics,
    jacobian,
)
from ..spr3.params import Params
from ..spr3.twists import TwistSums, as_wrench

__all__ = ["CUTTING_WRENCH", "PAPER_SCALE", "Deflection", "deflect", "gravity_wrenches", "limb_self_weight_sag", "normal_reaction", "rho2"]

#: Factor from SI (m, rad) to the paper's units (mm, 1e-4 rad) per twist component: tables and plots only.
PAPER_SCALE = np.array([1e3, 1e3, 1e3, 1e4, 1e4, 1e4])

#: The groove-milling wrench of the paper's example [Fx, Fy, Fz, Mx, My, Mz] (N, N m) at P in {R}.
CUTTING_WRENCH = np.array([215.0, -10.0, -25.0, 1.0, 21.5, 0.0])


def gravity_wrenches(params: Params, kin: Kinematics) -> tuple[np.ndarray, np.ndarray]:
    """($w,GP, $w,GL): (N, 6) equivalent wrenches at P of the platform's and the limbs' weight, Eq. (12).

    $w,GP = -m_P g [y; R (r_G0 - r_P0) x y];
    $w,GL = -m_L g sum_i ([y; (c_i - l_L s4 + t n) x y] - (l_L n.y + t s4.y)/q_i [n; (c_i - q_i s4) x n]),
    the second term being the known n-component of the base reaction, Eq. (11), moved to the left.
    """
    m, g = params.mass, params.geometry
    rP0 = np.array([0.0, -g.d, g.e])
    arm_G0 = np.einsum("nij,j->ni", kin.R, np.asarray(m.r_G0) - rP0)
    wGP = -m.m_P * m.g * np.concatenate([np.broadcast_to(Y_HAT, arm_G0.shape), cross(arm_G0, Y_HAT)], axis=-1)
    arm_G = kin.c - m.l_L * kin.s4 + m.t * kin.n  # P -> G_i
    own = np.concatenate([np.broadcast_to(Y_HAT, arm_G.shape), cross(arm_G, Y_HAT)], axis=-1)
    arm_B = kin.c - kin.q[..., None] * kin.s4
    nline = np.concatenate([kin.n, cross(arm_B, kin.n)], axis=-1)
    coef = (m.l_L * kin.n[..., 1] + m.t * kin.s4[..., 1]) / kin.q
    wGL = -m.m_L * m.g * (own - coef[..., None] * nline).sum(axis=1)
    return wGP, wGL


def normal_reaction(params: Params, kin: Kinematics) -> np.ndarray:
    """(N, 3) f_x4,i, the force of limb i on the base along n_i, Eq. (11)."""
    m = params.mass
    return -m.m_L * m.g / kin.q * (m.t * kin.s4[..., 1] + m.l_L * kin.n[..., 1])


def limb_self_weight_sag(params: Params, q: np.ndarray, load_y4: np.ndarray, c_y4y4_lbody: np.ndarray) -> np.ndarray:
    """Sag at B along y_4 of the limb body, a cantilever clamped at A, under its own weight (m).

    EI = q^3 / (3 c_y4y4,L_body(q)), so that its tip compliance is Table 2's. ``load_y4`` is the
    limb weight's component along y_4, -m_L g (s_5 . y). Models (``readings.self_weight``):

    * ``"uniform"``: w = load / L over [0, L], L = 2 l_L (centroid at l_L); at x = q:
      w x^2 (6 L^2 - 4 L x + x^2) / (24 EI) for x <= L, w L^3 (4 x - L) / (24 EI) beyond;
    * ``"point"``: the load at a = l_L: P x^2 (3a - x) / (6 EI) for x <= a, P a^2 (3x - a) / (6 EI) beyond;
    * ``"none"``: 0.
    """
    model = params.readings.self_weight
    if model == "none":
        return np.zeros_like(q)
    EI = q**3 / (3.0 * c_y4y4_lbody)
    lL = params.mass.l_L
    x = q
    if model == "point":
        a = lL
        return load_y4 * np.where(x <= a, x**2 * (3 * a - x), a**2 * (3 * x - a)) / (6 * EI)
    L = 2.0 * lL
    w = load_y4 / L
    return w * np.where(x <= L, x**2 * (6 * L**2 - 4 * L * x + x**2), L**3 * (4 * x - L)) / (24 * EI)


def rho2(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """rho''_t per group, (N, 6) [rho''_ta; rho''_tc] (Eqs. 33-34); only the R joint and the limb body
    contribute, and only along y_4 (rho''_ta and delta''_y4,i,2 neglected, as in the paper)."""
    m, c = params.mass, params.compliance
    q = kin.q
    load = -m.m_L * m.g * kin.s5[..., 1]  # limb weight along y_4 = s_5
    sag_r = load * (c.c_y5y5_rjoint + m.l_L * q * c.c_x5a5_rjoint)  # Eq. (34), second line
    cyy_lb, _ = lbody_compliance(params, q)
    sag_lb = limb_self_weight_sag(params, q, load, cyy_lb)
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    out = {}
    for grp, sag in (("r_joint", sag_r), ("limb_body", sag_lb)):
        v = np.zeros(q.shape[:1] + (6,))
        v[:, 3:] = sign * sag
        out[grp] = v
    return out


@dataclass(frozen=True)
class Deflection(TwistSums):
    """The closed-form deflection of N poses; twists (N, 6) in m and rad, at P, in {R}."""

    kin: Kinematics
    J: np.ndarray  # (N, 6, 6)
    Jinv: np.ndarray  # (N, 6, 6)
    cbar_groups: dict[str, np.ndarray]  # group -> (N, 6, 6)
    wrench: dict[str, np.ndarray]  # "external", "gravity_platform", "gravity_limbs" -> (N, 6)
    rho2_groups: dict[str, np.ndarray]  # group -> (N, 6)
    parts: dict[str, np.ndarray] = field(default_factory=dict)  # PARTS -> (N, 6) twists

    @property
    def cbar(self) -> np.ndarray:
        """(N, 6, 6) joint-space compliance Cbar (Eq. 20)."""
        return cast(np.ndarray, sum(self.cbar_groups.values()))

    @property
    def compliance(self) -> np.ndarray:
        """(N, 6, 6) Cartesian compliance C = J^-1 Cbar J^-T = (J^T Cbar^-1 J)^-1 (Eq. 20)."""
        return self.Jinv @ self.cbar @ np.swapaxes(self.Jinv, -1, -2)

    @property
    def rho_w(self) -> np.ndarray:
        """(N, 6) joint forces on the base [f_z4; f_y4] of the total wrench, J^-T $w (Eq. 12)."""
        return np.einsum("nji,nj->ni", self.Jinv, sum(self.wrench.values()))

    @property
    def rho2(self) -> np.ndarray:
        return cast(np.ndarray, sum(self.rho2_groups.values()))


    def contributions(self) -> dict[str, dict[str, np.ndarray]]:
        """group -> part -> (N, 6): the exact split of each twist part over the component groups.

        J^-1 Cbar_k J^-T $w for the wrench parts and J^-1 rho''_k for $t,GL''; summed over the groups
        they give the parts.
        """
        out: dict[str, dict[str, np.ndarray]] = {}
        rho = {k: np.einsum("nji,nj->ni", self.Jinv, w) for k, w in self.wrench.items()}  # J^-T $w
        zero = np.zeros_like(self.rho_w)
        for grp in GROUPS:
            ck = self.cbar_groups[grp]
            d = {
                part: np.einsum("nij,nj->ni", self.Jinv, np.einsum("nij,nj->ni", ck, rho[w]))
                for part, w in (("external", "external"), ("gravity_platform", "gravity_platform"), ("gravity_limbs_lumped", "gravity_limbs"))
            }
            d["gravity_limbs_distributed"] = np.einsum("nij,nj->ni", self.Jinv, self.rho2_groups.get(grp, zero))
            out[grp] = d
        return out


def deflect(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, kin: Kinematics | None = None) -> Deflection:
    """Closed-form deflection at one pose (3,) or a batch (N, 3) under gravity and an external wrench
    at P in {R} (6,) or (N, 6) (Eqs. 20-22). No Python loop per pose."""
    check = kin is None
    if kin is None:  # the condition check of J is made below, with the J^-1 computed here anyway
        kin = inverse_kinematics(params, poses, condition=False)
    n = kin.size
    wE = as_wrench(wrench, n)
    J = jacobian(kin)
    try:
        Jinv = np.linalg.inv(J)
    except np.linalg.LinAlgError:
        if check:
            check_condition(kin.r, J)  # raises ReachError naming the singular pose
        raise
    if check:
        check_condition(kin.r, J, Jinv)
    jc = joint_compliance(params, kin)
    cbar_groups = {k: v.matrix() for k, v in jc.items()}
    wGP, wGL = gravity_wrenches(params, kin)
    wrenches = {"external": wE, "gravity_platform": wGP, "gravity_limbs": wGL}
    r2 = rho2(params, kin)
    cbar = sum(cbar_groups.values())
    JT = np.swapaxes(Jinv, -1, -2)

    def tw(w: np.ndarray) -> np.ndarray:  # C w = J^-1 Cbar J^-T w
        return np.einsum("nij,nj->ni", Jinv, np.einsum("nij,nj->ni", cbar, np.einsum("nij,nj->ni", JT, w)))

    parts = {
        "external": tw(wE),
        "gravity_platform": tw(wGP),
        "gravity_limbs_lumped": tw(wGL),
        "gravity_limbs_distributed": np.einsum("nij,nj->ni", Jinv, sum(r2.values())),
    }
    return Deflection(kin=kin, J=J, Jinv=Jinv, cbar_groups=cbar_groups, wrench=wrenches, rho2_groups=r2, parts=parts)

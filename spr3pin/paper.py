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

import numpy as np

from .errors import InputError, ReachError
from .kinematics import Kinematics, as_real_array, check_condition, cross, inverse_kinematics, jacobian, limb_length_range
from .params import Params

Y_HAT = np.array([0.0, 1.0, 0.0])  # against gravity (the paper's y-hat)
GROUPS: tuple[str, ...] = ("s_joint", "p_joint", "limb_body", "r_joint")
PARTS: tuple[str, ...] = ("external", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed")

#: Factor from SI (m, rad) to the paper's units (mm, 1e-4 rad) per twist component: tables and plots only.
PAPER_SCALE = np.array([1e3, 1e3, 1e3, 1e4, 1e4, 1e4])

#: The groove-milling wrench of the paper's example [Fx, Fy, Fz, Mx, My, Mz] (N, N m) at P in {R}.
CUTTING_WRENCH = np.array([215.0, -10.0, -25.0, 1.0, 21.5, 0.0])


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

    def __add__(self, other: "LimbCompliance") -> "LimbCompliance":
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


def s_joint_compliance_limb(params: Params, kin: Kinematics) -> LimbCompliance:
    """The S joint's entries of Cbar (Eqs. 29-31): (z4, z4), (y4, y4), (y4, z4) of sum_j R_4j C_j R_4j^T.

    Same quantity as :func:`s_joint_compliance_r4` without the full 3x3: with u_j = R_j^T s_4 and
    v_j = R_j^T s_5 (the rows z_4, y_4 of R_4^T R_j), c_aa = sum_j u_j^T C_j u_j, c_cc = sum_j v_j^T C_j v_j,
    c_ac = sum_j v_j^T C_j u_j.
    """
    Cj = np.asarray(params.compliance.s_joint)

    def dot(a: list | np.ndarray, b: list | np.ndarray) -> np.ndarray:  # over 3 components, elementwise (fast for (N, 3) arrays)
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    caa = ccc = cac = 0.0
    s4, s5 = np.moveaxis(kin.s4, -1, 0), np.moveaxis(kin.s5, -1, 0)
    for j, cols in enumerate(_s_joint_frame_columns(params, kin)):
        u = [dot(np.moveaxis(col, -1, 0), s4) for col in cols]  # R_j^T s_4
        v = [dot(np.moveaxis(col, -1, 0), s5) for col in cols]  # R_j^T s_5
        Cu = [dot(Cj[j][b], u) for b in range(3)]
        Cv = [dot(Cj[j][b], v) for b in range(3)]
        caa = caa + dot(u, Cu)
        cac = cac + dot(v, Cu)
        ccc = ccc + dot(v, Cv)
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


def p_joint_axial(params: Params, q: np.ndarray) -> np.ndarray:
    """c_z4z4,P_joint = (q - L0)/EA + c_nut + c_bearing + (l_b / 2 pi)^2 c_motor, Eq. (32) (m/N).

    Every route takes the screw's compliance from here, so a limb not longer than L0 (a negative screw
    length, which would flip the sign of the sag) is a :class:`ReachError` on all of them."""
    c = params.compliance
    short = np.asarray(q) <= c.L0
    if np.any(short):
        raise ReachError(f"a limb ({float(np.min(q)):.4f} m) is shorter than L0 = {c.L0} m (Eq. 32)")
    return (q - c.L0) / c.EA + c.c_nut + c.c_bearing + (c.lead / (2 * np.pi)) ** 2 * c.c_motor


def joint_compliance(params: Params, kin: Kinematics) -> dict[str, LimbCompliance]:
    """Per-group joint-space compliances (Eqs. 26-32): S joint, P joint, limb body, R joint."""
    c = params.compliance
    q = kin.q
    zero = np.zeros_like(q)
    cyy_lb, cyz_lb = lbody_compliance(params, q)
    return {
        "s_joint": s_joint_compliance_limb(params, kin),  # Eqs. (29)-(31)
        "p_joint": LimbCompliance(p_joint_axial(params, q), np.full_like(q, c.c_y4y4_pjoint), zero),  # Eqs. (28), (32)
        "limb_body": LimbCompliance(np.full_like(q, c.c_z4z4_lbody), cyy_lb, cyz_lb),  # Eq. (27)
        "r_joint": LimbCompliance(np.full_like(q, c.c_z5z5_rjoint), c.c_y5y5_rjoint + q**2 * c.c_x5a5_rjoint, zero),  # Eq. (27)
    }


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


def gravity_of(parts: dict[str, np.ndarray]) -> np.ndarray:
    """$t,G = $t,GP + $t,GL' + $t,GL'' (Eq. 22) of a ``parts`` dict (PARTS -> twists)."""
    return parts["gravity_platform"] + parts["gravity_limbs_lumped"] + parts["gravity_limbs_distributed"]


class TwistSums:
    """The sums of Eqs. (21)-(22) over a ``parts`` dict (PARTS -> (N, 6)), for every route's result."""

    parts: dict[str, np.ndarray]

    @property
    def gravity(self) -> np.ndarray:
        """$t,G = $t,GP + $t,GL' + $t,GL'' (Eq. 22)."""
        return gravity_of(self.parts)

    @property
    def gravity_limbs(self) -> np.ndarray:
        """$t,GL = $t,GL' + $t,GL'' (Eq. 22)."""
        return self.parts["gravity_limbs_lumped"] + self.parts["gravity_limbs_distributed"]

    @property
    def total(self) -> np.ndarray:
        """$t = $t,E + $t,G (Eq. 21)."""
        return self.parts["external"] + self.gravity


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
        return sum(self.cbar_groups.values())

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
        return sum(self.rho2_groups.values())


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


def _as_wrench(wrench: object, n: int) -> np.ndarray:
    if wrench is None:
        return np.zeros((n, 6))
    w = as_real_array(wrench, "the wrench")
    if w.shape == (6,):
        w = np.broadcast_to(w, (n, 6))
    if w.shape != (n, 6):
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz] (N, N m), one or one per pose; got shape {np.shape(wrench)}")
    if not np.all(np.isfinite(w)):
        raise InputError("the wrench must be finite")
    return np.array(w)


def deflect(params: Params, poses: object, wrench: object = None, *, kin: Kinematics | None = None) -> Deflection:
    """Closed-form deflection at one pose (3,) or a batch (N, 3) under gravity and an external wrench
    at P in {R} (6,) or (N, 6) (Eqs. 20-22). No Python loop per pose."""
    check = kin is None
    if check:  # the condition check of J is made below, with the J^-1 computed here anyway
        kin = inverse_kinematics(params, poses, condition=False)
    n = kin.size
    wE = _as_wrench(wrench, n)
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

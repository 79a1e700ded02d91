"""Exact sensitivities of the deflection and of its workspace means (Eq. 33) to the compliances and masses.

Linear structure of the closed form (Eqs. 12-34). With rho_w = J^-T $w the joint forces on the base
(they depend on the geometry and the masses only),

    $t = J^-1 (Cbar rho_w + rho''),   Cbar = sum of per-limb blocks [caa cac; cac ccc] (Eqs. 18-20).

* Compliances. Each per-limb coefficient caa, ccc, cac is affine in the component compliances
  (Eqs. 27-32) and rho''_tc is linear in c_y5y5,R, c_x5a5,R and c_y4y4,L_body(q) (Eq. 34 and the limb
  self-weight sag, whose 1/EI = 3 c_y4y4,L_body(q)/q^3), so d$t/dc = J^-1 (dCbar/dc rho_w + drho''/dc)
  exactly, with the coefficient derivatives written out in :func:`coefficient_derivatives`. The
  twist is homogeneous of degree one in (all c_*, the S-joint entries, 1/EA): Euler's identity
  sum_c c d$t/dc - EA d$t/dEA = $t holds exactly (tested), and summed per component group it gives the
  paper's contributions (Fig. 12). L0 and the lead enter only c_z4z4,P (Eq. 32): d/dL0 = -1/EA,
  d/dlead = 2 lead c_motor / (2 pi)^2 on caa.
* Masses. $w,GP = m_P (...), $w,GL = m_L (...) including the Eq. (11) normal reaction, and rho'' is
  proportional to the limb load m_L g (s_5 . y): nothing else depends on a mass, so $t,GP is
  linear in m_P and $t,GL' + $t,GL'' linear in m_L: d$t/dm_P = $t,GP/m_P, d$t/dm_L = $t,GL/m_L
  (no term from rho'' or $w is non-linear in a mass; checked against finite differences).

* The completed model (:mod:`spr3pin.completed`) adds three joint-space displacements, each exact to
  differentiate (:func:`term_derivatives`): the S joint's x4 row C_S[z4/y4, x4] f_x4 is linear in the S-joint
  entries (the same R_4j products as Eqs. 29-31); the axial sag sign W_a (c_z5z5,R + c_beam,zz s) is linear in
  c_z5z5,R and in c_beam,zz = c_z4z4,L_body - b (b = c_z4z4,L_body / 2 where there is a coupling); the beam
  split is -sign sag(1) a with a = 4 c_y4z4^2 / c_z4z4,L_body (the sag is linear in the compliance), so
  d/dc_y4z4 = -sign sag(1) 8 c_y4z4 w / c_z4z4 and d/dc_z4z4 = sign sag(1) a / c_z4z4. All three are
  homogeneous of degree one in the compliances and proportional to m_L, so Euler's identity and the mass
  rule still hold.

The workspace means Phi = (1/V) int $t dV commute with d/dp. Elasticities e = d ln|Phi| / d ln p =
(p / Phi) dPhi/dp. Any other parameter (geometry, mass centres) or any other deflection model gets
central finite differences (:func:`fd_mean_derivatives`; :func:`mean_sensitivity` with a model that is not a
closed form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..io import progress as progress_bar
from ..paper.closedform import (
    Deflection,
    deflect,
    limb_self_weight_sag,
    normal_reaction,
)
from ..paper.completed import CompletedDeflection, axial_share, lbody_split
from ..registry import (
    DeflectionModel,
    closed_form,
    decomposed_names,
    get_decomposed,
    get_model,
)
from ..spr3.components import lbody_compliance, s_joint_frames
from ..spr3.kinematics import Kinematics, limb_length_range
from ..spr3.params import Params
from ..spr3.paramspace import SJ_ENTRIES, get_value, with_value
from .quadrature import CylinderRule, cylinder_rule

__all__ = ["COMPLIANCE_PARAMS", "COMPONENT_NAMES", "EQ33", "GROUP_OF", "MASS_PARAMS", "NOT_HOMOGENEOUS", "Sensitivity", "coefficient_derivatives", "fd_mean_derivatives", "lbody_weights", "mean_sensitivity", "s_joint_entry_derivatives", "term_derivatives", "twist_derivatives"]

_AX = {"x": 0, "y": 1, "z": 2}

#: Parameter -> component group (the paper's Fig. 12 groups, plus the masses).
GROUP_OF: dict[str, str] = {
    **{f"compliance.s_joint.{j}.{ab}": "s_joint" for j in (1, 2, 3) for ab in SJ_ENTRIES},
    "compliance.c_bearing": "p_joint",
    "compliance.c_nut": "p_joint",
    "compliance.c_motor": "p_joint",
    "compliance.EA": "p_joint",
    "compliance.L0": "p_joint",
    "compliance.lead": "p_joint",
    "compliance.c_y4y4_pjoint": "p_joint",
    "compliance.c_y4y4_lbody_min": "limb_body",
    "compliance.c_y4y4_lbody_max": "limb_body",
    "compliance.c_z4z4_lbody": "limb_body",
    "compliance.c_y4z4_lbody_min": "limb_body",
    "compliance.c_y4z4_lbody_max": "limb_body",
    "compliance.c_y5y5_rjoint": "r_joint",
    "compliance.c_z5z5_rjoint": "r_joint",
    "compliance.c_x5a5_rjoint": "r_joint",
    "mass.m_P": "mass",
    "mass.m_L": "mass",
}
COMPLIANCE_PARAMS = tuple(k for k in GROUP_OF if k.startswith("compliance."))
MASS_PARAMS = ("mass.m_P", "mass.m_L")
#: Parameters in which the twist is not homogeneous of degree one (excluded from Euler's identity).
NOT_HOMOGENEOUS = ("compliance.L0", "compliance.lead")
#: The components of the second Eq. (33): dy, dz, dthx.
EQ33 = (1, 2, 3)
COMPONENT_NAMES = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def lbody_weights(params: Params, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(w_min, w_max) with c_L_body(q) = w_min c_min + w_max c_max for the rule ``readings.lbody_q_rule``
    (the weights of :func:`spr3pin.spr3.components.lbody_compliance`; checked against it in the tests)."""
    rule = params.readings.lbody_q_rule
    if rule == "min":
        return np.ones_like(q), np.zeros_like(q)
    if rule == "max":
        return np.zeros_like(q), np.ones_like(q)
    qmin, qmax = limb_length_range(params)
    s = (q - qmin) / (qmax - qmin)
    return 1.0 - s, s


def s_joint_entry_derivatives(params: Params, kin: Kinematics, pairs: tuple[tuple[int, int], ...]) -> dict[str, list[np.ndarray]]:
    """S-joint parameter -> [d CS[p, q] / d C_j[a, b] for (p, q) in ``pairs``], each (N, 3): the derivatives of
    the entries of CS = sum_j R4j C_j R4j^T (Eqs. 29-31; axes of {R4}: 0 = x4, 1 = y4, 2 = z4) with respect to
    the symmetric entry ab of C_j (both triangles for a != b)."""
    R4j = np.einsum("nkab,nkjac->nkjbc", kin.frame4, s_joint_frames(params, kin))
    out: dict[str, list[np.ndarray]] = {}
    for j in range(3):
        Rj = R4j[:, :, j]
        for ab in SJ_ENTRIES:
            a, b = _AX[ab[0]], _AX[ab[1]]
            entries = []
            for p_, q_ in pairs:  # d(R C R^T)[p, q] / dC[a, b] = R[p, a] R[q, b] (+ R[p, b] R[q, a] for a != b)
                v = Rj[..., p_, a] * Rj[..., q_, b]
                entries.append(v + Rj[..., p_, b] * Rj[..., q_, a] if a != b else v)
            out[f"compliance.s_joint.{j + 1}.{ab}"] = entries
    return out


def coefficient_derivatives(params: Params, d: Deflection) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """parameter -> (dcaa, dccc, dcac, drho''_tc), each (N, 3): the derivatives of the per-limb joint-space
    compliances (Eqs. 27-32) and of rho''_tc (Eq. 34, limb self-weight) with respect to each compliance
    parameter."""
    c, m = params.compliance, params.mass
    kin = d.kin
    q = kin.q
    z = np.zeros_like(q)
    one = np.ones_like(q)
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    load = -m.m_L * m.g * kin.s5[..., 1]
    out: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
    # S joint, Eqs. (29)-(31): CS = sum_j R4j C_j R4j^T, caa = CS[z,z], ccc = CS[y,y], cac = CS[y,z].
    for name, (daa, dcc, dac) in s_joint_entry_derivatives(params, kin, ((2, 2), (1, 1), (1, 2))).items():
        out[name] = (daa, dcc, dac, z)
    # P joint, Eqs. (28), (32).
    lead2 = (c.lead / (2 * np.pi)) ** 2
    out["compliance.c_bearing"] = (one, z, z, z)
    out["compliance.c_nut"] = (one, z, z, z)
    out["compliance.c_motor"] = (lead2 * one, z, z, z)
    out["compliance.EA"] = (-(q - c.L0) / c.EA**2, z, z, z)
    out["compliance.L0"] = (-one / c.EA, z, z, z)
    out["compliance.lead"] = (2 * c.lead / (2 * np.pi) ** 2 * c.c_motor * one, z, z, z)
    out["compliance.c_y4y4_pjoint"] = (z, one, z, z)
    # Limb body, Eq. (27) and the self-weight sag (linear in c_y4y4,L_body(q)).
    w_min, w_max = lbody_weights(params, q)
    sag_unit = sign * limb_self_weight_sag(params, q, load, one)
    out["compliance.c_y4y4_lbody_min"] = (z, w_min, z, sag_unit * w_min)
    out["compliance.c_y4y4_lbody_max"] = (z, w_max, z, sag_unit * w_max)
    out["compliance.c_z4z4_lbody"] = (one, z, z, z)
    out["compliance.c_y4z4_lbody_min"] = (z, z, w_min, z)
    out["compliance.c_y4z4_lbody_max"] = (z, z, w_max, z)
    # R joint, Eq. (27) and Eq. (34).
    out["compliance.c_y5y5_rjoint"] = (z, one, z, sign * load)
    out["compliance.c_z5z5_rjoint"] = (one, z, z, z)
    out["compliance.c_x5a5_rjoint"] = (z, q**2, z, sign * load * m.l_L * q)
    return out


def term_derivatives(params: Params, d: CompletedDeflection) -> dict[str, np.ndarray]:
    """parameter -> (N, 6) exact derivative of the completed model's joint-space displacements (the sum of
    its three terms, :func:`spr3pin.paper.completed.term_displacements`) for the compliance parameters they depend
    on (module docstring); the masses are handled by the mass rule."""
    c, m = params.compliance, params.mass
    kin = d.kin
    q = kin.q
    z = np.zeros_like(q)
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    out: dict[str, np.ndarray] = {}
    # S joint's x4 row: CS[z4, x4] f_x4, CS[y4, x4] f_x4
    fx = normal_reaction(params, kin)
    for name, (dzx, dyx) in s_joint_entry_derivatives(params, kin, ((2, 0), (1, 0))).items():
        out[name] = np.concatenate([dzx * fx, dyx * fx], axis=-1)
    model = params.readings.self_weight
    if model == "none":
        return out
    _, cyz = lbody_compliance(params, q)
    has = cyz != 0.0
    a, _ = lbody_split(params, cyz)
    # axial self-weight sag: sign W_a (c_z5z5 + c_beam,zz s)
    Wa = sign * (-m.m_L * m.g) * kin.s4[..., 1]
    share = axial_share(params, q)
    out["compliance.c_z5z5_rjoint"] = np.concatenate([Wa, z], axis=-1)
    d_czz_axial = Wa * share * np.where(has, 0.5, 1.0)
    # beam split: -sign sag(1) a, a = 4 c_y4z4^2 / c_z4z4 where there is a coupling
    load = -m.m_L * m.g * kin.s5[..., 1]
    sag1 = sign * limb_self_weight_sag(params, q, load, np.ones_like(q))
    out["compliance.c_z4z4_lbody"] = np.concatenate([d_czz_axial, sag1 * a / c.c_z4z4_lbody], axis=-1)
    w_min, w_max = lbody_weights(params, q)
    d_cyz = np.where(has, -sag1 * 8.0 * cyz / c.c_z4z4_lbody, 0.0)
    out["compliance.c_y4z4_lbody_min"] = np.concatenate([z, d_cyz * w_min], axis=-1)
    out["compliance.c_y4z4_lbody_max"] = np.concatenate([z, d_cyz * w_max], axis=-1)
    return out


def twist_derivatives(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, d: Deflection | None = None) -> dict[str, np.ndarray]:
    """parameter -> (N, 6) exact d$t/dp of the total twist (gravity + ``wrench``) for every compliance
    parameter and mass (:data:`GROUP_OF`), of the closed form ``d`` was computed by (default: the paper's;
    a :class:`~spr3pin.completed.CompletedDeflection` adds :func:`term_derivatives`)."""
    if d is None:
        d = deflect(params, poses, wrench)
    rw = d.rho_w
    ra, rc = rw[:, :3], rw[:, 3:]
    extra = term_derivatives(params, d) if isinstance(d, CompletedDeflection) else {}
    out = {}
    for name, (dcaa, dccc, dcac, dr2) in coefficient_derivatives(params, d).items():
        v = np.concatenate([dcaa * ra + dcac * rc, dcac * ra + dccc * rc + dr2], axis=1)
        if name in extra:
            v = v + extra[name]
        out[name] = np.einsum("nij,nj->ni", d.Jinv, v)
    out["mass.m_P"] = d.parts["gravity_platform"] / params.mass.m_P
    out["mass.m_L"] = d.gravity_limbs / params.mass.m_L
    return out


@dataclass(frozen=True)
class Sensitivity:
    """Workspace-mean sensitivities: ``mean`` (6,) = Phi of the total twist, ``derivative[name]`` (6,) =
    dPhi/dp, ``value[name]`` = p, and ``elasticity[name]`` (6,) = (p / Phi) dPhi/dp."""

    mean: np.ndarray
    derivative: dict[str, np.ndarray]
    value: dict[str, float]
    rule_sizes: tuple[int, int, int]
    method: str = "exact"  # or "finite differences" (a model that is not a closed form)

    @property
    def elasticity(self) -> dict[str, np.ndarray]:
        with np.errstate(divide="ignore", invalid="ignore"):
            return {k: self.value[k] * v / self.mean for k, v in self.derivative.items()}

    def group_elasticity(self) -> dict[str, np.ndarray]:
        """Sum of the elasticities per group (homogeneous parameters only; EA counts with its sign):
        d ln|Phi| / d ln lambda when all the group's compliances are scaled by lambda."""
        out: dict[str, np.ndarray] = {}
        el = self.elasticity
        for k, e in el.items():
            if k in NOT_HOMOGENEOUS:
                continue
            e = -e if k == "compliance.EA" else e
            g = GROUP_OF[k]
            out[g] = out.get(g, 0.0) + e
        return out

    def ranked(self, component: int = 1) -> list[str]:
        """Parameters by decreasing |elasticity| of the mean ``component`` (default dy)."""
        el = self.elasticity
        return sorted(el, key=lambda k: -abs(el[k][component]))


def mean_sensitivity(params: Params, wrench: ArrayLike | None = None, rule: CylinderRule | None = None, *,
                     model: str = "paper", progress: bool = False) -> Sensitivity:
    """dPhi/dp of the workspace means (second Eq. 33) over all compliance parameters and masses: exact for the
    closed forms (``model`` ``"paper"`` or ``"completed"``), central finite differences
    (:func:`fd_mean_derivatives`) for any other registered model (``method`` says which)."""
    if rule is None:
        rule = cylinder_rule(params.workspace)
    names = list(GROUP_OF)
    if model in decomposed_names():
        d = get_decomposed(model)(params, rule.points, wrench)
        der = {k: rule.mean(v) for k, v in twist_derivatives(params, rule.points, wrench, d=d).items()}
        mean, method = rule.mean(d.total), "exact"
    else:
        fun = get_model(model)
        der = fd_mean_derivatives(params, names, wrench, rule=rule, model=fun, progress=progress)
        mean, method = rule.mean(fun(params, rule.points, wrench)), "finite differences"
    return Sensitivity(
        mean=mean, derivative=der, value={k: float(get_value(params, k)) for k in der}, rule_sizes=rule.sizes,
        method=method,
    )


def fd_mean_derivatives(
    params: Params, names: list[str], wrench: ArrayLike | None = None, *, rule: CylinderRule | None = None,
    model: DeflectionModel = closed_form, rel_step: float = 1e-4, progress: bool = False,
) -> dict[str, np.ndarray]:
    """Central finite differences of the workspace means for any parameters and any deflection model
    (step ``rel_step`` |p|, or ``rel_step`` if p = 0). The node set is kept fixed (so a workspace
    parameter is differentiated at fixed nodes: use it for the others)."""
    if rule is None:
        rule = cylinder_rule(params.workspace)
    out = {}
    for name in progress_bar(names, desc="finite differences", unit="parameter", enabled=progress):
        p0 = float(get_value(params, name))
        h = rel_step * abs(p0) if p0 != 0 else rel_step
        up = rule.mean(model(with_value(params, name, p0 + h), rule.points, wrench))
        dn = rule.mean(model(with_value(params, name, p0 - h), rule.points, wrench))
        out[name] = (up - dn) / (2 * h)
    return out

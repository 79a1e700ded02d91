"""The completed closed form (model ``completed``): Eqs. (9)-(34) plus the three terms that the FE frame shows
the paper leaves out under the limbs' weight, batched over poses like :func:`spr3pin.paper.deflect`.

docs/fe.md: under the external wrench and the platform's weight the FE frame (``spr3pin.fe.opensees``) *is* the closed
form; under the limbs' weight it equals the closed form plus three named terms to round-off. Each is a
joint-space displacement at B_i, J $t = delta rho (Eq. 15), so each adds J^-1 delta rho to the twist:

* ``s_joint_x4_row``: the S joint's x4 row, which Eq. (25) drops. Under the limbs' weight the force of limb i
  on the base along n_i, f_x4 of Eq. (11), is not zero, and the S joint's compliance C_S in {R4}
  (Eqs. 29-31 with the x4 row kept) turns it into delta rho_ta = C_S[z4, x4] f_x4,
  delta rho_tc = C_S[y4, x4] f_x4. Group: the S joint.
* ``axial_self_weight``: rho''_ta, the axial sag of B under the limb's own weight, which Section 3.5 neglects:
  W_a = -m_L g (s_4 . y) through the R joint's c_z5z5 and the tube's axial compliance c_beam,zz over the part
  of the tube that carries it: delta rho_ta = sign W_a (c_z5z5,R + c_beam,zz s), with
  s = (L - q/2)/L for the uniform load over [0, L = 2 l_L] (the axial force w_a (L - x) integrated over
  [0, q]; L/(2q) for q > L) and s = min(l_L, q)/q for the point load at l_L. Groups: the R joint and the
  limb body.
* ``beam_split``: the FE limb body is a beam with bending compliance c_beam,yy = c_y4y4,L_body - a plus a
  coupled spring at B that carries Table 2's c_y4z4,L_body (:func:`lbody_split`); the self-weight loads only
  the beam: delta rho_tc = sign (sag(c_beam,yy) - sag(c_y4y4,L_body)) with the sag of Eq. (34)
  (:func:`spr3pin.paper.closedform.limb_self_weight_sag`). Group: the limb body.

``sign`` is the compatibility sign of ``readings.rho2_sign`` (``"minus"``: -1). With
``readings.self_weight = "none"`` the two self-weight terms are zero. The per-pose oracle of the three terms
is :func:`spr3pin.fe.opensees.named_differences`, which reads the beam's section from the FE frame it built;
tests/paper/test_completed.py checks this module against it and against OpenSees. No OpenSees here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..spr3.components import GROUPS, lbody_compliance, s_joint_r4_entries
from ..spr3.kinematics import Kinematics
from ..spr3.params import Params
from ..spr3.twists import PARTS
from .closedform import Deflection, limb_self_weight_sag, normal_reaction
from .closedform import deflect as paper_deflect

#: The three named terms, in the order of docs/fe.md.
TERMS: tuple[str, ...] = ("s_joint_x4_row", "axial_self_weight", "beam_split")
#: Twist parts of a :class:`CompletedDeflection`: the paper's four (Eqs. 21-22) and the three terms.
COMPLETED_PARTS: tuple[str, ...] = PARTS + TERMS
#: Component groups that each term's joint-space displacement comes from.
TERM_GROUPS: dict[str, tuple[str, ...]] = {
    "s_joint_x4_row": ("s_joint",),
    "axial_self_weight": ("r_joint", "limb_body"),
    "beam_split": ("limb_body",),
}

FloatArray = npt.NDArray[np.float64]


def lbody_split(params: Params, c_y4z4: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(a, b): the limb body's Table 2 compliances at B split into a straight beam and a coupled spring at B.

    A straight beam has no y4-z4 coupling, so Table 2's c_y4z4,L_body sits in a spring with compliance
    [[a, c], [c, b]] in (y4, z4), b = c_z4z4,L_body / 2, a = 2 c^2 / b (positive definite: a b - c^2 = c^2);
    the beam keeps c_y4y4,L_body - a and c_z4z4,L_body - b. Where c = 0 there is no spring: a = b = 0.
    Arrays of the shape of ``c_y4z4`` (m/N).
    """
    c = np.asarray(c_y4z4, float)
    has = c != 0.0
    b = np.where(has, 0.5 * params.compliance.c_z4z4_lbody, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(has, 2.0 * c**2 / np.where(has, b, 1.0), 0.0)
    return a, b


def beam_compliance(params: Params, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(c_beam,yy, c_beam,zz): the tip compliances at B of the limb body's beam, clamped at A (m/N), after
    :func:`lbody_split`: c_y4y4,L_body(q) - a and c_z4z4,L_body - b. Raises InputError if one is not positive."""
    cyy, cyz = lbody_compliance(params, q)
    a, b = lbody_split(params, cyz)
    c_yy, c_zz = cyy - a, params.compliance.c_z4z4_lbody - b
    if np.any(c_yy <= 0.0) or np.any(c_zz <= 0.0):
        raise InputError("the limb body's coupling c_y4z4,L_body is too large for a beam plus a coupling spring "
                         "(needs c_y4z4^2 < c_y4y4,L_body c_z4z4,L_body / 4)")
    return c_yy, c_zz


def axial_share(params: Params, q: FloatArray) -> FloatArray:
    """s: the share of the tube's axial compliance c_beam,zz that the limb's own weight loads at B (module
    docstring): (L - q/2)/L for the uniform load over [0, L = 2 l_L] (L/(2q) for q > L), min(l_L, q)/q for
    the point load at l_L (``readings.self_weight``)."""
    m = params.mass
    if params.readings.self_weight == "point":
        return np.minimum(m.l_L, q) / q
    L = 2.0 * m.l_L
    return np.where(q <= L, (L - 0.5 * q) / L, 0.5 * L / q)


def term_displacements(params: Params, kin: Kinematics) -> dict[str, dict[str, FloatArray]]:
    """term -> group -> (N, 6) joint-space displacement delta rho = [delta rho_ta; delta rho_tc] at B of
    each named term (module docstring), split over the groups of :data:`TERM_GROUPS`."""
    m, c = params.mass, params.compliance
    q = kin.q
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    zero = np.zeros_like(q)
    # S joint's x4 row times f_x4 (Eq. 11)
    c_zx, c_yx = s_joint_r4_entries(params, kin, ((2, 0), (1, 0)))
    fx = normal_reaction(params, kin)
    out: dict[str, dict[str, FloatArray]] = {"s_joint_x4_row": {"s_joint": np.concatenate([c_zx * fx, c_yx * fx], axis=-1)}}
    model = params.readings.self_weight
    if model == "none":
        out["axial_self_weight"] = {g: np.zeros(q.shape[:1] + (6,)) for g in TERM_GROUPS["axial_self_weight"]}
        out["beam_split"] = {"limb_body": np.zeros(q.shape[:1] + (6,))}
        return out
    c_yy, c_zz = beam_compliance(params, q)
    # rho''_ta: axial sag of B under the limb's weight
    Wa = sign * (-m.m_L * m.g) * kin.s4[..., 1]
    share = axial_share(params, q)
    out["axial_self_weight"] = {
        "r_joint": np.concatenate([Wa * c.c_z5z5_rjoint, zero], axis=-1),
        "limb_body": np.concatenate([Wa * c_zz * share, zero], axis=-1),
    }
    # the beam's own bending compliance instead of Table 2's c_y4y4,L_body in the sag of Eq. (34)
    load = -m.m_L * m.g * kin.s5[..., 1]
    cyy, _ = lbody_compliance(params, q)
    d_b = sign * (limb_self_weight_sag(params, q, load, c_yy) - limb_self_weight_sag(params, q, load, cyy))
    out["beam_split"] = {"limb_body": np.concatenate([zero, d_b], axis=-1)}
    return out


@dataclass(frozen=True)
class CompletedDeflection(Deflection):
    """The completed model's deflection of N poses: the closed form's :class:`~spr3pin.paper.Deflection` with
    ``parts`` holding :data:`COMPLETED_PARTS` (the paper's four and the three terms, (N, 6) each), so that
    ``gravity_limbs``, ``gravity`` and ``total`` include the terms (``spr3pin.spr3.twists.gravity_limbs_of``).
    ``term_rho``: term -> group -> (N, 6) joint-space displacement at B (:func:`term_displacements`)."""

    term_rho: dict[str, dict[str, FloatArray]] = field(default_factory=dict)

    @property
    def paper_total(self) -> FloatArray:
        """The paper's $t (Eq. 21), without the terms."""
        return self.total - sum(self.parts[k] for k in TERMS)

    def contributions(self) -> dict[str, dict[str, FloatArray]]:
        """group -> part -> (N, 6) over :data:`COMPLETED_PARTS`: the paper's split
        (:meth:`Deflection.contributions`) and J^-1 delta rho of each term's groups (zero elsewhere)."""
        out = super().contributions()
        zero = np.zeros_like(self.parts["external"])
        for g in GROUPS:
            for t in TERMS:
                d = self.term_rho[t].get(g)
                out[g][t] = zero if d is None else np.einsum("nij,nj->ni", self.Jinv, d)
        return out


def deflect(params: Params, poses: object, wrench: object = None, *, kin: Kinematics | None = None) -> CompletedDeflection:
    """The completed model at one pose (3,) or a batch (N, 3) under gravity and an external wrench at P in {R}
    (6,) or (N, 6): :func:`spr3pin.paper.deflect` (Eqs. 20-22) plus J^-1 delta rho of each named term
    (module docstring). No Python loop per pose."""
    d = paper_deflect(params, poses, wrench, kin=kin)
    rho = term_displacements(params, d.kin)
    D = np.stack([sum(rho[t].values()) for t in TERMS], axis=-1)  # (N, 6, 3)
    tw = d.Jinv @ D  # (N, 6, 3): J^-1 delta rho per term (matmul: ~10x faster than the einsum)
    parts = dict(d.parts)
    for k, t in enumerate(TERMS):
        parts[t] = tw[..., k]
    return CompletedDeflection(kin=d.kin, J=d.J, Jinv=d.Jinv, cbar_groups=d.cbar_groups, wrench=d.wrench,
                               rho2_groups=d.rho2_groups, parts=parts, term_rho=rho)

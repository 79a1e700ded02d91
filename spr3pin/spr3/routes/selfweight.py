"""The sag of each limb's B end under the limb's own weight, from Pinocchio's gravity on a cantilever chain.

The lumped route's limbs are rigid bodies, so the limbs' weight only loads the 2x2 springs at B through the
equivalent wrench ($t,GL'). What the weight does *inside* a limb (Section 3.5's delta''_y4: the limb bends
under its own weight between A and B) is obtained here on the Pinocchio side, with no rho'' formula: per
limb a serial Pinocchio model of the limb clamped at A with B released (the situation that Eq. (34)
describes), in the limb's own frame {R4,i} = [n, s5, s4] at A_i (the limb runs along -z from A to B):

    fixed base at A -> R_ty (prismatic y5, c_y5y5,R) -> R_rx (revolute x5, c_x5a5,R)
                    -> 4 bending revolutes about x = n at x_k from A (the limb body) -> frame B at x = q,

the limb mass m_L on the rigid pieces between the joints (``readings.self_weight``: ``"uniform"``, spread
over [0, 2 l_L] from A, each piece at its own centroid, offset t along n; ``"point"``: m_L at x = l_L;
``"none"``: the limb body does not bend, only the R joint's springs give). With K dq = -g(q0) (Pinocchio's
generalised gravity, gravity expressed in {R4,i}) the sag of B along y4 is J_B,y dq, and its share per
component group is that of the R joint's two springs and of the limb body's hinges.

The beam. An Euler-Bernoulli cantilever of bending stiffness EI = q^3 / (3 c_y4y4,L_body(q)) (Table 2's
tip compliance) sags at B by  int_0^q M(x) (q - x) / EI dx,  M the bending moment of the load beyond x.
A chain of rigid pieces with hinges at x_k of compliance w_k / EI sags by  sum_k w_k M(x_k) (q - x_k) / EI,
where M(x_k) (the hinge's gravity torque, exact because each piece carries its own mass at its centroid)
and the arm q - x_k (the hinge column of J_B) come from Pinocchio. With the hinges at the two-point
Gauss-Legendre nodes of two sub-intervals [0, s], [s, q] (s the end of the load if it ends inside the
span: 2 l_L for ``"uniform"``, l_L for ``"point"``; else q/2), the integrand is a cubic on each, so the
quadrature -- and the chain's sag -- is exact: the beam with four hinges *is* the continuous cantilever.

Left out by design, as in the paper: the axial sag rho''_ta (Section 3.5); only the y4 sag is computed
(the n and axial components of gravity exert no torque on these joints, so the chain computes the y4 part
only by construction).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import lru_cache
from itertools import pairwise
from typing import cast

import numpy as np
import pinocchio as pin

from ..components import lbody_compliance
from ..kinematics import Kinematics, limb_length_range
from ..params import Params

__all__ = ["LEFT_OUT", "N_HINGES", "SAG_POWERS", "Cantilever", "SagPolynomial", "cantilever", "chain_sag", "hinges", "lumped_blocks", "rest_offset", "sag",
           "sag_polynomial"]

#: Two-point Gauss-Legendre nodes on [0, 1] (each with weight 1/2).
_GAUSS = (0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0))
N_HINGES = 4
#: What the lumped route's self-weight term leaves out by design (printed by the CLI, in its JSON).
LEFT_OUT: dict[str, str] = {
    "axial_self_weight": "rho''_ta, the axial sag of B under the limb's own weight, is left out as in the paper "
    "(Section 3.5); only the y4 sag rho''_tc is modelled (the component route and the FE have both)",
    "s_joint_x4_row": "the S joint's x4 row under the limb-weight reaction f_x4 (Eq. 11) is left out as in the "
    "paper's lumped springs (Eq. 25); the component route and the FE have it",
}


@dataclass
class Cantilever:
    """The serial chains of the module docstring, one per limb side by side from the universe (structure
    fixed; base placements, hinge placements and inertias set per pose)."""

    model: pin.Model
    data: pin.Data
    joints: tuple[tuple[int, ...], ...]  # per limb the joint ids: R_ty, R_rx, hinge 1..4
    tips: tuple[int, ...]  # per limb the frame id of B


def _chains() -> Cantilever:
    model = pin.Model()
    joints, tips = [], []
    for i in range(3):
        jid = model.addJoint(0, pin.JointModelPY(), pin.SE3.Identity(), f"limb{i + 1}_R_ty")
        ids = [jid]
        jid = model.addJoint(jid, pin.JointModelRX(), pin.SE3.Identity(), f"limb{i + 1}_R_rx")
        ids.append(jid)
        for k in range(N_HINGES):
            jid = model.addJoint(jid, pin.JointModelRX(), pin.SE3.Identity(), f"limb{i + 1}_hinge{k + 1}")
            ids.append(jid)
        joints.append(tuple(ids))
        tips.append(model.addFrame(pin.Frame(f"limb{i + 1}_B", jid, pin.SE3.Identity(), pin.FrameType.OP_FRAME)))
    return Cantilever(model=model, data=model.createData(), joints=tuple(joints), tips=tuple(tips))


@lru_cache(maxsize=8)
def _cached(thread: int) -> Cantilever:
    return _chains()


def cantilever() -> Cantilever:
    """The chains of this thread (the model and data are work space, updated in place per pose)."""
    return _cached(threading.get_ident())


def hinges(params: Params, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, w), each (..., 4): the hinge positions from A and their quadrature weights (m) for limb lengths q."""
    m = params.mass
    q = np.asarray(q, float)
    end = m.l_L if params.readings.self_weight == "point" else 2.0 * m.l_L
    s = np.where((end > 0.0) & (end < q), end, 0.5 * q)
    x, w = [], []
    for a, b in ((np.zeros_like(q), s), (s, q)):
        x += [a + (b - a) * g for g in _GAUSS]
        w += [0.5 * (b - a)] * 2
    return np.stack(x, -1), np.stack(w, -1)


def _pieces(params: Params, q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mass, z) each (..., 5): the limb mass on the bodies of R_rx and of hinges 1..4 and the centre's z in
    the body's joint frame (origin at x_k on the axis, the limb along -z); the centres are offset t along n."""
    m = params.mass
    lo = np.concatenate([np.zeros(x.shape[:-1] + (1,)), x], -1)  # body k spans [lo_k, hi_k]
    if params.readings.self_weight == "point":
        hi = np.concatenate([x, np.full(x.shape[:-1] + (1,), np.inf)], -1)
        mass = np.where((lo <= m.l_L) & (m.l_L < hi), m.m_L, 0.0)
        return mass, -(m.l_L - lo)
    L = 2.0 * m.l_L
    hi = np.concatenate([x, np.maximum(L, q)[..., None]], -1)
    a, b = np.minimum(lo, L), np.minimum(hi, L)
    return m.m_L / L * (b - a), -(0.5 * (a + b) - lo)


def chain_sag(params: Params, q: np.ndarray, F4: np.ndarray) -> dict[str, np.ndarray]:
    """group -> (N, 3): the sag of B_i along y4 under limb i's own weight from the Pinocchio chains, pose by pose,
    for limb lengths ``q`` (N, 3) and limb frames ``F4`` (N, 3, 3, 3) = {R4,i} (:attr:`Kinematics.frame4`): clamped
    at A_i, B_i released (m), split into the R joint's springs (``"r_joint"``) and the limb body's bending
    (``"limb_body"``). The reference of :func:`sag` (which evaluates it once per parameter set)."""
    c, m = params.compliance, params.mass
    ch = cantilever()
    model, data = ch.model, ch.data
    model.gravity = pin.Motion(np.array([0.0, -m.g, 0.0, 0.0, 0.0, 0.0]))
    x, w = hinges(params, q)
    EI = q**3 / (3.0 * lbody_compliance(params, q)[0])
    bend = w / EI[..., None] if params.readings.self_weight != "none" else np.zeros_like(w)
    comp = np.concatenate([np.broadcast_to([c.c_y5y5_rjoint, c.c_x5a5_rjoint], q.shape + (2,)), bend], -1)  # (N, 3, 6)
    step = np.zeros(q.shape + (N_HINGES, 3))  # translations of the hinges, each from the previous joint
    step[..., 2] = -np.diff(np.concatenate([np.zeros(q.shape + (1,)), x], -1), axis=-1)
    tip = np.zeros(q.shape + (3,))
    tip[..., 2] = -(q - x[..., -1])
    mass, zc = _pieces(params, q, x)
    lever = np.zeros(mass.shape + (3,))
    lever[..., 0], lever[..., 2] = m.t, zc
    size = len(q)
    q0 = pin.neutral(model)
    G = np.empty((size, model.nv))  # generalised gravity, the three chains side by side (6 joints each)
    J = np.empty((size, 3, 3, 6))  # linear Jacobian of each B over its own chain's joints, world axes
    for n in range(size):
        for i in range(3):  # set in place (the model's placements and inertias are references)
            ids = ch.joints[i]
            model.jointPlacements[ids[0]].rotation = F4[n, i]  # {R4,i} axes at A (origin: any)
            for k in range(N_HINGES):
                model.jointPlacements[ids[2 + k]].translation = step[n, i, k]
            model.frames[ch.tips[i]].placement.translation = tip[n, i]
            for k, j in enumerate(ids[1:]):
                inertia = model.inertias[j]
                inertia.mass = mass[n, i, k]
                inertia.lever = lever[n, i, k]
        G[n] = pin.computeGeneralizedGravity(model, data, q0)
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        for i in range(3):
            J[n, i] = pin.getFrameJacobian(model, data, ch.tips[i], pin.LOCAL_WORLD_ALIGNED)[:3, 6 * i:6 * i + 6]
    Jy = np.einsum("nia,niak->nik", F4[..., 1], J)  # the velocity of B along y4 = s5 per joint rate
    share = Jy * (-comp * G.reshape(size, 3, 6))  # dq = -C g, joint by joint
    return {"r_joint": share[..., :2].sum(-1), "limb_body": share[..., 2:].sum(-1)}


#: Powers of the limb length q in the sag per unit load along y4 on each side of the load's end (the
#: cantilever's with EI = q^3 / (3 c(q)), c linear in q: a Laurent polynomial, module docstring).
SAG_POWERS = (-3, -2, -1, 0, 1, 2)
#: Chebyshev nodes per branch at which :func:`chain_sag` is evaluated to fit the polynomial, and the largest
#: relative residual (at these and at as many check nodes between them) for the fit to count as exact.
_FIT_NODES = 16
_FIT_RTOL = 1e-13


@dataclass(frozen=True)
class SagPolynomial:
    """The sag of B along y4 per unit of the gravity component along y4, (g . s5) sum_n r_n q^n, on branches
    [lo, hi] of the limb length (one on each side of the load's end), per group; fitted from the Pinocchio
    chains (:func:`chain_sag`) once per parameter set. ``exact``: the fit reproduced the chains to
    :data:`_FIT_RTOL` (relative) at every node; where it did not, or q lies outside the branches, :func:`sag`
    asks the chains."""

    branches: tuple[tuple[float, float], ...]
    coefficients: dict[str, tuple[np.ndarray, ...]]  # group -> per branch (len(SAG_POWERS),)
    exact: bool


def _chebyshev(lo: float, hi: float, n: int) -> np.ndarray:
    k = np.arange(n)
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (k + 0.5) / n)


def _unit_frames(n: int) -> np.ndarray:
    """(n, 3, 3, 3) limb frames {R4} = identity: gravity (0, -g, 0) is then along -y4 (g . s5 = -g)."""
    return np.broadcast_to(np.eye(3), (n, 3, 3, 3)).copy()


def _chain_per_unit(params: Params, q: np.ndarray) -> dict[str, np.ndarray]:
    """group -> (len(q),) the chains' sag per unit of g . s5 at limb lengths ``q`` (1-D)."""
    pad = (-len(q)) % 3
    qq = np.concatenate([q, np.full(pad, q[-1])]).reshape(-1, 3)
    out = chain_sag(params, qq, _unit_frames(len(qq)))
    return {g: v.ravel()[: len(q)] / -params.mass.g for g, v in out.items()}


@lru_cache(maxsize=64)
def sag_polynomial(params: Params) -> SagPolynomial:
    """The :class:`SagPolynomial` of ``params``: branches cover [q_min / 2, 2 q_max] (the task workspace's
    stroke, :func:`spr3pin.spr3.kinematics.limb_length_range`, widened), split at the load's end (2 l_L for
    ``readings.self_weight = "uniform"``, l_L for ``"point"``); per branch the r_n solved (least squares) from
    the chains at :data:`_FIT_NODES` Chebyshev nodes and checked at the nodes between them."""
    qmin, qmax = limb_length_range(params)
    lo, hi = 0.5 * qmin, 2.0 * qmax
    m = params.mass
    end = m.l_L if params.readings.self_weight == "point" else 2.0 * m.l_L
    cuts = [lo] + ([end] if lo < end < hi else []) + [hi]
    branches = tuple(pairwise(cuts))
    coef: dict[str, list[np.ndarray]] = {}
    exact = True
    for a, b in branches:
        nodes = _chebyshev(a, b, 2 * _FIT_NODES)  # the even ones fit, the odd ones check
        vals = _chain_per_unit(params, nodes)
        for g, v in vals.items():
            A = nodes[:, None] ** np.array(SAG_POWERS, float)[None, :]
            scale = np.abs(A).max(axis=0)
            r = np.linalg.lstsq(A[0::2] / scale, v[0::2], rcond=None)[0] / scale
            err = np.abs(A @ r - v).max()
            exact &= bool(err <= _FIT_RTOL * max(np.abs(v).max(), np.finfo(float).tiny))
            coef.setdefault(g, []).append(r)
    return SagPolynomial(branches=branches, coefficients={g: tuple(c) for g, c in coef.items()}, exact=exact)


def sag(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """group -> (N, 3): the sag of B_i along y4 under limb i's own weight, clamped at A_i and B_i released
    (m), split into the R joint's springs (``"r_joint"``) and the limb body's bending (``"limb_body"``).

    The Pinocchio chains (:func:`chain_sag`) evaluated once per parameter set (:func:`sag_polynomial`): the sag
    is (g . s5) times a Laurent polynomial in q on each side of the load's end, so no chain is built per pose.
    Poses whose limb lengths the polynomial does not cover (or a parameter set whose fit is not exact) go
    through the chains."""
    poly = sag_polynomial(params)
    q = kin.q
    gs5 = -params.mass.g * kin.s5[..., 1]
    out = {g: np.zeros_like(q) for g in poly.coefficients}
    covered = np.zeros(q.shape, dtype=bool)
    if poly.exact:
        powers = q[..., None] ** np.array(SAG_POWERS, float)
        for k, (a, b) in enumerate(poly.branches):
            inside = (q >= a) & (q <= b) & ~covered
            for g, c in poly.coefficients.items():
                out[g] = np.where(inside, gs5 * (powers @ c[k]), out[g])
            covered |= inside
    rest = ~covered.all(axis=1)
    if np.any(rest):
        idx = np.flatnonzero(rest)
        got = chain_sag(params, q[idx], kin.frame4[idx])
        for g, v in got.items():
            out[g][idx] = v
    return out

def rest_offset(params: Params, kin: Kinematics) -> dict[str, np.ndarray]:
    """group -> (N, 3): the rest offset of the lumped route's y4 spring coordinates, rho''_tc of Eq. (20):
    compatibility at B (the limb's A-end frame sits off the carriage by minus the sag of B) gives
    ``-sag`` (``readings.rho2_sign = "minus"``); the ``"printed"`` reading takes Eq. (34)'s printed sign."""
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    return {g: sign * v for g, v in sag(params, kin).items()}


def lumped_blocks(params: Params, kin: Kinematics, idx: int) -> list[tuple[np.ndarray, dict[str, np.ndarray]]]:
    """Per limb of pose ``idx``: the gravity rest deflection (2,) of the lumped block on (P joint, y4 joint)
    (:func:`rest_offset` on y4, none on the actuator) and its split {group: (2,)} (the
    ``gravity_rest`` of :class:`spr3pin.closedloop.statics.SpringBlock`)."""
    rest = rest_offset(params, kin.take(idx))
    out = []
    for i in range(3):
        parts = {g: np.array([0.0, v[0, i]]) for g, v in rest.items()}
        out.append((cast(np.ndarray, sum(parts.values())), parts))
    return out

"""Exact derivatives of a machine's tool compliance C and gravity twist t_g in its named parameters
(:mod:`.parameters`), at an assembled configuration, through the linear structure of the statics. Generic.

The statics (:mod:`.statics`) solve K (dq - s r) = tau on the closures' kernel; the twist is t = J_f dq.
With the unit solutions dq_i (the responses to unit wrenches e_i at the tool, spring forces f_i,b) the
adjoint argument gives, for a parameter p that multiplies a block's matrix:

* a **compliance** block (C_b -> p C_b, its rest r_b -> p r_b; in stiffness form K_b -> K_b / p, and
  K_b r_b stays): d t_i / d p = f_i,b^T (C_b f_b + s r_b) / p, the block's unit-load share of the twist
  divided by p (:meth:`.statics.LinearStatics.contributions`); for the compliance,
  d C / d p = F_b^T C_b F_b / p, F_b = [f_1,b ... f_6,b] (k, 6);
* a **stiffness** block (K_b -> p K_b, its rest r_b -> r_b / p, K_b r_b stays):
  d t_i / d p = -dq_i,b^T K_b dq_b / p and d C / d p = -D_b^T K_b D_b / p, D_b the unit solutions' dq on
  the block (k, 6);
* ``spring.NAME.GROUP``: the same with the block's matrix and rest replaced by those of the group's terms;
* ``beam.NAME.EI`` (...): the sum over its segment blocks (stiffness value / segment, so p = the property);
* ``gravity`` (|g|): everything gravity causes is linear in it: d t_g / d g = t_g / g, d C / d g = 0;
* ``mass.LINK``: the generalised load of a unit mass at the link's centre of mass, J_c^T g (J_c the
  LOCAL_WORLD_ALIGNED Jacobian of that point), solved without rests: d t_g / d m = J_f dq of it; d C / d m = 0.

Each is exact (no step); the tests hold them against central differences of the whole model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import pinocchio as pin

from ..errors import InputError
from . import statics as st
from .constraints import world_jacobian
from .description import Machine
from .machine import springs_at
from .parameters import beam_of_block, parameters, source_of, unknown_name

__all__ = ["PoseDerivatives", "derivatives", "link_centres"]


@dataclass(frozen=True)
class PoseDerivatives:
    """At one configuration: C (6, 6), t_g (6,) and, per parameter name, d C / d p (6, 6) and d t_g / d p (6,)."""

    compliance: np.ndarray
    gravity: np.ndarray
    d_compliance: dict[str, np.ndarray]
    d_gravity: dict[str, np.ndarray]


def link_centres(urdf: str) -> dict[str, np.ndarray]:
    """Link name -> its centre of mass in the link frame (the ``<inertial><origin xyz>``), m."""
    out = {}
    for link in ET.fromstring(urdf).iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            origin = inertial.find("origin")
            xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
            out[str(link.get("name"))] = np.array([float(v) for v in xyz.split()])
    return out


def derivatives(m: Machine, q: np.ndarray, names: Sequence[str]) -> PoseDerivatives:
    """C, t_g and their derivatives in ``names`` at the assembled q (module docstring)."""
    src = source_of(m)
    table = {p.name: p for p in parameters(m)}
    for n in names:
        if n not in table:
            raise unknown_name(n, list(table))
    springs, terms = springs_at(m, q)
    ls = st.prepare(m.model, q, m.constraints, springs, m.tool_id)
    units = ls.unit_solutions()
    grav = ls.solve(ls.gravity_load(1.0), 1.0)
    blocks = {b.name: b for b in springs.blocks}
    beams = beam_of_block(src)

    def block_part(bname: str, group: str | None) -> tuple[np.ndarray, np.ndarray]:
        """(d C, d t_g) times p for the block's matrix (and rest), or only its terms of ``group``."""
        b = blocks[bname]
        k = len(b.idx)
        tv = [t for t in terms[bname] if group is None or t.group == group]
        M = cast(np.ndarray, sum(np.reshape(t.matrix, (k, k)) for t in tv))  # one configuration: (k, k)
        if b.kind == "compliance":
            rests = [np.reshape(t.rest, k) for t in tv if t.rest is not None]
            r = cast(np.ndarray, sum(rests)) if rests else np.zeros(k)
            F = np.stack([u.spring_forces[bname] for u in units])  # (6, k)
            return F @ M @ F.T, F @ (M @ grav.spring_forces[bname] + grav.rest_scale * r)
        ix = list(b.idx)
        D = np.stack([u.dq[ix] for u in units])
        return -D @ M @ D.T, -D @ M @ grav.dq[ix]

    dC: dict[str, np.ndarray] = {}
    dg: dict[str, np.ndarray] = {}
    g_norm = float(np.linalg.norm(m.model.gravity.linear))
    centres = link_centres(src.urdf) if any(n.startswith("mass.") for n in names) else {}
    for n in names:
        p = table[n]
        if p.kind == "spring":
            rest = n[len("spring."):]
            bname, group = (rest, None) if rest in blocks else rest.rsplit(".", 1)
            a, b = block_part(bname, group)
            dC[n], dg[n] = a / p.value, b / p.value
        elif p.kind == "beam":
            beam, key = n[len("beam."):].rsplit(".", 1)
            parts = [block_part(bn, None) for bn, bk in beams.items() if bk == (beam, key)]
            dC[n] = np.sum([a for a, _ in parts], axis=0) / p.value
            dg[n] = np.sum([b for _, b in parts], axis=0) / p.value
        elif p.kind == "gravity":
            if not g_norm > 0:
                raise InputError("gravity: the machine has no gravity, so the derivative in |g| is not defined here")
            dC[n], dg[n] = np.zeros((6, 6)), grav.twist / g_norm
        else:  # mass
            link = n[len("mass."):]
            fid = m.model.getFrameId(link)
            pin.computeJointJacobians(m.model, m.data, q)
            pin.updateFramePlacements(m.model, m.data)
            J = world_jacobian(m.model, m.data, fid)
            c = m.data.oMf[fid].rotation @ centres[link]
            Jc = J[:3] - pin.skew(c) @ J[3:]  # v_c = v_o + w x c
            tau = Jc.T @ np.asarray(m.model.gravity.linear)
            dC[n], dg[n] = np.zeros((6, 6)), ls.solve(tau, 0.0).twist
    return PoseDerivatives(compliance=ls.compliance, gravity=grav.twist, d_compliance=dC, d_gravity=dg)

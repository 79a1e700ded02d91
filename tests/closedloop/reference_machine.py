"""The one-pose statics of a machine from files as they were before the batched path (issue 20 item 3):
springs evaluated term by term at one configuration, :class:`spr3pin.closedloop.statics.SpringBlock` built
and validated per pose, :func:`spr3pin.closedloop.statics.prepare` per load part. Kept as the independent
reference the batched :func:`spr3pin.closedloop.machine_path.deflect_path` is tested against (every field to
1e-10), and timed by scripts/bench_machines.py as the per-pose path of before."""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import pinocchio as pin

from spr3pin.closedloop import statics as st
from spr3pin.closedloop.description import BlockSpec, Machine


@dataclass(frozen=True)
class TermValue:
    group: str
    matrix: np.ndarray
    rest: np.ndarray | None = None
    load: str = ""


def block_terms(m: Machine, b: BlockSpec, q: np.ndarray) -> list[TermValue]:
    k = len(b.idx)
    out = []
    for t in b.terms:
        s = t.offset + q[t.variable] if t.variable >= 0 else 1.0
        if t.rest:
            along = m.model.joints[t.along]
            J = np.array(pin.getJointJacobian(m.model, m.data, t.along, pin.WORLD))[:, along.idx_v]
            a = J[:3] if along.shortname().startswith("JointModelP") else J[3:]
            g = float(np.asarray(m.model.gravity.linear) @ a)
            out.append(TermValue(t.group, np.zeros((k, k)), g * cast(np.ndarray, sum(r * s**n for n, r in zip(t.powers, t.rest))), t.load))
        elif t.point is not None:
            A = np.stack([np.array(pin.getJointJacobian(m.model, m.data, j, pin.WORLD))[:3, i]
                          for j, i in zip(b.jids, b.idx)], axis=1)
            R = m.data.oMf[t.frame].rotation
            out.append(TermValue(t.group, A.T @ R @ t.point @ R.T @ A))
        elif t.variable >= 0:
            out.append(TermValue(t.group, cast(np.ndarray, sum(c * s**n for n, c in enumerate(t.coefficients)))))
        else:
            out.append(TermValue(t.group, t.coefficients[0]))
    return out


def springs_at(m: Machine, q: np.ndarray, loads: set[str] | None = None) -> tuple[st.Springs, dict[str, list[TermValue]]]:
    pin.computeJointJacobians(m.model, m.data, q)
    pin.updateFramePlacements(m.model, m.data)
    blocks, terms = [], {}
    for b in m.blocks:
        tv = [t for t in block_terms(m, b, q) if t.rest is None or loads is None or t.load in loads]
        terms[b.name] = tv
        rests = [t.rest for t in tv if t.rest is not None]
        blocks.append(st.SpringBlock(b.idx, cast(np.ndarray, sum(t.matrix for t in tv)), b.kind, b.name,
                                     gravity_rest=cast(np.ndarray, sum(rests)) if rests else None))
    return st.Springs(tuple(blocks)), terms


def reference_deflect(m: Machine, q: np.ndarray, wrench=None, gravity: float = 1.0) -> dict:
    """The fields of a MachineDeflection at the assembled q, as a dict."""
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    springs, terms = springs_at(m, q)
    ls = st.prepare(m.model, q, m.constraints, springs, m.tool_id)
    g_all = ls.gravity_load(gravity)
    loads: dict[str, tuple[np.ndarray, float, set[str] | None]] = {
        "external": (ls.wrench_load(w), 0.0, set()), "gravity": (g_all, gravity, None)}
    if m.load_groups:
        rest = g_all.copy()
        for g, joints in m.load_groups.items():
            tau = -gravity * st.partial_gravity(m.model, q, joints)
            loads[f"gravity/{g}"] = (tau, gravity, {g})
            rest -= tau
        loads["gravity/other"] = (rest, gravity, {""})
    loads["total"] = (loads["external"][0] + g_all, gravity, None)
    sols, term_sets = {}, {}
    for part, (tau, scale, keep) in loads.items():
        if scale == 0 or keep is None or not any(t.rest is not None for tv in terms.values() for t in tv):
            sols[part], term_sets[part] = ls.solve(tau, scale), (ls, terms)
        else:
            sp, tp = springs_at(m, q, keep)
            lsp = st.prepare(m.model, q, m.constraints, sp, m.tool_id)
            sols[part], term_sets[part] = lsp.solve(tau, scale), (lsp, tp)
    units = ls.unit_solutions()
    block_shares: dict[str, dict[str, np.ndarray]] = {b.name: {} for b in springs.blocks}
    group_shares: dict[str, dict[str, np.ndarray]] = {}
    for part, sol in sols.items():
        lsp, tp = term_sets[part]
        shares = lsp.contributions(sol, units)
        for b in lsp.springs.blocks:
            block_shares[b.name][part] = shares[b.name]
            for t in tp[b.name]:
                if b.kind == "compliance":
                    dvec = t.matrix @ sol.spring_forces[b.name]
                    if t.rest is not None:
                        dvec = dvec + sol.rest_scale * t.rest
                    s = np.array([u.spring_forces[b.name] @ dvec for u in units])
                else:
                    ix = list(b.idx)
                    s = np.array([u.dq[ix] @ t.matrix @ sol.dq[ix] for u in units])
                acc = group_shares.setdefault(t.group, {})
                acc[part] = acc.get(part, np.zeros(6)) + s
    pin.framesForwardKinematics(m.model, m.data, q)
    return {"q": np.asarray(q, float), "placement": np.array(m.data.oMf[m.tool_id].homogeneous), "compliance": ls.compliance,
                "parts": {k: s.twist for k, s in sols.items()}, "block_shares": block_shares, "group_shares": group_shares,
                "dq": {k: s.dq for k, s in sols.items()}, "spring_forces": {k: s.spring_forces for k, s in sols.items()}}

"""Poses, springs and the linear statics of a :class:`~.description.Machine` read from files. Generic.

Pose. A pose is the position of the tool frame's origin (m, base axes) and, optionally, the world
direction of the tool axis; :func:`assemble` finds the configuration by Newton on [closures; tool
position; R a - a*] (:func:`spr3pin.closedloop.assembly.newton`) over every joint but the virtual ones
(and the ``orientation_joints``, held at their reference value, when no axis is given), approaching the
target from the reference configuration in halving steps if Newton fails (continuation).

Springs at a pose. Each block's matrix is the sum of its terms evaluated at the configuration
(:mod:`.description`): constant, polynomial in a joint value, or a point compliance in a frame's axes
seen by the block's prismatic joints, A^T R C R^T A.

Statics (:func:`deflect`): :func:`spr3pin.closedloop.statics.prepare` at the assembled q0 with those
springs, under the external wrench at the tool frame (w = [F; M about its origin], base axes) and
gravity, split into the load groups of the file; the twist of the tool frame of every load and the
share of each spring block and each component group (unit-load method: the shares sum to the twist).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import pinocchio as pin

from ..errors import InputError, ReachError
from . import statics as st
from .arrays import real_array
from .assembly import newton
from .description import BlockSpec, Machine

__all__ = ["MAX_ITER", "TOL", "MachineDeflection", "MachineNonlinear", "Pose", "TermValue", "as_pose", "assemble", "block_terms", "deflect", "free_joints", "nonlinear_deflect", "springs_at", "tool_placement", "within_limits"]

TOL = 1e-12
MAX_ITER = 30


@dataclass(frozen=True)
class Pose:
    """Where the tool is: position of the tool frame's origin (m) and, optionally, the tool axis direction."""

    position: np.ndarray
    axis: np.ndarray | None = None


def as_pose(position: Sequence[float], axis: Sequence[float] | None = None) -> Pose:
    """A checked :class:`Pose` (InputError on a wrong shape or a zero axis)."""
    p = real_array(position, "a pose")
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError(f"a pose is the tool position (x, y, z) in metres; got {list(np.ravel(p))}")
    if axis is None:
        return Pose(p)
    a = real_array(axis, "a tool axis")
    n = float(np.linalg.norm(a)) if a.shape == (3,) and np.all(np.isfinite(a)) else 0.0
    if not n > 0:
        raise InputError(f"a tool axis is a non-zero direction (ax, ay, az); got {list(np.ravel(a))}")
    return Pose(p, a / n)


def free_joints(m: Machine, with_axis: bool) -> np.ndarray:
    """v indices Newton moves: all but the virtual joints (and the orientation joints without an axis)."""
    fixed = set(m.held.tolist()) | (set() if with_axis else set(m.orientation.tolist()))
    return np.array([i for i in range(m.nv) if i not in fixed], int)


def tool_placement(m: Machine, q: np.ndarray) -> pin.SE3:
    pin.framesForwardKinematics(m.model, m.data, q)
    return pin.SE3(m.data.oMf[m.tool_id])


def assemble(m: Machine, pose: Pose, q0: np.ndarray | None = None, *, tol: float = TOL, max_iter: int = MAX_ITER,
             max_halvings: int = 5) -> np.ndarray:
    """The configuration with the tool at ``pose`` and every loop closed (see the module docstring);
    ReachError when Newton with continuation does not converge."""
    q_start = pin.neutral(m.model) if q0 is None else np.asarray(q0, float)
    free = free_joints(m, pose.axis is not None)
    cds = [c.createData() for c in m.constraints]
    M0 = tool_placement(m, q_start)
    p0, a0 = M0.translation.copy(), M0.rotation @ m.tool_axis
    err = np.inf
    for halving in range(max_halvings + 1):
        n = 2**halving
        q, ok = q_start.copy(), True
        for k in range(1, n + 1):
            s = k / n
            target = p0 + s * (pose.position - p0)
            axis = None
            if pose.axis is not None:
                a = (1 - s) * a0 + s * pose.axis
                axis = (m.tool_axis, a / np.linalg.norm(a))
            q, err, _ = newton(m.model, m.data, q, m.constraints, cds, free, tol, max_iter, m.tool_id, target, axis)
            if not err < tol:
                ok = False
                break
        if ok:
            return within_limits(m, q, pose)
    where = ", ".join(f"{v:.6g}" for v in pose.position)
    raise ReachError(f"tool position ({where}) m cannot be assembled: residual {err:.3g} after Newton with up to "
                     f"{2**max_halvings} continuation steps")


def within_limits(m: Machine, q: np.ndarray, pose: Pose) -> np.ndarray:
    """q if every joint but the virtual ones is within its URDF limits (a revolute joint's angle taken modulo
    2 pi into them when it can be), else ReachError naming the joint."""
    held = set(m.held.tolist())
    lo, hi = m.model.lowerPositionLimit, m.model.upperPositionLimit
    q = np.array(q, float)
    for j in range(1, m.model.njoints):
        iq, iv = m.model.idx_qs[j], m.model.idx_vs[j]
        if m.model.joints[j].shortname().startswith("JointModelR") and m.model.joints[j].nq == 1:
            mid = 0.5 * (lo[iq] + hi[iq])
            q[iq] -= 2 * np.pi * np.round((q[iq] - mid) / (2 * np.pi))
        if m.model.joints[j].nq == 1 and iv not in held and not (lo[iq] - 1e-12 <= q[iq] <= hi[iq] + 1e-12):
            where = ", ".join(f"{v:.6g}" for v in pose.position)
            raise ReachError(f"tool position ({where}) m: joint {m.model.names[j]} = {q[iq]:.6g} is outside its "
                             f"joint limits [{lo[iq]:.6g}, {hi[iq]:.6g}]")
    return q


@dataclass(frozen=True)
class TermValue:
    """A term of a spring block evaluated at a configuration: its k x k matrix and its gravity rest (k,)."""

    group: str
    matrix: np.ndarray
    rest: np.ndarray | None = None
    load: str = ""


def block_terms(m: Machine, b: BlockSpec, q: np.ndarray) -> list[TermValue]:
    """Each term of block ``b`` at q (joint Jacobians and frame placements computed at q)."""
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
    """(the springs at q, block -> its terms at q); ``loads``: the load groups whose gravity rest terms are
    kept (None: all)."""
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


@dataclass(frozen=True)
class MachineDeflection:
    """The linear statics of one pose: compliance at the tool frame, twists of the loads, their shares."""

    q: np.ndarray  # assembled configuration
    placement: np.ndarray  # (4, 4) tool frame placement
    compliance: np.ndarray  # (6, 6) twist = C w at the tool frame (gravity off)
    parts: dict[str, np.ndarray]  # "external", "gravity", "gravity/<group>", "total" -> (6,)
    block_shares: dict[str, dict[str, np.ndarray]]  # block -> part -> (6,)
    group_shares: dict[str, dict[str, np.ndarray]]  # component group -> part -> (6,)
    dq: dict[str, np.ndarray]  # part -> (nv,) joint deflections
    spring_forces: dict[str, dict[str, np.ndarray]]  # part -> block -> (k,)


def deflect(m: Machine, pose: Pose | None = None, wrench: Sequence[float] | None = None, *,
            q: np.ndarray | None = None, gravity: float = 1.0) -> MachineDeflection:
    """The statics of the module docstring at ``pose`` (or at the assembled configuration ``q``)."""
    if q is None:
        if pose is None:
            raise InputError("deflect needs a pose or a configuration")
        q = assemble(m, pose if isinstance(pose, Pose) else as_pose(pose))
    w = np.zeros(6) if wrench is None else real_array(wrench, "a wrench")
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz] (finite); got {list(np.ravel(w))}")
    springs, terms = springs_at(m, q)
    ls = st.prepare(m.model, q, m.constraints, springs, m.tool_id)
    g_all = ls.gravity_load(gravity)
    # part -> (generalised load, rest scale, the load groups whose rest deflections it carries)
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
    return MachineDeflection(
        q=np.asarray(q, float), placement=np.array(tool_placement(m, q).homogeneous), compliance=ls.compliance,
        parts={k: s.twist for k, s in sols.items()}, block_shares=block_shares, group_shares=group_shares,
        dq={k: s.dq for k, s in sols.items()}, spring_forces={k: s.spring_forces for k, s in sols.items()},
    )


@dataclass(frozen=True)
class MachineNonlinear:
    """The geometrically non-linear equilibrium of one pose next to the linear statics of the same springs."""

    twist: np.ndarray  # (6,) [p - p0; log3(R R0^T)] of the tool frame
    linear: np.ndarray  # (6,) J dq of the linear statics, same loads
    relative_gap: float  # max |twist - linear| / max |linear|
    iterations: int
    step_iterations: tuple[int, ...]
    residual: float
    gravity_scale: float
    steps: int


def nonlinear_deflect(m: Machine, q: np.ndarray, wrench: Sequence[float] | None = None, *, gravity_scale: float = 1.0,
                      steps: int = 10) -> MachineNonlinear:
    """:func:`spr3pin.closedloop.statics.nonlinear_statics` at the assembled q with the springs evaluated there
    (at rest at q), under gravity x ``gravity_scale`` and the wrench, beside the linear twist of the same loads."""
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    springs, _ = springs_at(m, q)
    nl = st.nonlinear_statics(m.model, q, m.constraints, springs, m.tool_id, w, gravity_scale, steps)
    lin = st.prepare(m.model, q, m.constraints, springs, m.tool_id).respond(w, gravity_scale).twist
    gap = float(np.abs(nl.twist - lin).max() / max(np.abs(lin).max(), np.finfo(float).tiny))
    return MachineNonlinear(twist=nl.twist, linear=lin, relative_gap=gap, iterations=nl.iterations,
                            step_iterations=nl.step_iterations, residual=nl.residual, gravity_scale=gravity_scale, steps=steps)

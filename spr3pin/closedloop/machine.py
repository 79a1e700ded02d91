"""Poses, springs and the linear statics of a :class:`~.description.Machine` read from files. Generic.

Pose. A pose is the position of the tool frame's origin (m, the machine's axes: its ``[report] frame``, else
the URDF's world; :mod:`.frames`) and, optionally, the direction of the tool axis a* or the tool frame's whole orientation R* (:func:`as_pose`, rpy = (roll,
pitch, yaw), R = Rz Ry Rx). :func:`assemble_pose` finds the configuration by damped, rank-revealing
Gauss-Newton (:func:`spr3pin.closedloop.assembly.gauss_newton`) on [closures; p - p*; the tilt of R a
from a* (2 rows); log3(R R*^T)] (those given) over every joint but the virtual ones (and the
``orientation_joints``, held at their reference value, when no orientation is given), approaching the
target from the reference configuration in halving steps if it fails (continuation).

Open freedoms. k = :func:`orientation_mobility`, the rotations the tool can still make at a fixed
position. Those the pose does not give are set so: none open (k = 0 as the 3-SPR, or the orientation
joints held, or an axis on a 5-axis machine) - nothing to set; k = 3 (a 6-DOF machine) - position only:
the reference orientation R_ref (zero joint values) as a target, with an axis: R* = (the smallest turn
taking R_ref a onto a*) R_ref, i.e. no spin about the axis; 0 < k < 3 without orientation joints - R_ref
(or the turned one) as a secondary task in the null space of the others (as close as the machine
allows). :class:`Assembled` ``resolved`` says which, in one line. Failure is a one-line ReachError
naming each task's residual and why (beyond the mobility, near a singular configuration, out of reach).

Springs at a pose. Each block's matrix is the sum of its terms evaluated at the configuration
(:mod:`.description`, evaluated by :mod:`.machine_springs`): constant, polynomial in a joint value, or a
point compliance in a frame's axes seen by the block's prismatic joints, A^T R C R^T A.

Statics (:func:`deflect`): the linearised statics (:mod:`.statics`) at the assembled q0 with those
springs, under the external wrench at the tool frame (w = [F; M about its origin], the machine's axes) and
gravity, split into the load groups of the file; the twist of the tool frame of every load and the
share of each spring block and each component group (unit-load method: the shares sum to the twist).
It is :func:`spr3pin.closedloop.machine_path.deflect_path`, the batched statics of a tool path, with one pose.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from ..errors import InputError, ReachError
from . import beam_layout
from . import statics as st
from .arrays import real_array
from .assembly import RCOND, GaussNewton, cross, gauss_newton, lu_step, normal_plane, rotation_task, tilt_task
from .constraints import calc_closures, stacked_jacobian, stacked_residual, world_jacobian
from .description import Machine
from .machine_springs import TermArrays, evaluate, world_jacobians

__all__ = ["MAX_ITER", "NEAR_SINGULAR", "SINGULAR", "TOL", "Assembled", "MachineDeflection", "MachineNonlinear", "Pose", "as_pose", "assemble", "assemble_near", "assemble_near_batch", "assemble_pose", "constraint_datas", "deflect", "free_joints", "limits_batch", "nonlinear_deflect", "orientation_mobility", "pose_text", "reference_rotation", "rpy_matrix", "rpy_text", "smallest_turn", "springs_at", "tool_placement", "within_limits"]

TOL = 1e-12
MAX_ITER = 30


@dataclass(frozen=True)
class Pose:
    """Where the tool is: position of the tool frame's origin (m, world axes) and, optionally, the tool axis
    direction (world, unit) or the full orientation ``rotation`` (3, 3) of the tool frame in the world.
    A field left None is a freedom the user did not give (see :func:`assemble` for how it is resolved)."""

    position: np.ndarray
    axis: np.ndarray | None = None
    rotation: np.ndarray | None = None


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) of (roll, pitch, yaw) in radians, world axes (``pin.rpy.rpyToMatrix``);
    InputError unless three finite numbers."""
    r = real_array(rpy, "a tool orientation (roll, pitch, yaw)")
    if r.shape != (3,) or not np.all(np.isfinite(r)):
        raise InputError(f"an orientation is (roll, pitch, yaw) in radians, finite; got {[float(v) for v in np.ravel(r)]}")
    return np.array(pin.rpy.rpyToMatrix(r))


def as_pose(position: Sequence[float], axis: Sequence[float] | None = None, rpy: Sequence[float] | None = None) -> Pose:
    """A checked :class:`Pose` (InputError on a wrong shape, a non-finite number, a zero axis, or an axis and
    an orientation given together); ``rpy`` = (roll, pitch, yaw), see :func:`rpy_matrix`."""
    p = real_array(position, "a pose")
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError(f"a pose is the tool position (x, y, z) in metres; got {list(np.ravel(p))}")
    if axis is not None and rpy is not None:
        raise InputError("give the tool axis or the orientation (roll, pitch, yaw), not both: the orientation fixes the axis")
    if rpy is not None:
        return Pose(p, rotation=rpy_matrix(rpy))
    if axis is None:
        return Pose(p)
    a = real_array(axis, "a tool axis")
    n = float(np.linalg.norm(a)) if a.shape == (3,) and np.all(np.isfinite(a)) else 0.0
    if not n > 0:
        raise InputError("a tool axis is a non-zero direction (ax, ay, az); got (" + ", ".join(f"{float(v):g}" for v in np.ravel(a)) + ")")
    return Pose(p, a / n)


def free_joints(m: Machine, with_axis: bool) -> np.ndarray:
    """v indices Newton moves: all but the virtual joints (and the orientation joints without an axis)."""
    key = ("free_joints", bool(with_axis))
    if key not in m.cache:
        fixed = set(m.held.tolist()) | (set() if with_axis else set(m.orientation.tolist()))
        m.cache[key] = np.array([i for i in range(m.nv) if i not in fixed], int)
    return np.array(m.cache[key])


def tool_placement(m: Machine, q: np.ndarray) -> pin.SE3:
    pin.framesForwardKinematics(m.model, m.data, q)
    return pin.SE3(m.data.oMf[m.tool_id])


SINGULAR = 1e-8  # a singular value below SINGULAR x the largest counts as lost rank (mobility)
NEAR_SINGULAR = 1e-2  # a failed assembly is "near a singular configuration" when the Jacobian's conditioning
# (smallest kept / largest singular value) there is below NEAR_SINGULAR x its value at the reference configuration


def _rank(A: np.ndarray) -> int:
    s = np.linalg.svd(A, compute_uv=False) if A.size else np.zeros(0)
    return int(np.sum(s > SINGULAR * s[0])) if s.size and s[0] > 0 else 0


def _primary(m: Machine, q: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(closures and tool position Jacobian, tool angular Jacobian) over ``free`` at q (LOCAL_WORLD_ALIGNED)."""
    cds = calc_closures(m.model, m.data, q, m.constraints)
    Jf = world_jacobian(m.model, m.data, m.tool_id)
    return np.vstack([stacked_jacobian(m.model, m.data, m.constraints, cds), Jf[:3]])[:, free], Jf[3:, free]


def orientation_mobility(m: Machine, free: np.ndarray) -> int:
    """How many rotations of the tool the joints ``free`` can make with the loops closed and the tool position
    fixed, at the reference configuration: rank(J_omega N), N the null space of [closures; tool position]
    (0 for the 3-SPR: its orientation follows its position; 3 for a 6-DOF machine)."""
    key = ("orientation_mobility", tuple(free.tolist()))
    if key not in m.cache:
        J, Jw = _primary(m, pin.neutral(m.model), free)
        _, s, Vt = np.linalg.svd(J, full_matrices=True)
        rank = int(np.sum(s > SINGULAR * s[0])) if s.size and s[0] > 0 else 0
        m.cache[key] = _rank(Jw @ Vt[rank:].T)
    return int(m.cache[key])


def reference_rotation(m: Machine) -> np.ndarray:
    """The tool frame's orientation at the reference configuration (zero joint values)."""
    if "reference_rotation" not in m.cache:
        m.cache["reference_rotation"] = np.array(tool_placement(m, pin.neutral(m.model)).rotation)
    return np.array(m.cache["reference_rotation"])


def smallest_turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation of least angle taking the unit vector a onto the unit vector b (about a x b)."""
    c = cross(a, b)
    n = float(np.linalg.norm(c))
    angle = float(np.arctan2(n, float(a @ b)))
    if n < 1e-15:
        if angle < 1.0:
            return np.eye(3)
        c, n = cross(a, np.eye(3)[int(np.argmin(np.abs(a)))]), 1.0  # a half turn about a normal to a
        c /= np.linalg.norm(c)
    return np.array(pin.exp3(c / n * angle))


def rpy_text(R: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in pin.rpy.matrixToRpy(R)) + ") rad"


@dataclass(frozen=True)
class Assembled:
    """An assembled pose: the configuration q and how the orientation freedoms the pose did not give were
    resolved: ``mobility`` rotations of the tool possible at a fixed position, ``open`` of them not given,
    ``resolved`` one line saying how they were set."""

    q: np.ndarray
    mobility: int
    open: int
    resolved: str


def _resolve(m: Machine, pose: Pose) -> tuple[np.ndarray, int, int, str, np.ndarray | None, np.ndarray | None]:
    """(free v indices, mobility, open rotations, the line, a primary orientation target, a secondary one)."""
    oriented = pose.axis is not None or pose.rotation is not None
    free = free_joints(m, oriented)
    k = orientation_mobility(m, free)
    given = 3 if pose.rotation is not None else 2 if pose.axis is not None else 0
    held = "" if oriented or not m.orientation.size else (
        "the orientation joints " + ", ".join(m.model.names[j] for j in range(1, m.model.njoints)
                                              if m.model.idx_vs[j] in m.orientation.tolist()) + " held at their reference values; ")
    if pose.rotation is not None:
        return free, k, 0, "orientation: as given", None, None
    if k <= given:
        what = "the tool axis as given, " if given else held
        return free, k, 0, f"orientation: {what}the rest set by the position (no orientation freedom left)", None, None
    R_ref = reference_rotation(m)
    if pose.axis is None:
        target, how = R_ref, f"held at the reference orientation (roll, pitch, yaw) = {rpy_text(R_ref)}"
    else:
        target = smallest_turn(R_ref @ m.tool_axis, pose.axis) @ R_ref
        how = "the reference orientation turned onto the tool axis by the smallest rotation (no spin about the axis)"
    n = k - given
    head = f"orientation: {held}{n} rotation{'s' if n > 1 else ''} not given: "
    if k == 3:  # full rotational mobility: the target is reachable, a primary task
        return free, k, n, head + how, target, None
    return free, k, n, head + "as close as the machine allows to " + how.replace("held at ", ""), None, target


def assemble_pose(m: Machine, pose: Pose, q0: np.ndarray | None = None, *, tol: float = TOL, max_iter: int = MAX_ITER,
                  max_halvings: int = 5) -> Assembled:
    """The configuration with the tool at ``pose`` and every loop closed, and how the orientation the pose
    left open was resolved (see the module docstring); ReachError when the damped Gauss-Newton with
    continuation does not converge (naming the residual, and a singular configuration when the assembly
    Jacobian lost rank there)."""
    q_start = pin.neutral(m.model) if q0 is None else np.asarray(q0, float)
    if m.layouts:
        beam_layout.place(m.model, m.layouts, q_start)
    free, k, n_open, line, R_primary, R_secondary = _resolve(m, pose)
    rotation = pose.rotation if pose.rotation is not None else R_primary
    cds = constraint_datas(m)
    M0 = tool_placement(m, q_start)
    p0, a0, R0 = M0.translation.copy(), M0.rotation @ m.tool_axis, M0.rotation.copy()
    turn = None if rotation is None else np.array(pin.log3(rotation @ R0.T))
    first = None
    for halving in range(max_halvings + 1):
        n = 2**halving
        q, ok = q_start.copy(), True
        for j in range(1, n + 1):
            s = j / n
            axis = None
            if pose.axis is not None and rotation is None:
                a = (1 - s) * a0 + s * pose.axis
                axis = (m.tool_axis, a / np.linalg.norm(a))
            res = gauss_newton(m.model, m.data, q, m.constraints, cds, free, tol, max_iter, m.tool_id,
                               position=p0 + s * (pose.position - p0), axis=axis,
                               rotation=None if turn is None else np.array(pin.exp3(s * turn)) @ R0,
                               secondary=R_secondary)
            q = res.q
            if first is None:
                first = res
            if not res.err < tol or (axis is not None and (tool_placement(m, q).rotation @ m.tool_axis) @ axis[1] <= 0):
                ok = False
                break
        if ok:
            return Assembled(within_limits(m, q, pose), k, n_open, line)
    assert first is not None
    raise ReachError(_failure(m, pose, free, k, first))


class _Near:
    """The Gauss-Newton of :func:`assemble_near` at one pose: the targets set up at the start, the residual at a
    trial configuration (placements and joint Jacobians computed, so that the Jacobian and, at the last
    iterate, the caller read them), the Jacobian of the last residual. ``ok`` False where :func:`assemble_pose`
    would take another path from the start (a secondary orientation task)."""

    def __init__(self, m: Machine, pose: Pose, resolved: tuple | None = None) -> None:
        free, k, n_open, line, R_primary, R_secondary = _resolve(m, pose) if resolved is None else resolved
        self.m, self.pose, self.free, self.k, self.n_open, self.line = m, pose, free, k, n_open, line
        self.ok = R_secondary is None
        self.cds = constraint_datas(m)
        self.rotation = pose.rotation if pose.rotation is not None else R_primary
        self.axis = None
        if pose.axis is not None and self.rotation is None:
            self.axis = (m.tool_axis, pose.axis / np.linalg.norm(pose.axis))  # (1 - s) a0 + s a* at s = 1
        self.plane = None if self.axis is None else normal_plane(self.axis[1])
        self.position: np.ndarray | None = None
        self.target: np.ndarray | None = None

    def start(self, q0: np.ndarray) -> np.ndarray:
        """The residual at the start q0, the targets set there (the continuation's at s = 1)."""
        m = self.m
        model, data, tid = m.model, m.data, m.tool_id
        if m.layouts:  # the beams along a joint laid out at the start (the closures at their rest do not depend on it)
            beam_layout.place(model, m.layouts, q0, inertias=False)
        pin.computeJointJacobians(model, data, q0)
        M0 = pin.updateFramePlacement(model, data, tid)
        p0 = M0.translation.copy()
        self.position = p0 + (self.pose.position - p0)
        if self.rotation is not None:
            R0 = M0.rotation.copy()
            self.target = np.array(pin.exp3(np.array(pin.log3(self.rotation @ R0.T)))) @ R0
        return self.residual(None, M0)

    def residual(self, q: np.ndarray | None, M: pin.SE3 | None = None) -> np.ndarray:
        """[closures; p - p*; the tilt or rotation task] at q (None: at the placements computed last; ``M`` the
        tool frame's placement there if the caller has it)."""
        m = self.m
        model, data, tid = m.model, m.data, m.tool_id
        if q is not None:  # the joint placements and Jacobians, the tool frame's placement
            pin.computeJointJacobians(model, data, q)
            M = pin.updateFramePlacement(model, data, tid)
        elif M is None:
            M = data.oMf[tid]
        rs = []
        for cm, cd in zip(m.constraints, self.cds):
            cm.calc(model, data, cd)
            rs.append(cd.constraint_position_error)
        rs.append(M.translation - self.position)
        if self.axis is not None:
            a = M.rotation @ m.tool_axis
            rs.append(self.plane @ ((a - self.axis[1]) + self.axis[1]))  # tilt_task's numbers
        elif self.target is not None:
            rs.append(pin.log3(M.rotation @ self.target.T))
        return np.concatenate(rs, axis=None)

    def jacobian(self) -> np.ndarray:
        """The residual's Jacobian in the free joints, at the configuration of the last residual."""
        m = self.m
        model, data, tid = m.model, m.data, m.tool_id
        Js = [np.asarray(cm.jacobian(model, data, cd)).reshape(-1, model.nv) for cm, cd in zip(m.constraints, self.cds)]
        Js.append(world_jacobian(model, data, tid)[:3])
        if self.axis is not None:
            Js.append(tilt_task(model, data, tid, self.axis, self.plane)[1])
        elif self.target is not None:
            Js.append(rotation_task(model, data, tid, self.target)[1])
        return np.vstack(Js)[:, self.free]

    def step(self, q: np.ndarray, dv_free: np.ndarray) -> np.ndarray:
        dv = np.zeros(self.m.model.nv)
        dv[self.free] = dv_free
        return pin.integrate(self.m.model, q, dv)

    def axis_kept(self) -> bool:
        """At the converged configuration (``m.data`` there): the tool axis not reversed."""
        m = self.m
        return self.axis is None or (m.data.oMf[m.tool_id].rotation @ m.tool_axis) @ self.axis[1] > 0

    def assembled(self, q: np.ndarray) -> Assembled | None:
        """The result at the converged q (``m.data`` there): None where the tool axis is reversed."""
        if not self.axis_kept():
            return None
        return Assembled(within_limits(self.m, q, self.pose), self.k, self.n_open, self.line)


def _iterate(task: _Near, q0: np.ndarray, tol: float, max_iter: int) -> np.ndarray | None:
    """The Gauss-Newton of :func:`assemble_near` from q0: the converged q (``m.data`` there), or None where a
    step would be halved, the residual is not finite, it does not converge or the tool axis is reversed."""
    q = np.array(q0, float)
    r = task.start(q)
    norm = -1.0  # ||r||, computed where a step is taken (a start that converges takes none)
    for it in range(max_iter + 1):
        rl = r.tolist()  # a short vector: the max of its |entries| in Python, faster than numpy's reduction
        err = max(map(abs, rl), default=0.0)
        if not math.isfinite(err) or any(map(math.isnan, rl)):
            return None
        if err < tol:
            break
        if it == max_iter:
            return None
        if norm < 0.0:
            norm = math.sqrt(float(r @ r))
        qn = task.step(q, -lu_step(task.jacobian(), r, RCOND))
        rn = task.residual(qn)
        nn = math.sqrt(float(rn @ rn))  # np.linalg.norm's numbers
        if not nn < norm:
            return None  # a halved step: gauss_newton's line search
        q, r, norm = qn, rn, nn
    return q if task.axis_kept() else None


def assemble_near(m: Machine, pose: Pose, q0: np.ndarray, *, tol: float = TOL, max_iter: int = MAX_ITER) -> Assembled | None:
    """:func:`assemble_pose` from a start ``q0`` near the solution (a tool path's warm start) where its first
    damped Gauss-Newton converges with every full step accepted: the same iterates, at a fraction of the cost
    (constraint datas and the targets set up once, the residual alone at a trial configuration and its
    Jacobian only where another step is needed, the step by :func:`~spr3pin.closedloop.assembly.lu_step`).
    None where :func:`assemble_pose` would take another path (a step halved, a secondary orientation task, no
    convergence, the tool axis reversed): the caller runs it. ReachError (as it) for a joint out of its limits.
    On success ``m.data`` and :func:`constraint_datas` are left at the returned q (before the joint limits' 2 pi
    turns of revolute angles): joint placements and Jacobians, the tool frame's placement, closures calculated."""
    task = _Near(m, pose)
    if not task.ok:
        return None
    q = _iterate(task, q0, tol, max_iter)
    return None if q is None else task.assembled(q)


def assemble_near_batch(m: Machine, poses: Sequence[Pose], starts: np.ndarray, at: Callable[[int, np.ndarray], None] | None = None,
                        *, tol: float = TOL, max_iter: int = MAX_ITER) -> list[Assembled | None]:
    """:func:`assemble_near` of every pose from its start (N, nq), each start corrected by the previous pose's
    correction (its configuration minus its start: where the starts are off by a smooth error, as a closed
    form on a URDF's rounded numbers, the pose is then assembled at its first residual, without a Newton step),
    or from the start itself where that fails; the poses visited in the order of :func:`_visit_order` (the
    given one on a path, a space-filling curve through scattered ones, so that the previous pose is near); the joint limits checked for all at once. ``at(i, q)`` is called
    where pose i converged, with ``m.data`` and :func:`constraint_datas` at q (as :func:`assemble_near` leaves
    them). None for a pose where :func:`assemble_near` from either start gives None or a ReachError (the
    joint limits): the caller assembles it otherwise."""
    out: list[Assembled | None] = [None] * len(poses)
    plain = None  # the resolution of a pose without orientation: the same for all of them
    done: dict[int, tuple[_Near, np.ndarray]] = {}
    corr = None
    for i in _visit_order(np.array([p.position for p in poses])):
        pose = poses[i]
        if pose.axis is None and pose.rotation is None:
            plain = _resolve(m, pose) if plain is None else plain
            task = _Near(m, pose, plain)
        else:
            task = _Near(m, pose)
        if not task.ok:
            continue
        q = None if corr is None else _iterate(task, starts[i] + corr, tol, max_iter)
        if q is None:
            q = _iterate(task, starts[i], tol, max_iter)
        if q is None:
            continue
        done[i] = (task, q)
        corr = q - starts[i]
        if at is not None:
            at(i, q)
    if done:  # the joint limits of all of them at once (within_limits)
        ids = sorted(done)
        Q, ok = limits_batch(m, np.array([done[i][1] for i in ids]))
        for i, qi, good in zip(ids, Q, ok):
            task = done[i][0]
            out[i] = Assembled(qi, task.k, task.n_open, task.line) if good else None
    return out


def _visit_order(P: np.ndarray) -> Sequence[int]:
    """An order of the positions P (n, 3) in which each is near the one before: the given order where its path
    is the shorter, else the Z-order (Morton) curve through a 1024^3 grid of their bounding box (scattered
    poses)."""
    n = len(P)
    if n < 3:
        return range(n)
    lo, hi = P.min(axis=0), P.max(axis=0)
    cells = np.minimum(((P - lo) / np.where(hi > lo, hi - lo, 1.0) * 1024).astype(np.int64), 1023)
    code = np.zeros(n, np.int64)
    for b in range(10):
        for k in range(3):
            code |= ((cells[:, k] >> b) & 1) << (3 * b + k)
    z = np.argsort(code, kind="stable")
    given = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
    return range(n) if given <= float(np.linalg.norm(np.diff(P[z], axis=0), axis=1).sum()) else z.tolist()


def limits_batch(m: Machine, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Q with the revolute angles turned into their limits, (N,) every joint within them) of
    :func:`within_limits` for N configurations (N, nq)."""
    rq, mid, _, cq, (lo, hi) = _limits(m)
    Q = np.array(Q, float)
    Q[:, rq] -= 2 * np.pi * np.round((Q[:, rq] - mid) / (2 * np.pi))
    ok = ((lo[cq] - 1e-12 <= Q[:, cq]) & (Q[:, cq] <= hi[cq] + 1e-12)).all(axis=1)
    return Q, ok


def assemble(m: Machine, pose: Pose, q0: np.ndarray | None = None, *, tol: float = TOL, max_iter: int = MAX_ITER,
             max_halvings: int = 5) -> np.ndarray:
    """The configuration of :func:`assemble_pose`."""
    return assemble_pose(m, pose, q0, tol=tol, max_iter=max_iter, max_halvings=max_halvings).q


def pose_text(pose: Pose) -> str:
    out = "tool position (" + ", ".join(f"{v:.6g}" for v in pose.position) + ") m"
    if pose.rotation is not None:
        out += ", (roll, pitch, yaw) " + rpy_text(pose.rotation)
    elif pose.axis is not None:
        out += ", axis (" + ", ".join(f"{v:.6g}" for v in pose.axis) + ")"
    return out


def _failure(m: Machine, pose: Pose, free: np.ndarray, mobility: int, res: GaussNewton) -> str:
    """The one line of a pose that cannot be assembled: the residual of each task at the closest
    configuration of the direct (one-step) attempt; why: an orientation beyond the machine's ``mobility``
    (rotations at a fixed position), a singular configuration (the Jacobian of the closures and the tool
    frame has lower rank there than at the reference configuration), or else out of reach."""
    nc = stacked_residual(calc_closures(m.model, m.data, res.q, m.constraints)).size
    r = res.residual
    parts = [f"closures {np.abs(r[:nc]).max(initial=0.0):.3g}", f"position {np.abs(r[nc:nc + 3]).max(initial=0.0):.3g} m"]
    if r.size > nc + 3:
        parts.append(f"orientation {np.linalg.norm(r[nc + 3:]):.3g} rad")
    why = "out of the machine's reach"
    given = 3 if pose.rotation is not None else 2 if pose.axis is not None else 0
    if given > mobility:
        why = (f"at a fixed tool position the machine turns the tool about {mobility} ax{'i' if mobility == 1 else 'e'}s, "
               f"the pose sets {given}: this orientation is out of its mobility")
    elif np.all(np.isfinite(res.q)):
        at, ref = (np.vstack(_primary(m, q, free)) for q in (res.q, pin.neutral(m.model)))
        k = _rank(ref)  # 0 where the machine has no free joint: then nothing is singular, the pose is out of reach
        if k:
            s_at, s_ref = (np.linalg.svd(a, compute_uv=False) for a in (at, ref))
            ratio_at, ratio_ref = s_at[k - 1] / s_at[0], s_ref[k - 1] / s_ref[0]
            if ratio_at < NEAR_SINGULAR * ratio_ref:
                why = (f"near a singular configuration (the Jacobian of the closures and the tool frame there has singular "
                       f"values down to {ratio_at:.2g} of the largest, {ratio_ref:.2g} at the reference configuration)")
    return (f"{pose_text(pose)} cannot be assembled: {why}; closest residual: {', '.join(parts)} "
            f"(damped Gauss-Newton, {res.status}, then up to 32 continuation steps)")


def _limits(m: Machine) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q indices of the one-angle revolute joints, their mid-ranges, joint ids of the checked joints (one
    coordinate, not virtual), their q indices, ...) of :func:`within_limits`, computed once per machine."""
    if "limits" not in m.cache:
        held = set(m.held.tolist())
        lo, hi = m.model.lowerPositionLimit, m.model.upperPositionLimit
        rev = [j for j in range(1, m.model.njoints)
               if m.model.joints[j].shortname().startswith("JointModelR") and m.model.joints[j].nq == 1]
        checked = [j for j in range(1, m.model.njoints) if m.model.joints[j].nq == 1 and m.model.idx_vs[j] not in held]
        rq = np.array([m.model.idx_qs[j] for j in rev], int)
        m.cache["limits"] = (rq, 0.5 * (lo[rq] + hi[rq]), np.array(checked, int),
                             np.array([m.model.idx_qs[j] for j in checked], int), np.array([lo, hi]))
    return m.cache["limits"]


def within_limits(m: Machine, q: np.ndarray, pose: Pose) -> np.ndarray:
    """q if every joint but the virtual ones is within its URDF limits (a revolute joint's angle taken modulo
    2 pi into them when it can be), else ReachError naming the joint."""
    rq, mid, checked, cq, (lo, hi) = _limits(m)
    q = np.array(q, float)
    q[rq] -= 2 * np.pi * np.round((q[rq] - mid) / (2 * np.pi))
    bad = ~((lo[cq] - 1e-12 <= q[cq]) & (q[cq] <= hi[cq] + 1e-12))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        j, iq = int(checked[k]), int(cq[k])
        raise ReachError(f"{pose_text(pose)}: joint {m.model.names[j]} = {q[iq]:.6g} is outside its "
                         f"joint limits [{lo[iq]:.6g}, {hi[iq]:.6g}]")
    return q


def constraint_datas(m: Machine) -> list:
    """The machine's closure constraint datas, created once and reused by every assembly."""
    if "constraint_datas" not in m.cache:
        m.cache["constraint_datas"] = [c.createData() for c in m.constraints]
    return m.cache["constraint_datas"]


def springs_at(m: Machine, q: np.ndarray, loads: set[str] | None = None) -> tuple[st.Springs, dict[str, tuple[TermArrays, ...]]]:
    """(the springs at q, block -> its terms at q, arrays over one configuration); ``loads``: the load groups
    whose gravity rest terms are kept (None: all). The terms are :func:`spr3pin.closedloop.machine_springs.evaluate`'s."""
    J, rot = world_jacobians(m, np.asarray(q, float))
    blocks, terms = [], {}
    for b in evaluate(m, np.asarray(q, float)[None], J, rot):
        tv = b.kept(loads)
        terms[b.spec.name] = tv
        r = b.rest(loads)
        blocks.append(st.SpringBlock(b.spec.idx, b.matrix[0], b.spec.kind, b.spec.name,
                                     gravity_rest=None if r is None else r[0]))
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
    resolved: str = ""  # how the orientation freedoms the pose did not give were set (Assembled.resolved)


def deflect(m: Machine, pose: Pose | None = None, wrench: Sequence[float] | None = None, *,
            q: np.ndarray | None = None, gravity: float = 1.0) -> MachineDeflection:
    """The statics of the module docstring at ``pose`` (or at the assembled configuration ``q``): the batched
    :func:`spr3pin.closedloop.machine_path.deflect_path` with one pose."""
    from .machine_path import deflect_path

    resolved = ""
    if q is None:
        if pose is None:
            raise InputError("deflect needs a pose or a configuration")
        a = assemble_pose(m, pose if isinstance(pose, Pose) else as_pose(pose))
        q, resolved = a.q, a.resolved
    return replace(deflect_path(m, wrench=wrench, qs=np.asarray(q, float)[None], gravity=gravity)[0], resolved=resolved)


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
    w = np.zeros(6) if wrench is None else real_array(wrench, "a wrench")
    if m.layouts:
        raise InputError(f"the non-linear statics of beam {m.layouts[0].name!r}, whose layout follows a joint, is not "
                         "computed (its segments are laid out per configuration only for the linear statics)")
    springs, _ = springs_at(m, q)
    nl = st.nonlinear_statics(m.model, q, m.constraints, springs, m.tool_id, w, gravity_scale, steps)
    lin = st.prepare(m.model, q, m.constraints, springs, m.tool_id).respond(w, gravity_scale).twist
    gap = float(np.abs(nl.twist - lin).max() / max(np.abs(lin).max(), np.finfo(float).tiny))
    return MachineNonlinear(twist=nl.twist, linear=lin, relative_gap=gap, iterations=nl.iterations,
                            step_iterations=nl.step_iterations, residual=nl.residual, gravity_scale=gravity_scale, steps=steps)

"""The linear statics of a machine from files along a tool path: N poses at once. Generic.

:func:`deflect_path` is the one implementation of the statics of :mod:`.machine` (``machine.deflect`` is it
with N = 1). Per pose, only what Pinocchio must compute: the assembly (warm-started from the neighbouring
pose's configuration, or from a caller's starts, :func:`assemble_path`), then at the assembled q (read from
the assembly's last iterate where it can be) the world joint Jacobians, the closure and tool-frame Jacobians
and the tool placement (:func:`kinematics`). Everything else is batched numpy over the poses, in chunks of
:data:`CHUNK`: the generalised gravity of the machine and of each load group from those Jacobians
(:mod:`.gravity_batch`; per pose by Pinocchio where a joint has more than one coordinate), the rotations of the
frames the springs name (:func:`frame_rotations`), the springs (:mod:`.machine_springs`, the file's matrices checked
once per machine), their split into
stiffness and rigid rows, the null-space statics (:mod:`.statics_batch`) of every load part and of the six
unit wrenches, and the shares of the blocks and component groups (unit-load method, see
:meth:`spr3pin.closedloop.statics.LinearStatics.contributions`).

Where every block is a compliance without rigid direction and the springs' coordinates are coordinates of the
mobility (the other joints as many as the closures' rows, their block of Jc regular), the statics is solved in
those coordinates (:func:`_coordinate_form`: f = G^T tau, dq_s = C_s f, no nv x nv matrix); else by the null
space of the closures and the rigid rows. Beams along a joint (:mod:`.beam_layout`) are laid out at each
pose before its Jacobians, and the batched gravity takes their origins and inertias per pose.

Load parts (as in :func:`spr3pin.closedloop.machine.deflect`): ``external`` (J_f^T w, no rest), ``gravity``
(-s g(q), every gravity rest), ``gravity/<group>`` (-s g_group(q), the rests of that group), ``gravity/other``
(the rest of the weight, the rests of no group) and ``total``; s the gravity factor; and the caller's
``reduced`` parts (generalised loads reduced to a wrench at the tool, :func:`deflect_path`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InputError, ReachError
from ..io import progress
from . import beam_layout, gravity_batch
from . import machine_springs as ms
from . import statics as st
from .arrays import real_array
from .description import Machine
from .machine import Assembled, MachineDeflection, Pose, assemble_near, assemble_near_batch, assemble_pose, constraint_datas
from .statics_batch import batch_statics, group_rows, null_spaces

__all__ = ["CHUNK", "MAX_JOINT_STEP", "LoadParts", "MachineKinematics", "PathDeflection", "assemble_path", "deflect_path", "kinematics"]

CHUNK = 1024  # poses per batched statics (bounds the memory: ~50 kB per pose on a 30-joint machine, ~50 MB a chunk; fewer chunks, less overhead per pose)


@dataclass
class _Cache:
    """What a machine needs once: the checked blocks, the load groups' massless copies, constraint datas."""

    varying: tuple[bool, ...]
    frames: tuple[int, ...]
    groups: tuple[tuple[pin.Model, pin.Data], ...]
    cdatas: list[Any]
    revolute: np.ndarray  # v indices of the one-angle revolute joints
    chains: _Chains | None  # the frames' chains for frame_rotations (None: per pose by Pinocchio)
    tree: gravity_batch.Tree | None  # the batched generalised gravities (None: per pose by Pinocchio)


def _cache(m: Machine) -> _Cache:
    c = m.cache.get("path")
    if c is None:
        groups = tuple((pm, pm.createData()) for pm in (st.partial_model(m.model, j) for j in m.load_groups.values()))
        frames = ms.frames_used(m)
        c = _Cache(varying=ms.check_blocks(m), frames=frames, groups=groups, chains=_chains(m.model, frames),
                   tree=gravity_batch.tree(m.model, list(m.load_groups.values())),
                   cdatas=[cm.createData() for cm in m.constraints],
                   revolute=np.array([m.model.idx_vs[j] for j in range(1, m.model.njoints)
                                      if m.model.joints[j].shortname().startswith("JointModelR") and m.model.joints[j].nq == 1], int))
        if m.layouts and c.tree is None:
            raise InputError(f"beam {m.layouts[0].name!r} follows a joint: its statics need every joint of the machine of "
                             "one coordinate (revolute about an axis, or prismatic)")
        m.cache["path"] = c
    return c


@dataclass(frozen=True)
class MachineKinematics:
    """What the statics need from Pinocchio at N assembled configurations (arrays over the poses)."""

    q: np.ndarray  # (N, nq)
    J: np.ndarray  # (N, 6, nv) world joint Jacobians
    Jc: np.ndarray  # (N, nc, nv) closure Jacobians
    Jf: np.ndarray  # (N, 6, nv) tool frame Jacobian, LOCAL_WORLD_ALIGNED
    placement: np.ndarray  # (N, 4, 4) tool frame
    rotations: dict[int, np.ndarray]  # frame -> (N, 3, 3)
    g: np.ndarray  # (N, nv) generalised gravity of the machine
    g_groups: np.ndarray  # (N, groups, nv) of each load group's bodies


def frame_rotations(m: Machine, qs: np.ndarray) -> dict[int, np.ndarray]:
    """frame -> (N, 3, 3) the world rotations of the frames the springs name at the configurations qs (N, nq),
    batched over the poses where every joint of their chains has one coordinate (revolute about an axis, or
    prismatic): R_i = R_parent R_placement,i exp([a_i] q_i) (Rodrigues), R_f = R_joint R_placement,f, Pinocchio's
    forward kinematics written over arrays (equal to it to round-off). Else per pose by Pinocchio."""
    c = _cache(m)
    n = len(qs)
    if c.chains is None:
        model, data = m.model, m.data
        out = {f: np.zeros((n, 3, 3)) for f in c.frames}
        for i, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            for f, r in out.items():
                r[i] = pin.updateFramePlacement(model, data, f).rotation
        return out
    joints: dict[int, np.ndarray] = {0: np.broadcast_to(np.eye(3), (n, 3, 3))}
    for j, parent, R0, axis, iq in c.chains.joints:
        Rp = joints[parent] @ R0
        if axis is None:
            joints[j] = Rp
            continue
        th = qs[:, iq]
        cs, sn = np.cos(th), np.sin(th)
        k = int(np.flatnonzero(axis)[0]) if np.count_nonzero(axis) == 1 and axis.max() == 1.0 else -1
        if k >= 0:  # about a base axis: the rotation's entries (Pinocchio's JointModelR{X,Y,Z})
            a, b = (k + 1) % 3, (k + 2) % 3
            E = np.zeros((n, 3, 3))
            E[:, k, k] = 1.0
            E[:, a, a] = E[:, b, b] = cs
            E[:, a, b], E[:, b, a] = -sn, sn
        else:
            K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
            E = np.eye(3) + sn[:, None, None] * K + (1.0 - cs)[:, None, None] * (K @ K)
        joints[j] = Rp @ E
    return {f: joints[j] @ Rf for f, (j, Rf) in c.chains.frames.items()}


@dataclass(frozen=True)
class _Chains:
    """The joints from the root to the frames the springs name: (joint, parent, placement rotation, revolute
    axis or None for a prismatic joint, q index), parents first; frame -> (joint, placement rotation)."""

    joints: tuple[tuple[int, int, np.ndarray, np.ndarray | None, int], ...]
    frames: dict[int, tuple[int, np.ndarray]]


_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def _chains(model: pin.Model, frames: Sequence[int]) -> _Chains | None:
    """:class:`_Chains` of the frames, None where a joint of their chains is not of one coordinate."""
    need: set[int] = set()
    for f in frames:
        j = model.frames[f].parentJoint
        while j > 0:
            need.add(j)
            j = model.parents[j]
    rows = []
    for j in sorted(need):  # Pinocchio numbers a parent before its children
        jm, name = model.joints[j], model.joints[j].shortname()
        if jm.nq != 1 or jm.nv != 1:
            return None
        if name in _AXES:
            axis = np.array(_AXES[name])
        elif name == "JointModelRevoluteUnaligned":
            axis = np.array(jm.extract().axis, float)
        elif name.startswith("JointModelP"):
            axis = None
        else:
            return None
        rows.append((j, int(model.parents[j]), np.array(model.jointPlacements[j].rotation), axis, int(jm.idx_q)))
    return _Chains(tuple(rows), {f: (int(model.frames[f].parentJoint), np.array(model.frames[f].placement.rotation)) for f in frames})


def kinematics(m: Machine, qs: np.ndarray) -> MachineKinematics:
    """:class:`MachineKinematics` at the configurations qs (N, nq)."""
    arrays = _KinArrays(m, len(qs))
    for i, q in enumerate(qs):
        arrays.fill(i, q)
    return arrays.done(np.array(qs, float))


class _KinArrays:
    """The arrays of a :class:`MachineKinematics` of n configurations, filled pose by pose (:meth:`fill`)."""

    def __init__(self, m: Machine, n: int) -> None:
        self.m, self.c, self.cds = m, _cache(m), constraint_datas(m)
        nv = m.model.nv
        nc = sum(int(cm.residualSize()) for cm in m.constraints)
        self.J, self.Jc, self.Jf = np.zeros((n, 6, nv)), np.zeros((n, nc, nv)), np.zeros((n, 6, nv))
        self.placement, self.g = np.zeros((n, 4, 4)), np.zeros((n, nv))
        self.rot = {f: np.zeros((n, 3, 3)) for f in self.c.frames}
        self.gg = np.zeros((n, len(self.c.groups), nv))

    def fill(self, i: int, q: np.ndarray, at_q: bool = False) -> None:
        """Pose i at the configuration q; ``at_q``: ``m.data`` and the constraint datas already hold q's joint
        and frame placements, joint Jacobians and calculated closures (:func:`~.machine.assemble_near` leaves
        them so), which are then read, not computed again."""
        m, c = self.m, self.c
        model, data = m.model, m.data
        # (the bodies' inertias are not needed here: done() gives the gravity from the layouts' arrays)
        if m.layouts and beam_layout.place(model, m.layouts, q, inertias=c.tree is None):
            at_q = False  # the beams along a joint laid out at q: what the assembly left was computed on another layout
        if not at_q:
            pin.computeJointJacobians(model, data, q)
        nv = model.nv
        self.J[i] = data.J.reshape(6, nv)  # (6,) when nv = 1
        row = 0
        Jc = self.Jc[i]
        for cm, cd in zip(m.constraints, self.cds):
            if not at_q:
                cm.calc(model, data, cd)
            Jm = cm.jacobian(model, data, cd)
            Jc[row:row + Jm.shape[0]] = Jm
            row += Jm.shape[0]
        # constraints.world_jacobian's numbers, without its copy; sets oMf[tool]
        self.Jf[i] = pin.getFrameJacobian(model, data, m.tool_id, pin.LOCAL_WORLD_ALIGNED).reshape(6, nv)
        self.placement[i] = data.oMf[m.tool_id].homogeneous
        if c.chains is None:
            for f, r in self.rot.items():
                r[i] = pin.updateFramePlacement(model, data, f).rotation
        if c.tree is not None:  # batched in done()
            return
        self.g[i] = pin.computeGeneralizedGravity(model, data, q)
        gg = self.gg[i]
        for k, (pm, pd) in enumerate(c.groups):
            gg[k] = pin.computeGeneralizedGravity(pm, pd, q)

    def done(self, qs: np.ndarray) -> MachineKinematics:
        if self.c.chains is not None and self.rot:
            self.rot = frame_rotations(self.m, qs)
        if self.c.tree is not None and len(qs):
            origins: dict[int, np.ndarray] = {}
            inertias: dict[int, tuple[np.ndarray, np.ndarray]] = {}
            for lay in self.m.layouts:  # the beams along a joint: their origins and bodies per configuration
                o, mass, com = beam_layout.arrays(lay, qs)
                origins.update({j: o[:, k] for k, j in enumerate(lay.joints)})
                inertias.update({j: (mass[:, k], com[:, k]) for k, j in enumerate(lay.bodies)})
            G = gravity_batch.gravities(self.c.tree, qs, self.J, origins, inertias)
            self.g, self.gg = G[:, 0], G[:, 1:]
        return MachineKinematics(q=qs, J=self.J, Jc=self.Jc, Jf=self.Jf, placement=self.placement, rotations=self.rot,
                                 g=self.g, g_groups=self.gg)


@dataclass(frozen=True)
class PathDeflection:
    """The linear statics of N poses (the fields of :class:`~spr3pin.closedloop.machine.MachineDeflection`
    with a leading axis of poses); ``path[i]`` is the one-pose record."""

    q: np.ndarray  # (N, nq)
    placement: np.ndarray  # (N, 4, 4)
    compliance: np.ndarray  # (N, 6, 6)
    parts: dict[str, np.ndarray]  # part -> (N, 6)
    block_shares: dict[str, dict[str, np.ndarray]]  # block -> part -> (N, 6)
    group_shares: dict[str, dict[str, np.ndarray]]  # group -> part -> (N, 6)
    dq: dict[str, np.ndarray]  # part -> (N, nv)
    spring_forces: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # part -> block -> (N, k)
    resolved: tuple[str, ...] = ()  # per pose: how the orientation freedoms it did not give were set ("" at a given q)
    wrenches: dict[str, np.ndarray] = field(default_factory=dict)  # the reduced parts' wrenches at the tool (N, 6)

    def __len__(self) -> int:
        return len(self.q)

    def __getitem__(self, i: int) -> MachineDeflection:
        return MachineDeflection(
            q=self.q[i], placement=self.placement[i], compliance=self.compliance[i],
            parts={k: v[i] for k, v in self.parts.items()},
            block_shares={b: {p: v[i] for p, v in s.items()} for b, s in self.block_shares.items()},
            group_shares={g: {p: v[i] for p, v in s.items()} for g, s in self.group_shares.items()},
            dq={k: v[i] for k, v in self.dq.items()},
            spring_forces={p: {b: v[i] for b, v in s.items()} for p, s in self.spring_forces.items()},
            resolved=self.resolved[i] if self.resolved else "")


def _progress(it: Iterable[Any] | None, total: int, desc: str, show: bool | None) -> Any:
    """:func:`spr3pin.io.progress` over the poses when ``show`` (None: when the path is long, 200 poses or more)."""
    return progress(it, total=total, desc=desc, unit="pose", enabled=total >= 200 if show is None else show)


#: A warm-started pose whose joints move more than this from the neighbour's (rad or m) is assembled again from
#: the reference configuration, as a single pose is: Newton from a distant neighbour may land on another branch.
MAX_JOINT_STEP = 0.5


def _joint_steps(m: Machine, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(N,) :func:`_joint_step` of N pairs of configurations (without Pinocchio where every joint has one
    coordinate: the difference is q1 - q0)."""
    if len(q0) == 0:
        return np.zeros(0)
    if m.model.nq == m.model.nv and all(m.model.joints[j].nq == 1 for j in range(1, m.model.njoints)):
        d = q1 - q0
        rev = _cache(m).revolute
        d[:, rev] = (d[:, rev] + np.pi) % (2 * np.pi) - np.pi
        return np.abs(d).max(axis=1)
    return np.array([_joint_step(m, a, b) for a, b in zip(q0, q1)])


def _joint_step(m: Machine, q0: np.ndarray, q1: np.ndarray) -> float:
    """max |q1 - q0| over the joints, a revolute angle's modulo 2 pi (the assembly takes them into their limits)."""
    return float(np.abs(_wrapped(m, pin.difference(m.model, q0, q1))).max(initial=0.0))


def _wrapped(m: Machine, dv: np.ndarray) -> np.ndarray:
    """A joint step with the revolute angles' taken into [-pi, pi)."""
    d = np.array(dv, float)
    rev = _cache(m).revolute
    d[rev] = (d[rev] + np.pi) % (2 * np.pi) - np.pi
    return d


def assemble_path(m: Machine, poses: Sequence[Pose], *, starts: ArrayLike | None = None,
                  progress: bool | None = False) -> np.ndarray:
    """(N, nq) the configurations of the poses, each assembled by Newton from ``starts[k]`` if given (N, nq: e.g.
    a machine's closed-form inverse kinematics, the caller's; the joints the assembly holds are taken at their
    reference values), else from the previous pose's configuration;
    from the reference configuration (:func:`spr3pin.closedloop.machine.assemble_pose`, as a single pose) if
    that fails or moves a joint by more than :data:`MAX_JOINT_STEP` from where it started. ReachError naming
    the pose."""
    return _assemble(m, poses, _starts(m, starts, poses), progress)[0]


def _starts(m: Machine, starts: ArrayLike | None, poses: Sequence[Pose]) -> np.ndarray | None:
    """The starts checked, with the joints the assembly holds at their reference values as it holds them (the
    virtual joints; the orientation joints of a pose without orientation): a start sets only the others."""
    if starts is None:
        return None
    n = len(poses)
    s = real_array(starts, "the assembly's starts")
    if s.shape != (n, m.model.nq) or not np.all(np.isfinite(s)):
        raise InputError(f"the assembly's starts are (N = {n}, nq = {m.model.nq}) finite configurations; got shape {s.shape}")
    s = np.array(s, float)
    ref = pin.neutral(m.model)
    q_of = {int(m.model.idx_vs[j]): j for j in range(1, m.model.njoints)}

    def q_indices(vs: np.ndarray) -> np.ndarray:
        return np.array([i for v in vs.tolist() for i in range(m.model.idx_qs[q_of[v]], m.model.idx_qs[q_of[v]] + m.model.nqs[q_of[v]])], int)

    held = q_indices(m.held)
    s[:, held] = ref[held]
    if m.orientation.size:
        loose = np.array([p.axis is None and p.rotation is None for p in poses])
        ori = q_indices(m.orientation)
        s[np.ix_(loose, ori)] = ref[ori]
    return s


class _Walk:
    """The state of the assembly along a path: the previous pose's configuration, and the one before if that
    was a warm start (the secant predictor)."""

    def __init__(self) -> None:
        self.q: np.ndarray | None = None
        self.q_before: np.ndarray | None = None


def _assemble(m: Machine, poses: Sequence[Pose], starts: np.ndarray | None, progress: bool | None,
              walk: _Walk | None = None, kin: _KinArrays | None = None, offset: int = 0) -> tuple[np.ndarray, tuple[str, ...]]:
    """(configurations, how each pose's open orientation freedoms were set) of :func:`assemble_path`; ``walk``
    the state carried from the poses before (a chunk of a longer path, poses offset + 1, ...), ``kin``: the
    kinematics filled at each assembled pose (read from the assembly's last iterate where it can be)."""
    out = np.zeros((len(poses), m.model.nq))
    resolved = []
    w = _Walk() if walk is None else walk
    seeded: list[Assembled | None] = [None] * len(poses)
    if starts is not None:  # every pose from its start at once, its kinematics read where it converged
        seeded = assemble_near_batch(m, poses, starts, None if kin is None else (lambda i, q: kin.fill(i, q, True)))
        far = _joint_steps(m, starts, np.array([starts[i] if a is None else a.q for i, a in enumerate(seeded)]))
        seeded = [None if f else a for a, f in zip(seeded, far > MAX_JOINT_STEP)]
    for k, pose in enumerate(_progress(poses, len(poses), f"{m.name}: assembly", progress)):
        at_q = warm = False
        try:
            a = seeded[k]
            if a is not None:
                w.q, w.q_before = a.q, None
                out[k] = a.q
                resolved.append(a.resolved)
                continue
            if w.q is not None:
                q, qb = w.q, w.q_before
                # start: the previous configuration, moved on by the last step (a secant predictor)
                start = q if qb is None else pin.integrate(m.model, q, _wrapped(m, pin.difference(m.model, qb, q)))
                try:
                    a = assemble_near(m, pose, start)
                    at_q = a is not None
                    a = a or assemble_pose(m, pose, q0=start)
                except ReachError:
                    pass
                if a is not None and _joint_step(m, q, a.q) > MAX_JOINT_STEP:
                    a, at_q = None, False
                warm = a is not None
            w.q_before = w.q if warm else None
            a = assemble_pose(m, pose) if a is None else a
        except ReachError as exc:
            raise ReachError(f"pose {offset + k + 1}: {exc}" if offset + len(poses) > 1 else str(exc)) from None
        w.q = out[k] = a.q
        if kin is not None:
            kin.fill(k, a.q, at_q)
        resolved.append(a.resolved)
    return out, tuple(resolved)


def _loads(m: Machine, kin: MachineKinematics, w: np.ndarray, gravity: float) -> dict[str, tuple[np.ndarray, float, set[str] | None]]:
    """part -> (generalised loads (N, nv), rest scale, the load groups whose rests it carries)."""
    g_all = -gravity * kin.g
    ext = _external(kin, w)
    loads: dict[str, tuple[np.ndarray, float, set[str] | None]] = {"external": (ext, 0.0, set()), "gravity": (g_all, gravity, None)}
    if m.load_groups:
        rest = g_all.copy()
        for k, g in enumerate(m.load_groups):
            tau = -gravity * kin.g_groups[:, k]
            loads[f"gravity/{g}"] = (tau, gravity, {g})
            rest -= tau
        loads["gravity/other"] = (rest, gravity, {""})
    loads["total"] = (ext + g_all, gravity, None)
    return loads


def _external(kin: MachineKinematics, w: np.ndarray) -> np.ndarray:
    """(N, nv) J_f^T w of a wrench (6,) or one per pose (N, 6)."""
    return kin.Jf.transpose(0, 2, 1) @ w if w.ndim == 1 else np.einsum("nji,nj->ni", kin.Jf, w)


def _split(b: ms.BlockArrays, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rigid counts (N,), c (N, k), U (N, k, k)) of :meth:`spr3pin.closedloop.statics.SpringBlock.split`:
    the eigen-decomposition of a compliance block (ascending c; the first ``count`` are rigid)."""
    n, k = b.matrix.shape[:2]
    if b.spec.kind == "stiffness":
        return np.zeros(n, int), np.zeros((n, k)), np.zeros((n, k, k))
    if k == 1:  # the compliance itself, no eigen-decomposition
        c = b.matrix[:, 0, :]
        return (c[:, 0] <= 0.0).astype(int), c, np.ones((n, 1, 1))
    c, U = np.linalg.eigh(b.matrix)
    top = c.max(axis=1)
    pos = np.where(top[:, None] > 0, c > rtol * np.maximum(top, 0.0)[:, None], False)
    return (~pos).sum(axis=1), c, U


def _statics(m: Machine, kin: MachineKinematics, blocks: Sequence[ms.BlockArrays], loads: dict, labels: Sequence[str],
             splits: list[tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
             reduce: dict[str, np.ndarray] | None = None, opts: _Options | None = None) -> dict[str, Any]:
    """The statics of configurations with equal shapes (rigid rows per block, rank of Jc): arrays over them
    (``splits``: :func:`_split` of the blocks if computed; ``reduce``: the reduced parts of :func:`deflect_path`,
    generalised loads (N, nv))."""
    reduce = reduce or {}
    opts = opts or _Options()
    reduce_free, remainders = opts.free, opts.remainders
    n, nv = kin.q.shape[0], m.model.nv
    splits = [_split(b) for b in blocks] if splits is None else splits
    rests: dict[str, list[np.ndarray | None]]
    co = _coordinate_form(kin, blocks, splits, loads, reduce, reduce_free, remainders, nv)
    if co is not None:
        C, dq_u, D, F, Fu, wrenches, loads, parts, rests = co
    else:
        Kb_all, Rb_all = [], []
        K = np.zeros((n, nv, nv))
        rows = [kin.Jc]
        for b, (cnt, c, U) in zip(blocks, splits):
            ix = np.asarray(b.spec.idx, int)
            if b.spec.kind == "stiffness":
                Kb, Rb = b.matrix, np.zeros((n, 0, len(ix)))
            else:
                nr = int(cnt[0]) if n else 0
                Up, cp = U[:, :, nr:], c[:, nr:]
                Kb = (Up / cp[:, None, :]) @ np.swapaxes(Up, 1, 2)
                Rb = np.swapaxes(U[:, :, :nr], 1, 2)
            K[:, ix[:, None], ix[None, :]] += Kb
            if Rb.shape[1]:
                Rr = np.zeros((n, Rb.shape[1], nv))
                Rr[:, :, ix] = Rb
                rows.append(Rr)
            Kb_all.append(Kb)
            Rb_all.append(Rb)
        Jc = np.concatenate(rows, axis=1)
        spaces = null_spaces(Jc)
        if len(spaces) > 1:  # kernels of different dimensions (or bases): each group on its own
            return _merge(n, [(ix, _statics(m, _take(kin, ix), [_take_block(b, ix) for b in blocks],
                                            {p: (t[ix], s, k) for p, (t, s, k) in loads.items()}, [labels[i] for i in ix],
                                            reduce={p: t[ix] for p, t in reduce.items()}, opts=opts))
                              for ix, _ in spaces])
        Z = spaces[0][1] if spaces else np.zeros((0, nv, 0))
        bs = batch_statics(K, Jc, kin.Jf, Z, labels=labels if len(labels) > 1 else None)
        C, dq_u = bs.compliance_and_units()
        wrenches = {}
        if reduce:
            V = Z if reduce_free is None else _reduction_space(blocks, Z, reduce_free)
            loads, wrenches = _reduced(kin, loads, reduce, kin.Jf @ V, lambda tau: np.swapaxes(V, 1, 2) @ tau,
                                       reduce_free is not None, remainders)
        parts = list(loads)
        rests = {}
        T = np.zeros((n, nv, len(parts)))
        for j, p in enumerate(parts):
            tau, s, keep = loads[p]
            rb = [b.rest(keep) if s else None for b in blocks]
            rests[p] = rb
            rv = np.zeros((n, nv))
            for b, x in zip(blocks, rb):
                if x is not None:
                    rv[:, list(b.spec.idx)] += x
            T[:, :, j] = tau + s * (K @ rv[:, :, None])[:, :, 0]
            _check_rests(blocks, rb, Rb_all, labels)
        D = bs.solve(T)
        rigid = Jc.shape[1] > kin.Jc.shape[1]
        if rigid:
            Tu = np.swapaxes(kin.Jf, 1, 2)
            lam = bs.multipliers(np.concatenate([T, Tu], axis=2), np.concatenate([D, dq_u], axis=2))
        # spring forces f = K_b (dq_b - s r_b) + R_b^T lam_b of every part (columns) and of the unit wrenches
        row = kin.Jc.shape[1]
        F, Fu = [], []
        for bi, b in enumerate(blocks):
            cols = list(b.spec.idx)
            E = D[:, cols, :].copy()
            for j, p in enumerate(parts):
                x = rests[p][bi]
                if x is not None:
                    E[:, :, j] -= loads[p][1] * x
            f, fu = Kb_all[bi] @ E, Kb_all[bi] @ dq_u[:, cols, :]
            nr = Rb_all[bi].shape[1]
            if nr:
                Rt = np.swapaxes(Rb_all[bi], 1, 2)
                f = f + Rt @ lam[:, row:row + nr, :len(parts)]
                fu = fu + Rt @ lam[:, row:row + nr, len(parts):]
                row += nr
            F.append(f)
            Fu.append(fu)
    out: dict[str, Any] = {"compliance": C, "parts": {}, "dq": {}, "spring_forces": {}, "block_shares": {}, "group_shares": {},
                           "wrenches": wrenches}
    TW = kin.Jf @ D
    for j, p in enumerate(parts):
        out["parts"][p] = TW[:, :, j]
        out["dq"][p] = D[:, :, j]
        out["spring_forces"][p] = {b.spec.name: F[bi][:, :, j] for bi, b in enumerate(blocks)}
    # the shares of every part at once (unit-load method): (P, N, 6) per block and per term; the one-coordinate
    # compliance blocks of one term without rest all at once (share = fu^T c f, an outer product per block)
    shared = [j for j, p in enumerate(parts) if opts.shares is None or p in opts.shares]
    single = [bi for bi, b in enumerate(blocks)
              if b.spec.kind == "compliance" and len(b.spec.idx) == 1 and len(b.terms) == 1 and b.terms[0].rest is None]
    if single:
        FU = np.concatenate([Fu[bi] for bi in single], axis=1)  # (n, B, 6)
        CF = np.concatenate([blocks[bi].matrix[:, 0, 0][:, None, None] * F[bi] for bi in single], axis=1)  # (n, B, P)
        SH = {j: FU * CF[:, :, j, None] for j in shared}  # part -> (n, B, 6)
        by_group: dict[str, list[int]] = {}
        for k, bi in enumerate(single):
            out["block_shares"][blocks[bi].spec.name] = {parts[j]: SH[j][:, k] for j in shared}
            by_group.setdefault(blocks[bi].terms[0].group, []).append(k)
        for grp, ks in by_group.items():
            acc = out["group_shares"].setdefault(grp, {})
            sel = slice(ks[0], ks[-1] + 1) if ks == list(range(ks[0], ks[-1] + 1)) else ks
            for j in shared:
                total = SH[j][:, sel].sum(axis=1)
                acc[parts[j]] = acc[parts[j]] + total if parts[j] in acc else total
    done_blocks = set(single)
    for bi, b in enumerate(blocks):
        if bi in done_blocks:
            continue
        cols = list(b.spec.idx)
        if b.spec.kind == "compliance":
            fu = Fu[bi]
            V = b.matrix @ F[bi]
            for j, p in enumerate(parts):
                x = rests[p][bi]
                if loads[p][1] and x is not None:
                    V[:, :, j] += loads[p][1] * x
            share = np.moveaxis(np.swapaxes(fu, 1, 2) @ V, 2, 0)
        else:
            du = dq_u[:, cols, :]
            share = np.moveaxis(np.swapaxes(du, 1, 2) @ (b.matrix @ D[:, cols, :]), 2, 0)
        for j in shared:
            out["block_shares"].setdefault(b.spec.name, {})[parts[j]] = share[j]
        for t in b.terms:
            kept = [j for j in shared if t.rest is None or not loads[parts[j]][1] or loads[parts[j]][2] is None
                    or t.load in loads[parts[j]][2]]
            if not kept:
                continue
            if t.rest is not None:  # a rest term (a zero matrix): s r_t where the part carries it, else zero
                base = (np.swapaxes(fu, 1, 2) @ t.rest[:, :, None])[:, :, 0] if b.spec.kind == "compliance" else None
                gs = [loads[parts[j]][1] * base if base is not None and loads[parts[j]][1] else np.zeros((n, 6)) for j in kept]
            elif b.spec.kind == "compliance":
                G = np.moveaxis(np.swapaxes(fu, 1, 2) @ (t.matrix @ F[bi]), 2, 0)
                gs = [G[j] for j in kept]
            else:
                G = np.moveaxis(np.swapaxes(du, 1, 2) @ (t.matrix @ D[:, cols, :]), 2, 0)
                gs = [G[j] for j in kept]
            acc = out["group_shares"].setdefault(t.group, {})
            for j, g in zip(kept, gs):
                acc[parts[j]] = acc[parts[j]] + g if parts[j] in acc else g
    # in the blocks' order, and the groups in the order the blocks' terms name them (the one-coordinate ones came first)
    out["block_shares"] = {b.spec.name: out["block_shares"][b.spec.name] for b in blocks if b.spec.name in out["block_shares"]}
    order = list(dict.fromkeys(t.group for b in blocks for t in b.terms))
    out["group_shares"] = {g: {p: out["group_shares"][g][p] for p in parts if p in out["group_shares"][g]}
                           for g in order if g in out["group_shares"]}
    return out


@dataclass(frozen=True)
class _Options:
    """The options of :func:`deflect_path` its statics need: the spring coordinates free in a reduction (None: all),
    the reduced parts' remainders, the parts whose shares are computed (None: all)."""

    free: tuple[int, ...] | None = None
    remainders: bool = False
    shares: frozenset[str] | None = None


def _coordinate_form(kin: MachineKinematics, blocks: Sequence[ms.BlockArrays], splits: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                     loads: dict, reduce: dict[str, np.ndarray], reduce_free: Sequence[int] | None, remainders: bool,
                     nv: int) -> tuple[Any, ...] | None:
    """The statics of :func:`_statics` in the springs' coordinates, where they are coordinates of the mobility:
    every block a compliance without rigid direction, the joints in no block as many as the closures' rows
    and their block Jd of Jc regular (the test of :func:`~.statics_batch.null_spaces`); else None. With X =
    Jd^-1 Jc_s, the motions G = [I; -X] (spring coordinates s, dependent d) span ker Jc and G^T K G = K_s, so
    per load tau: spring forces f = G^T tau = tau_s - X^T tau_d, deflections dq_s = C_s f + s r (the block
    compliances, no solve), dq_d = -X dq_s, and C = (J_f G) C_s (J_f G)^T: the same statics without the
    (nv x nv) matrices. (C, dq_u, D, F, Fu, wrenches, loads, parts, rests) as the general branch gives them."""
    n = kin.q.shape[0]
    if n == 0 or not blocks or any(b.spec.kind != "compliance" for b in blocks) or any(c.any() for c, _, _ in splits):
        return None
    S = np.array([v for b in blocks for v in b.spec.idx], int)
    Dd = np.setdiff1d(np.arange(nv), S)
    Jc = kin.Jc
    if len(Dd) != Jc.shape[1] or len(np.unique(S)) != len(S):
        return None
    if len(Dd):
        cut = 1e-6 * np.sqrt((Jc**2).sum(axis=(1, 2)))
        with np.errstate(all="ignore"):
            try:
                inv = np.linalg.inv(Jc[:, :, Dd])
            except np.linalg.LinAlgError:
                return None
        if not (np.isfinite(inv).all() and np.all(np.sqrt((inv**2).sum(axis=(1, 2))) * cut < 1.0)):
            return None
        X = inv @ Jc[:, :, S]
    else:
        X = np.zeros((n, 0, len(S)))
    JfG = kin.Jf[:, :, S] - kin.Jf[:, :, Dd] @ X  # (n, 6, k)
    sizes = [len(b.spec.idx) for b in blocks]
    offs = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    ones = [bi for bi, k in enumerate(sizes) if k == 1]
    diag = np.zeros((n, len(S)))
    diag[:, offs[ones]] = np.stack([blocks[bi].matrix[:, 0, 0] for bi in ones], axis=1) if ones else 0.0
    dense = [bi for bi, k in enumerate(sizes) if k > 1]

    def comply(f: np.ndarray) -> np.ndarray:  # C_s f, f (n, k, P)
        u = diag[:, :, None] * f
        for bi in dense:
            o, e = offs[bi], offs[bi + 1]
            u[:, o:e] = blocks[bi].matrix @ f[:, o:e]
        return u

    def forces(t: np.ndarray) -> np.ndarray:  # G^T t, t (n, nv, P)
        return t[:, S] - np.swapaxes(X, 1, 2) @ t[:, Dd]

    def motions(x: np.ndarray) -> np.ndarray:  # G x, x (n, k, P)
        out = np.zeros((n, nv, x.shape[2]))
        out[:, S] = x
        out[:, Dd] = -(X @ x)
        return out

    wrenches: dict[str, np.ndarray] = {}
    if reduce:
        if reduce_free is None:
            cols = np.arange(len(S))
        else:
            pos = {int(v): k for k, v in enumerate(S)}
            cols = np.array([pos[int(v)] for v in reduce_free], int)
        loads, wrenches = _reduced(kin, loads, reduce, JfG[:, :, cols], lambda tau: forces(tau)[:, cols],
                                   reduce_free is not None, remainders)  # V = G_free
    parts = list(loads)
    rests: dict[str, list[np.ndarray | None]] = {}
    f = forces(np.stack([loads[p][0] for p in parts], axis=2))  # (n, k, P)
    x = comply(f)
    for j, p in enumerate(parts):
        _tau, sc, keep = loads[p]
        rb = [b.rest(keep) if sc else None for b in blocks]
        rests[p] = rb
        for bi, r in enumerate(rb):
            if r is not None:
                x[:, offs[bi]:offs[bi + 1], j] += sc * r
    fu = np.swapaxes(JfG, 1, 2)
    xu = comply(fu)
    C = JfG @ xu
    F = [f[:, offs[bi]:offs[bi + 1]] for bi in range(len(blocks))]
    Fu = [fu[:, offs[bi]:offs[bi + 1]] for bi in range(len(blocks))]
    return 0.5 * (C + np.swapaxes(C, 1, 2)), motions(xu), motions(x), F, Fu, wrenches, loads, parts, rests


def _reduced(kin: MachineKinematics, loads: dict, reduce: dict[str, np.ndarray], JfV: np.ndarray,
             project: Callable[[np.ndarray], np.ndarray], held: bool, remainders: bool) -> tuple[dict, dict[str, np.ndarray]]:
    """The loads with each of ``reduce`` (part -> tau (N, nv)) replaced by its equivalent wrench at the tool,
    w = (J_f V)^-T V^T tau (the same work as tau on every motion V; ``JfV`` (N, 6, 6) = J_f V, ``project`` tau
    (N, nv, 1) -> V^T tau), applied as an external load; with ``remainders`` also what the wrench leaves of tau,
    tau - J_f^T w, as its own load ``<part>/remainder`` (not a difference of two solutions). (loads, wrenches)."""
    A = np.swapaxes(JfV, 1, 2)
    if A.shape[1:] != (6, 6):
        raise InputError(f"a load reduced to the tool needs a mobility of 6 with the springs' coordinates "
                         f"{'given free (the others held)' if held else 'free'}; this machine has {A.shape[1]}")
    loads, wrenches = dict(loads), {}
    for p, tau in reduce.items():
        wrenches[p] = np.linalg.solve(A, project(tau[:, :, None]))[:, :, 0]
        loads[p] = (_external(kin, wrenches[p]), 0.0, set())
        if remainders:
            loads[f"{p}/remainder"] = (tau - loads[p][0], 0.0, set())
    return loads, wrenches


def _reduction_space(blocks: Sequence[ms.BlockArrays], Z: np.ndarray, free: Sequence[int]) -> np.ndarray:
    """(N, nv, k) a basis of the motions of Z (N, nv, m) that leave every spring coordinate outside ``free``
    (v indices) at zero: Z (Z_s)^-1 E_free where the springs' coordinates s are coordinates of the mobility
    (Z_s = Z[s] square), else Z times a null space of Z[held] (SVD)."""
    free = [int(v) for v in free]
    held = [v for b in blocks for v in b.spec.idx if v not in set(free)]
    coords = held + free
    n, _, m = Z.shape
    if len(coords) == m:
        E = np.zeros((m, len(free)))
        E[len(held):] = np.eye(len(free))
        Zs = Z[:, coords, :]
        return Z @ np.linalg.solve(Zs, np.broadcast_to(E, (n, m, len(free))))
    _, sv, Vt = np.linalg.svd(Z[:, held, :])
    tol = 1e-10 * np.maximum(sv[:, :1], np.finfo(float).tiny)
    rank = int((sv > tol).sum(axis=1).max()) if sv.size else 0
    return Z @ np.swapaxes(Vt[:, rank:, :], 1, 2)


def _check_rests(blocks: Sequence[ms.BlockArrays], rests: Sequence[np.ndarray | None], Rb: Sequence[np.ndarray],
                 labels: Sequence[str]) -> None:
    """A gravity rest must lie in its block's compliant directions (|R_b r| <= 1e-12 max |r|)."""
    for b, r, R in zip(blocks, rests, Rb):
        if r is None or R.shape[1] == 0:
            continue
        scale = np.maximum(np.abs(r).max(axis=1), np.finfo(float).tiny)
        bad = np.abs((R @ r[:, :, None])[:, :, 0]).max(axis=1) > 1e-12 * scale
        if bad.any():
            at = f" at {labels[int(np.flatnonzero(bad)[0])]}" if len(labels) > 1 else ""
            raise InputError(f"spring {b.spec.name!r}: gravity_rest moves a rigid direction of the block{at}")


def _take(kin: MachineKinematics, ix: np.ndarray) -> MachineKinematics:
    return MachineKinematics(q=kin.q[ix], J=kin.J[ix], Jc=kin.Jc[ix], Jf=kin.Jf[ix], placement=kin.placement[ix],
                             rotations={f: r[ix] for f, r in kin.rotations.items()}, g=kin.g[ix], g_groups=kin.g_groups[ix])


def _take_block(b: ms.BlockArrays, ix: np.ndarray) -> ms.BlockArrays:
    return ms.BlockArrays(b.spec, b.matrix[ix], tuple(ms.TermArrays(t.group, t.matrix[ix], None if t.rest is None else t.rest[ix], t.load)
                                                      for t in b.terms))


def _merge(n: int, pieces: list[tuple[np.ndarray, dict[str, Any]]]) -> dict[str, Any]:
    """Scatter the results of groups of configurations (index arrays) back into arrays over all n."""
    def walk(objs: list[Any]) -> Any:
        if isinstance(objs[0], dict):
            return {k: walk([o[k] for o in objs]) for k in objs[0]}
        out = np.zeros((n,) + objs[0].shape[1:])
        for (ix, _), a in zip(pieces, objs):
            out[ix] = a
        return out

    return walk([p for _, p in pieces])


class _Labels(Sequence[str]):
    """The names "pose k" of n poses from offset + 1 (made where a message needs one)."""

    def __init__(self, offset: int, n: int) -> None:
        self.offset, self.n = offset, n

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self.n))]
        k = int(i) + self.n if int(i) < 0 else int(i)
        if not 0 <= k < self.n:
            raise IndexError(i)
        return f"pose {self.offset + k + 1}"


def _solve_chunk(m: Machine, kin: MachineKinematics, w: np.ndarray, gravity: float, offset: int, total: int,
                 reduce: dict[str, np.ndarray] | None = None, opts: _Options | None = None) -> dict[str, Any]:
    blocks = ms.evaluate(m, kin.q, kin.J, kin.rotations)
    labels = _Labels(offset, len(kin.q)) if total > 1 else _Labels(0, 0)
    ms.check_batch(blocks, _cache(m).varying, labels or None, ms.springs_file(m))
    loads = _loads(m, kin, w, gravity)
    reduce = reduce or {}
    sp = [_split(b) for b in blocks]
    splits = np.stack([c for c, _, _ in sp], axis=1) if blocks else np.zeros((len(kin.q), 0), int)
    groups = group_rows(splits)
    if len(groups) == 1:
        return _statics(m, kin, blocks, loads, labels, sp, reduce, opts)
    return _merge(len(kin.q), [(ix, _statics(m, _take(kin, ix), [_take_block(b, ix) for b in blocks],
                                             {p: (t[ix], s, k) for p, (t, s, k) in loads.items()}, [labels[i] for i in ix],
                                             reduce={p: t[ix] for p, t in reduce.items()}, opts=opts))
                               for ix in groups])


#: Named load parts computed from the kinematics of the poses: kinematics -> part -> generalised loads (N, nv).
LoadParts = Callable[[MachineKinematics], dict[str, np.ndarray]]


def deflect_path(m: Machine, poses: Sequence[Pose] | None = None, wrench: ArrayLike | None = None, *,
                 qs: np.ndarray | None = None, gravity: float = 1.0, starts: ArrayLike | None = None,
                 reduced: LoadParts | None = None, reduced_free: Sequence[int] | None = None,
                 remainders: bool = False, shares: Iterable[str] | None = None,
                 progress: bool | None = False) -> PathDeflection:
    """The statics of the module docstring at the poses (assembled by :func:`assemble_path`, from ``starts``
    if given) or at the assembled configurations ``qs`` (N, nq), under a wrench w = [F; M] at the tool frame
    (6,) or one per pose (N, 6), and gravity x ``gravity``. ``reduced``: more load parts, generalised loads tau
    (N, nv) computed from the kinematics of each chunk of poses, each reduced to the tool: the wrench that does
    the same work on every motion the closures and the rigid spring rows allow (Z spanning them, a mobility
    of 6), w = (J_f Z)^-T Z^T tau, applied at the tool frame without rest (a part like ``external``; w is in the
    result's ``wrenches``); ``reduced_free`` (v indices of spring coordinates): the motions of the reduction those
    that hold every other spring coordinate at zero (e.g. a machine's lumped springs among its component ones),
    default all of Z; ``remainders``: also each reduced part's remainder, tau - J_f^T w, as the part
    ``<name>/remainder`` (without rest: solved as one load, not the difference of two solutions). ``progress``: a progress bar on stderr (None: when stderr is a terminal and the path
    long)."""
    if qs is None and poses is None:
        raise InputError("deflect needs a pose or a configuration")
    if qs is not None:
        qs = np.atleast_2d(np.asarray(qs, float))
        if qs.ndim != 2 or qs.shape[1] != m.model.nq:
            raise InputError(f"configurations are (N, nq = {m.model.nq}); got {qs.shape}")
    n = len(qs) if qs is not None else len(poses or ())
    w = np.zeros(6) if wrench is None else real_array(wrench, "a wrench")
    if w.shape not in ((6,), (n, 6)) or not np.all(np.isfinite(w)):
        got = list(np.ravel(w)) if w.size <= 12 else f"shape {w.shape}"
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz] (finite), or one per pose; got {got}")
    st0 = None if qs is not None or poses is None else _starts(m, starts, poses)
    opts = _Options(None if reduced_free is None else tuple(int(v) for v in reduced_free), bool(remainders),
                    None if shares is None else frozenset(shares))
    walk = _Walk()
    resolved: list[str] = []
    qparts: list[np.ndarray] = []
    pieces = []
    bar = _progress(None, n, f"{m.name}: deflection", n >= 200 if progress is None else progress)
    for a in range(0, n, CHUNK):
        b = min(a + CHUNK, n)
        if qs is not None:
            kin = kinematics(m, qs[a:b])
        else:
            assert poses is not None
            arrays = _KinArrays(m, b - a)
            qa, ra = _assemble(m, poses[a:b], None if st0 is None else st0[a:b], False, walk, arrays, a)
            kin = arrays.done(qa)
            qparts.append(qa)
            resolved.extend(ra)
        wa = w if w.ndim == 1 else w[a:b]
        red = reduced(kin) if reduced is not None else None
        pieces.append((np.arange(a, b), kin.placement, _solve_chunk(m, kin, wa, gravity, a, n, red, opts)))
        bar.update(b - a)
    bar.close()
    res = pieces[0][2] if len(pieces) == 1 else _merge(n, [(ix, r) for ix, _, r in pieces])
    placement = np.concatenate([p for _, p, _ in pieces])
    q_all = qs if qs is not None else (np.concatenate(qparts) if qparts else np.zeros((0, m.model.nq)))
    return PathDeflection(q=q_all, placement=placement, compliance=res["compliance"], parts=res["parts"],
                          block_shares=res["block_shares"], group_shares=res["group_shares"], dq=res["dq"],
                          spring_forces=res["spring_forces"], resolved=tuple(resolved), wrenches=res["wrenches"])

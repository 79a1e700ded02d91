"""The linear statics of a machine from files along a tool path: N poses at once. Generic.

:func:`deflect_path` is the one implementation of the statics of :mod:`.machine` (``machine.deflect`` is it
with N = 1). Per pose, only what Pinocchio must compute: the assembly (warm-started from the neighbouring
pose's configuration, :func:`assemble_path`), then at the assembled q the world joint Jacobians, the closure
and tool-frame Jacobians, the tool placement, the frames the springs name and the generalised gravity of
the machine and of each load group (:func:`kinematics`). Everything else is batched numpy over the poses:
the springs (:mod:`.machine_springs`, the file's matrices checked once per machine), their split into
stiffness and rigid rows, the null-space statics (:mod:`.statics_batch`) of every load part and of the six
unit wrenches, and the shares of the blocks and component groups (unit-load method, see
:meth:`spr3pin.closedloop.statics.LinearStatics.contributions`).

Load parts (as in :func:`spr3pin.closedloop.machine.deflect`): ``external`` (J_f^T w, no rest), ``gravity``
(-s g(q), every gravity rest), ``gravity/<group>`` (-s g_group(q), the rests of that group), ``gravity/other``
(the rest of the weight, the rests of no group) and ``total``; s the gravity factor.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InputError, ReachError
from ..io import progress
from . import machine_springs as ms
from . import statics as st
from .arrays import real_array
from .constraints import world_jacobian
from .description import Machine
from .machine import MachineDeflection, Pose, assemble_near, assemble_pose
from .statics_batch import batch_statics, group_rows, null_spaces

__all__ = ["CHUNK", "MAX_JOINT_STEP", "MachineKinematics", "PathDeflection", "assemble_path", "deflect_path", "kinematics"]

CHUNK = 256  # poses per batched statics (bounds the memory: ~50 kB per pose on a 30-joint machine)


@dataclass
class _Cache:
    """What a machine needs once: the checked blocks, the load groups' massless copies, constraint datas."""

    varying: tuple[bool, ...]
    frames: tuple[int, ...]
    groups: tuple[tuple[pin.Model, pin.Data], ...]
    cdatas: list[Any]
    revolute: np.ndarray  # v indices of the one-angle revolute joints


def _cache(m: Machine) -> _Cache:
    c = m.cache.get("path")
    if c is None:
        groups = tuple((pm, pm.createData()) for pm in (st.partial_model(m.model, j) for j in m.load_groups.values()))
        c = _Cache(varying=ms.check_blocks(m), frames=ms.frames_used(m), groups=groups,
                   cdatas=[cm.createData() for cm in m.constraints],
                   revolute=np.array([m.model.idx_vs[j] for j in range(1, m.model.njoints)
                                      if m.model.joints[j].shortname().startswith("JointModelR") and m.model.joints[j].nq == 1], int))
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


def kinematics(m: Machine, qs: np.ndarray) -> MachineKinematics:
    """:class:`MachineKinematics` at the configurations qs (N, nq)."""
    c = _cache(m)
    model, data = m.model, m.data
    n, nv = len(qs), model.nv
    nc = sum(int(cm.residualSize()) for cm in m.constraints)
    J, Jc, Jf = np.zeros((n, 6, nv)), np.zeros((n, nc, nv)), np.zeros((n, 6, nv))
    placement, g = np.zeros((n, 4, 4)), np.zeros((n, nv))
    rot = {f: np.zeros((n, 3, 3)) for f in c.frames}
    gg = np.zeros((n, len(c.groups), nv))
    for i, q in enumerate(qs):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J[i] = np.asarray(data.J).reshape(6, nv)  # (6,) when nv = 1
        row = 0
        for cm, cd in zip(m.constraints, c.cdatas):
            cm.calc(model, data, cd)
            Jm = cm.jacobian(model, data, cd)
            Jc[i, row:row + Jm.shape[0]] = Jm
            row += Jm.shape[0]
        Jf[i] = world_jacobian(model, data, m.tool_id)
        placement[i] = data.oMf[m.tool_id].homogeneous
        for f in c.frames:
            rot[f][i] = data.oMf[f].rotation
        g[i] = pin.computeGeneralizedGravity(model, data, q)
        for k, (pm, pd) in enumerate(c.groups):
            gg[i, k] = pin.computeGeneralizedGravity(pm, pd, q)
    return MachineKinematics(q=np.array(qs, float), J=J, Jc=Jc, Jf=Jf, placement=placement, rotations=rot, g=g, g_groups=gg)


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


def _progress(it: Iterable[Any], total: int, desc: str, show: bool | None) -> Iterable[Any]:
    """:func:`spr3pin.io.progress` over the poses when ``show`` (None: when the path is long, 200 poses or more)."""
    return progress(it, total=total, desc=desc, unit="pose", enabled=total >= 200 if show is None else show)


#: A warm-started pose whose joints move more than this from the neighbour's (rad or m) is assembled again from
#: the reference configuration, as a single pose is: Newton from a distant neighbour may land on another branch.
MAX_JOINT_STEP = 0.5


def _joint_step(m: Machine, q0: np.ndarray, q1: np.ndarray) -> float:
    """max |q1 - q0| over the joints, a revolute angle's modulo 2 pi (the assembly takes them into their limits)."""
    return float(np.abs(_wrapped(m, pin.difference(m.model, q0, q1))).max(initial=0.0))


def _wrapped(m: Machine, dv: np.ndarray) -> np.ndarray:
    """A joint step with the revolute angles' taken into [-pi, pi)."""
    d = np.array(dv, float)
    rev = _cache(m).revolute
    d[rev] = (d[rev] + np.pi) % (2 * np.pi) - np.pi
    return d


def assemble_path(m: Machine, poses: Sequence[Pose], *, progress: bool | None = False) -> np.ndarray:
    """(N, nq) the configurations of the poses, each assembled by Newton from the previous pose's; from the
    reference configuration (:func:`spr3pin.closedloop.machine.assemble_pose`, as a single pose) if that fails
    or moves a joint by more than :data:`MAX_JOINT_STEP`. ReachError naming the pose."""
    return _assemble(m, poses, progress)[0]


def _assemble(m: Machine, poses: Sequence[Pose], progress: bool | None) -> tuple[np.ndarray, tuple[str, ...]]:
    """(configurations, how each pose's open orientation freedoms were set) of :func:`assemble_path`."""
    out = np.zeros((len(poses), m.model.nq))
    resolved = []
    q = q_before = None  # the previous pose's configuration, and the one before if q was a warm start
    for k, pose in enumerate(_progress(poses, len(poses), f"{m.name}: assembly", progress)):
        try:
            a = None
            if q is not None:
                # start: the previous configuration, moved on by the last step (a secant predictor)
                start = q if q_before is None else pin.integrate(m.model, q, _wrapped(m, pin.difference(m.model, q_before, q)))
                try:
                    a = assemble_near(m, pose, start) or assemble_pose(m, pose, q0=start)
                except ReachError:
                    pass
                if a is not None and _joint_step(m, q, a.q) > MAX_JOINT_STEP:
                    a = None
            q_before = q if a is not None else None
            a = assemble_pose(m, pose) if a is None else a
        except ReachError as exc:
            raise ReachError(f"pose {k + 1}: {exc}" if len(poses) > 1 else str(exc)) from None
        q = out[k] = a.q
        resolved.append(a.resolved)
    return out, tuple(resolved)


def _loads(m: Machine, kin: MachineKinematics, w: np.ndarray, gravity: float) -> dict[str, tuple[np.ndarray, float, set[str] | None]]:
    """part -> (generalised loads (N, nv), rest scale, the load groups whose rests it carries)."""
    g_all = -gravity * kin.g
    ext = kin.Jf.transpose(0, 2, 1) @ w if w.ndim == 1 else np.einsum("nji,nj->ni", kin.Jf, w)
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


def _split(b: ms.BlockArrays, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rigid counts (N,), c (N, k), U (N, k, k)) of :meth:`spr3pin.closedloop.statics.SpringBlock.split`:
    the eigen-decomposition of a compliance block (ascending c; the first ``count`` are rigid)."""
    n, k = b.matrix.shape[:2]
    if b.spec.kind == "stiffness":
        return np.zeros(n, int), np.zeros((n, k)), np.zeros((n, k, k))
    c, U = np.linalg.eigh(b.matrix)
    top = c.max(axis=1)
    pos = np.where(top[:, None] > 0, c > rtol * np.maximum(top, 0.0)[:, None], False)
    return (~pos).sum(axis=1), c, U


def _statics(m: Machine, kin: MachineKinematics, blocks: Sequence[ms.BlockArrays], loads: dict, labels: list[str]) -> dict[str, Any]:
    """The statics of configurations with equal shapes (rigid rows per block, rank of Jc): arrays over them."""
    n, nv = kin.q.shape[0], m.model.nv
    splits = [_split(b) for b in blocks]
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
                                        {p: (t[ix], s, k) for p, (t, s, k) in loads.items()}, [labels[i] for i in ix]))
                          for ix, _ in spaces])
    Z = spaces[0][1] if spaces else np.zeros((0, nv, 0))
    bs = batch_statics(K, Jc, kin.Jf, Z, labels=labels if len(labels) > 1 else None)
    C, dq_u = bs.compliance_and_units()
    parts = list(loads)
    rests: dict[str, list[np.ndarray | None]] = {}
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
    out: dict[str, Any] = {"compliance": C, "parts": {}, "dq": {}, "spring_forces": {}, "block_shares": {}, "group_shares": {}}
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
    for j, p in enumerate(parts):
        s, keep = loads[p][1], loads[p][2]
        out["parts"][p] = (kin.Jf @ D[:, :, j:j + 1])[:, :, 0]
        out["dq"][p] = D[:, :, j]
        out["spring_forces"][p] = {b.spec.name: F[bi][:, :, j] for bi, b in enumerate(blocks)}
        for bi, b in enumerate(blocks):
            cols = list(b.spec.idx)
            f, fu = F[bi][:, :, j], Fu[bi]
            x = rests[p][bi]
            if b.spec.kind == "compliance":
                vec = (b.matrix @ f[:, :, None])[:, :, 0]
                if s and x is not None:
                    vec = vec + s * x
                share = np.einsum("nki,nk->ni", fu, vec)
            else:
                share = np.einsum("nki,nk->ni", dq_u[:, cols, :], (b.matrix @ D[:, cols, j:j + 1])[:, :, 0])
            out["block_shares"].setdefault(b.spec.name, {})[p] = share
            for t in b.kept(keep if s else None):  # a part without rest (external) lists every term
                if b.spec.kind == "compliance":
                    dvec = (t.matrix @ f[:, :, None])[:, :, 0]
                    if t.rest is not None:
                        dvec = dvec + s * t.rest
                    gs = np.einsum("nki,nk->ni", fu, dvec)
                else:
                    gs = np.einsum("nki,nk->ni", dq_u[:, cols, :], (t.matrix @ D[:, cols, j:j + 1])[:, :, 0])
                acc = out["group_shares"].setdefault(t.group, {})
                acc[p] = acc.get(p, np.zeros((n, 6))) + gs
    return out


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


def _solve_chunk(m: Machine, kin: MachineKinematics, w: np.ndarray, gravity: float, offset: int, total: int) -> dict[str, Any]:
    blocks = ms.evaluate(m, kin.q, kin.J, kin.rotations)
    labels = [f"pose {offset + i + 1}" for i in range(len(kin.q))] if total > 1 else []
    ms.check_batch(blocks, _cache(m).varying, labels or None)
    loads = _loads(m, kin, w, gravity)
    splits = np.stack([_split(b)[0] for b in blocks], axis=1) if blocks else np.zeros((len(kin.q), 0), int)
    groups = group_rows(splits)
    if len(groups) == 1:
        return _statics(m, kin, blocks, loads, labels)
    return _merge(len(kin.q), [(ix, _statics(m, _take(kin, ix), [_take_block(b, ix) for b in blocks],
                                             {p: (t[ix], s, k) for p, (t, s, k) in loads.items()}, [labels[i] for i in ix]))
                               for ix in groups])


def deflect_path(m: Machine, poses: Sequence[Pose] | None = None, wrench: ArrayLike | None = None, *,
                 qs: np.ndarray | None = None, gravity: float = 1.0, progress: bool | None = False) -> PathDeflection:
    """The statics of the module docstring at the poses (assembled by :func:`assemble_path`) or at the
    assembled configurations ``qs`` (N, nq), under a wrench w = [F; M] at the tool frame (6,) or one per pose
    (N, 6), and gravity x
    ``gravity``. ``progress``: a progress bar on stderr (None: when stderr is a terminal and the path long)."""
    resolved: tuple[str, ...] = ()
    if qs is None:
        if poses is None:
            raise InputError("deflect needs a pose or a configuration")
        qs, resolved = _assemble(m, poses, progress)
    qs = np.atleast_2d(np.asarray(qs, float))
    if qs.ndim != 2 or qs.shape[1] != m.model.nq:
        raise InputError(f"configurations are (N, nq = {m.model.nq}); got {qs.shape}")
    n = len(qs)
    w = np.zeros(6) if wrench is None else real_array(wrench, "a wrench")
    if w.shape not in ((6,), (n, 6)) or not np.all(np.isfinite(w)):
        got = list(np.ravel(w)) if w.size <= 12 else f"shape {w.shape}"
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz] (finite), or one per pose; got {got}")
    pieces = []
    for a in _progress(range(0, n, CHUNK), -(-n // CHUNK), f"{m.name}: statics", progress and n > CHUNK):
        kin = kinematics(m, qs[a:a + CHUNK])
        wa = w if w.ndim == 1 else w[a:a + CHUNK]
        pieces.append((np.arange(a, min(a + CHUNK, n)), kin.placement, _solve_chunk(m, kin, wa, gravity, a, n)))
    res = pieces[0][2] if len(pieces) == 1 else _merge(n, [(ix, r) for ix, _, r in pieces])
    placement = np.concatenate([p for _, p, _ in pieces])
    return PathDeflection(q=qs, placement=placement, compliance=res["compliance"], parts=res["parts"],
                          block_shares=res["block_shares"], group_shares=res["group_shares"], dq=res["dq"],
                          spring_forces=res["spring_forces"], resolved=resolved)

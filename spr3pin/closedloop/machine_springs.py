"""The spring blocks of a machine from files evaluated at N configurations as arrays. Generic.

A block's matrix is the sum of its terms (:mod:`.description`), each evaluated for all configurations at once
from the joint values q (N, nq), the world joint Jacobians J (N, 6, nv) (``data.J`` after
``computeJointJacobians``: the columns are the joints' world axes) and the rotations of the frames the
terms name:

* constant M;  polynomial sum_n M_n s^n (the powers n the file's, default 0, 1, ...), s = offset + q[variable];
* point compliance A^T R C R^T A, A (3, k) the world axes of the block's prismatic joints, R the frame's
  rotation (Eqs. 29-31 of the 3-SPR paper);
* gravity rest (g . a) sum_n r_n s^n, a the world axis of the joint ``along`` (a zero matrix term).

The file's matrices are checked once per machine (:func:`check_blocks`: every term symmetric, a constant
block a valid :class:`~spr3pin.closedloop.statics.SpringBlock`); the sums that depend on q are checked over
the whole batch (:func:`check_batch`: finite, positive semi-definite), with the messages of
:class:`~spr3pin.closedloop.statics.SpringBlock`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError
from . import beam_layout
from . import statics as st
from .description import BlockSpec, Machine

__all__ = ["BlockArrays", "TermArrays", "check_batch", "check_blocks", "evaluate", "frames_used"]


@dataclass(frozen=True)
class TermArrays:
    """A term of a block at N configurations: its matrices (N, k, k) and, for a gravity rest term, its rest
    deflection (N, k) per unit gravity factor, counted with load group ``load``."""

    group: str
    matrix: np.ndarray
    rest: np.ndarray | None = None
    load: str = ""


@dataclass(frozen=True)
class BlockArrays:
    """A block at N configurations: the symmetrised sum of its terms (N, k, k) and the terms."""

    spec: BlockSpec
    matrix: np.ndarray
    terms: tuple[TermArrays, ...]

    def kept(self, keep: set[str] | None) -> tuple[TermArrays, ...]:
        """The terms of a load part that carries the rest deflections of the load groups ``keep`` (None: all)."""
        return tuple(t for t in self.terms if t.rest is None or keep is None or t.load in keep)

    def rest(self, keep: set[str] | None) -> np.ndarray | None:
        """(N, k) the sum of the kept rest deflections, None if the part keeps none."""
        rests = [t.rest for t in self.kept(keep) if t.rest is not None]
        if not rests:
            return None
        out = rests[0]
        for r in rests[1:]:
            out = out + r
        return out


def frames_used(m: Machine) -> tuple[int, ...]:
    """The frame ids whose rotations the point-compliance terms need."""
    return tuple(sorted({t.frame for b in m.blocks for t in b.terms if t.point is not None}))


def _symmetric(name: str, M: np.ndarray) -> None:
    scale = max(float(np.abs(M).max(initial=0.0)), np.finfo(float).tiny)
    if np.abs(M - M.T).max(initial=0.0) > 1e-12 * scale:
        raise InputError(f"spring {name!r}: matrix is not symmetric")


def check_blocks(m: Machine) -> tuple[bool, ...]:
    """Check the file's matrices once (module docstring); for each block, whether its matrix depends on q
    (and is then checked per batch by :func:`check_batch`). An error names the springs file."""
    try:
        return _check_blocks(m)
    except InputError as exc:
        raise InputError(in_file(springs_file(m), str(exc))) from None


def springs_file(m: Machine) -> str | None:
    """The machine's springs file as its errors name it (None for a machine built in code)."""
    f = m.files.get("springs") if isinstance(m.files, dict) else None
    return None if f is None else str(f)


def in_file(where: str | None, text: str) -> str:
    """``text`` prefixed by the file ``where`` it is about (once)."""
    return text if not where or text.startswith(where) else f"{where}: {text}"


def _check_blocks(m: Machine) -> tuple[bool, ...]:
    st.Springs(tuple(st.SpringBlock(b.idx, np.eye(len(b.idx)), b.kind, b.name) for b in m.blocks)).check(m.model.nv)
    varying = []
    for b in m.blocks:
        for t in b.terms:
            for M in (*t.coefficients, *(() if t.point is None else (t.point,))):
                _symmetric(b.name, np.asarray(M))
        v = any(t.point is not None or (t.variable >= 0 and not t.rest) for t in b.terms)
        if not v:
            st.SpringBlock(b.idx, sum((np.asarray(t.coefficients[0]) for t in b.terms if not t.rest), np.zeros((len(b.idx),) * 2)),
                           b.kind, b.name)
        varying.append(v)
    return tuple(varying)


def _at(labels: Sequence[str] | None, i: int) -> str:
    return f" at {labels[i]}" if labels else ""


def check_batch(blocks: Sequence[BlockArrays], varying: Sequence[bool], labels: Sequence[str] | None = None,
                where: str | None = None) -> None:
    """The q-dependent block sums: finite and positive semi-definite at every configuration (InputError
    naming the file ``where``, the block, and the configuration by ``labels``)."""
    try:
        _check_batch(blocks, varying, labels)
    except InputError as exc:
        raise InputError(in_file(where, str(exc))) from None


def _check_batch(blocks: Sequence[BlockArrays], varying: Sequence[bool], labels: Sequence[str] | None) -> None:
    for b, v in zip(blocks, varying):
        M = b.matrix
        fin = np.isfinite(M).all(axis=(1, 2))
        for t in b.terms:
            if t.rest is not None:
                fin &= np.isfinite(t.rest).all(axis=1)
        if not fin.all():
            i = int(np.flatnonzero(~fin)[0])
            raise InputError(f"spring {b.spec.name!r}: matrix must be finite{_at(labels, i)}")
        if not v:
            continue
        scale = np.maximum(np.abs(M).max(axis=(1, 2)), np.finfo(float).tiny)
        low = M[:, 0, 0] if M.shape[1] == 1 else np.linalg.eigvalsh(M).min(axis=1)  # a 1 x 1 block is its eigenvalue
        bad = low < -1e-12 * scale
        if bad.any():
            raise InputError(f"spring {b.spec.name!r}: matrix is not positive semi-definite{_at(labels, int(np.flatnonzero(bad)[0]))}")


def _powers(coefs: Sequence[np.ndarray], powers: Sequence[int], s: np.ndarray) -> np.ndarray:
    """sum_n c_n s^n over the configurations: (N,) s, c_n (...) -> (N, ...)."""
    out = np.zeros((len(s),) + np.shape(coefs[0]))
    for n, c in zip(powers, coefs):
        out = out + (s**n).reshape((-1,) + (1,) * np.ndim(c)) * np.asarray(c)
    return out


def evaluate(m: Machine, q: np.ndarray, J: np.ndarray, rotations: dict[int, np.ndarray]) -> tuple[BlockArrays, ...]:
    """Every block of ``m`` at the configurations q (N, nq) with their world joint Jacobians J (N, 6, nv)
    and the rotations (N, 3, 3) of the frames of :func:`frames_used`."""
    n = len(q)
    gvec = np.asarray(m.model.gravity.linear, float)
    out = []
    for b in m.blocks:
        k = len(b.idx)
        terms = []
        for t in b.terms:
            s = t.offset + q[:, t.variable] if t.variable >= 0 else np.ones(n)
            if t.rest:
                along = m.model.joints[t.along]
                col = J[:, :, along.idx_v]
                a = col[:, :3] if along.shortname().startswith("JointModelP") else col[:, 3:]
                terms.append(TermArrays(t.group, np.zeros((n, k, k)), (a @ gvec)[:, None] * _powers(t.rest, t.powers, s), t.load))
            elif t.point is not None:
                A = J[:, :3, list(b.idx)]
                R = rotations[t.frame]
                terms.append(TermArrays(t.group, np.swapaxes(A, 1, 2) @ R @ t.point @ np.swapaxes(R, 1, 2) @ A))
            elif t.variable >= 0:
                terms.append(TermArrays(t.group, _powers(t.coefficients, t.powers or range(len(t.coefficients)), s)))
            else:
                terms.append(TermArrays(t.group, np.broadcast_to(np.asarray(t.coefficients[0], float), (n, k, k))))
        total = terms[0].matrix
        for tv in terms[1:]:
            total = total + tv.matrix
        out.append(BlockArrays(b, 0.5 * (total + np.swapaxes(total, 1, 2)), tuple(terms)))
    return tuple(out)


def world_jacobians(m: Machine, q: np.ndarray) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """(J (1, 6, nv), rotations) at one configuration, for :func:`evaluate` with N = 1 (the beams along a joint laid
    out at q first)."""
    if m.layouts:
        beam_layout.place(m.model, m.layouts, q)
    pin.computeJointJacobians(m.model, m.data, q)
    pin.updateFramePlacements(m.model, m.data)
    return np.array(m.data.J).reshape(6, m.model.nv)[None], {f: np.array(m.data.oMf[f].rotation)[None] for f in frames_used(m)}

"""Assembly of a closed-loop Pinocchio model by Newton: closures r(q) = 0, optionally with a frame at a
target. Generic (see :mod:`.constraints` for the residuals and Jacobians)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from .constraints import calc_closures, stacked_jacobian, stacked_residual


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least-squares solution of A x = b; a square regular A (the usual Newton step) by LU, which is
    the same solution and several times cheaper than the SVD of ``np.linalg.lstsq``."""
    if A.shape[0] == A.shape[1]:
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(A, b, rcond=None)[0]


def newton(model: pin.Model, data: pin.Data, q: np.ndarray, constraints: Sequence[Any], datas: Sequence[Any],
           free: np.ndarray, tol: float, max_iter: int, frame: int | None = None,
           target: np.ndarray | None = None, axis: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, float, int]:
    """Newton on the closure residuals (and, if ``target`` is given, position of ``frame`` = target; if
    ``axis`` = (a in the frame, a* in the world) is given, R a = a*, Jacobian -[R a]x J_omega) over the
    v indices ``free`` (least squares when not square); returns (q, final max |residual| (inf if not
    finite), iterations)."""
    q = np.array(q, float)
    err = np.inf
    for it in range(max_iter + 1):
        cds = calc_closures(model, data, q, constraints, datas)
        r = stacked_residual(cds)
        J = stacked_jacobian(model, data, constraints, cds)
        if target is not None:
            p = data.oMf[frame].translation
            Jt = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            r = np.concatenate([r, p - target])
            J = np.vstack([J, Jt])
        if axis is not None:
            ra, Ja = axis_task(model, data, frame, axis)
            r = np.concatenate([r, ra])
            J = np.vstack([J, Ja])
        err = float(np.abs(r).max(initial=0.0))
        if not np.isfinite(err):
            break
        if err < tol:
            return q, err, it
        if it == max_iter:
            break
        dv = np.zeros(model.nv)
        dv[free] = -lstsq(J[:, free], r)
        q = pin.integrate(model, q, dv)
    return q, err, max_iter


def axis_task(model: pin.Model, data: pin.Data, frame: int, axis: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(R a - a*, its Jacobian -[R a]x J_omega) of a frame's axis a (frame axes) and a target direction a*
    (world), after the frame placements and joint Jacobians are computed (d(R a) = omega x R a)."""
    a = data.oMf[frame].rotation @ np.asarray(axis[0], float)
    Jw = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[3:]
    return a - np.asarray(axis[1], float), -pin.skew(a) @ Jw


@dataclass(frozen=True)
class Solve:
    """Result of :func:`solve_prioritized`: q, the final residual norm of each task (in order), iterations."""

    q: np.ndarray
    residuals: tuple[float, ...]
    iterations: int


def prioritized_step(tasks: Sequence[tuple[np.ndarray, np.ndarray]], n: int, rcond: float = 1e-10) -> np.ndarray:
    """dx solving J_1 dx = e_1, then J_2 dx = e_2 in the null space of J_1, ... in the least-squares
    sense at each level (hierarchical least squares by successive null-space projection)."""
    dx = np.zeros(n)
    N = np.eye(n)
    for J, e in tasks:
        if N.shape[1] == 0 or J.shape[0] == 0:
            continue
        A = J @ N
        U, s, Vt = np.linalg.svd(A, full_matrices=True)
        rank = int(np.sum(s > rcond * max(s[0], 1e-300))) if s.size else 0
        z = Vt[:rank].T @ ((U[:, :rank].T @ (e - J @ dx)) / s[:rank])
        dx = dx + N @ z
        N = N @ Vt[rank:].T
    return dx


def solve_prioritized(model: pin.Model, constraints: Sequence[Any], q0: np.ndarray, fid: int,
                      position: np.ndarray | None = None, rotation: np.ndarray | None = None,
                      free: np.ndarray | None = None, *, tol: float = 1e-13, max_iter: int = 50) -> Solve:
    """Prioritized Gauss-Newton from ``q0`` over the v indices ``free`` (None: all): (1) closures
    r(q) = 0, (2) position of frame ``fid`` = ``position``, (3) its rotation = ``rotation`` (errors in the
    world: p* - p, log3(R* R^T); Jacobians LOCAL_WORLD_ALIGNED). Stops when a step is below ``tol``."""
    data = model.createData()
    cds = [cm.createData() for cm in constraints]
    free = np.arange(model.nv) if free is None else np.asarray(free)
    q = np.array(q0, float)
    it = 0

    def tasks(q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        calc_closures(model, data, q, constraints, cds)
        out = [(stacked_jacobian(model, data, constraints, cds), -stacked_residual(cds))]
        Jf = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        M = data.oMf[fid]
        if position is not None:
            out.append((Jf[:3], np.asarray(position) - M.translation))
        if rotation is not None:
            out.append((Jf[3:], pin.log3(np.asarray(rotation) @ M.rotation.T)))
        return out

    for it in range(1, max_iter + 1):
        ts = tasks(q)
        dx = prioritized_step([(J[:, free], e) for J, e in ts], free.size)
        dv = np.zeros(model.nv)
        dv[free] = dx
        q = pin.integrate(model, q, dv)
        if np.linalg.norm(dx) < tol:
            break
    ts = tasks(q)
    return Solve(q=q, residuals=tuple(float(np.linalg.norm(e)) for _, e in ts), iterations=it)

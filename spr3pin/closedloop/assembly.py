"""Assembly of a closed-loop Pinocchio model by Newton: closures r(q) = 0, optionally with a frame at a
target. Generic (see :mod:`.constraints` for the residuals and Jacobians)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .constraints import calc_closures, stacked_jacobian, stacked_residual, world_jacobian

__all__ = [
    "ILL_CONDITIONED",
    "RCOND",
    "GaussNewton",
    "Solve",
    "axis_task",
    "cross",
    "gauss_newton",
    "lstsq",
    "lu_step",
    "min_norm_step",
    "newton",
    "normal_plane",
    "prioritized_step",
    "rotation_task",
    "solve_prioritized",
    "tilt_task",
]

RCOND = 1e-10  # singular values below RCOND * the largest are dropped from a Gauss-Newton step
ILL_CONDITIONED = 1e10  # a square system whose LU solution shows cond(A) >= this is solved by truncated SVD


def lstsq(A: np.ndarray, b: np.ndarray, rcond: float | None = None) -> np.ndarray:
    """Least-squares solution of A x = b. A square A (the usual Newton step) by LU, which is the same
    solution and several times cheaper than the SVD of ``np.linalg.lstsq``, unless the LU solution shows
    the matrix singular or ill-conditioned: ||A|| ||x|| / ||b|| (a lower bound of cond(A), inf-norms)
    >= ILL_CONDITIONED; then, and for a non-square A, the SVD solution with singular values below
    ``rcond`` x the largest dropped (``rcond`` None: numpy's default, or RCOND for a singular square A)."""
    if A.shape[0] == A.shape[1]:
        try:
            x = np.linalg.solve(A, b)
            if np.all(np.isfinite(x)) and (np.abs(A).sum(axis=1).max(initial=0.0) * np.abs(x).max(initial=0.0)
                                           < ILL_CONDITIONED * np.abs(b).max(initial=0.0) or not np.any(x)):
                return x
        except np.linalg.LinAlgError:
            pass
        rcond = RCOND if rcond is None else rcond
    return np.linalg.lstsq(A, b, rcond=rcond)[0]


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
        if target is not None and frame is not None:
            p = data.oMf[frame].translation
            Jt = world_jacobian(model, data, frame)[:3]
            r = np.concatenate([r, p - target])
            J = np.vstack([J, Jt])
        if axis is not None and frame is not None:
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
    Jw = world_jacobian(model, data, frame)[3:]
    return a - np.asarray(axis[1], float), -pin.skew(a) @ Jw


def min_norm_step(J: np.ndarray, r: np.ndarray, rcond: float) -> np.ndarray:
    """``np.linalg.lstsq(J, r, rcond)[0]``: the minimum-norm least-squares solution, singular values below
    ``rcond`` x the largest dropped. A square J whose singular values are all above that (the usual Gauss-Newton
    step) is solved by LU instead: the same (unique) solution, and the singular values without the vectors
    cost less than the full SVD of lstsq."""
    if J.shape[0] == J.shape[1] and J.size:
        s = np.linalg.svd(J, compute_uv=False)
        if s[-1] > rcond * s[0]:
            return np.linalg.solve(J, r)
    return np.linalg.lstsq(J, r, rcond=rcond)[0]


#: :func:`lu_step` takes the LU solution where LAPACK's estimate of 1 / cond_1 (a lower bound of 1 / cond_2
#: within a factor n, the estimate itself rarely off by more than 10) is above LU_MARGIN x the cut-off
LU_MARGIN = 1e4


def lu_step(J: np.ndarray, r: np.ndarray, rcond: float) -> np.ndarray:
    """:func:`min_norm_step` of a square J without its SVD: the LU solution (LAPACK getrf/getrs, the
    factorisation ``np.linalg.solve`` makes) where the condition estimate of the LU (gecon) shows J far from
    the cut-off (1 / cond_1 > LU_MARGIN n ``rcond``), else :func:`min_norm_step` itself. The assembly's
    inner loop: the SVD costs several times the solve."""
    n = J.shape[0]
    if n == 0 or J.shape[1] != n:
        return min_norm_step(J, r, rcond)
    lu, piv, info = _getrf(J)
    if info == 0:
        rc, info_c = _gecon(lu, float(np.abs(J).sum(axis=0).max()), norm="1")
        if info_c == 0 and rc > LU_MARGIN * n * rcond:
            x, info_s = _getrs(lu, piv, r)
            if info_s == 0 and np.all(np.isfinite(x)):
                return np.asarray(x)
    return min_norm_step(J, r, rcond)


def _lapack() -> tuple[Any, Any, Any]:
    from scipy.linalg import lapack

    return lapack.dgetrf, lapack.dgetrs, lapack.dgecon


_getrf, _getrs, _gecon = _lapack()


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (``np.cross``'s numbers, without its general-axis overhead: this is in the
    assembly's inner loop)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def normal_plane(n: np.ndarray) -> np.ndarray:
    """(2, 3) an orthonormal basis (rows) of the plane normal to the unit vector n."""
    x, y, z = (float(c) for c in n)
    if abs(x) <= abs(y) and abs(x) <= abs(z):  # u = n x e_x, then n x u (written out: np.cross is slow)
        u = np.array([0.0, z, -y])
    elif abs(y) <= abs(z):
        u = np.array([-z, 0.0, x])
    else:
        u = np.array([y, -x, 0.0])
    u /= np.linalg.norm(u)
    return np.array([u, [y * u[2] - z * u[1], z * u[0] - x * u[2], x * u[1] - y * u[0]]])


def tilt_task(model: pin.Model, data: pin.Data, frame: int, axis: tuple[np.ndarray, np.ndarray],
              plane: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The axis condition of rank 2: (B R a, -B [R a]x J_omega) with B (2, 3) an orthonormal basis of the
    plane normal to a* (:func:`normal_plane`): zero iff R a is parallel to a* (the sign is checked by the
    caller); the two rows are the tilt of R a away from a*, the spin about a* has no row (it does not move
    the axis), so the task is well-posed where :func:`axis_task` (3 rows, rank 2) is not."""
    r, J = axis_task(model, data, frame, axis)
    B = normal_plane(axis[1]) if plane is None else plane  # ``plane``: normal_plane(a*), computed by the caller once
    return B @ (r + np.asarray(axis[1], float)), B @ J


def rotation_task(model: pin.Model, data: pin.Data, frame: int, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(log3(R R*^T), Jlog3(X) X^T J_omega) with X = R R*^T: the world rotation vector from the target
    orientation R* to the frame's R and its exact Jacobian (R -> exp(omega) R gives X -> exp(omega) X and
    d log3(X) = Jlog3(X) X^T omega; J_omega LOCAL_WORLD_ALIGNED), after the frame placements and joint
    Jacobians are computed. At the target it is J_omega; the residual of ``solve_prioritized`` is its negative."""
    X = data.oMf[frame].rotation @ np.asarray(rotation, float).T
    Jw = world_jacobian(model, data, frame)[3:]
    return np.array(pin.log3(X)), np.array(pin.Jlog3(X)) @ X.T @ Jw


@dataclass(frozen=True)
class GaussNewton:
    """Result of :func:`gauss_newton`: q, max |primary residual| (inf if not finite), iterations, why it
    stopped ("converged", "stalled": no step lowers the residual, "iterations"), the primary residual and
    Jacobian (over the free v indices) at q, and the secondary task's residual at q (None without one)."""

    q: np.ndarray
    err: float
    iterations: int
    status: str
    residual: np.ndarray
    jacobian: np.ndarray
    secondary: np.ndarray | None = None


def gauss_newton(model: pin.Model, data: pin.Data, q: np.ndarray, constraints: Sequence[Any], datas: Sequence[Any],
                 free: np.ndarray, tol: float, max_iter: int, frame: int | None = None, *,
                 position: np.ndarray | None = None, axis: tuple[np.ndarray, np.ndarray] | None = None,
                 rotation: np.ndarray | None = None, secondary: np.ndarray | None = None,
                 rcond: float = RCOND, max_halvings: int = 12) -> GaussNewton:
    """Damped Gauss-Newton on the primary tasks r(q) = [closures; position of ``frame`` - ``position``;
    :func:`tilt_task` of ``axis``; :func:`rotation_task` of ``rotation``] (those given) over the v indices
    ``free``: the step dx = -J+ r by the SVD with singular values below ``rcond`` x the largest dropped
    (rank-revealing: the minimum-norm step, never a step along a singular direction, also when J is square:
    LU "solves" a singular square system with a pivot of rounding size), halved until |r| (2-norm) decreases (at most ``max_halvings`` times, else "stalled": a
    least-squares minimum of r that is not zero, or a singular configuration). With ``secondary`` (a target
    orientation R'), the step is :func:`prioritized_step` of (primary, :func:`rotation_task` of R'): R' is
    approached in the null space of the primary tasks only, and the iteration ends when max |r| < ``tol``
    and the step is below ``tol``. Without it, when max |r| < ``tol`` (the numbers of :func:`newton` on a
    regular square system)."""
    q = np.array(q, float)
    plane = None if axis is None else normal_plane(axis[1])

    def evaluate(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        cds = calc_closures(model, data, q, constraints, datas)
        rs, Js = [stacked_residual(cds)], [stacked_jacobian(model, data, constraints, cds)]
        if frame is not None:
            if position is not None:
                rs.append(data.oMf[frame].translation - position)
                Js.append(world_jacobian(model, data, frame)[:3])
            for task in ((tilt_task(model, data, frame, axis, plane) if axis is not None else None),
                         (rotation_task(model, data, frame, rotation) if rotation is not None else None)):
                if task is not None:
                    rs.append(task[0])
                    Js.append(task[1])
        sec = rotation_task(model, data, frame, secondary) if secondary is not None and frame is not None else None
        return np.concatenate(rs), np.vstack(Js)[:, free], sec

    r, J, sec = evaluate(q)
    status, it = "iterations", 0
    for it in range(max_iter + 1):
        err = float(np.abs(r).max(initial=0.0)) if np.all(np.isfinite(r)) else np.inf
        if not np.isfinite(err):
            status = "stalled"
            break
        if err < tol and sec is None:
            status = "converged"
            break
        if sec is None:
            dx = -min_norm_step(J, r, rcond)
        else:
            dx = prioritized_step([(J, -r), (sec[1][:, free], -sec[0])], free.size, rcond)
            if err < tol and np.abs(dx).max(initial=0.0) < tol:
                status = "converged"
                break
        if it == max_iter:
            break
        norm, t = float(np.linalg.norm(r)), 1.0
        for _ in range(max_halvings + 1):
            dv = np.zeros(model.nv)
            dv[free] = t * dx
            qn = pin.integrate(model, q, dv)
            rn, Jn, secn = evaluate(qn)
            nn = float(np.linalg.norm(rn))
            better = nn < norm or (sec is not None and secn is not None and nn <= max(norm, tol)
                                   and np.linalg.norm(secn[0]) < np.linalg.norm(sec[0]))
            if np.isfinite(nn) and better:
                break
            t *= 0.5
        else:
            r, J, sec = evaluate(q)  # data back at q
            status = "stalled"
            break
        q, r, J, sec = qn, rn, Jn, secn
    err = float(np.abs(r).max(initial=0.0)) if np.all(np.isfinite(r)) else np.inf
    return GaussNewton(q=q, err=err, iterations=it, status=status, residual=r, jacobian=J,
                       secondary=None if sec is None else sec[0])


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
        Jf = world_jacobian(model, data, fid)
        M = data.oMf[fid]
        if position is not None:
            out.append((Jf[:3], np.asarray(position) - M.translation))
        if rotation is not None:
            out.append((Jf[3:], pin.log3(np.asarray(rotation) @ M.rotation.T)))
        return out

    it = 0
    while it < max_iter:
        it += 1
        ts = tasks(q)
        dx = prioritized_step([(J[:, free], e) for J, e in ts], free.size)
        dv = np.zeros(model.nv)
        dv[free] = dx
        q = pin.integrate(model, q, dv)
        if np.linalg.norm(dx) < tol:
            break
    ts = tasks(q)
    return Solve(q=q, residuals=tuple(float(np.linalg.norm(e)) for _, e in ts), iterations=it)

"""Closed-form inverse displacement of the 3-SPR, Eqs. (2)-(8), batched over poses.

A pose is the position r = (x, y, z) of the tool point P in the base frame {R} (m). The platform
orientation R = Rot(x, alpha) Rot(y', beta) (Eq. 2) follows from the two constraints of Eqs. (5)-(6):

* Eq. (5) ``v . r + d = 0`` gives alpha. Eq. (7) prints ``tan(alpha/2) = (z - S)/(y - d)``,
  S = sqrt(y^2 + z^2 - d^2), which is 0/0 at y = d (inside the workspace). We use the same root in the
  form ``tan(alpha/2) = -(y + d)/(z + S)`` (multiply by (z + S)/(z + S)), which has no singularity.
* Eq. (6) ``u . (r - b_1) = 0`` gives ``tan(beta) = x / (z cos(alpha) - (y + b1) sin(alpha))``.

Then c_i = a_i + d v - e w (Eq. 3), q_i = |r - b_i + c_i| and the joint axes s_1..s_5 of Eq. (8),
n_i = s_5,i x s_4,i (Eq. 9). Arrays are laid out [pose, limb, xyz].
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, ReachError, StrokeError
from .params import Geometry, Params, Workspace

__all__ = ["MAX_JACOBIAN_CONDITION", "Kinematics", "alpha_printed", "as_poses", "base_points", "check_condition", "cross", "cylinder_points", "in_workspace", "inverse_kinematics", "jacobian", "limb_length_range", "limb_lengths", "orientation", "platform_points", "random_workspace_poses"]

#: Largest acceptable 2-norm condition number of the generalized Jacobian J = [Ja; Jc].
MAX_JACOBIAN_CONDITION = 1e6
#: Condition number above which a pose is near-singular (the commands warn): 70 times the largest over
#: the paper's task workspace (13.6, scripts/hostile_limits.py).
WARN_JACOBIAN_CONDITION = 1e3


@dataclass(frozen=True)
class Kinematics:
    """Inverse displacement of N poses. Shapes: scalars (N,), vectors (N, 3), per-limb vectors
    (N, 3, 3) indexed [pose, limb, xyz]."""

    r: np.ndarray  # (N, 3) position of P
    alpha: np.ndarray  # (N,)
    beta: np.ndarray  # (N,)
    R: np.ndarray  # (N, 3, 3) orientation of {R'} = [u v w]
    q: np.ndarray  # (N, 3) limb lengths |B_i A_i|
    b: np.ndarray  # (3, 3) B_i in {R}
    a: np.ndarray  # (N, 3, 3) a_i = R a_0i (O' to A_i, in {R})
    c: np.ndarray  # (N, 3, 3) c_i = a_i + d v - e w (P to A_i)
    s1: np.ndarray  # (N, 3, 3) first revolute axis of the S joint (base fixed)
    s2: np.ndarray  # (N, 3, 3) second revolute axis
    s3: np.ndarray  # (N, 3, 3) third revolute axis = s4
    s4: np.ndarray  # (N, 3, 3) limb axis, from B_i to A_i
    s5: np.ndarray  # (N, 3, 3) R-joint axis
    n: np.ndarray  # (N, 3, 3) n_i = s5 x s4
    in_workspace: np.ndarray  # (N,) bool

    @property
    def size(self) -> int:
        return self.r.shape[0]

    @property
    def A(self) -> np.ndarray:
        """(N, 3, 3) centres A_i of the R joints in {R}."""
        return self.r[:, None, :] + self.c

    @property
    def frame4(self) -> np.ndarray:
        """(N, 3, 3, 3) the limb frames {R4,i} = [n_i, s_5,i, s_4,i] (columns) at B_i."""
        return np.stack([self.n, self.s5, self.s4], axis=-1)

    def take(self, idx: int | slice) -> Kinematics:
        """The single-pose kinematics of pose ``idx`` (kept batched, N = 1), or of the poses of a slice."""
        sl = idx if isinstance(idx, slice) else slice(idx, idx + 1)
        return Kinematics(**{k: (v if k == "b" else v[sl]) for k, v in self.__dict__.items()})


def _holds_bool(value: object, limit: int = 100_000) -> bool:
    """Whether a (nested) list or tuple holds a bool (numpy turns [True, 0.5] into [1.0, 0.5] silently)."""
    stack, seen = [value], 0
    while stack and seen < limit:
        v = stack.pop()
        seen += 1
        if isinstance(v, (bool, np.bool_)):
            return True
        if isinstance(v, (list, tuple)):
            stack.extend(v)
    return False


def as_real_array(value: object, name: str) -> np.ndarray:
    """``value`` as a float array; :class:`InputError` naming ``name`` for strings, ragged lists, complex
    numbers or anything else that is not real numbers."""
    try:
        arr = np.asarray(value)
        if arr.dtype.kind == "b" or _holds_bool(value):
            raise TypeError("booleans are not numbers here")
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"entries of type {arr.dtype}")
        return arr.astype(float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be real numbers, got {str(value)[:60]!r} ({exc})") from None


def as_params(params: object) -> Params:
    """``params`` if it is a :class:`Params`; else :class:`InputError` (e.g. ``None`` or a dict)."""
    if not isinstance(params, Params):
        raise InputError(f"params must be a spr3pin.spr3.params.Params (e.g. paper_params() or params.load(FILE)), "
                         f"got {type(params).__name__}")
    return params


def as_poses(poses: object) -> tuple[np.ndarray, bool]:
    """(N, 3) float array of poses and whether the input was a single pose."""
    arr = as_real_array(poses, "a pose")
    given = arr.shape
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"a pose is (x, y, z) in metres; got an array of shape {given}")
    if not np.all(np.isfinite(arr)):
        raise InputError("poses must be finite numbers")
    return arr, single


def base_points(g: Geometry) -> np.ndarray:
    """(3, 3) B_i = b_i s_i (Eq. 4)."""
    gam = np.asarray(g.gamma)
    radius = np.array([g.b1, g.b2, g.b2])
    return np.stack([radius * np.cos(gam), radius * np.sin(gam), np.zeros(3)], axis=-1)


def platform_points(g: Geometry) -> np.ndarray:
    """(3, 3) a_0i = a_i s_i in {R'} (Eq. 4)."""
    gam = np.asarray(g.gamma)
    radius = np.array([g.a1, g.a2, g.a2])
    return np.stack([radius * np.cos(gam), radius * np.sin(gam), np.zeros(3)], axis=-1)


def orientation(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """(N, 3, 3) R = Rot(x, alpha) Rot(y', beta), Eq. (2)."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    R = np.empty(alpha.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = cb, 0.0, sb
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = sa * sb, ca, -sa * cb
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = -ca * sb, sa, ca * cb
    return R


def alpha_printed(y: np.ndarray, z: np.ndarray, d: float) -> np.ndarray:
    """alpha as printed in Eq. (7) (0/0 at y = d; used by the tests only)."""
    S = np.sqrt(y**2 + z**2 - d**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isclose(y, d, rtol=0, atol=1e-15), -2 * np.arctan(d / z), 2 * np.arctan((z - S) / (y - d)))


def in_workspace(ws: Workspace, poses: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """(N,) True where P lies in the task workspace cylinder (with a tolerance of ``tol`` m)."""
    p = np.atleast_2d(poses)
    rho2 = p[:, 0] ** 2 + (p[:, 1] + ws.f) ** 2
    return (rho2 <= (ws.R + tol) ** 2) & (p[:, 2] >= ws.H - tol) & (p[:, 2] <= ws.H + ws.h + tol)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (length 3), broadcast; the same arithmetic as ``np.cross`` (bitwise equal)
    without its dtype copies, which dominate for small batched vectors."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    np.multiply(a1, b2, out=out[..., 0])
    out[..., 0] -= a2 * b1
    np.multiply(a2, b0, out=out[..., 1])
    out[..., 1] -= a0 * b2
    np.multiply(a0, b1, out=out[..., 2])
    out[..., 2] -= a1 * b0
    return out


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    nrm = np.linalg.norm(v, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return v / nrm[..., None], nrm


def inverse_kinematics(params: Params, poses: object, *, check: bool = True, condition: bool = True) -> Kinematics:
    """Inverse displacement, Eqs. (2)-(8), of one pose (3,) or a batch (N, 3); no Python loop per pose.

    With ``check`` (default) a pose that cannot be reached raises :class:`ReachError` naming it:
    y^2 + z^2 < d^2 (no alpha), z <= 0 or a platform turned away from the base, a singular S joint, or a
    generalized Jacobian whose condition number exceeds :data:`MAX_JACOBIAN_CONDITION`. A pose outside
    the task workspace is allowed and flagged in ``in_workspace``. ``condition=False`` skips the last
    check, for callers that invert J anyway and call :func:`check_condition` with it.
    """
    g = as_params(params).geometry
    r, _ = as_poses(poses)
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    disc = y**2 + z**2 - g.d**2
    S = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = 2.0 * np.arctan(-(y + g.d) / (z + S))  # Eq. (7), stable form
        ca, sa = np.cos(alpha), np.sin(alpha)
        den = z * ca - (y + g.b1) * sa
        beta = np.arctan2(x, den)  # Eq. (7); equals arctan(x/den) for den > 0
    bad = ~(disc > 0) | ~(z > 0) | ~(den > 0)
    if check and np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ReachError(
            f"pose {i} (x, y, z) = {_fmt(r[i])} m cannot be reached: the platform needs "
            f"y^2 + z^2 > d^2 and z > 0 in front of the base (d = {g.d} m)"
        )
    R = orientation(alpha, beta)
    u, v, w = R[..., 0], R[..., 1], R[..., 2]
    b = base_points(g)
    a = np.einsum("nij,kj->nki", R, platform_points(g))
    c = a + g.d * v[:, None, :] - g.e * w[:, None, :]  # Eq. (3)
    s4, q = _unit(r[:, None, :] - b[None, :, :] + c)  # Eq. (8)
    s5 = np.stack([u, v, -v], axis=1)
    gam = np.asarray(g.gamma)
    s1_one = np.stack([np.cos(g.phi) * np.cos(gam), np.cos(g.phi) * np.sin(gam), np.full(3, np.sin(g.phi))], axis=-1)
    s1 = np.broadcast_to(s1_one, s4.shape).copy()
    s2, s2n = _unit(cross(s4, s1))
    n = cross(s5, s4)
    kin = Kinematics(
        r=r, alpha=alpha, beta=beta, R=R, q=q, b=b, a=a, c=c, s1=s1, s2=s2, s3=s4.copy(), s4=s4, s5=s5, n=n,
        in_workspace=in_workspace(params.workspace, r),
    )
    if check:
        sing = ~(s2n > 1e-6).all(axis=1)
        if np.any(sing):
            i = int(np.flatnonzero(sing)[0])
            raise ReachError(f"pose {i} {_fmt(r[i])} m: a limb is aligned with its S joint's first axis (singular)")
        if condition:
            check_condition(r, jacobian(kin))
    return kin


def check_condition(r: np.ndarray, J: np.ndarray, Jinv: np.ndarray | None = None) -> None:
    """Raise :class:`ReachError` naming the first pose whose cond_2(J) >= :data:`MAX_JACOBIAN_CONDITION`.

    Cheap screen first: cond_2(J) <= |J|_F |J^-1|_F, so a pose whose Frobenius bound is below the limit
    passes; the exact 2-norm condition number (SVD) is computed only for the others (none, inside the
    task workspace). ``Jinv`` may be passed if already known.
    """
    undecided = np.ones(J.shape[0], dtype=bool)
    if Jinv is None:
        try:
            Jinv = np.linalg.inv(J)
        except np.linalg.LinAlgError:  # an exactly singular J somewhere in the batch
            Jinv = None
    if Jinv is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            bound = np.sqrt(np.einsum("nij,nij->n", J, J) * np.einsum("nij,nij->n", Jinv, Jinv))
        undecided = ~(bound < MAX_JACOBIAN_CONDITION)
    if not np.any(undecided):
        return
    idx = np.flatnonzero(undecided)
    cond = np.linalg.cond(J[idx])
    badc = ~(cond < MAX_JACOBIAN_CONDITION)
    if np.any(badc):
        k = int(np.flatnonzero(badc)[0])
        i = int(idx[k])
        raise ReachError(
            f"pose {i} {_fmt(r[i])} m is (near) singular: cond(J) = {cond[k]:.3g} > {MAX_JACOBIAN_CONDITION:.0e}"
        )


def jacobian(kin: Kinematics) -> np.ndarray:
    """(N, 6, 6) generalized Jacobian J = [Ja; Jc] of Eq. (12).

    Row i of Ja is the unit actuation wrench [s_4,i; c_i x s_4,i]; row i of Jc the unit constraint wrench
    [s_5,i; (c_i - q_i s_4,i) x s_5,i] (through B_i). J $t = rho_t maps a platform twist at P to the
    displacements at B_i along z_4,i and y_4,i (Eq. 14).
    """
    arm_b = kin.c - kin.q[..., None] * kin.s4  # P -> B_i
    J = np.empty(kin.q.shape[:1] + (6, 6))
    J[:, :3, :3] = kin.s4
    J[:, :3, 3:] = cross(kin.c, kin.s4)
    J[:, 3:, :3] = kin.s5
    J[:, 3:, 3:] = cross(arm_b, kin.s5)
    return J


def limb_lengths(params: Params, poses: object) -> np.ndarray:
    """(N, 3) limb lengths q_i (Eq. 8)."""
    return inverse_kinematics(params, poses).q


def cylinder_points(ws: Workspace, rho: np.ndarray, theta: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Poses (..., 3) at cylinder coordinates about the workspace axis (x, y) = (0, -f)."""
    rho, theta, z = np.broadcast_arrays(rho, theta, z)
    return np.stack([rho * np.cos(theta), -ws.f + rho * np.sin(theta), z], axis=-1)


def random_workspace_poses(ws: Workspace, n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) poses uniform in the task workspace cylinder (seeded): rho = R sqrt(u) (uniform in area),
    theta uniform in [-pi, pi), z uniform in [H, H + h], drawn in that order."""
    rng = np.random.default_rng(seed)
    rho = ws.R * np.sqrt(rng.uniform(0.0, 1.0, n))
    return cylinder_points(ws, rho, rng.uniform(-np.pi, np.pi, n), rng.uniform(ws.H, ws.H + ws.h, n))


@functools.lru_cache(maxsize=32)
def _limb_length_range(g: Geometry, ws: Workspace) -> tuple[float, float]:
    from scipy.optimize import minimize

    p = Params(geometry=g, workspace=ws)
    # q_i is smooth and has no interior extremum (B_i lie far outside the cylinder), so its extremes lie
    # on the boundary: the two end discs and the lateral surface. Dense grid, then a bounded polish.
    th = np.linspace(-np.pi, np.pi, 721)
    rr = np.linspace(0.0, ws.R, 61)
    zz = np.linspace(ws.H, ws.H + ws.h, 61)
    def disc(z0: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:  # an end disc: (theta, rho)
        return lambda a, b_: cylinder_points(ws, b_, a, np.full_like(a, z0))

    def lateral(a: np.ndarray, b_: np.ndarray) -> np.ndarray:  # the lateral surface: (theta, z)
        return cylinder_points(ws, np.full_like(a, ws.R), a, b_)

    faces: list[tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], tuple[np.ndarray, np.ndarray],
                      tuple[tuple[float, float], tuple[float, float]]]] = [
        (disc(z0), (th, rr), ((-np.pi, np.pi), (0.0, ws.R))) for z0 in (ws.H, ws.H + ws.h)
    ]
    faces.append((lateral, (th, zz), ((-np.pi, np.pi), (ws.H, ws.H + ws.h))))
    lo, hi = np.inf, -np.inf
    for make, (ga, gb), bounds in faces:
        A_, B_ = np.meshgrid(ga, gb, indexing="ij")
        q = inverse_kinematics(p, make(A_.ravel(), B_.ravel()).reshape(-1, 3)).q
        for sign in (1.0, -1.0):
            for limb in range(3):
                k = int(np.argmin(sign * q[:, limb]))
                x0 = np.array([A_.ravel()[k], B_.ravel()[k]])

                def fun(xv: np.ndarray, limb: int = limb, sign: float = sign, make=make) -> float:
                    pt = make(np.array([xv[0]]), np.array([xv[1]])).reshape(1, 3)
                    return float(sign * inverse_kinematics(p, pt, check=False).q[0, limb])

                res = minimize(fun, x0, method="L-BFGS-B", bounds=bounds, options={"ftol": 1e-15, "gtol": 1e-12})
                val = sign * min(res.fun, fun(x0))
                lo, hi = (min(lo, val), hi) if sign > 0 else (lo, max(hi, val))
    return float(lo), float(hi)


def limb_length_range(params: Params) -> tuple[float, float]:
    """(q_min, q_max): the smallest and largest limb length of any limb over the task workspace (m)."""
    return _limb_length_range(params.geometry, params.workspace)


#: Relative tolerance of :func:`check_stroke` on the ends of the stroke (round-off of the range's polish).
STROKE_RTOL = 1e-6


def check_stroke(params: Params, poses: object) -> Kinematics:
    """The kinematics of ``poses`` if every limb length lies in the stroke [q_min, q_max] of
    :func:`limb_length_range` (the limb lengths the task workspace needs); else :class:`ReachError`
    naming the first pose, its limb lengths and the stroke (:class:`StrokeError` if reachable but outside)."""
    kin = inverse_kinematics(params, poses)
    lo, hi = limb_length_range(params)
    tol = STROKE_RTOL * hi
    out = ~((kin.q >= lo - tol) & (kin.q <= hi + tol)).all(axis=1)
    if np.any(out):
        i = int(np.flatnonzero(out)[0])
        raise StrokeError(
            f"pose {_fmt(kin.r[i])} m needs limb lengths {_fmt(kin.q[i])} m, outside the stroke "
            f"[{lo:.4f}, {hi:.4f}] m (the limb lengths of the task workspace)"
        )
    return kin


def condition_number(kin: Kinematics) -> np.ndarray:
    """(N,) 2-norm condition number of the generalized Jacobian J (Eq. 12) at each pose."""
    return np.linalg.cond(jacobian(kin))

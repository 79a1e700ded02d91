"""Springs on a Pinocchio model and the linearised statics of a closed-loop mechanism.

Generic: a Pinocchio ``model``, an assembled configuration ``q0`` (closures satisfied), a list of
closure constraint models (``pin.FrameAnchorConstraintModel`` 6D, ``pin.PointAnchorConstraintModel`` 3D)
and a :class:`Springs` specification: blocks of joint-velocity indices, each with a symmetric stiffness
or compliance matrix. A joint in no block is a free passive joint; a zero compliance (direction of zero
eigenvalue) is a rigid direction and becomes a constraint row, never an infinite stiffness.

Model (small deflections about q0). The springs are at rest at q0 (the rigid assembly); the loads are
gravity and an external wrench w at a frame, given in LOCAL_WORLD_ALIGNED at the frame origin
(force in world axes, moment about the frame origin in world axes). The generalised load is

    tau = -g(q0) + J_f(q0)^T w,    (g = Pinocchio's generalised gravity, the torque that holds gravity)

and the deflection dq solves the constrained statics (stationarity of 1/2 dq^T K dq - tau^T dq under
Jc dq = 0):

    [K   Jc^T] [dq ]   [tau]
    [Jc  0   ] [lam] = [ 0 ],       twist = J_f dq.

Jc stacks the closure Jacobians and the rigid rows of the springs. This is the paper's small-deflection
model: it keeps no geometric stiffness (no derivative of g, of J_f^T w or of Jc^T lam with q, i.e. no
stiffening or softening by the gravity preload); :func:`nonlinear_statics` solves the full geometry.

Solution by the null-space method: Z spans ker Jc (SVD), dq = Z (Z^T K Z)^-1 Z^T tau, so the Cartesian
compliance is C = J_f Z (Z^T K Z)^-1 Z^T J_f^T (symmetric positive semi-definite), and lam is the
least-squares (minimum-norm, with redundant closures) solution of Jc^T lam = tau - K dq.

When the spring joints are independent coordinates of the closed-loop mobility (all other joints free
and fixed by the closures), :func:`coordinate_statics` solves the same statics for a batch of
configurations in compliance form, without the per-configuration SVD and KKT solves (the fast path).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve

from ..errors import InputError, Spr3pinError
from .constraints import (
    closure_jacobian,
    closure_residual,
    frame_displacement,
    frame_id,
    frame_jacobian,
    null_space,
)


class MechanismError(Spr3pinError):
    """The springs and closures leave a mobility (a zero-stiffness direction): the statics is singular."""


@dataclass(frozen=True)
class SpringBlock:
    """A spring over the joint-velocity indices ``idx`` with a symmetric (k, k) ``matrix``.

    ``kind = "compliance"``: matrix = C (m/N, rad/(N m), PSD); its zero-eigenvalue directions are rigid.
    ``kind = "stiffness"``: matrix = K (PSD); its zero-eigenvalue directions are free.
    The spring force is f = K (dq_idx - s r) (the generalised force the spring carries; it acts on the
    joints as -f); for a compliance block with rigid directions, f includes their reaction, and
    dq_idx = C f + s r. ``gravity_rest`` r (k,) (default 0): a rest deflection of the spring that gravity
    causes and that scales with it (s = the gravity factor of the load case, e.g. the self-weight sag of a
    body that the model keeps rigid); it must lie in the block's compliant directions.
    """

    idx: tuple[int, ...]
    matrix: np.ndarray
    kind: Literal["compliance", "stiffness"] = "compliance"
    name: str = ""
    gravity_rest: np.ndarray | None = None

    def __post_init__(self) -> None:
        m = np.atleast_2d(np.asarray(self.matrix, dtype=float))
        k = len(self.idx)
        if m.shape != (k, k):
            raise InputError(f"spring {self.name!r}: matrix is {m.shape}, expected ({k}, {k}) for indices {self.idx}")
        if not np.all(np.isfinite(m)):
            raise InputError(f"spring {self.name!r}: matrix must be finite")
        scale = max(np.abs(m).max(), np.finfo(float).tiny)
        if np.abs(m - m.T).max() > 1e-12 * scale:
            raise InputError(f"spring {self.name!r}: matrix is not symmetric")
        if np.linalg.eigvalsh(0.5 * (m + m.T)).min() < -1e-12 * scale:
            raise InputError(f"spring {self.name!r}: matrix is not positive semi-definite")
        if self.kind not in ("compliance", "stiffness"):
            raise InputError(f"spring {self.name!r}: kind is 'compliance' or 'stiffness', not {self.kind!r}")
        object.__setattr__(self, "matrix", 0.5 * (m + m.T))
        object.__setattr__(self, "idx", tuple(int(i) for i in self.idx))
        if self.gravity_rest is not None:
            r = np.asarray(self.gravity_rest, dtype=float).reshape(-1)
            if r.shape != (k,) or not np.all(np.isfinite(r)):
                raise InputError(f"spring {self.name!r}: gravity_rest must be {k} finite numbers")
            _, Rb = self.split()
            if Rb.shape[0] and np.abs(Rb @ r).max() > 1e-12 * max(np.abs(r).max(), np.finfo(float).tiny):
                raise InputError(f"spring {self.name!r}: gravity_rest moves a rigid direction of the block")
            object.__setattr__(self, "gravity_rest", r)

    def split(self, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
        """(K_b, R_b): the block stiffness (k, k) and its rigid rows (r, k) (R_b dq_idx = 0).

        Compliance C = U diag(c) U^T: K_b = U_+ diag(1/c_+) U_+^T, R_b = U_0^T (c <= rtol max c).
        """
        if self.kind == "stiffness":
            return self.matrix, np.zeros((0, len(self.idx)))
        c, U = np.linalg.eigh(self.matrix)
        pos = c > rtol * max(c.max(), 0.0) if c.max() > 0 else np.zeros(c.shape, bool)
        K = (U[:, pos] / c[pos]) @ U[:, pos].T
        return K, U[:, ~pos].T


@dataclass(frozen=True)
class Springs:
    """A spring specification: non-overlapping :class:`SpringBlock` s over a model's velocity indices."""

    blocks: tuple[SpringBlock, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "blocks", tuple(self.blocks))
        seen: set[int] = set()
        for b in self.blocks:
            if seen & set(b.idx) or len(set(b.idx)) != len(b.idx):
                raise InputError(f"spring {b.name!r}: velocity indices {b.idx} overlap another block")
            seen |= set(b.idx)

    def gravity_rest(self, nv: int) -> np.ndarray:
        """(nv,) the blocks' gravity rest deflections (:class:`SpringBlock`) as one joint-space vector."""
        r = np.zeros(nv)
        for b in self.blocks:
            if b.gravity_rest is not None:
                r[list(b.idx)] += b.gravity_rest
        return r

    def check(self, nv: int) -> None:
        for b in self.blocks:
            if b.idx and (min(b.idx) < 0 or max(b.idx) >= nv):
                raise InputError(f"spring {b.name!r}: velocity indices {b.idx} outside 0..{nv - 1}")

    def assemble(self, nv: int) -> tuple[np.ndarray, np.ndarray]:
        """(K, R): the (nv, nv) joint-space stiffness and the (r, nv) rigid rows of all blocks."""
        self.check(nv)
        K = np.zeros((nv, nv))
        rows = []
        for b in self.blocks:
            Kb, Rb = b.split()
            ix = np.asarray(b.idx, dtype=int)
            K[np.ix_(ix, ix)] += Kb
            if Rb.shape[0]:
                R = np.zeros((Rb.shape[0], nv))
                R[:, ix] = Rb
                rows.append(R)
        return K, (np.vstack(rows) if rows else np.zeros((0, nv)))


def partial_model(model: pin.Model, joints: Sequence[int]) -> pin.Model:
    """A copy of ``model`` in which only the bodies attached to ``joints`` keep their inertia."""
    m = pin.Model(model)
    keep = set(int(j) for j in joints)
    for j in range(1, m.njoints):
        if j not in keep:
            m.inertias[j] = pin.Inertia.Zero()
    return m


def partial_gravity(model: pin.Model, q: np.ndarray, joints: Sequence[int], data: pin.Data | None = None) -> np.ndarray:
    """Generalised gravity g(q) of the bodies attached to ``joints`` only (the others made massless);
    ``data``: a Data of ``model`` to work in (creating one is the costly part for large models)."""
    m = partial_model(model, joints)
    return np.array(pin.computeGeneralizedGravity(m, m.createData() if data is None else data, q))


@dataclass(frozen=True)
class StaticsSolution:
    """The response to one generalised load: deflections, closure forces, spring forces, frame twist."""

    dq: np.ndarray  # (nv,) joint deflections (tangent space at q0)
    lam: np.ndarray  # (nc,) closure-row multipliers (Jc^T lam = tau - K dq), closures first, rigid rows last
    twist: np.ndarray  # (6,) [dp; dtheta] of the frame, LOCAL_WORLD_ALIGNED
    spring_forces: dict[str, np.ndarray]  # block name -> (k,) f = K (dq_idx - s r) (+ rigid reactions)
    rest_scale: float = 0.0  # s: the factor of the springs' gravity rest deflections r in this solution

    def strain_energy(self, springs: Springs) -> float:
        """1/2 sum_b f_b^T C_b f_b (compliance blocks) + 1/2 sum_b dq_b^T K_b dq_b (stiffness blocks)."""
        e = 0.0
        for i, b in enumerate(springs.blocks):
            name = b.name or f"block{i}"
            if b.kind == "compliance":
                f = self.spring_forces[name]
                e += 0.5 * f @ b.matrix @ f
            else:
                d = self.dq[list(b.idx)] - (0.0 if b.gravity_rest is None else self.rest_scale * b.gravity_rest)
                e += 0.5 * d @ b.matrix @ d
        return float(e)


@dataclass(frozen=True)
class LinearStatics:
    """The linearised constrained statics prepared at q0 (K, Jc, Z and the Cholesky factor of Z^T K Z)."""

    model: Any
    q0: np.ndarray
    springs: Springs
    frame: int
    K: np.ndarray  # (nv, nv)
    Jc: np.ndarray  # (nc, nv): closure Jacobians then the springs' rigid rows
    n_closure_rows: int
    Jf: np.ndarray  # (6, nv) frame Jacobian, LOCAL_WORLD_ALIGNED
    Z: np.ndarray  # (nv, nz) basis of ker Jc
    _chol: Any = field(repr=False)
    _splits: tuple = field(default=(), repr=False)  # SpringBlock.split() of each block
    data: Any = field(default=None, repr=False)  # the pin.Data it was prepared with (reused for the loads)

    def solve(self, tau: np.ndarray, rest_scale: float = 0.0) -> StaticsSolution:
        """The deflection under the generalised load tau (nv,) with the springs' gravity rest deflections r
        scaled by ``rest_scale`` s: K (dq - s r) = tau on ker Jc (the rest acts as the load s K r)."""
        tau = np.asarray(tau, dtype=float)
        s = float(rest_scale)
        r = self.springs.gravity_rest(self.model.nv) if s else np.zeros(self.model.nv)
        t = tau + s * (self.K @ r)
        y = cho_solve(self._chol, self.Z.T @ t)
        dq = self.Z @ y
        lam = np.linalg.lstsq(self.Jc.T, t - self.K @ dq, rcond=None)[0] if self.Jc.shape[0] else np.zeros(0)
        return StaticsSolution(dq=dq, lam=lam, twist=self.Jf @ dq, spring_forces=self._spring_forces(dq - s * r, lam),
                               rest_scale=s)

    def _spring_forces(self, dq: np.ndarray, lam: np.ndarray) -> dict[str, np.ndarray]:
        """f = K_b dq_b of each block (dq: the elastic part, rest removed) plus the rigid rows' reactions."""
        out = {}
        row = self.n_closure_rows
        splits = self._splits or tuple(b.split() for b in self.springs.blocks)
        for i, b in enumerate(self.springs.blocks):
            Kb, Rb = splits[i]
            f = Kb @ dq[list(b.idx)]
            r = Rb.shape[0]
            if r:
                f = f + Rb.T @ lam[row : row + r]  # the rigid directions' reaction
                row += r
            out[b.name or f"block{i}"] = f
        return out

    def gravity_load(self, gravity_scale: float = 1.0) -> np.ndarray:
        """tau_g = -g(q0) (scaled), the generalised force of gravity."""
        m = self.model
        data = m.createData() if self.data is None else self.data
        return -gravity_scale * np.array(pin.computeGeneralizedGravity(m, data, self.q0))

    def wrench_load(self, wrench: np.ndarray) -> np.ndarray:
        """tau_w = J_f^T w, w = [F; M about the frame origin] in world axes."""
        return self.Jf.T @ np.asarray(wrench, dtype=float)

    @property
    def compliance(self) -> np.ndarray:
        """(6, 6) Cartesian compliance C = J_f Z (Z^T K Z)^-1 Z^T J_f^T: twist = C w (gravity off)."""
        A = self.Jf @ self.Z
        C = A @ cho_solve(self._chol, A.T)
        return 0.5 * (C + C.T)

    def unit_solutions(self) -> list[StaticsSolution]:
        """The six responses to unit wrenches e_i at the frame (gravity off)."""
        return [self.solve(self.wrench_load(e)) for e in np.eye(6)]

    def contributions(self, sol: StaticsSolution, units: list[StaticsSolution] | None = None) -> dict[str, np.ndarray]:
        """block name -> (6,) its share of the twist, by the unit-load method (virtual work).

        twist_i = e_i^T J_f dq = dq_i^T K dq = sum_b f_i,b^T (C_b f_b + s r_b) (compliance blocks;
        dq_i,b^T K_b dq_b for stiffness blocks), dq_i the response to the unit wrench e_i, s r_b the block's
        scaled gravity rest deflection; the shares sum to the twist exactly.
        """
        units = self.unit_solutions() if units is None else units
        out = {}
        for i, b in enumerate(self.springs.blocks):
            name = b.name or f"block{i}"
            if b.kind == "compliance":
                f = sol.spring_forces[name]
                if sol.rest_scale and b.gravity_rest is not None:
                    f = b.matrix @ f + sol.rest_scale * b.gravity_rest  # the block's deflection C f + s r
                    out[name] = np.array([u.spring_forces[name] @ f for u in units])
                else:
                    out[name] = np.array([u.spring_forces[name] @ b.matrix @ f for u in units])
            else:
                ix = list(b.idx)
                out[name] = np.array([u.dq[ix] @ b.matrix @ sol.dq[ix] for u in units])
        return out

    def respond(self, wrench: np.ndarray | None = None, gravity: bool | float = True) -> StaticsSolution:
        """The deflection under gravity (True/False or a scale factor) and a wrench at the frame."""
        tau = np.zeros(self.model.nv)
        if gravity:
            tau += self.gravity_load(float(gravity))
        if wrench is not None:
            tau += self.wrench_load(wrench)
        return self.solve(tau, float(gravity))


def prepare(model: pin.Model, q0: np.ndarray, constraints: Sequence[Any], springs: Springs, frame: int | str,
            rtol: float = 1e-10, data: pin.Data | None = None) -> LinearStatics:
    """Build the linear statics at q0 (see the module docstring); MechanismError if Z^T K Z is singular.
    ``data``: a Data of ``model`` to work in (default: a new one)."""
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (model.nq,):
        raise InputError(f"q0 has shape {q0.shape}, the model has nq = {model.nq}")
    fid = frame_id(model, frame)
    data = model.createData() if data is None else data
    K, R = springs.assemble(model.nv)
    Jcl = closure_jacobian(model, data, q0, constraints)
    Jc = np.vstack([Jcl, R])
    Jf = frame_jacobian(model, data, q0, fid)
    Z = null_space(Jc, model.nv, rtol)
    Kr = Z.T @ K @ Z
    Kr = 0.5 * (Kr + Kr.T)
    if Kr.shape[0]:
        ev = np.linalg.eigvalsh(Kr)
        if ev.min() <= rtol * max(ev.max(), 0.0) or ev.max() <= 0:
            raise MechanismError(
                f"the springs and closures leave {int((ev <= rtol * max(ev.max(), 0.0)).sum())} free "
                "mobility direction(s): the constrained stiffness is singular"
            )
        chol = cho_factor(Kr)
    else:
        chol = (np.zeros((0, 0)), False)
    return LinearStatics(model=model, q0=q0, springs=springs, frame=fid, K=K, Jc=Jc, n_closure_rows=Jcl.shape[0],
                         Jf=Jf, Z=Z, _chol=chol, _splits=tuple(b.split() for b in springs.blocks), data=data)


def linear_statics(model: pin.Model, q0: np.ndarray, constraints: Sequence[Any], springs: Springs, frame: int | str,
                   wrench: np.ndarray | None = None, gravity: bool | float = True) -> tuple[StaticsSolution, np.ndarray]:
    """One-call form: (solution under gravity and the wrench, the (6, 6) Cartesian compliance)."""
    ls = prepare(model, q0, constraints, springs, frame)
    return ls.respond(wrench, gravity), ls.compliance


@dataclass(frozen=True)
class CoordinateStatics:
    """The linear statics of N configurations (batched) whose spring joints are independent coordinates
    of the closed-loop mobility (e.g. the actuated and virtual joints of a parallel mechanism).

    Spring joints ``idx`` (k velocity indices) carry the compliance C (N, k, k) (all spring blocks side
    by side; PSD, zero eigenvalues are rigid directions); every other joint is a free passive joint that
    the closures fix: Jc[:, other] (nc x (nv - k)) has full column rank. Then the velocity map from the
    spring coordinates u is v = G u, G[idx] = I, G[other] = -Jc[:, other]^+ Jc[:, idx], and the
    constrained statics of the module docstring reduce to

        f = G^T tau (spring forces),   u = C f,   dq = G u,   twist = J_f dq = J_p u,  J_p = J_f G,

    with the Cartesian compliance C_x = J_p C J_p^T. This is the null-space method with Z = G
    (Z^T K Z = C^-1), written in compliance form: a zero compliance needs no rigid row, and the
    systems solved are the small (nv - k) ones of the passive joints, batched in numpy.
    """

    idx: tuple[int, ...]
    G: np.ndarray  # (N, nv, k)
    Jp: np.ndarray  # (N, 6, k) frame Jacobian per spring-coordinate rate
    C: np.ndarray  # (N, k, k)

    @property
    def compliance(self) -> np.ndarray:
        """(N, 6, 6) Cartesian compliance J_p C J_p^T (twist = C_x w, gravity off)."""
        Cx = self.Jp @ self.C @ np.swapaxes(self.Jp, 1, 2)
        return 0.5 * (Cx + np.swapaxes(Cx, 1, 2))

    def forces(self, tau: np.ndarray) -> np.ndarray:
        """(N, k) spring forces f = G^T tau under the generalised loads tau (N, nv)."""
        return np.matmul(np.asarray(tau)[:, None, :], self.G)[:, 0]

    def wrench_forces(self, wrench: np.ndarray) -> np.ndarray:
        """(N, k) spring forces under a wrench (N, 6) at the frame: f = J_p^T w."""
        return np.einsum("nik,ni->nk", self.Jp, wrench)

    def twist(self, f: np.ndarray) -> np.ndarray:
        """(N, 6) frame twist J_p C f of the spring forces f (N, k)."""
        return np.einsum("nik,nk->ni", self.Jp, np.einsum("nkl,nl->nk", self.C, f))

    def share(self, f: np.ndarray, cols: Sequence[int], Cb: np.ndarray) -> np.ndarray:
        """(N, 6) share of the twist of a spring block over the spring coordinates ``cols`` (positions in
        ``idx``) with compliance Cb (N, kb, kb), by the unit-load method: twist_i = f_i^T C f, f_i = J_p^T e_i,
        so the share is J_p[:, cols] Cb f[cols] (the shares of blocks that tile C sum to the twist)."""
        c = list(cols)
        return np.einsum("nik,nk->ni", self.Jp[:, :, c], np.einsum("nkl,nl->nk", Cb, f[:, c]))

    def equivalent_wrench(self, tau: np.ndarray) -> np.ndarray:
        """(N, 6) the wrench at the frame that loads the springs as tau (N, nv) does: J_p^T w = G^T tau
        (needs k = 6 and J_p regular)."""
        if self.Jp.shape[2] != 6:
            raise InputError(f"an equivalent wrench needs six spring coordinates, not {self.Jp.shape[2]}")
        return np.linalg.solve(np.swapaxes(self.Jp, 1, 2), self.forces(tau)[..., None])[..., 0]


@dataclass(frozen=True)
class CoordinateMap:
    """The closed-loop velocity map of N configurations from their spring coordinates (see
    :class:`CoordinateStatics`) without the (N, nv, k) G: G[idx] = I, G[other] = Go."""

    idx: tuple[int, ...]
    other: tuple[int, ...]  # the passive joints' velocity indices
    Go: np.ndarray  # (N, nv - k, k)
    Jp: np.ndarray  # (N, 6, k) frame Jacobian per spring-coordinate rate, J_f G

    def forces(self, tau: np.ndarray) -> np.ndarray:
        """(N, k) spring forces f = G^T tau = tau[idx] + Go^T tau[other] under generalised loads tau (N, nv)."""
        tau = np.asarray(tau, dtype=float)
        return tau[:, list(self.idx)] + np.matmul(tau[:, list(self.other)][:, None, :], self.Go)[:, 0]

    @property
    def G(self) -> np.ndarray:
        """(N, nv, k) the full velocity map."""
        n, k = self.Jp.shape[0], self.Jp.shape[2]
        G = np.zeros((n, len(self.idx) + len(self.other), k))
        G[:, list(self.idx), np.arange(k)] = 1.0
        G[:, list(self.other)] = self.Go
        return G


def coordinate_map(Jc: np.ndarray, Jf: np.ndarray, idx: Sequence[int], rtol: float = 1e-10) -> CoordinateMap:
    """The velocity map of :class:`CoordinateStatics` from the closure Jacobians Jc (N, nc, nv), the frame
    Jacobians Jf (N, 6, nv) (LOCAL_WORLD_ALIGNED) and the spring joints ``idx``: Go = -Jc[:, other]^+ Jc[:, idx]
    (the inverse when square); MechanismError if the passive joints are not fixed by the closures (rank of
    Jc[:, other] below nv - k, relative ``rtol``) or the closures restrict the spring joints."""
    Jc, Jf = (np.asarray(a, dtype=float) for a in (Jc, Jf))
    n, nc, nv = Jc.shape
    idx = tuple(int(i) for i in idx)
    k = len(idx)
    other = [j for j in range(nv) if j not in set(idx)]
    if len(set(idx)) != k or (idx and (min(idx) < 0 or max(idx) >= nv)):
        raise InputError(f"spring coordinates {idx} must be distinct velocity indices in 0..{nv - 1}")
    if Jf.shape != (n, 6, nv):
        raise InputError(f"Jf is {Jf.shape}; expected {(n, 6, nv)}")
    perm = list(idx) + other  # one gather of the columns, then views
    Jcp = Jc[:, :, perm]
    Js, Jo = Jcp[:, :, :k], Jcp[:, :, k:]
    square = nc == len(other)
    if other:
        s = np.linalg.svd(Jo, compute_uv=False)
        bad = s[:, -1] <= rtol * s[:, 0] if nc >= len(other) else np.ones(n, bool)
        if np.any(bad):
            raise MechanismError(
                f"the closures leave the passive joints free at {int(bad.sum())} of {n} configuration(s) "
                "(a singular pose, or springs that are not independent coordinates of the mobility)"
            )
        Go = -(np.linalg.inv(Jo) @ Js if square else np.linalg.pinv(Jo) @ Js)
    else:
        Go = np.zeros((n, 0, k))
    if nc and not square:  # a square regular Jo satisfies Jc G = Js + Jo Go = 0 by construction
        res = np.abs(Js + Jo @ Go).max(axis=(1, 2))
        scale = np.abs(Jc).max(axis=(1, 2)) * np.maximum(np.abs(Go).max(axis=(1, 2), initial=0.0), 1.0)
        bad = ~(res <= 1e-9 * scale)
        if np.any(bad):
            raise MechanismError(
                f"the spring joints {idx} are not independent coordinates of the mobility at {int(bad.sum())} of {n} "
                "configuration(s): the closures restrict them (use compliance.prepare)"
            )
    Jfp = Jf[:, :, perm]
    Jp = Jfp[:, :, :k] + Jfp[:, :, k:] @ Go
    return CoordinateMap(idx=idx, other=tuple(other), Go=Go, Jp=Jp)


def coordinate_statics(Jc: np.ndarray, Jf: np.ndarray, idx: Sequence[int], C: np.ndarray,
                       rtol: float = 1e-10) -> CoordinateStatics:
    """:class:`CoordinateStatics` from the closure Jacobians Jc (N, nc, nv), the frame Jacobians Jf (N, 6, nv)
    (LOCAL_WORLD_ALIGNED), the spring joints ``idx`` and their compliance C (N, k, k) (:func:`coordinate_map`;
    MechanismError as there)."""
    C = np.asarray(C, dtype=float)
    n, k = np.shape(Jc)[0], len(tuple(idx))
    if C.shape != (n, k, k):
        raise InputError(f"C is {C.shape}; expected {(n, k, k)}")
    cm = coordinate_map(Jc, Jf, idx, rtol)
    return CoordinateStatics(idx=cm.idx, G=cm.G, Jp=cm.Jp, C=C)


@dataclass(frozen=True)
class NonlinearSolution:
    """Geometrically non-linear equilibrium: configuration, deflection, multipliers, frame displacement."""

    q: np.ndarray  # (nq,)
    dq: np.ndarray  # (nv,) q ⊖ q0
    lam: np.ndarray  # closure-row multipliers
    twist: np.ndarray  # (6,) [p - p0; log3(R R0^T)] of the frame, world axes
    iterations: int  # total Newton iterations over the load steps
    residual: float  # final max |force residual| (N, N m) and |closure residual|
    step_iterations: tuple[int, ...] = ()  # Newton iterations of each load step


def nonlinear_statics(model: pin.Model, q0: np.ndarray, constraints: Sequence[Any], springs: Springs,
                      frame: int | str, wrench: np.ndarray | None = None, gravity: float = 1.0, steps: int = 10,
                      tol: float = 1e-10, max_iter: int = 30, fd_step: float = 1e-7) -> NonlinearSolution:
    """Equilibrium on the full geometry by load stepping with Newton.

    Unknowns q, lam. Residuals: F = K (q ⊖ q0 - s_g r) + s_g g(q) - s J_f(q)^T w + Jc(q)^T lam = 0 (springs at
    rest at q0 plus their gravity rest deflections r scaled like gravity, s_g = gravity s; dead loads: gravity
    and a world-fixed wrench at the moving frame origin), r(q) = 0 (closures)
    and R (q ⊖ q0) = 0 (rigid spring directions), for s = 1/steps, ..., 1. The tangent dF/dq is K plus
    a central finite difference of the load and constraint-force terms (the geometric stiffness).
    Converged when the Newton step is below ``tol`` times the load step's first; a load step that does not
    converge raises MechanismError.
    """
    if int(steps) != steps or steps < 1:
        raise InputError(f"non-linear statics needs at least one load step, not {steps}")
    steps = int(steps)
    q0 = np.asarray(q0, dtype=float)
    fid = frame_id(model, frame)
    data = model.createData()
    K, R = springs.assemble(model.nv)
    rest = springs.gravity_rest(model.nv)
    w = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)
    nv = model.nv

    q = q0.copy()
    Jc0 = np.vstack([closure_jacobian(model, data, q0, constraints), R])
    lam = np.zeros(Jc0.shape[0])
    total = 0
    per_step: list[int] = []
    res = np.inf
    for k in range(1, steps + 1):
        sg, sw = gravity * k / steps, k / steps
        for it in range(max_iter):
            dqv = np.array(pin.difference(model, q0, q))
            G, Jc, _ = _nl_terms(model, data, q, lam, sg, sw, w, R, constraints, fid)
            F = K @ (dqv - sg * rest) + G
            r = np.concatenate([closure_residual(model, data, q, constraints), R @ dqv])
            res = max(np.abs(F).max(initial=0.0), np.abs(r).max(initial=0.0))
            H = K.copy()
            for j in range(nv):
                e = np.zeros(nv)
                e[j] = fd_step
                Gp = _nl_terms(model, data, pin.integrate(model, q, e), lam, sg, sw, w, R, constraints, fid)[0]
                Gm = _nl_terms(model, data, pin.integrate(model, q, -e), lam, sg, sw, w, R, constraints, fid)[0]
                H[:, j] += (Gp - Gm) / (2 * fd_step)
            alpha = max(np.abs(H).max(), 1.0)
            nc = Jc.shape[0]
            A = np.block([[H, alpha * Jc.T], [alpha * Jc, np.zeros((nc, nc))]])
            sol = np.linalg.lstsq(A, -np.concatenate([F, alpha * r]), rcond=None)[0]
            step_q, step_l = sol[:nv], alpha * sol[nv:]
            q = pin.integrate(model, q, step_q)
            lam = lam + step_l
            total += 1
            if it == 0:
                first = max(np.abs(step_q).max(), np.finfo(float).tiny)
            if np.abs(step_q).max() <= tol * first or np.abs(step_q).max() < 1e-15:
                per_step.append(it + 1)
                break
        else:
            raise MechanismError(f"non-linear statics: load step {k}/{steps} did not converge in {max_iter} Newton iterations")
    dqv = np.array(pin.difference(model, q0, q))
    G = _nl_terms(model, data, q, lam, gravity, 1.0, w, R, constraints, fid)[0]
    r = np.concatenate([closure_residual(model, data, q, constraints), R @ dqv])
    res = max(np.abs(K @ (dqv - gravity * rest) + G).max(initial=0.0), np.abs(r).max(initial=0.0))
    return NonlinearSolution(q=q, dq=dqv, lam=lam, twist=frame_displacement(model, q0, q, fid), iterations=total,
                             residual=float(res), step_iterations=tuple(per_step))


def _nl_terms(model: pin.Model, data: pin.Data, q: np.ndarray, lam: np.ndarray, sg: float, sw: float, w: np.ndarray,
              R: np.ndarray, constraints: Sequence[Any], fid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sg g(q) - sw J_f(q)^T w + Jc(q)^T lam, Jc(q) with rigid rows, closure Jc(q))."""
    g = np.array(pin.computeGeneralizedGravity(model, data, q))
    Jcl = closure_jacobian(model, data, q, constraints)
    Jf = frame_jacobian(model, data, q, fid)
    Jc = np.vstack([Jcl, R])
    return sg * g - sw * Jf.T @ w + Jc.T @ lam, Jc, Jcl

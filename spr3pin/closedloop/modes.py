"""Natural frequencies and mode shapes of a closed-loop mechanism on springs. Generic: knows no machine.

Small free vibrations about an assembled configuration q0 (the springs at rest there, as in
:mod:`.statics`: no gravity preload stiffness). The admissible velocities are dq = Z x, Z a basis of
the closures' (and rigid spring directions') null space (:func:`.statics.prepare`), or the velocity
map G of independent spring coordinates (:func:`.statics.coordinate_statics`). With the joint-space
mass matrix M(q0) (Pinocchio's CRBA) and the spring stiffness K:

    kinetic energy 1/2 x'^T M_r x',  M_r = Z^T M Z;     strain energy 1/2 x^T K_r x,  K_r = Z^T K Z,
    K_r phi_k = w_k^2 M_r phi_k  (generalized symmetric eigenproblem, scipy.linalg.eigh),
    phi_k^T M_r phi_l = delta_kl (unit modal mass), joint-space shape dq_k = Z phi_k.

Massless directions (M_r singular: e.g. a node between two springs in series that carries no mass)
have infinite frequency. The pencil is solved the other way round, M_r psi = lambda K_r psi with
K_r positive definite (lambda = 1 / w^2; psi^T K_r psi = 1), which is well posed however singular
M_r is: lambda = 0 (to round-off) are the massless directions, the rest the modes. Since
sum_all psi psi^T = K_r^-1, the static flexibility splits exactly into the modes and a residual:

    K_r^-1 = sum_k phi_k phi_k^T / w_k^2 + sum_(lambda = 0) psi psi^T          (modal expansion),

so the Cartesian compliance of the statics is C = J_f Z K_r^-1 Z^T J_f^T = sum_k t_k t_k^T / w_k^2 +
residual, t_k = J_f Z phi_k the modal twist of the frame (zero residual when M_r is regular).

Effective modal mass: a uniform acceleration a of the base (or field) loads the joints with
tau = -(sum_b m_b J_b^T) a = -m J_com^T a (J_com the centre-of-mass Jacobian); the participation of
mode k along the world axis d is Gamma_kd = phi_k^T Z^T m J_com^T d and its effective mass Gamma_kd^2
(kg). Strain energy share of a spring block b in mode k: 1/2 dq_b^T K_b dq_b / (1/2 w_k^2); the
shares of all blocks sum to 1. A block that is a series of parts with compliances C_p (C = sum_p C_p)
splits its share as 1/2 f^T C_p f, f = K_b dq_b the spring force (:func:`series_energy`).

Repeated frequencies (a symmetric machine: the Stewart platform's two tilts) leave the shapes of a cluster
defined only up to a rotation within it, which the eigensolver picks by round-off (another CPU or LAPACK,
another split of the effective masses and energies between the pair). :func:`orient_clusters` fixes it:
within each cluster (w^2 equal to :data:`REPEAT_RTOL`), by Gram-Schmidt over linear functionals of the
shapes in a fixed order — the participations Gamma along x, y, z, then the frame's modal twist — the first
mode takes all of the first functional that the cluster sees, the next all of the next one in the rest, and
so on; each sign makes its functional positive. Distinct modes are untouched.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import scipy.linalg

from ..errors import InputError
from .statics import CoordinateStatics, LinearStatics, MechanismError, Springs, prepare

__all__ = ["MASS_RTOL", "REPEAT_RTOL", "Array", "Modes", "ReducedModes", "acceleration_loads", "block_energy", "clusters", "constrained_modes", "coordinate_modes", "mass_matrix", "modes", "orient_clusters", "reduced_modes", "rigid_bodies", "series_energy"]

Array = npt.NDArray[np.float64]
#: lambda = 1 / w^2 below this times the largest is a massless direction (round-off of lambda = 0: about
#: 1e-16 on the 3-SPR's component model, whose smallest true lambda is 6e-12 times the largest).
MASS_RTOL = 1e-14
#: Relative gap of w^2 below which neighbouring modes are one repeated frequency (a symmetric machine's pair is
#: equal to ~1e-13; the closest distinct modes of the shipped machines differ by more than 1e-4).
REPEAT_RTOL = 1e-8
#: A functional whose largest value over the modes is below this times the largest of its group is zero
#: (round-off) on a cluster and orients nothing.
_ORIENT_ZERO = 1e-8


def clusters(omega2: Array, rtol: float = REPEAT_RTOL) -> list[tuple[int, int]]:
    """The runs [start, stop) of ascending ``omega2`` (m,) whose neighbours differ by less than ``rtol``
    relative: the repeated frequencies (runs of one mode are left out)."""
    w2 = np.asarray(omega2, float)
    out, start = [], 0
    for k in range(1, w2.size + 1):
        if k == w2.size or abs(w2[k] - w2[k - 1]) > rtol * max(abs(w2[k]), abs(w2[k - 1])):
            if k - start > 1:
                out.append((start, k))
            start = k
    return out


def orient_clusters(omega2: Array, shapes: Array, functionals: Sequence[Array], rtol: float = REPEAT_RTOL) -> Array:
    """``shapes`` (nz, m) with each cluster of repeated ``omega2`` (:func:`clusters`) rotated to the canonical
    basis of the module doc: ``functionals`` a sequence of groups (p_g, nz) of linear functionals of the
    shapes, in priority order (rows of one group share a unit). Orthogonal within each cluster, so the
    shapes stay mass-normalised and the cluster's span, its modal expansion and its summed energies
    and effective masses are unchanged."""
    X = np.array(shapes, float)
    rows = []
    for F in functionals:
        V = np.asarray(F, float) @ X
        scale = float(np.abs(V).max()) if V.size else 0.0
        rows += [(r, scale) for r in np.asarray(F, float)]
    for a, b in clusters(omega2, rtol):
        Xc = X[:, a:b]
        c = b - a
        Q = np.zeros((c, 0))
        for r, scale in rows:
            if Q.shape[1] == c:
                break
            v = r @ Xc
            v = v - Q @ (Q.T @ v)
            norm = float(np.linalg.norm(v))
            if scale > 0.0 and norm > _ORIENT_ZERO * scale:
                Q = np.column_stack([Q, v / norm])  # r . (Xc q) = norm > 0: the functional's sign positive
        if Q.shape[1] < c:  # no functional sees the rest: complete in a fixed order (the cluster's own axes)
            for e in np.eye(c):
                v = e - Q @ (Q.T @ e)
                if np.linalg.norm(v) > 1e-6:
                    Q = np.column_stack([Q, v / np.linalg.norm(v)])
                if Q.shape[1] == c:
                    break
        X[:, a:b] = Xc @ Q
    return X


def mass_matrix(model: pin.Model, data: pin.Data, q: Array) -> Array:
    """(nv, nv) joint-space mass matrix M(q) by the composite rigid body algorithm (symmetrised)."""
    M = np.array(pin.crba(model, data, np.asarray(q, float)))
    return np.triu(M) + np.triu(M, 1).T


def acceleration_loads(model: pin.Model, data: pin.Data, q: Array) -> Array:
    """(nv, 3) m J_com(q)^T: column d is the generalised inertia force of a unit acceleration of the base
    along world axis d (with the sign reversed), sum_b m_b J_b^T e_d."""
    Jcom = np.array(pin.jacobianCenterOfMass(model, data, np.asarray(q, float), False))
    return float(data.mass[0]) * Jcom.T


def rigid_bodies(model: pin.Model, data: pin.Data, q: Array) -> list[tuple[str, float, Array, Array]]:
    """[(joint name, mass, centre of mass (3,), inertia about it (3, 3))] in the world at q, for every body
    with mass (the mass model of the modes, for an independent model to use)."""
    pin.forwardKinematics(model, data, np.asarray(q, float))
    out = []
    for j in range(1, model.njoints):
        Y = model.inertias[j]
        if Y.mass > 0:
            R = np.array(data.oMi[j].rotation)
            out.append((model.names[j], float(Y.mass), np.array(data.oMi[j].act(Y.lever)), R @ np.array(Y.inertia) @ R.T))
    return out


@dataclass(frozen=True)
class ReducedModes:
    """The eigen-solution of a reduced pencil (K_r, M_r): w^2 (m,) ascending, mass-normalised shapes
    (nz, m) and the residual flexibility (nz, nz) of the massless directions (see the module doc)."""

    omega2: Array
    shapes: Array
    residual: Array
    massless: int  # number of massless (condensed) directions


def reduced_modes(Kr: Array, Mr: Array, rtol: float = MASS_RTOL) -> ReducedModes:
    """Solve K_r phi = w^2 M_r phi as M_r psi = lambda K_r psi (scipy.linalg.eigh; K_r positive definite,
    psi^T K_r psi = 1, lambda = 1 / w^2): stable however singular M_r is. Directions with lambda below
    ``rtol`` times the largest are massless (round-off of lambda = 0, infinite frequency); the others are
    the modes, w^2 = 1 / lambda, phi = psi / sqrt(lambda) (unit modal mass). K_r^-1 = sum psi psi^T
    exactly, split into the modes' sum phi phi^T / w^2 and the massless directions' residual.
    MechanismError if K_r is not positive definite (a free mobility)."""
    Kr = 0.5 * (np.asarray(Kr, float) + np.asarray(Kr, float).T)
    Mr = 0.5 * (np.asarray(Mr, float) + np.asarray(Mr, float).T)
    nz = Kr.shape[0]
    if Kr.shape != (nz, nz) or Mr.shape != (nz, nz):
        raise InputError(f"K_r {Kr.shape} and M_r {Mr.shape} must be square of one size")
    if nz == 0:
        return ReducedModes(np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), 0)
    try:
        lam, Psi = scipy.linalg.eigh(Mr, Kr)
    except np.linalg.LinAlgError:
        raise MechanismError("the reduced stiffness is not positive definite: the springs leave a mobility") from None
    lam, Psi = lam[::-1], Psi[:, ::-1]  # descending lambda = ascending w^2
    top = float(lam[0])
    if top <= 0.0:
        raise MechanismError("the mass matrix is zero: no mode has a finite frequency")
    heavy = lam > rtol * top
    X = Psi[:, heavy] / np.sqrt(lam[heavy])
    R = Psi[:, ~heavy] @ Psi[:, ~heavy].T
    return ReducedModes(omega2=1.0 / lam[heavy], shapes=X, residual=0.5 * (R + R.T), massless=int((~heavy).sum()))


@dataclass(frozen=True)
class Modes:
    """The first m modes of N configurations (batched).

    ``omega2`` (N, m) rad^2/s^2; ``shapes`` (N, nv, m) joint-space shapes dq_k = Z phi_k at unit modal
    mass; ``twist`` (N, 6, m) the frame's modal twist J_f dq_k (LOCAL_WORLD_ALIGNED) at unit modal mass
    (m/sqrt(kg), rad/sqrt(kg)); ``participation`` (N, 3, m) Gamma along world x, y, z (sqrt(kg));
    ``energy`` block name -> (N, m) strain energy shares; ``residual_compliance`` (N, 6, 6) the part of
    the frame compliance in the massless directions (zero when every direction carries mass).
    """

    omega2: Array
    shapes: Array
    twist: Array
    participation: Array
    energy: dict[str, Array]
    residual_compliance: Array
    massless: tuple[int, ...] = ()

    @property
    def omega(self) -> Array:
        """(N, m) circular frequencies w (rad/s)."""
        return np.sqrt(self.omega2)

    @property
    def frequency(self) -> Array:
        """(N, m) natural frequencies f = w / (2 pi) (Hz)."""
        return self.omega / (2.0 * np.pi)

    @property
    def effective_mass(self) -> Array:
        """(N, 3, m) effective modal masses Gamma^2 along world x, y, z (kg)."""
        return self.participation**2

    def compliance(self) -> Array:
        """(N, 6, 6) the frame compliance by modal expansion over the kept modes, plus the residual:
        sum_k t_k t_k^T / w_k^2 + residual (equals the statics' C when all modes are kept)."""
        C = np.einsum("nik,njk,nk->nij", self.twist, self.twist, 1.0 / self.omega2)
        return C + self.residual_compliance


def _keep(n: int | None, total: int) -> int:
    if n is None:
        return total
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the number of modes must be a whole number >= 1, not {n}")
    return min(int(n), total)


def block_energy(springs: Springs, splits: Sequence[tuple[Array, Array]], dq: Array) -> dict[str, Array]:
    """block name -> (m,) strain energy 1/2 dq_b^T K_b dq_b of each column of dq (nv, m); ``splits`` are
    the blocks' :meth:`~.statics.SpringBlock.split` (K_b, rigid rows)."""
    out = {}
    for i, b in enumerate(springs.blocks):
        d = dq[list(b.idx)]
        out[b.name or f"block{i}"] = 0.5 * np.einsum("km,kl,lm->m", d, splits[i][0], d)
    return out


def series_energy(K_b: Array, parts: dict[str, Array], dq_b: Array) -> dict[str, Array]:
    """part -> (..., m) strain energy 1/2 f^T C_p f, f = K_b dq_b, of the parts of a block in series
    (C_b = sum_p C_p); ``K_b`` (..., k, k), ``dq_b`` (..., k, m), each C_p (..., k, k)."""
    f = K_b @ dq_b
    return {p: 0.5 * np.einsum("...km,...kl,...lm->...m", f, C, f) for p, C in parts.items()}


def modes(ls: LinearStatics, n: int | None = None, rtol: float = MASS_RTOL) -> Modes:
    """The first ``n`` modes (all when None) of the linear statics ``ls`` (:func:`.statics.prepare`:
    its K, Z and J_f at q0), with M from CRBA at q0 (one configuration: arrays with N = 1)."""
    model, data = ls.model, (ls.data if ls.data is not None else ls.model.createData())
    M = mass_matrix(model, data, ls.q0)
    Z = ls.Z
    rm = reduced_modes(Z.T @ ls.K @ Z, Z.T @ M @ Z, rtol)
    k = _keep(n, rm.omega2.size)
    loads = acceleration_loads(model, data, ls.q0)
    X = orient_clusters(rm.omega2, rm.shapes, (loads.T @ Z, ls.Jf @ Z))
    dq = Z @ X[:, :k]
    splits = tuple(b.split() for b in ls.springs.blocks)
    energy = block_energy(ls.springs, splits, dq)
    energy = {name: e / (0.5 * rm.omega2[:k]) for name, e in energy.items()}
    A = ls.Jf @ Z
    return Modes(omega2=rm.omega2[None, :k], shapes=dq[None], twist=(ls.Jf @ dq)[None],
                 participation=(loads.T @ dq)[None], energy={b: e[None] for b, e in energy.items()},
                 residual_compliance=(A @ rm.residual @ A.T)[None], massless=(rm.massless,))


def coordinate_modes(st: CoordinateStatics, M: Array, loads: Array, blocks: Mapping[str, Sequence[int]],
                     n: int | None = None, rtol: float = MASS_RTOL) -> Modes:
    """The first ``n`` modes of N configurations whose springs are independent coordinates
    (:func:`.statics.coordinate_statics`, Z = G, K_r = C^-1): M (N, nv, nv) from CRBA, ``loads``
    (N, nv, 3) from :func:`acceleration_loads`, ``blocks`` name -> the block's positions in ``st.idx``
    (the blocks must tile C: C block diagonal over them). C must be regular (no rigid direction)."""
    G, C = st.G, st.C
    N, _, kk = G.shape
    if M.shape != (N, G.shape[1], G.shape[1]) or loads.shape != (N, G.shape[1], 3):
        raise InputError(f"M {M.shape} and loads {loads.shape} do not match G {G.shape}")
    Mr = np.swapaxes(G, 1, 2) @ M @ G
    try:
        Kr = np.linalg.inv(C)
    except np.linalg.LinAlgError:
        raise MechanismError("a spring coordinate is rigid (zero compliance): use modes() on prepared statics") from None
    k = _keep(n, kk)
    w2, X = np.empty((N, k)), np.empty((N, kk, k))
    for p in range(N):
        rm = reduced_modes(Kr[p], Mr[p], rtol)
        if rm.massless:
            raise MechanismError(f"configuration {p}: {rm.massless} spring coordinate direction(s) move no mass")
        w2[p], X[p] = rm.omega2[:k], orient_clusters(rm.omega2, rm.shapes, (loads[p].T @ G[p], st.Jp[p]))[:, :k]
    f = Kr @ X  # (N, kk, k) modal spring forces
    energy = {}
    for name, cols in blocks.items():
        c = list(cols)
        energy[name] = 0.5 * np.einsum("nam,nab,nbm->nm", f[:, c], C[:, c][:, :, c], f[:, c]) / (0.5 * w2)
    return Modes(omega2=w2, shapes=G @ X, twist=st.Jp @ X, participation=np.swapaxes(loads, 1, 2) @ (G @ X),
                 energy=energy, residual_compliance=np.zeros((N, 6, 6)), massless=(0,) * N)


def constrained_modes(model: pin.Model, q0: Array, constraints: Sequence[Any], springs: Springs, frame: int | str,
                      n: int | None = None, data: pin.Data | None = None) -> Modes:
    """One-call form: :func:`modes` of :func:`.statics.prepare` (model, q0, closures, springs, frame)."""
    return modes(prepare(model, q0, constraints, springs, frame, data=data), n)

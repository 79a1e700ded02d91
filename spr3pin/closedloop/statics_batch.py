"""The linearised constrained statics of :mod:`.statics` for N configurations at once (batched numpy). Generic.

The same model and the same method as :func:`spr3pin.closedloop.statics.prepare`, written over arrays with a
leading axis of configurations: Z spans ker Jc (SVD of each configuration, rank with the relative ``rtol``),

    dq = Z (Z^T K Z)^-1 Z^T t,   twist = J_f dq,   C = J_f Z (Z^T K Z)^-1 Z^T J_f^T,

and lam is the least-squares (minimum-norm) solution of Jc^T lam = t - K dq. All loads of all
configurations are one batched solve. A batch holds configurations of equal shapes: the caller groups
configurations whose ranks differ (:func:`null_space_ranks` gives them, :func:`group_rows` groups).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .statics import MechanismError

__all__ = ["BatchStatics", "batch_statics", "group_rows", "null_space_ranks", "null_spaces"]


def group_rows(keys: np.ndarray) -> list[np.ndarray]:
    """The row indices of each distinct row of ``keys`` (N, m), in the order of first appearance."""
    keys = np.asarray(keys).reshape(len(keys), -1)
    if len(keys) == 0:
        return []
    if keys.shape[1] == 0 or np.all(keys == keys[0]):
        return [np.arange(len(keys))]
    _, first, inv = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inv = np.ravel(inv)
    return [np.flatnonzero(inv == u) for u in np.argsort(first)]


def null_spaces(Jc: np.ndarray, rtol: float = 1e-10) -> list[tuple[np.ndarray, np.ndarray]]:
    """[(configuration indices, Z (n, nv, nz) orthonormal bases of ker Jc)] over groups of equal rank.

    Where the closures have full row rank with a regular square block: Jc = [Jd, Ji] (columns d chosen by a
    pivoted QR of the first configuration), ker Jc = span [-Jd^-1 Ji; I], orthonormalised by QR: the kernel
    the SVD gives (the same subspace, so the same statics), at a fraction of the cost of the SVD of Jc. The
    block is taken where its smallest singular value is above 1e-6 ||Jc||_F (then rank Jc = nc under the SVD's
    criterion too: shown by 1 / ||Jd^-1||_F, a lower bound of it, from the inverse that gives Jd^-1 Ji, and by
    the singular values only where the bound does not decide); the other configurations get the SVD of
    :func:`null_space_ranks`."""
    n, nc, nv = Jc.shape
    out: list[tuple[np.ndarray, np.ndarray]] = []
    rest = np.arange(n)
    if 0 < nc < nv and n:
        from scipy.linalg import qr

        perm = qr(Jc[0], pivoting=True, mode="r")[1]
        d, i = np.sort(perm[:nc]), np.sort(perm[nc:])
        Jd = Jc[:, :, d]
        cut = 1e-6 * np.sqrt((Jc**2).sum(axis=(1, 2)))
        # [Jd^-1 Ji, Jd^-1] from one LU; 1 / ||Jd^-1||_F <= the smallest singular value, so where it is above
        # the cut-off the SVD's test passes too; the others take that test
        try:
            with np.errstate(all="ignore"):
                inv = np.linalg.inv(Jd)
                X = inv @ Jc[:, :, i]
            fin = np.isfinite(X).all(axis=(1, 2)) & np.isfinite(inv).all(axis=(1, 2))
            inv_norm = np.sqrt((np.where(fin[:, None, None], inv, 0.0) ** 2).sum(axis=(1, 2)))
            good = fin & (inv_norm * cut < 1.0)
        except np.linalg.LinAlgError:
            X, good = None, np.zeros(n, bool)
        if not good.all():  # the SVD's test where the bound does not decide
            u = np.flatnonzero(~good)
            s = np.linalg.svd(Jd[u], compute_uv=False)
            good[u] = s[:, -1] > cut[u]
        if good.any():
            g = np.flatnonzero(good)
            Z0 = np.zeros((g.size, nv, nv - nc))
            if X is not None and np.isfinite(X[g]).all():
                Z0[:, d] = -X[g]
            else:
                Z0[:, d] = -np.linalg.solve(Jd[g], Jc[g][:, :, i])
            Z0[:, i, np.arange(nv - nc)] = 1.0
            out.append((g, np.linalg.qr(Z0)[0]))
            rest = np.flatnonzero(~good)
    if rest.size:
        ranks, Vt = null_space_ranks(Jc[rest], rtol)
        for ix in group_rows(ranks):
            out.append((rest[ix], np.swapaxes(Vt[ix, int(ranks[ix[0]]):, :], 1, 2)))
    return out


def null_space_ranks(Jc: np.ndarray, rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """(ranks (N,), Vt (N, nv, nv)) of the SVDs of Jc (N, nc, nv): ker Jc[i] = span of the rows of
    Vt[i, rank_i:] (rank: singular values above ``rtol`` times the largest)."""
    n, nc, nv = Jc.shape
    if nc == 0:
        return np.zeros(n, int), np.broadcast_to(np.eye(nv), (n, nv, nv))
    _, s, Vt = np.linalg.svd(Jc)
    top = s.max(axis=1)
    ranks = np.where(top > 0, (s > rtol * top[:, None]).sum(axis=1), 0)
    return ranks, Vt


@dataclass(frozen=True)
class BatchStatics:
    """n configurations of equal shapes: K (n, nv, nv), Jc (n, nc, nv), J_f (n, 6, nv), Z (n, nv, nz) and
    Z^T K Z (n, nz, nz)."""

    K: np.ndarray
    Jc: np.ndarray
    Jf: np.ndarray
    Z: np.ndarray
    Kr: np.ndarray

    def solve(self, t: np.ndarray) -> np.ndarray:
        """(n, nv, P) deflections dq = Z (Z^T K Z)^-1 Z^T t of the loads t (n, nv, P)."""
        if self.Z.shape[2] == 0:
            return np.zeros(t.shape)
        return self.Z @ np.linalg.solve(self.Kr, np.swapaxes(self.Z, 1, 2) @ t)

    def multipliers(self, t: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """(n, nc, P) lam = the minimum-norm least-squares solution of Jc^T lam = t - K dq (``np.linalg.lstsq``'s
        cut-off of small singular values: eps max(nv, nc))."""
        n, nc, nv = self.Jc.shape
        if nc == 0:
            return np.zeros((n, 0, t.shape[2]))
        P = np.linalg.pinv(np.swapaxes(self.Jc, 1, 2), rtol=np.finfo(float).eps * max(nc, nv))
        return P @ (t - self.K @ dq)

    def compliance_and_units(self) -> tuple[np.ndarray, np.ndarray]:
        """((n, 6, 6) Cartesian compliance, (n, nv, 6) responses dq_i to the unit wrenches e_i at the frame)."""
        n, nv, nz = self.Z.shape
        if nz == 0:
            return np.zeros((n, 6, 6)), np.zeros((n, nv, 6))
        A = self.Jf @ self.Z
        Y = np.linalg.solve(self.Kr, np.swapaxes(A, 1, 2))
        C = A @ Y
        return 0.5 * (C + np.swapaxes(C, 1, 2)), self.Z @ Y


def _clearly_regular(Kr: np.ndarray, rtol: float) -> bool:
    """Every symmetric Kr (n, k, k) with its smallest eigenvalue above rtol x its largest, shown without the
    eigenvalues: Kr - rtol tr(Kr) I positive definite (a Cholesky factorisation of it exists; tr(Kr) >= the
    largest eigenvalue where Kr is semi-definite, which the factorisation also shows). False: undecided."""
    tr = np.trace(Kr, axis1=1, axis2=2)
    if not np.all(tr > 0):
        return False
    try:
        np.linalg.cholesky(Kr - (rtol * tr)[:, None, None] * np.eye(Kr.shape[1]))
    except np.linalg.LinAlgError:
        return False
    return True


def batch_statics(K: np.ndarray, Jc: np.ndarray, Jf: np.ndarray, Z: np.ndarray, rtol: float = 1e-10,
                  labels: Sequence[str] | None = None) -> BatchStatics:
    """:class:`BatchStatics` with Z^T K Z checked as :func:`spr3pin.closedloop.statics.prepare` does
    (MechanismError if singular; ``labels``: a name for each configuration, e.g. "pose 3", for the message)."""
    Kr = np.swapaxes(Z, 1, 2) @ K @ Z
    Kr = 0.5 * (Kr + np.swapaxes(Kr, 1, 2))
    if Kr.shape[1] and not _clearly_regular(Kr, rtol):
        ev = np.linalg.eigvalsh(Kr)
        top = np.maximum(ev.max(axis=1), 0.0)
        bad = (ev.min(axis=1) <= rtol * top) | (ev.max(axis=1) <= 0)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise MechanismError(
                f"the springs and closures leave {int((ev[i] <= rtol * top[i]).sum())} free mobility direction(s)"
                f"{' at ' + labels[i] if labels else ''}: the constrained stiffness is singular")
    return BatchStatics(K=K, Jc=Jc, Jf=Jf, Z=Z, Kr=Kr)

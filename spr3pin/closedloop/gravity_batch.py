"""Generalised gravity of a tree and of groups of its bodies at N configurations at once, from the world joint
Jacobians Pinocchio already computed. Generic.

The weight of body j (mass m_j, centre of mass c_j in the world) does the work m_j g . v(c_j) on a motion, and
v(c_j) = v_k + omega_k x c_j per unit velocity of a joint column k supporting j (Pinocchio's WORLD joint
Jacobian J = [v; omega], v the velocity of the point at the world's origin). So the generalised gravity
(``pin.computeGeneralizedGravity``, g = -sum_j J_cj^T m_j g) is, column by column,

    g_k = -M_k (g . v_k) - omega_k . (H_k x g),   M_k = sum_{j in S_k} m_j,   H_k = sum_{j in S_k} m_j c_j,

S_k the bodies of the subtree of column k's joint; a group of bodies (the others massless, as
:func:`spr3pin.closedloop.statics.partial_model`) keeps only its own m_j in M_k and H_k. The centres of mass
come from the forward kinematics written over arrays (R_j = R_parent R_placement exp([a] q_j), p_j = p_parent
+ R_parent t_placement (+ R_parent R_placement a q_j for a prismatic joint), c_j = p_j + R_j lever_j), where
every joint has one coordinate (revolute about an axis, or prismatic); else :func:`tree` is None and the caller
asks Pinocchio per pose. M_k and H_k are the subtree sums, accumulated from the leaves; a model laid out per
configuration (:mod:`.beam_layout`) gives its joints' origins and its bodies' masses and levers per
configuration. Equal to Pinocchio's to round-off (tests/closedloop/test_gravity_batch.py: 1e-12 of
the largest entry).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["Tree", "gravities", "tree"]

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Tree:
    """The joints of a model, parents first: (parent, prismatic, q index, P) with P (3, 13) the constant
    factors of the child's frame in the parent's: for a revolute joint [R0, R0 K, R0 K^2, t0, R0 l, R0 K l,
    R0 K^2 l] (R = R0 (I + sin q K + (1 - cos q) K^2), Rodrigues, K = [a]x; t0, R0 the placement, l the lever),
    for a prismatic one [R0, t0, R0 a, R0 l] (zero-padded); gravity (3,); the joints' placement rotations R0
    and axes a (for factors per pose, :func:`gravities`' ``origins``); the sets' bodies ``keep`` (the whole
    tree first, then each group's), the bodies' ``masses`` and each joint's velocity index ``columns`` (the
    subtree sums of :func:`gravities`)."""

    joints: tuple[tuple[int, bool, int, np.ndarray], ...]
    gravity: np.ndarray
    rotations: tuple[np.ndarray, ...]
    axes: tuple[np.ndarray, ...]
    keep: np.ndarray  # (1 + groups, njoints - 1): 1 where body j is in the set
    masses: np.ndarray  # (njoints - 1,)
    columns: np.ndarray  # (njoints - 1,) the velocity index of each joint
    simple: tuple[int, ...]  # per joint: the base axis (0, 1, 2) of a joint whose placement has no rotation, else -1


def _axis(jm: object) -> tuple[np.ndarray, bool] | None:
    name = jm.shortname()  # type: ignore[attr-defined]
    for head, prismatic in (("JointModelR", False), ("JointModelP", True)):
        if name in (head + "X", head + "Y", head + "Z"):
            return np.array(_AXES[name[-1]]), prismatic
    if name == "JointModelRevoluteUnaligned":
        return np.array(jm.extract().axis, float), False  # type: ignore[attr-defined]
    if name == "JointModelPrismaticUnaligned":
        return np.array(jm.extract().axis, float), True  # type: ignore[attr-defined]
    return None


def _skew(a: np.ndarray) -> np.ndarray:
    """[a]x, the cross-product matrix of a (3,)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _factors(R0: np.ndarray, t0: np.ndarray, a: np.ndarray, lever: np.ndarray, prismatic: bool) -> np.ndarray:
    """(..., 3, 13) the factors P of :class:`Tree` of placements with translations t0 (..., 3) and levers (..., 3)."""
    shape = np.broadcast_shapes(np.shape(t0)[:-1], np.shape(lever)[:-1])
    P = np.zeros(shape + (3, 13))
    P[..., :3] = R0
    if prismatic:
        P[..., 3], P[..., 4], P[..., 5] = t0, R0 @ a, lever @ R0.T
    else:
        K = _skew(a)
        RK, RK2 = R0 @ K, R0 @ K @ K
        P[..., 3:6], P[..., 6:9], P[..., 9] = RK, RK2, t0
        P[..., 10], P[..., 11], P[..., 12] = lever @ R0.T, lever @ RK.T, lever @ RK2.T
    return P


def tree(model: pin.Model, groups: Sequence[Sequence[int]]) -> Tree | None:
    """The :class:`Tree` of ``model`` with the load groups (joint ids whose bodies make the group); None where a
    joint is not of one coordinate (revolute about an axis, or prismatic)."""
    nj = model.njoints
    rows, rots, axes = [], [], []
    for j in range(1, nj):
        jm = model.joints[j]
        ax = _axis(jm) if jm.nq == 1 and jm.nv == 1 else None
        if ax is None:
            return None
        a, prismatic = ax
        M0 = model.jointPlacements[j]
        R0, t0 = np.array(M0.rotation), np.array(M0.translation)
        lever = np.array(model.inertias[j].lever, float).reshape(3)
        rows.append((int(model.parents[j]), prismatic, int(jm.idx_q), _factors(R0, t0, a, lever, prismatic)))
        rots.append(R0)
        axes.append(a)
    masses = np.array([model.inertias[j].mass for j in range(1, nj)])
    sets: list[Sequence[int] | None] = [None, *groups]
    keep = np.zeros((len(sets), nj - 1))
    for s, g in enumerate(sets):
        keep[s] = np.ones(nj - 1, bool) if g is None else np.isin(np.arange(1, nj), np.asarray(g, int))
    simple = tuple(int(np.flatnonzero(a)[0]) if np.array_equal(R0, np.eye(3)) and np.count_nonzero(a) == 1 and a.max() == 1.0
                   else -1 for R0, a in zip(rots, axes))
    return Tree(tuple(rows), np.array(model.gravity.linear, float), tuple(rots), tuple(axes), keep, masses,
                np.array([int(model.idx_vs[j]) for j in range(1, nj)], int), simple)


def gravities(t: Tree, qs: np.ndarray, J: np.ndarray, origins: dict[int, np.ndarray] | None = None,
              inertias: dict[int, tuple[np.ndarray, np.ndarray]] | None = None) -> np.ndarray:
    """(N, 1 + groups, nv) the generalised gravity of the whole tree and of each group (module docstring) at
    the configurations qs (N, nq), J (N, 6, nv) their WORLD joint Jacobians; ``origins`` (joint id -> (N, 3)
    its placement's translation per configuration) and ``inertias`` (joint id -> (masses (N,), levers (N, 3)))
    in place of the tree's where a model is laid out per configuration (:mod:`.beam_layout`)."""
    n = len(qs)
    origins, inertias = origins or {}, inertias or {}
    R: list[np.ndarray] = [np.eye(3)]
    p: list[np.ndarray] = [np.zeros((n, 3))]
    C = np.zeros((n, len(t.joints), 3))
    for j, (parent, prismatic, iq, P) in enumerate(t.joints):
        if t.simple[j] >= 0 and parent > 0:  # R0 = I, about or along a base axis: the few products it needs
            Rp = R[parent]
            t0 = origins[j + 1] if j + 1 in origins else None
            lv = inertias[j + 1][1] if j + 1 in inertias else None
            # R_parent [t0, l] (and the axis, for a prismatic joint), per configuration where they vary
            T0 = Rp[:, :, :] @ P[:, 3 if prismatic else 9] if t0 is None else np.einsum("nij,nj->ni", Rp, t0)
            k = t.simple[j]
            x = qs[:, iq, None]
            if prismatic:
                Rj = Rp
                pj = p[parent] + T0 + Rp[:, :, k] * x
                L = Rp @ P[:, 5] if lv is None else np.einsum("nij,nj->ni", Rp, lv)
                C[:, j] = pj + L
            else:
                ia, ib = (k + 1) % 3, (k + 2) % 3
                cs, sn = np.cos(x), np.sin(x)
                Rj = np.empty_like(Rp)
                Rj[:, :, k] = Rp[:, :, k]
                Rj[:, :, ia] = cs * Rp[:, :, ia] + sn * Rp[:, :, ib]
                Rj[:, :, ib] = cs * Rp[:, :, ib] - sn * Rp[:, :, ia]
                pj = p[parent] + T0
                lever = P[:, 10] if lv is None else lv  # R0 l = l
                C[:, j] = pj + (Rj @ lever if lv is None else np.einsum("nij,nj->ni", Rj, lever))
            R.append(Rj)
            p.append(pj)
            continue
        # (N, 3, 13): R_parent [the factors], one matrix product over the stacked rows
        X = np.broadcast_to(P, (n, 3, 13)) if parent == 0 else (R[parent].reshape(3 * n, 3) @ P).reshape(n, 3, 13)
        if j + 1 in origins or j + 1 in inertias:  # this joint's translation and lever factors per configuration
            R0 = t.rotations[j]
            t0 = origins[j + 1] if j + 1 in origins else np.broadcast_to(P[:, 3 if prismatic else 9], (n, 3))
            mats: tuple[np.ndarray, ...]
            if prismatic:
                cols, mats = [3, 5], (R0,)
            else:
                a = t.axes[j]
                K = _skew(a)
                cols, mats = [9, 10, 11, 12], (R0, R0 @ K, R0 @ K @ K)
            if j + 1 in inertias:
                lv = inertias[j + 1][1] @ np.concatenate([M.T for M in mats], axis=1)  # (N, 3 c): R0 l, R0 K l, ...
                V = np.concatenate([t0[:, :, None], lv.reshape(n, len(mats), 3).transpose(0, 2, 1)], axis=2)
            else:
                V = np.concatenate([t0[:, :, None], np.broadcast_to(P[:, cols[1:]], (n, 3, len(mats)))], axis=2)
            X = np.array(X)
            X[:, :, cols] = V if parent == 0 else np.einsum("nij,njc->nic", R[parent], V)
        x = qs[:, iq, None]
        if prismatic:
            Rj = np.ascontiguousarray(X[:, :, :3])
            pj = p[parent] + X[:, :, 3] + X[:, :, 4] * x
            C[:, j] = pj + X[:, :, 5]
        else:
            sn, cs = np.sin(x), 1.0 - np.cos(x)
            Rj = X[:, :, :3] + sn[:, :, None] * X[:, :, 3:6] + cs[:, :, None] * X[:, :, 6:9]
            pj = p[parent] + X[:, :, 9]
            C[:, j] = pj + X[:, :, 10] + sn * X[:, :, 11] + cs * X[:, :, 12]
        R.append(Rj)
        p.append(pj)
    vg = t.gravity @ J[:, :3, :]  # (N, nv) g . v_k
    gw = np.cross(t.gravity, np.swapaxes(J[:, 3:, :], 1, 2))  # (N, nv, 3): omega_k . (H_k x g) = (g x omega_k) . H_k
    m = np.array(np.broadcast_to(t.masses, (n, len(t.masses))))
    for j, (mj, _lever) in inertias.items():
        m[:, j - 1] = mj
    # M_k, H_k: the sums over each joint's subtree (and set), accumulated from the leaves (Pinocchio numbers a
    # parent before its children): O(N nb) rather than a product with a (nv, nb) subtree mask
    Ms = np.ascontiguousarray(m.T[:, :, None] * t.keep.T[:, None, :])  # (nb, N, sets), a body's rows together
    Hs = Ms[..., None] * np.swapaxes(C, 0, 1)[:, :, None, :]  # (nb, N, sets, 3)
    for b in range(len(t.joints) - 1, -1, -1):
        parent = t.joints[b][0]
        if parent > 0:
            Ms[parent - 1] += Ms[b]
            Hs[parent - 1] += Hs[b]
    vcols = t.columns
    out = np.zeros((n, t.keep.shape[0], vg.shape[1]))
    gwc = np.swapaxes(gw[:, vcols], 0, 1)  # (nb, N, 3)
    out[:, :, vcols] = -np.moveaxis(Ms * vg[:, vcols].T[:, :, None] + np.einsum("bnsx,bnx->bns", Hs, gwc), 0, 2)
    return out

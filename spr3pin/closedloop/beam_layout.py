"""Beams whose length follows a prismatic joint: the segment chain laid out again at every configuration. Generic.

A ``[[beam]]`` of a springs file with ``along`` (a prismatic joint) is a chain of N equal segments whose length
is L = offset + q[along] (e.g. the part of a limb between its slider and its tip, whose length is the
actuator's): the URDF holds the chain laid out for L0 = ``offset`` (joint value 0), as the midpoint chain of
:mod:`.description` (hinges at (k - 1/2) L / N from the end, the beam along ``direction`` d from its root link
to the ``end`` joint, the joint after the chain), and at a configuration q:

* the origins of the chain's joints and of ``end`` are moved along d: origin = p_perp + n_j h d, h = L / N,
  n_j = -(N - 1/2) for the chain's first joint, +1 for the first joint of each later hinge, 0 for the others
  of a hinge (several joints at one hinge: bending, axial, ...) and +1/2 for ``end``; p_perp is the URDF
  origin's part across d. The chain's net placement is then the same for every L (root to end: p_perp's sum),
  so the closures at the chain's rest do not depend on L, only the lever arms do;
* the beam's mass (``mass`` over ``span`` m, a uniform line mass from the end over [0, max(span, L)], its
  centre line at ``mass_offset`` across d) is shared out: the segment [xi_k+1, xi_k] (xi_k the distance of hinge
  k from the end) on the body after hinge k (its last joint's), [0, h/2] on the last hinge's, and
  [xi_1, max(span, L)] on the root link: a point mass at each share's centre added to the URDF's inertial of
  that body (the URDF gives the chain's links no part of the beam's mass).

:func:`place` sets this in a ``pin.Model`` in place for one configuration (nothing is set where the model
is laid out for q's lengths already); :func:`arrays` gives the same numbers for N configurations as arrays (the joint origins and the
bodies' masses and centres), for the batched generalised gravity (:mod:`.gravity_batch`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["Layout", "arrays", "chain", "lengths", "place", "shares"]


@dataclass(frozen=True)
class Layout:
    """A beam that follows a prismatic joint, resolved on a model (module docstring)."""

    name: str
    along_q: int  # q index of the joint the length follows
    offset: float  # L = offset + q[along]
    segments: int
    direction: np.ndarray  # (3,) d, unit, in the chain's frames
    joints: tuple[int, ...]  # the chain's joints, root first, then end
    steps: tuple[float, ...]  # n_j of each joint (module docstring)
    across: np.ndarray  # (len(joints), 3) p_perp of each joint's origin
    bodies: tuple[int, ...]  # joint ids whose bodies carry the shares: the root's, then hinge 1 .. N's last joint
    base: tuple[pin.Inertia, ...]  # their URDF inertias
    mass: float
    span: float
    mass_offset: np.ndarray  # (3,)

    @property
    def moving(self) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
        """(joints, p_perp (k, 3), n_j d (k, 3)) of the joints whose origins change with the length (n_j != 0)."""
        cached = self.__dict__.get("_moving")
        if cached is None:
            keep = [k for k, s in enumerate(self.steps) if s != 0.0]
            cached = (tuple(self.joints[k] for k in keep), self.across[keep],
                      np.asarray(self.steps)[keep, None] * self.direction)
            object.__setattr__(self, "_moving", cached)
        return cached


def chain(model: pin.Model, first: int, end: int) -> list[int] | None:
    """The joints from ``first`` to the parent of ``end`` (root first), None if ``first`` is not an ancestor of
    ``end``."""
    out: list[int] = []
    j = int(model.parents[end])
    while j > 0:
        out.append(j)
        if j == first:
            return out[::-1]
        j = int(model.parents[j])
    return None


def lengths(layout: Layout, qs: np.ndarray) -> np.ndarray:
    """(N,) the beam's length L = offset + q[along] at the configurations qs (N, nq)."""
    return layout.offset + np.asarray(qs, float)[:, layout.along_q]


def _hinges(layout: Layout, L: np.ndarray) -> np.ndarray:
    """(N, N_seg) xi_k, the distance from the end of hinge k = 1..N_seg (root first), (k - 1/2) L / N_seg from the
    end's side, at lengths L (N,)."""
    N = layout.segments
    return (np.arange(N, 0, -1)[None, :] - 0.5) * (L / N)[:, None]


def shares(layout: Layout, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(masses (N, N_seg + 1), distances from the end of their centres (N, N_seg + 1)) of the shares of the beam's
    mass at lengths L (N,), in :attr:`Layout.bodies` order (the root's first)."""
    rho = layout.mass / layout.span if layout.span > 0 else 0.0
    xi = _hinges(layout, L)
    hi = np.maximum(layout.span, L)
    lo = np.concatenate([xi[:, 1:], np.zeros((len(L), 1))], axis=1)  # the segment after hinge k ends at hinge k+1
    m = np.concatenate([(rho * (hi - xi[:, 0]))[:, None], rho * (xi - lo)], axis=1)
    c = np.concatenate([(0.5 * (xi[:, 0] + hi))[:, None], 0.5 * (xi + lo)], axis=1)
    return m, c


def _share_centres(layout: Layout, L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origins (N, joints, 3), share masses (N, bodies), share centres (N, bodies, 3) in their bodies' joint
    frames) at lengths L (N,)."""
    h = L / layout.segments
    d = layout.direction
    origins = layout.across[None] + (np.asarray(layout.steps)[None, :, None] * h[:, None, None]) * d
    m, dist = shares(layout, L)
    # a share's centre in its body's frame: the root's at (its frame to the end) - dist d, a hinge's at (xi_k - dist) d
    end = layout.across.sum(axis=0)  # the root frame to the end at every L (the steps sum to zero)
    along = np.concatenate([-dist[:, :1], _hinges(layout, L) - dist[:, 1:]], axis=1)
    at = along[:, :, None] * d + layout.mass_offset
    at[:, 0] += end
    return origins, m, at


def arrays(layout: Layout, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origins (N, joints, 3) of :attr:`Layout.joints`, masses (N, bodies), centres of mass (N, bodies, 3) of
    :attr:`Layout.bodies` in their joint frames: the URDF's inertial plus the beam's share) at qs (N, nq)."""
    origins, m, at = _share_centres(layout, lengths(layout, qs))
    base_m = np.array([b.mass for b in layout.base])
    base_c = np.array([np.asarray(b.lever, float).reshape(3) for b in layout.base])
    total = base_m[None] + m
    safe = np.where(total > 0, total, 1.0)
    com = np.where((total > 0)[:, :, None], (base_m[None, :, None] * base_c[None] + m[:, :, None] * at) / safe[:, :, None],
                   base_c[None])
    return origins, total, com


#: The attribute of a ``pin.Model`` that records the lengths it is laid out for (a copy of the model has none).
_STATE = "_spr3pin_beam_lengths"


def place(model: pin.Model, layouts: tuple[Layout, ...], q: np.ndarray, *, inertias: bool = True) -> bool:
    """Set the layouts' joint origins and (``inertias``) the bodies' inertias in ``model`` for the configuration q
    (nq,), where the model is not laid out for q's lengths already (recorded on the model itself, so that
    machines sharing a model agree; a copied or rebuilt model is laid out again). True if anything was set."""
    state = getattr(model, _STATE, None)
    if state is None:
        state = {"origins": [None] * len(layouts), "inertias": [None] * len(layouts), "refs": {}}
        setattr(model, _STATE, state)
    q = np.asarray(q, float)
    changed = False
    for n, lay in enumerate(layouts):
        L = lay.offset + float(q[lay.along_q])
        do_o, do_i = state["origins"][n] != L, inertias and state["inertias"][n] != L
        if not (do_o or do_i):
            continue
        if do_o:  # only the joints with a step move (a hinge's other joints keep their origins), set in place
            h = L / lay.segments
            first = state["origins"][n] is None  # every joint of the chain the first time, the moving ones after
            ids, A, U = lay.moving if not first else (lay.joints, lay.across, np.asarray(lay.steps)[:, None] * lay.direction)
            refs = state["refs"].get((n, first))
            if refs is None:  # the model's own placements (references into it, kept with the model's state)
                refs = state["refs"][(n, first)] = [model.jointPlacements[j] for j in ids]
            for M, row in zip(refs, A + h * U):
                M.translation = row
            state["origins"][n] = L
        if do_i:
            _, m, at = _share_centres(lay, np.array([L]))
            for j, b, mass, c in zip(lay.bodies, lay.base, m[0], at[0]):
                model.inertias[j] = _with_share(b, mass, c)
            state["inertias"][n] = L
        changed = True
    return changed


def _with_share(b: pin.Inertia, mass: float, c: np.ndarray) -> pin.Inertia:
    """The URDF's inertia ``b`` of a body with a share (a point mass ``mass`` at c) of the beam."""
    if not mass > 0:
        return b
    if b.mass > 0:
        return b + pin.Inertia(float(mass), c, np.zeros((3, 3)))
    return pin.Inertia(float(mass), c, np.asarray(b.inertia, float))  # a massless link: its rotational inertia kept

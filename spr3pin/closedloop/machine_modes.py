"""Natural frequencies and mode shapes of a :class:`~.description.Machine` read from files. Generic.

At an assembled configuration q0 (:func:`.machine.assemble`) the springs are evaluated there
(:func:`.machine.springs_at`), the linear statics prepared (:func:`.statics.prepare`: the closures'
null space Z, the springs' K, the tool frame's Jacobian) and the modes solved by :func:`.modes.modes`:
M_r = Z^T M(q0) Z with M from the URDF's masses by CRBA, K_r = Z^T K Z, K_r phi = w^2 M_r phi; massless
directions (spring joints that carry no mass) are condensed. No gravity preload stiffness (the springs
at rest at q0, as in the statics).

Strain energy per component group: every block is a sum of terms, each with a group. In a compliance
block C_b = sum_t C_t the terms are in series and carry the block's force f = K_b dq_b: term t stores
1/2 f^T C_t f (:func:`.modes.series_energy`); in a stiffness block K_b = sum_t K_t they are in parallel
and term t stores 1/2 dq_b^T K_t dq_b. Either way the terms of a block sum to its energy, and the
shares of all groups (divided by the mode's 1/2 w^2) sum to 1. Gravity-rest terms store none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import modes as cm
from . import statics as st
from .description import Machine
from .machine import Pose, assemble, springs_at

__all__ = ["MachineModes", "machine_modes"]


@dataclass(frozen=True)
class MachineModes:
    """The first m modes at one configuration ``q``: the generic :class:`~.modes.Modes` (N = 1; frame:
    the machine's tool frame), and ``groups`` component group -> (1, m) strain-energy shares."""

    q: np.ndarray
    modes: cm.Modes
    groups: dict[str, np.ndarray]

    @property
    def frequency(self) -> np.ndarray:
        """(1, m) natural frequencies (Hz)."""
        return self.modes.frequency


def machine_modes(m: Machine, pose: Pose | None = None, n: int | None = None, *, q: np.ndarray | None = None) -> MachineModes:
    """The first ``n`` modes (all when None) at ``pose`` (or at the assembled configuration ``q``)."""
    if q is None:
        if pose is None:
            raise InputError("the modes need a pose or a configuration")
        q = assemble(m, pose)
    q = np.asarray(q, float)
    springs, terms = springs_at(m, q)
    ls = st.prepare(m.model, q, m.constraints, springs, m.tool_id, data=m.data)
    md = cm.modes(ls, n)
    dq = md.shapes[0]  # (nv, k) unit modal mass
    half_w2 = 0.5 * md.omega2[0]
    groups: dict[str, np.ndarray] = {}
    for b in springs.blocks:
        d = dq[list(b.idx)]
        for t in terms[b.name]:
            if t.rest is not None:
                continue
            if b.kind == "compliance":
                Kb, _ = b.split()
                e = cm.series_energy(Kb, {"t": t.matrix[0]}, d)["t"]
            else:
                e = 0.5 * np.einsum("km,kl,lm->m", d, t.matrix[0], d)
            groups[t.group] = groups.get(t.group, np.zeros_like(half_w2)) + e / half_w2
    return MachineModes(q=q, modes=md, groups={g: v[None] for g, v in groups.items()})

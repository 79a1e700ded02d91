"""Natural frequencies and mode shapes of the 3-SPR on the URDF model, with the springs of the static routes.

The generic maths is :mod:`spr3pin.closedloop.modes` (CRBA mass matrix reduced through the closures,
the springs' stiffness, ``scipy.linalg.eigh``); this module supplies the 3-SPR's models and names:

* ``"lumped"``: the model of :mod:`spr3pin.spr3.routes.lumped` (rigid limbs; per limb the 2x2 lumped
  compliance of Eq. (18) on the P joint and the virtual y_4 joint at B_i): six spring coordinates, six
  modes, batched over poses (:func:`spr3pin.closedloop.modes.coordinate_modes`, Z = G).
* ``"component"``: the component machine files of the ``pinocchio-component`` model (a spring per component,
  each limb body a beam of ``segments`` rigid pieces on bending hinges and axial springs, carrying its mass,
  laid out per pose by the loader: :mod:`spr3pin.closedloop.beam_layout`), per pose
  :func:`spr3pin.closedloop.machine_modes.machine_modes` (Z = ker Jc); its massless nodes (between springs in
  series) are condensed.

Masses and inertias are the URDF's (:mod:`spr3pin.spr3.robot`): m_L at G_i with a thin-walled tube's
inertia and m_P at G0 with a solid cylinder's, each scaled by ``params.inertia`` (Table 6 gives masses
only). Strain-energy shares per group (S, P, limb body, R joints, :data:`spr3pin.spr3.components.GROUPS`):
in the lumped route a limb's block is the series sum of the groups (Eq. 26), split by
:func:`spr3pin.closedloop.modes.series_energy`; in the component route every block is one group's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..io import progress as progress_bar
from .components import GROUPS
from .kinematics import Kinematics, inverse_kinematics
from .params import Params
from .routes.kinds import check_springs

if TYPE_CHECKING:
    from ..closedloop import modes as cm

__all__ = ["N_MODES", "MachineModes", "component_modes", "lumped_modes", "machine_modes"]

#: Default number of modes reported.
N_MODES = 6


@dataclass(frozen=True)
class MachineModes:
    """The modes of N poses with the 3-SPR's names: the generic :class:`~spr3pin.closedloop.modes.Modes`
    (frame: the tool frame at P), the strain energy share per component group (N, m) and per spring
    block (``modes.energy``), the spring kind and the beam segments (component springs)."""

    kin: Kinematics
    springs: str
    segments: int | None
    modes: cm.Modes
    groups: dict[str, np.ndarray]  # GROUPS -> (N, m) strain-energy shares (sum over groups = 1)

    @property
    def frequency(self) -> np.ndarray:
        """(N, m) natural frequencies (Hz)."""
        return self.modes.frequency


def lumped_modes(params: Params, poses: ArrayLike | None = None, n: int | None = N_MODES, *, kin: Kinematics | None = None,
                 progress: bool = False) -> MachineModes:
    """The first ``n`` (at most six) modes at N poses with the lumped springs (batched over the poses)."""
    from ..closedloop import modes as cm  # Pinocchio and SciPy only when computing (the CLI's parser reads N_MODES)
    from ..closedloop import statics as cp
    from .routes import lumped

    if kin is None:
        kin = inverse_kinematics(params, poses)
    lm = lumped.lumped_model(params)
    lin = lumped.linearise(lm, kin, progress)
    parts = lumped.spring_blocks(params, kin)  # group -> (N, 3, 2, 2)
    Cl = cast(np.ndarray, sum(parts.values()))
    N = kin.size
    C = np.zeros((N, 6, 6))
    for i in range(3):
        C[:, 2 * i:2 * i + 2, 2 * i:2 * i + 2] = Cl[:, i]
    st = cp.coordinate_statics(lin.Jc, lin.Jf, lm.spring_idx, C)
    model = lm.robot.model
    data = lm.robot.data
    M = np.empty((N, model.nv, model.nv))
    loads = np.empty((N, model.nv, 3))
    for p in range(N):
        M[p] = cm.mass_matrix(model, data, lin.q[p])
        loads[p] = cm.acceleration_loads(model, data, lin.q[p])
    blocks = {f"lumped/limb{i + 1}": (2 * i, 2 * i + 1) for i in range(3)}
    md = cm.coordinate_modes(st, M, loads, blocks, n)
    u = md.shapes[:, list(st.idx)]  # (N, 6, m) modal spring displacements (G[idx] = I)
    Kl = np.linalg.inv(Cl)  # (N, 3, 2, 2)
    groups = {g: np.zeros(md.omega2.shape) for g in GROUPS}
    for i in range(3):
        ui = u[:, 2 * i:2 * i + 2]  # (N, 2, m)
        for g, e in cm.series_energy(Kl[:, i], {g: parts[g][:, i] for g in GROUPS}, ui).items():
            groups[g] += e / (0.5 * md.omega2)
    return MachineModes(kin=kin, springs="lumped", segments=None, modes=md, groups=groups)


def component_modes(params: Params, poses: ArrayLike | None = None, n: int | None = N_MODES, *, segments: int = 20,
                    kin: Kinematics | None = None, progress: bool = False) -> MachineModes:
    """The first ``n`` modes at N poses with the component springs: the 3-SPR's component machine files (the
    ``pinocchio-component`` model's, :func:`spr3pin.spr3.routes.generic.machine`), each pose assembled from the
    closed form and its modes by :func:`spr3pin.closedloop.machine_modes.machine_modes` (the beams laid out at
    the pose, their pieces' masses placed)."""
    from ..closedloop import modes as cm
    from ..closedloop.machine import Pose
    from ..closedloop.machine_modes import machine_modes as file_modes
    from ..closedloop.machine_path import assemble_path
    from .routes import generic
    from .routes.component import check_segments

    check_segments(segments)
    if kin is None:
        kin = inverse_kinematics(params, poses)
    m = generic.machine(params, "component", segments)
    Q = assemble_path(m, [Pose(np.array(r)) for r in kin.r], starts=generic.seeds(m, params, kin))
    it = progress_bar(range(kin.size), desc="modes (component)", unit="pose", enabled=progress)
    recs = [file_modes(m, n=n, q=Q[k]).modes for k in it]
    block_groups = {b.name: b.terms[0].group for b in m.blocks}
    k = min(r.omega2.shape[1] for r in recs)
    md = cm.Modes(
        omega2=np.concatenate([r.omega2[:, :k] for r in recs]),
        shapes=np.concatenate([r.shapes[:, :, :k] for r in recs]),
        twist=np.concatenate([r.twist[:, :, :k] for r in recs]),
        participation=np.concatenate([r.participation[:, :, :k] for r in recs]),
        energy={b: np.concatenate([r.energy[b][:, :k] for r in recs]) for b in recs[0].energy},
        residual_compliance=np.concatenate([r.residual_compliance for r in recs]),
        massless=tuple(x for r in recs for x in r.massless),
    )
    groups = {g: np.zeros(md.omega2.shape) for g in GROUPS}
    for b, e in md.energy.items():
        groups[block_groups[b]] += e
    return MachineModes(kin=kin, springs="component", segments=segments, modes=md, groups=groups)


def machine_modes(params: Params, poses: ArrayLike | None = None, n: int | None = N_MODES, *, springs: str = "lumped",
                  segments: int = 20, kin: Kinematics | None = None, progress: bool = False) -> MachineModes:
    """The modes with the ``springs`` of the static routes (``"lumped"`` or ``"component"``)."""
    segments = check_springs(springs, segments)
    if n is not None and (isinstance(n, bool) or int(n) != n or n < 1):
        raise InputError(f"the number of modes must be a whole number >= 1, not {n}")
    if springs == "lumped":
        return lumped_modes(params, poses, n, kin=kin, progress=progress)
    return component_modes(params, poses, n, segments=segments, kin=kin, progress=progress)


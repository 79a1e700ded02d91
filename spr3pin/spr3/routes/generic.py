"""The lumped Pinocchio route of the 3-SPR on the generic machine path: the tested twin of :mod:`.lumped`.

The machine is the 3-SPR's own files (:mod:`spr3pin.spr3.machine_files`: the URDF with the y_4 joints, its
closures, the lumped springs as terms of one 2x2 compliance block per limb), loaded once per parameter set,
and its statics :func:`spr3pin.closedloop.machine_path.deflect_path` along the poses (the assembly
warm-started from the neighbouring pose). The result is a :class:`~.result.PinDeflection` with the route's
part names (Eqs. 21-22), mapped from the generic load parts:

* ``external`` and ``gravity_platform``: the parts ``external`` and ``gravity/platform``;
* ``gravity_limbs_lumped``: the response to the limbs' weight as the equivalent wrench at P,
  w = (J_f G)^-T G^T tau_limbs, G = Z (Z_s)^-1 the velocity map from the six spring coordinates (Z spans
  ker Jc, Z_s its rows of the spring joints), applied as a wrench per pose (a second statics at the same
  configurations: its part ``external`` and shares);
* ``gravity_limbs_distributed``: ``gravity/limbs`` (with the springs' gravity rests: the self-weight sag)
  minus the lumped part; ``gravity/other`` (the S-joint links, whose weight does no work) is left out, as the
  route leaves it out (round-off).

Shares per spring block (``lumped/limb<i>``) and per component group are the path's unit-load shares of the
same parts. Not the built-in model: :mod:`.lumped` is faster on the 3-SPR (docs/benchmark_machines.txt), and
stays the ``pinocchio`` model; this is the check that the generic path and the route are one computation
(tests/spr3/routes/test_generic.py: every field to 1e-10).
"""

from __future__ import annotations

import tempfile
import threading
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ...closedloop import description
from ...closedloop.machine import Pose
from ...closedloop.machine_path import MachineKinematics, deflect_path, kinematics
from ...closedloop.statics_batch import null_spaces
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import PARTS, as_wrench
from . import selfweight
from .result import PinDeflection

__all__ = ["deflect", "equivalent_wrench", "machine"]


def machine(params: Params) -> description.Machine:
    """The 3-SPR's lumped machine files of ``params`` loaded (cached per parameter set and thread: a Machine's
    ``pin.Data`` are work space)."""
    return _machine(params, threading.get_ident())


@lru_cache(maxsize=8)
def _machine(params: Params, thread: int) -> description.Machine:
    from .. import machine_files

    with tempfile.TemporaryDirectory() as d:
        machine_files.write(params, Path(d))
        return description.load(Path(d))


def equivalent_wrench(m: description.Machine, qs: np.ndarray, tau: np.ndarray, kin: MachineKinematics | None = None) -> np.ndarray:
    """(N, 6) the wrench at the tool frame that loads the mechanism, rigid but for the springs' coordinates, as
    the generalised loads tau (N, nv) do: w = (J_f G)^-T G^T tau, G = Z (Z_s)^-1 (module docstring); ``kin``:
    the kinematics at qs if computed."""
    kin = kinematics(m, qs) if kin is None else kin
    idx = np.array(sorted({i for b in m.blocks for i in b.idx}), int)
    w = np.zeros((len(qs), 6))
    for ix, Z in null_spaces(kin.Jc):
        G = Z @ np.linalg.inv(Z[:, idx, :])
        Jp = kin.Jf[ix] @ G
        w[ix] = np.linalg.solve(np.swapaxes(Jp, 1, 2), (np.swapaxes(G, 1, 2) @ tau[ix][:, :, None]))[:, :, 0]
    return w


def deflect(params: Params, poses: ArrayLike | None = None, wrench: ArrayLike | None = None, *,
            kin: Kinematics | None = None) -> PinDeflection:
    """The lumped route's :class:`~.result.PinDeflection` at N poses computed on the generic machine path
    (module docstring)."""
    if kin is None:
        kin = inverse_kinematics(params, poses)
    n = kin.size
    wE = as_wrench(wrench, n)
    m = machine(params)
    path = deflect_path(m, [Pose(np.array(r)) for r in kin.r], wE)
    k_limbs = list(m.load_groups).index("limbs")
    kin_q = kinematics(m, path.q)
    w_gl = equivalent_wrench(m, path.q, -kin_q.g_groups[:, k_limbs], kin_q)
    lumped = deflect_path(m, wrench=w_gl, qs=path.q, gravity=0.0)

    def mapped(src: dict[str, np.ndarray], lump: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {"external": src["external"], "gravity_platform": src["gravity/platform"],
                "gravity_limbs_lumped": lump["external"], "gravity_limbs_distributed": src["gravity/limbs"] - lump["external"]}

    parts = mapped(path.parts, lumped.parts)
    spring_parts = {b: mapped(path.block_shares[b], lumped.block_shares[b]) for b in path.block_shares}
    zero = np.zeros((n, 6))
    group_parts = {g: mapped({p: path.group_shares[g].get(p, zero) for p in ("external", "gravity/platform", "gravity/limbs")},
                             {"external": lumped.group_shares[g].get("external", zero)})
                   for g in path.group_shares}
    assert tuple(parts) == PARTS
    return PinDeflection(kin=kin, springs="lumped", compliance=path.compliance, parts=parts, wrench_limbs=w_gl,
                         group_parts=group_parts, spring_parts=spring_parts, left_out=dict(selfweight.LEFT_OUT))

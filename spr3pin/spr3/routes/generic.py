"""The lumped Pinocchio route of the 3-SPR (the ``pinocchio`` model) on the generic machine path.

The machine is the 3-SPR's own files (:mod:`spr3pin.spr3.machine_files`: the URDF with the y_4 joints, its
closures, the lumped springs as terms of one 2x2 compliance block per limb), written with every number to the
double (``exact``, not the committed files' 12 digits: the closed-form start then satisfies the closures to
round-off and no pose takes a Newton step) and loaded once per parameter set, and its statics :func:`spr3pin.closedloop.machine_path.deflect_path` along the poses, each pose's assembly
started from the closed-form inverse kinematics (:func:`seeds`, the tree's joint values by name; the
generic layer takes them as ``starts`` and knows no machine). The result is a :class:`~.result.PinDeflection`
with the route's part names (Eqs. 21-22), mapped from the generic load parts:

* ``external`` and ``gravity_platform``: the parts ``external`` and ``gravity/platform``;
* ``gravity_limbs_lumped``: the limbs' weight reduced to the tool (a ``reduced`` part of the path,
  :data:`LUMPED`): the equivalent wrench at P, w = (J_f Z)^-T Z^T tau_limbs with Z spanning ker Jc, which is
  the route's (J_f G)^-T G^T tau_limbs for G = Z (Z_s)^-1 (the spring coordinates' choice cancels), applied
  as a wrench in the same statics;
* ``gravity_limbs_distributed``: ``gravity/limbs`` (with the springs' gravity rests: the self-weight sag)
  minus the lumped part; ``gravity/other`` (the S-joint links, whose weight does no work) is left out, as the
  route leaves it out (round-off).

Shares per spring block (``lumped/limb<i>``) and per component group are the path's unit-load shares of the
same parts. Its checks: every field equal to the in-code route's (:mod:`.oracle`, the same springs on models
built in code, per pose) to 1e-10 (tests/spr3/routes/test_generic.py), the closed form to 1e-8
(tests/spr3/routes/test_lumped.py). The route that was built beside it on the 3-SPR's own URDF model
(coordinate statics in the six spring coordinates) is retired; :mod:`.lumped` keeps that model for the modes,
the per-pose model (:func:`.lumped.pose_model`) and the non-linear statics.
"""

from __future__ import annotations

import tempfile
import threading
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ...closedloop import description
from ...closedloop.machine import Pose
from ...closedloop.machine_path import MachineKinematics, deflect_path
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..robot import joint_values
from ..twists import PARTS, as_wrench
from . import selfweight
from .result import PinDeflection

__all__ = ["LUMPED", "clear_cache", "deflect", "machine", "seeds"]


def machine(params: Params) -> description.Machine:
    """The 3-SPR's lumped machine files of ``params`` loaded (cached per parameter set and thread: a Machine's
    ``pin.Data`` are work space)."""
    return _machine(params, threading.get_ident())


def clear_cache() -> None:
    """Forget the loaded machines (e.g. to time a fresh load)."""
    _machine.cache_clear()


@lru_cache(maxsize=8)
def _machine(params: Params, thread: int) -> description.Machine:
    from .. import machine_files

    with tempfile.TemporaryDirectory() as d:
        machine_files.write(params, Path(d), exact=True)
        return description.load(Path(d))


def seeds(m: description.Machine, params: Params, kin: Kinematics) -> np.ndarray:
    """(N, nq) the closed-form configurations of the poses of ``kin`` in the files' model (the joints named as
    the tree's, :func:`spr3pin.spr3.robot.joint_values`; the y_4 joints 0): the assembly's starts."""
    Q = np.tile(pin.neutral(m.model), (kin.size, 1))
    for name, v in joint_values(params, kin).items():
        Q[:, m.model.idx_qs[m.model.getJointId(name)]] = v
    return Q


#: The part of the limbs' weight reduced to an equivalent wrench at the tool (module docstring).
LUMPED = "gravity/limbs/lumped"


def deflect(params: Params, poses: ArrayLike | None = None, wrench: ArrayLike | None = None, *,
            kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The lumped route's :class:`~.result.PinDeflection` at N poses computed on the generic machine path
    (module docstring): one statics, the assembly started from the closed-form inverse kinematics, the limbs'
    weight reduced to the tool one of its parts."""
    if kin is None:
        kin = inverse_kinematics(params, poses)
    n = kin.size
    wE = as_wrench(wrench, n)
    m = machine(params)
    k_limbs = list(m.load_groups).index("limbs")

    def lumped(k: MachineKinematics) -> dict[str, np.ndarray]:
        return {LUMPED: -k.g_groups[:, k_limbs]}

    path = deflect_path(m, [Pose(np.array(r)) for r in kin.r], wE, starts=seeds(m, params, kin), reduced=lumped,
                        progress=progress)

    def mapped(src: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {"external": src["external"], "gravity_platform": src["gravity/platform"],
                "gravity_limbs_lumped": src[LUMPED], "gravity_limbs_distributed": src["gravity/limbs"] - src[LUMPED]}

    parts = mapped(path.parts)
    spring_parts = {b: mapped(path.block_shares[b]) for b in path.block_shares}
    zero = np.zeros((n, 6))
    group_parts = {g: mapped({p: path.group_shares[g].get(p, zero) for p in ("external", "gravity/platform", "gravity/limbs", LUMPED)})
                   for g in path.group_shares}
    assert tuple(parts) == PARTS
    return PinDeflection(kin=kin, springs="lumped", compliance=path.compliance, parts=parts, wrench_limbs=path.wrenches[LUMPED],
                         group_parts=group_parts, spring_parts=spring_parts, left_out=dict(selfweight.LEFT_OUT))

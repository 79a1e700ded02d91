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
from ..robot import LIMBS, joint_name, joint_values
from ..twists import PARTS, as_wrench
from . import selfweight
from .result import PinDeflection

__all__ = ["LUMPED", "clear_cache", "component_deflect", "deflect", "machine", "seeds"]


def machine(params: Params, springs: str = "lumped", segments: int = 20) -> description.Machine:
    """The 3-SPR's machine files of ``params`` loaded: the lumped ones, or the component ones with limb beams of
    ``segments`` pieces (cached per parameter set, springs, segments and thread: a Machine's ``pin.Data`` and, for
    the component files, its model (the beams laid out per pose) are work space)."""
    return _machine(params, springs, int(segments) if springs == "component" else 0, threading.get_ident())


def clear_cache() -> None:
    """Forget the loaded machines (e.g. to time a fresh load)."""
    _machine.cache_clear()


@lru_cache(maxsize=8)
def _machine(params: Params, springs: str, segments: int, thread: int) -> description.Machine:
    from .. import machine_files

    with tempfile.TemporaryDirectory() as d:
        if springs == "component":
            machine_files.write_component(params, Path(d), segments, exact=True)
        else:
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
    return _deflect(params, "lumped", 0, poses, wrench, kin, progress)


def component_deflect(params: Params, poses: ArrayLike | None = None, wrench: ArrayLike | None = None, *, segments: int = 20,
                      kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The component route (the ``pinocchio-component`` model) on the generic machine path: the component machine
    files (:func:`spr3pin.spr3.machine_files.component_files`, the limb bodies beams along the P joints laid out per
    pose), the same parts as :func:`deflect`, the limbs' weight reduced to the tool on the lumped coordinates alone
    (the P joints and the y_4 springs free, every other spring held: the route's equivalent wrench at P)."""
    from .component import check_segments, left_out

    check_segments(segments)
    return _deflect(params, "component", int(segments), poses, wrench, kin, progress, left_out(params))


def _deflect(params: Params, springs: str, segments: int, poses: ArrayLike | None, wrench: ArrayLike | None,
             kin: Kinematics | None, progress: bool, left: dict[str, str] | None = None) -> PinDeflection:
    if kin is None:
        kin = inverse_kinematics(params, poses)
    n = kin.size
    wE = as_wrench(wrench, n)
    m = machine(params, springs, segments or 20)
    groups = list(m.load_groups)
    k_limbs, k_platform = groups.index("limbs"), groups.index("platform")
    free = None
    if springs == "component":  # the lumped coordinates: the P joints and the y4 springs
        free = [m.v_index(jn) for i in LIMBS for jn in (joint_name(i, "p"), f"limb{i}_y4")]

    def lumped(k: MachineKinematics) -> dict[str, np.ndarray]:
        if springs == "component":  # all the weight but the platform's (the pieces of the beams included)
            return {LUMPED: -(k.g - k.g_groups[:, k_platform])}
        return {LUMPED: -k.g_groups[:, k_limbs]}

    rest = f"{LUMPED}/remainder"
    wanted = ("external", "gravity/platform", LUMPED) + ((rest,) if springs == "component" else ("gravity/limbs",))
    path = deflect_path(m, [Pose(np.array(r)) for r in kin.r], wE, starts=seeds(m, params, kin), reduced=lumped,
                        reduced_free=free, remainders=springs == "component", shares=wanted, progress=progress)

    def mapped(src: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        # the component files carry no gravity rest: the limbs' sag is the remainder of their weight, solved as one load
        dist = src[rest] if springs == "component" else src["gravity/limbs"] - src[LUMPED]
        return {"external": src["external"], "gravity_platform": src["gravity/platform"],
                "gravity_limbs_lumped": src[LUMPED], "gravity_limbs_distributed": dist}

    parts = mapped(path.parts)
    spring_parts = {b: mapped(path.block_shares[b]) for b in path.block_shares}
    zero = np.zeros((n, 6))
    group_parts = {g: mapped({p: path.group_shares[g].get(p, zero) for p in wanted})
                   for g in path.group_shares}
    assert tuple(parts) == PARTS
    return PinDeflection(kin=kin, springs=springs, compliance=path.compliance, parts=parts, wrench_limbs=path.wrenches[LUMPED],
                         group_parts=group_parts, spring_parts=spring_parts,
                         left_out=dict(selfweight.LEFT_OUT) if left is None else left)

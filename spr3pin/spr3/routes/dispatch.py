"""The batched entry points of the 3-SPR's Pinocchio routes.

:func:`pinocchio_deflect` runs the springs on the URDF model (linear statics, batched): the lumped ones on the
3-SPR's lumped machine files, the component ones on its component machine files, both on the generic machine
path (:mod:`.generic`). :func:`nonlinear_deflect` solves the geometrically
non-linear equilibrium of one pose on the same URDF models (:func:`pose_model`). The independent oracle of
both, the same models built in code, is :mod:`.oracle`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ...closedloop import statics as cp
from ...errors import InputError
from ..kinematics import Kinematics, inverse_kinematics
from ..params import Params
from ..twists import as_wrench
from . import component, generic, lumped
from .kinds import SpringKind, check_springs
from .result import PinDeflection, PoseSpringModel

__all__ = ["NonlinearDeflection", "nonlinear_deflect", "pinocchio_deflect", "pose_model"]


def pinocchio_deflect(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, springs: SpringKind = "lumped",
                      segments: int = 20, kin: Kinematics | None = None, progress: bool = False) -> PinDeflection:
    """The Pinocchio route (batched entry point): deflection of P at one pose (3,) or N poses (N, 3) under
    gravity and an external wrench at P in {R} (6,) or (N, 6), with the ``springs`` specification.

    ``"lumped"``: the generic machine path on the 3-SPR's lumped files (:mod:`spr3pin.spr3.routes.generic`, fast);
    ``"component"``: the same path on the 3-SPR's component files (:func:`spr3pin.spr3.routes.generic.component_deflect`:
    the limb bodies beams along the P joints, laid out per pose by the loader). The per-pose URDF
    (:func:`spr3pin.spr3.routes.component.oracle_deflect`) and the in-code models (:mod:`.oracle`) are their test oracles.
    Parts named as in :func:`spr3pin.paper.deflect`: $t,E, $t,GP, $t,GL' (the response to the limbs'
    weight as the equivalent wrench at P) and $t,GL'' (the rest of the limbs' weight response: the self-weight
    sag of the limbs, as the y4 springs' rest deflection for ``lumped``, from the beams for ``component``).
    """
    segments = check_springs(springs, segments)
    if springs == "lumped":
        return generic.deflect(params, poses, wrench, kin=kin, progress=progress)
    return generic.component_deflect(params, poses, wrench, segments=segments, kin=kin, progress=progress)


@dataclass(frozen=True)
class NonlinearDeflection:
    """The geometrically non-linear equilibrium of one pose next to the linear statics of the same model.

    ``twist``: [p - p0; log3(R R0^T)] of the tool frame at the non-linear equilibrium, relative to the
    nominal (rigid) assembly at the pose, {R} axes; ``linear``: J_f dq of the linear statics of the same
    model and loads (the paper's small-deflection model, $t of Eq. 21 for these springs).
    """

    pose: np.ndarray  # (3,) the nominal position of P (m)
    springs: str
    segments: int | None  # beam segments per limb body (component springs), else None
    gravity_scale: float
    wrench: np.ndarray  # (6,) the external wrench at P, {R} (N, N m)
    twist: np.ndarray  # (6,) non-linear total twist (m, rad)
    linear: np.ndarray  # (6,) linear total twist of the same model (m, rad)
    steps: int  # load steps
    iterations: int  # Newton iterations over all the steps
    step_iterations: tuple[int, ...]  # Newton iterations of each load step
    residual: float  # final max |force residual| (N, N m) and |closure residual| (m, rad)
    q0: np.ndarray  # (nq,) the nominal assembly (springs at rest)
    q: np.ndarray  # (nq,) the non-linear equilibrium configuration

    @property
    def difference(self) -> np.ndarray:
        """(6,) non-linear minus linear twist."""
        return self.twist - self.linear

    @property
    def relative_gap(self) -> float:
        """max |t_nl - t_lin| / max |t_lin| over the six components (m and rad together, as in
        docs/compliance_tables.md); 0 when both vanish."""
        d, s = np.abs(self.difference).max(), np.abs(self.linear).max()
        return float(d / s) if s > 0 else (0.0 if d == 0 else float("inf"))


def pose_model(params: Params, kin: Kinematics, idx: int = 0, springs: SpringKind = "lumped",
               segments: int = 20) -> PoseSpringModel:
    """The URDF model of pose ``idx`` with the ``springs`` specification, assembled (q0):
    :func:`spr3pin.spr3.routes.lumped.pose_model` or :func:`spr3pin.spr3.routes.component.pose_model` (the URDF written for the pose)."""
    segments = check_springs(springs, segments)
    if springs == "lumped":
        return lumped.pose_model(params, kin, idx)
    return component.pose_model(params, kin, idx, segments)


def nonlinear_deflect(params: Params, pose: ArrayLike, wrench: ArrayLike | None = None, *, springs: SpringKind = "lumped",
                      segments: int = 20, gravity_scale: float = 1.0, steps: int = 10,
                      kin: Kinematics | None = None) -> NonlinearDeflection:
    """The geometrically non-linear equilibrium of P at one pose (3,) on the URDF spring model
    (:func:`pose_model`) under ``gravity_scale`` x gravity and the wrench at P (6,), world-fixed (dead loads),
    by load stepping (``steps`` equal increments) with Newton on the full Pinocchio geometry
    (:func:`spr3pin.closedloop.statics.nonlinear_statics`: K (q ⊖ q0) + s g(q) - s J_f(q)^T w + Jc(q)^T lam = 0,
    closures r(q) = 0), with the linear statics of the same model (:func:`spr3pin.closedloop.statics.prepare`:
    K dq = -g(q0) + J_f(q0)^T w projected on the closures, the paper's model) for comparison.
    MechanismError if a load step does not converge (too large a load for the steps)."""
    g = float(gravity_scale)
    if not np.isfinite(g):
        raise InputError(f"the gravity scale must be finite, not {gravity_scale}")
    if int(steps) != steps or steps < 1:
        raise InputError(f"the load needs at least one step, not {steps}")
    if kin is None:
        kin = inverse_kinematics(params, pose)
    if kin.size != 1:
        raise InputError(f"the non-linear equilibrium is computed at one pose, not {kin.size}")
    w = as_wrench(wrench, 1)[0]
    sm = pose_model(params, kin, 0, springs, segments)
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, data=sm.data)
    lin = ls.respond(w, g).twist
    nl = cp.nonlinear_statics(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame, wrench=w, gravity=g,
                              steps=int(steps))
    return NonlinearDeflection(pose=np.array(kin.r[0]), springs=springs,
                               segments=int(segments) if springs == "component" else None, gravity_scale=g,
                               wrench=w, twist=nl.twist, linear=lin, steps=int(steps), iterations=nl.iterations,
                               step_iterations=nl.step_iterations, residual=nl.residual,
                               q0=np.array(sm.q0), q=np.array(nl.q))

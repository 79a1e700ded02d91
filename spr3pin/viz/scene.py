"""The 3-SPR in the Meshcat scene of :mod:`spr3pin.closedloop.scene`: nominal and (magnified) deflected
mechanism, with loads and deflection.

What is drawn (all in the base frame {R}; the scene is turned so that "up", -g, is up on screen):

* the nominal robot (its URDF colours) at the configuration ``q_nominal``;
* the deflected robot, a transparent red ghost (a second ``pinocchio.visualize.MeshcatVisualizer`` on
  copied models, root node ``deflected``), with the deflection magnified by a scale S;
* arrows (cylinder + cone; WebGL lines are 1 px): the external force at P, the external moment at P
  (double head), the weight m g of every heavy body at its centre of mass (read from the Pinocchio
  model's inertias: the platform's G0 and the limb bodies' G_i for the 3-SPR), and the magnified
  deflection of P;
* an optional transparent cylinder (the task workspace) and a text label (a PNG texture, so that it
  survives in the static HTML page) with the pose, the scale and the deflection in mm and µrad.

Magnified deflected pose. Two ghosts (``spr3_scene(..., ghost=...)``):

* ``"compliant"`` (default): the URDF with the lumped route's virtual prismatic joints along y_4 at B_i
  (:func:`spr3pin.spr3.routes.lumped.y4_joints`). The platform twist $t (closed form, Eq. 21) gives the joint-space
  deflection rho_t = J $t (Eqs. 14-15): along z_4 on the actuators, along y_4 on the virtual joints
  (:func:`spring_deflection`); magnified by S and set on those joints, the passive S and R joints then
  re-close the loops (:func:`joint_deflection_configuration`). To first order the ghost shows the whole
  twist, rotation included (tested at S = 1 to 2e-4); at a large S the magnified motion is no longer
  small, and the label prints what the ghost shows next to the twist (at configuration (1), x200: 132.7
  against 130.4 urad about x).
* ``"rigid"``: the rigid URDF, by a prioritized Gauss-Newton solve from the nominal configuration:
  (1) the loop closures exactly, (2) the tool position P' = P + S dp exactly, (3) the orientation
  exp(S [dth]x) R as well as the remaining freedom allows; the rigid 3-SPR has three freedoms, all used by
  P', so its orientation is the rigid mechanism's at P' (218 against 130 urad at configuration (1)).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..closedloop.elements import AUX_MASS
from ..closedloop.scene import Cylinder, Scene, SceneModel, build_scene, fmt_vec
from ..closedloop.writers import urdf_text
from ..errors import InputError
from ..registry import get_model
from ..spr3 import model as model_mod
from ..spr3 import robot as robot_mod
from ..spr3.kinematics import inverse_kinematics, jacobian
from ..spr3.params import Params, paper_params
from ..spr3.routes.lumped import y4_joints

__all__ = ["MODE_FRAMES", "mode_scene", "spr3_robot", "spr3_scene", "spring_deflection", "workspace_cylinder"]


def spr3_robot(params: Params | None = None, *, compliant: bool = False) -> tuple[SceneModel, model_mod.Spr3Model]:
    """The 3-SPR of :mod:`spr3pin.spr3.robot` / :mod:`spr3pin.spr3.model` as a :class:`SceneModel`, and its ``Spr3Model``.

    ``compliant=False``: the rigid URDF; the solver moves the actuated and passive joints.
    ``compliant=True``: the URDF with the lumped route's virtual prismatic joints along y_4 at B_i
    (:func:`spr3pin.spr3.routes.lumped.y4_joints`); the solver moves the passive joints only, so that a joint-space
    deflection set on the actuators and the y_4 joints is kept while the loops are re-closed."""
    params = params or paper_params()
    extra = y4_joints(params) if compliant else ()
    m = model_mod.build(params, extra=extra, aux_mass=AUX_MASS)  # weights: the platform as one body
    visual = pin.buildGeomFromUrdfString(m.model, urdf_text(robot_mod.build_robot(params, extra=extra)), pin.GeometryType.VISUAL)
    free = np.sort(m.passive) if compliant else np.sort(np.concatenate([m.act, m.passive]))
    robot = SceneModel(model=m.model, visual_model=visual, tool_frame=robot_mod.TOOL_FRAME, constraints=tuple(m.constraints), free=free, name="3-SPR")
    return robot, m


def spring_deflection(robot_model: SceneModel, kin_twist: np.ndarray, J: np.ndarray) -> np.ndarray:
    """(nv,) the joint-space deflection of the compliant 3-SPR model for the platform twist ``kin_twist``
    at P: rho_t = J $t (Eqs. 14-15), the displacements at B_i along z_4 (on the actuators ``limb<i>_p``)
    and y_4 (on the virtual joints ``limb<i>_y4``); the passive joints are left to the loop closure."""
    model = robot_model.model
    rho = np.asarray(J, float) @ np.asarray(kin_twist, float)
    dv = np.zeros(model.nv)
    for i in range(3):
        dv[model.joints[model.getJointId(f"limb{i + 1}_p")].idx_v] = rho[i]
        dv[model.joints[model.getJointId(f"limb{i + 1}_y4")].idx_v] = rho[3 + i]
    return dv


def workspace_cylinder(params: Params) -> Cylinder:
    """The task workspace (Table 1): radius R, height h, axis z from z = H, centred at (0, -f)."""
    w = params.workspace
    return Cylinder("workspace", np.array([0.0, -w.f, w.H + w.h / 2]), np.array([0.0, 0.0, 1.0]), w.R, w.h)


def spr3_scene(
    params: Params | None, pose: ArrayLike, wrench: ArrayLike | None = None, *, scale: float | None = None,
    title: str | None = None, ghost: str = "compliant", model: str = "paper",
) -> Scene:
    """The 3-SPR at P = ``pose`` under gravity and the external ``wrench`` at P: the nominal assembly
    (:func:`spr3pin.spr3.model.assemble`) and the ghost for the total twist of the registered deflection
    ``model`` (default ``"paper"``: ``spr3pin.paper.deflect(params, pose, wrench).total``, Eq. 21), magnified.

    ``ghost="compliant"`` (default): the joint-space deflection rho_t = J $t on the actuators and on
    virtual y_4 joints at B_i (:func:`spring_deflection`), magnified, loops re-closed by the passive
    joints: the ghost shows the whole twist, rotation included (to first order in the magnified
    deflection; the label prints what it shows). ``ghost="rigid"``: the rigid URDF through P + S dp."""
    if ghost not in ("compliant", "rigid"):
        raise InputError(f"ghost must be 'compliant' or 'rigid', not {ghost!r}")
    fun = get_model(model)
    params = params or paper_params()
    r = np.asarray(pose, float)
    total = np.asarray(fun(params, r.reshape(1, 3), wrench), dtype=np.float64)[0]
    robot, m = spr3_robot(params, compliant=ghost == "compliant")
    q0 = model_mod.assemble(m, r)
    dv = spring_deflection(robot, total, jacobian(inverse_kinematics(params, r))[0]) if ghost == "compliant" else None
    w = None if wrench is None else np.asarray(wrench, float)
    wtxt = "no external wrench" if w is None or not np.any(w) else (
        f"wrench at P: F = {fmt_vec(w[:3], 1.0, '{:.4g}')} N, M = {fmt_vec(w[3:], 1.0, '{:.4g}')} N m")
    what = "closed form, Eq. 21" if model == "paper" else f"model {model}"
    return build_scene(
        robot, q0, total, wrench=w, scale=scale, cylinders=(workspace_cylinder(params),),
        title=title or f"3-SPR under gravity + external wrench ({what})", extra_label=(wtxt,),
        joint_deflection=dv,
    )




#: Keyframes per period of a mode animation.
MODE_FRAMES = 24


def mode_scene(params: Params | None, pose: ArrayLike, mode: int, *, scale: float | None = None,
               frames: int = MODE_FRAMES) -> Scene:
    """The 3-SPR at P = ``pose`` with mode ``mode`` (1-based) of the lumped springs
    (:func:`spr3pin.spr3.modes.lumped_modes`): the ghost at the peak S dq_k of the joint-space shape (unit
    modal mass, magnified by S; loops re-closed by the passive joints) and an animation of one period,
    S sin(2 pi j / frames) dq_k, j = 0..frames-1, played in a loop at one period per second."""
    import dataclasses

    from ..closedloop.scene import joint_deflection_configuration
    from ..spr3.components import GROUPS
    from ..spr3.modes import lumped_modes

    params = params or paper_params()
    if isinstance(mode, bool) or int(mode) != mode or not 1 <= mode <= 6:
        raise InputError(f"the lumped springs have modes 1 to 6, not {mode}")
    if isinstance(frames, bool) or int(frames) != frames or frames < 4:
        raise InputError(f"a mode animation needs at least 4 frames, not {frames}")
    k = int(mode) - 1
    r = np.asarray(pose, float)
    robot, m = spr3_robot(params, compliant=True)
    mm = lumped_modes(params, r.reshape(1, 3), None)
    md = mm.modes
    if md.shapes.shape[1] != m.model.nv:
        raise InputError("the scene model and the lumped model differ")  # pragma: no cover - same tree by construction
    q0 = model_mod.assemble(m, r)
    dq, t = md.shapes[0, :, k], md.twist[0, :, k]
    shares = ", ".join(f"{g} {100 * mm.groups[g][0, k]:.0f} %" for g in GROUPS)
    meff = md.effective_mass[0, :, k]
    scene = build_scene(
        robot, q0, t, scale=scale, cylinders=(workspace_cylinder(params),), joint_deflection=dq,
        title=f"3-SPR mode {mode}: f = {md.frequency[0, k]:.3f} Hz (lumped springs, unit modal mass x S)",
        extra_label=(f"strain energy: {shares}", f"effective mass x, y, z: {fmt_vec(meff, 1.0, '{:.1f}')} kg"), loads=False,
    )
    S = scene.scale
    anim = tuple(joint_deflection_configuration(robot, q0, dq, S * np.sin(2 * np.pi * j / frames)).q for j in range(frames))
    return dataclasses.replace(scene, animation=anim, fps=int(frames))

"""A machine from files in the generic Meshcat scene (:mod:`spr3pin.closedloop.scene`): the nominal machine at
the tool pose and, as the red ghost, the machine deflected under gravity and the external wrench by the linear
statics of its springs file (:func:`spr3pin.closedloop.machine.deflect`), magnified.

The ghost carries the joint deflection dq of the statics, magnified, on the spring joints; the free passive
joints (those in no spring block) re-close the loops (:func:`spr3pin.closedloop.scene.joint_deflection_configuration`),
so it shows the whole twist, head included, to first order in the magnified deflection.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..closedloop.description import Machine
from ..closedloop.machine import Pose, deflect
from ..closedloop.scene import Cylinder, Scene, SceneModel, build_scene, fmt_vec
from ..closedloop.urdfload import build_geometry

__all__ = ["machine_scene", "scene_model"]


def scene_model(m: Machine) -> SceneModel:
    """The machine as a :class:`SceneModel`: URDF visuals, closures, the tool frame; the solver moves the
    joints in no spring block."""
    visual = build_geometry(m.model, m.files["urdf"], pin.GeometryType.VISUAL)
    sprung = {i for b in m.blocks for i in b.idx}
    free = np.array([i for i in range(m.nv) if i not in sprung], int)
    return SceneModel(model=m.model, visual_model=visual, tool_frame=m.tool_frame, constraints=tuple(m.constraints),
                      free=free, name=m.name)


def machine_scene(m: Machine, pose: Pose, wrench: Sequence[float] | None = None, *, scale: float | None = None,
                  title: str | None = None) -> Scene:
    """The scene of the module docstring at ``pose``."""
    d = deflect(m, pose, wrench)
    robot = scene_model(m)
    w = None if wrench is None else np.asarray(wrench, float)
    ws = m.workspace
    cyl = () if ws is None else (Cylinder("workspace", ws.centre, ws.axis, ws.radius, ws.height),)
    wtxt = "no external wrench" if w is None or not np.any(w) else (
        f"wrench at the tool: F = {fmt_vec(w[:3], 1.0, '{:.4g}')} N, M = {fmt_vec(w[3:], 1.0, '{:.4g}')} N m")
    return build_scene(robot, d.q, d.parts["total"], wrench=w, scale=scale, cylinders=cyl,
                       title=title or f"{m.name} under gravity + external wrench (springs of {m.files['springs'].name})",
                       extra_label=(wtxt, *((d.resolved,) if d.resolved else ())), joint_deflection=d.dq["total"])

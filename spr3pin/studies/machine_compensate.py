"""Deflection compensation of a machine from files (any :class:`~spr3pin.closedloop.description.Machine`).

The actuated joints are commanded so that the *deflected* tool lands on the target. Without a tool axis
(a 3-axis machine such as the 3-SPR, or orientation joints held) only the tool position is corrected:
command p_c with p_c + dp(q_c) = p*, the rotation follows. With a tool axis (a 5-axis machine: three limbs
and two head axes) the axis direction is corrected too: command (p_c, a_c) with

    p_c + dp(q_c) = p*,   exp([dtheta(q_c)]) a_c = a*,

solved by the fixed point p_c <- p* - dp(q_c), a_c <- exp(-[dtheta(q_c)]) a* (each step one assembly,
:func:`spr3pin.closedloop.machine.assemble`, and one linear statics, :func:`~spr3pin.closedloop.machine.deflect`;
it contracts by |d t / d q| ~ 1e-4 per step). What is left is the rotation of the deflected tool frame
from the target's, log3(exp([dtheta_c]) R_c R*^T): with five actuators only its component about the tool
axis, which does not matter for milling.

With a full orientation (a 6-axis machine such as the Gough-Stewart platform: six actuators and three
rotations of the tool at a fixed position) the whole pose is corrected: command (p_c, R_c) with

    p_c + dp(q_c) = p*,   exp([dtheta(q_c)]) R_c = R*,

by the same fixed point, R_c <- exp(-[dtheta(q_c)]) R*, each step assembling the full pose
(:func:`spr3pin.closedloop.machine.assemble` with ``Pose.rotation``); R* is the target's orientation, or,
when the target gives none, the orientation the uncompensated command assembles to. Nothing is left but
round-off. Which of the three applies: a target with a rotation -> 6 axes (refused on a machine that cannot
turn its tool three ways at a fixed position); with an axis -> 5; neither -> 6 on a machine with at least
six actuators and three orientation freedoms, else 3 (the position only).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..closedloop.description import Machine
from ..closedloop.machine import Pose, assemble, assemble_pose, deflect, free_joints, orientation_mobility, tool_placement
from ..errors import InputError

__all__ = ["MachineCompensation", "compensate"]


@dataclass(frozen=True)
class MachineCompensation:
    """The compensation of one target pose (SI units)."""

    target: Pose
    q_target: np.ndarray  # configuration that commands the target (uncompensated)
    q_command: np.ndarray  # corrected configuration
    twist_uncompensated: np.ndarray  # (6,) deflection at the target command
    twist_command: np.ndarray  # (6,) deflection at the corrected command
    residual_translation: np.ndarray  # (3,) deflected tool position - target
    rotation_uncompensated: np.ndarray  # (3,) rotation vector of the deflected tool frame from the target's
    residual_rotation: np.ndarray  # (3,) the same after compensation
    tool_axis: np.ndarray  # (3,) the target tool axis in the world
    iterations: int
    history: tuple[float, ...]  # max |residual| (m, rad) per step
    corrected_axes: int = 3  # 3: the tool position; 5: and the tool axis; 6: position and orientation
    resolved: str = ""  # how the target's open orientation freedoms were set (closedloop.machine.Assembled)

    def dq(self, m: Machine) -> dict[str, float]:
        """Actuated joint corrections (m or rad; tangent-space difference, revolute angles wrapped)."""
        dv = np.array(pin.difference(m.model, self.q_target, self.q_command))
        for j in range(1, m.model.njoints):
            if m.model.joints[j].shortname().startswith("JointModelR") and m.model.joints[j].nv == 1:
                i = m.model.idx_vs[j]
                dv[i] = (dv[i] + np.pi) % (2 * np.pi) - np.pi
        return {n: float(dv[i]) for n, i in zip(m.actuated, m.act)}

    @property
    def residual_about_axis(self) -> float:
        """The rotation left about the tool axis (rad)."""
        return float(self.residual_rotation @ self.tool_axis)

    @property
    def residual_off_axis(self) -> float:
        """The norm of the rotation left normal to the tool axis (rad)."""
        r = self.residual_rotation
        return float(np.linalg.norm(r - (r @ self.tool_axis) * self.tool_axis))


def compensate(m: Machine, target: Pose, wrench: Sequence[float] | None = None, *, tol: float = 1e-13,
               max_iter: int = 20) -> MachineCompensation:
    """The compensation of the module docstring (the tool axis is corrected when ``target.axis`` is given, the
    whole orientation when ``target.rotation`` is, or on a 6-axis machine when neither is)."""
    full = target.rotation is not None
    if full or target.axis is None:
        six = len(m.act) >= 6 and orientation_mobility(m, free_joints(m, True)) == 3
        if full and not six:
            raise InputError(f"{m.name}: a full orientation is compensated by a machine with six actuators and three "
                             "rotations of the tool at a fixed position; give the tool axis (--axis) instead")
        full = six
    a_t = assemble_pose(m, target)
    q_t = a_t.q
    M_t = tool_placement(m, q_t)
    t0 = deflect(m, q=q_t, wrench=wrench).parts["total"]
    axis = M_t.rotation @ m.tool_axis if target.axis is None else target.axis
    R_t = np.array(M_t.rotation) if target.rotation is None else np.asarray(target.rotation, float)
    q, t = q_t, t0
    history: list[float] = []
    for it in range(1, max_iter + 1):
        p_c = target.position - t[:3]
        if full:
            command = Pose(p_c, rotation=np.array(pin.exp3(-t[3:])) @ R_t)
        else:
            command = Pose(p_c, None if target.axis is None else pin.exp3(-t[3:]) @ target.axis)
        q = assemble(m, command, q0=q)
        t = deflect(m, q=q, wrench=wrench).parts["total"]
        M = tool_placement(m, q)
        err_p = M.translation + t[:3] - target.position
        err = float(np.abs(err_p).max())
        if full:
            err = max(err, float(np.abs(pin.log3(pin.exp3(t[3:]) @ M.rotation @ R_t.T)).max()))
        elif target.axis is not None:
            err = max(err, float(np.abs(pin.exp3(t[3:]) @ M.rotation @ m.tool_axis - target.axis).max()))
        history.append(err)
        if err < tol or (it > 2 and err >= history[-2]):
            break
    else:
        raise InputError(f"compensation did not converge in {max_iter} steps (residual {history[-1]:.3g})")
    M = tool_placement(m, q)
    return MachineCompensation(
        target=target, q_target=q_t, q_command=q, twist_uncompensated=t0, twist_command=t,
        residual_translation=M.translation + t[:3] - target.position,
        rotation_uncompensated=pin.log3(pin.exp3(t0[3:]) @ M_t.rotation @ R_t.T),
        residual_rotation=pin.log3(pin.exp3(t[3:]) @ M.rotation @ R_t.T),
        tool_axis=axis, iterations=it, history=tuple(history),
        corrected_axes=6 if full else 5 if target.axis is not None else 3, resolved=a_t.resolved,
    )

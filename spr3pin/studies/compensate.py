"""Gravity-deflection compensation: actuator length corrections that put the *deflected* P on target.

Which three directions the actuators control. The 3-SPR has three DOF; its motion is parameterised by
the position r of P, with the orientation R(alpha(r), beta(r)) tied to r by the constraints of
Eqs. (5)-(6). A rigid-body (actuated) twist T = [v; w] at P is reciprocal to the three constraint
wrenches, Jc T = 0 (Eq. 12), and its translation v is free: the map from the motion space to P's
translation is one-to-one. So the actuators control exactly the three translations of P, and with them
the rotation they drag along (w = -M^-1 S v, M_i = (B_i - P) x s_5,i, S_i = s_5,i). The deflection's
rotation (and the parasitic rotation the correction itself causes) cannot be cancelled with three
actuators: it is reported as a residual.

The correction (on a deflection model that gives the small twist $t of P, the linear model): command
P at r_c so that r_c + dp(r_c) = r_target, dp the translation part of $t(r_c). Solved by the fixed
point r_c <- r_target - dp(r_c) with the closed-form inverse kinematics (Eqs. 2-8) at each shifted
target, iterated pose by pose until the residual |r_c + dp(r_c) - r_target| stops improving (it
contracts by the factor |d dp / dr| ~ 1e-4 per step, so a few steps reach round-off). The corrected
actuator lengths are q(r_c); the corrections dq = q(r_c) - q(r_target). First order:
dq = Ja [v; w] with v = -dp (:func:`linear_correction`).

Residual rotation: the deflected platform's orientation exp([dtheta(r_c)]) R(r_c) relative to the
target orientation R(r_target), as a rotation vector (without compensation it is dtheta(r_target)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..registry import DeflectionModel, closed_form
from ..spr3.kinematics import as_poses, inverse_kinematics, jacobian
from ..spr3.params import Params


@dataclass(frozen=True)
class Compensation:
    """Compensation of N target poses (SI units; arrays over poses)."""

    target: np.ndarray  # (N, 3) where P must be
    command: np.ndarray  # (N, 3) corrected commanded position of P
    q_target: np.ndarray  # (N, 3) limb lengths that command the target (uncompensated)
    q_command: np.ndarray  # (N, 3) corrected limb lengths
    twist_uncompensated: np.ndarray  # (N, 6) deflection twist when the target itself is commanded
    twist_command: np.ndarray  # (N, 6) deflection twist at the corrected command
    residual_translation: np.ndarray  # (N, 3) r_c + dp(r_c) - r_target
    rotation_uncompensated: np.ndarray  # (N, 3) rotation error without compensation (rotation vector)
    residual_rotation: np.ndarray  # (N, 3) rotation error left after compensation
    iterations: int
    history: np.ndarray  # (iterations,) max over poses of |residual translation| per step

    @property
    def dq(self) -> np.ndarray:
        """(N, 3) actuator length corrections q(r_c) - q(r_target) (m)."""
        return self.q_command - self.q_target


def rotation_error(R_actual: np.ndarray, R_target: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vector of R_actual R_target^T (in {R})."""
    return Rotation.from_matrix(np.einsum("nij,nkj->nik", R_actual, R_target)).as_rotvec()


def deflected_orientation(R: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """(N, 3, 3) exp([dtheta]) R: the orientation after the small rotation dtheta of the twist (in {R})."""
    return Rotation.from_rotvec(twist[:, 3:]).as_matrix() @ R


def compensate(
    params: Params, targets: object, wrench: object = None, *, model: DeflectionModel = closed_form, max_iter: int = 50
) -> Compensation:
    """Corrected commands for one target (3,) or a batch (N, 3) of P, under gravity and ``wrench``."""
    target, _ = as_poses(targets)
    kin_t = inverse_kinematics(params, target)
    tw_t = np.asarray(model(params, target, wrench), dtype=float)
    best_cmd, best_tw = target.copy(), tw_t.copy()
    res = target + tw_t[:, :3] - target
    best = np.linalg.norm(res, axis=1)
    history = [float(best.max())]
    cmd = target - tw_t[:, :3]
    it = 0
    for it in range(1, max_iter + 1):
        tw = np.asarray(model(params, cmd, wrench), dtype=float)
        res = cmd + tw[:, :3] - target
        nrm = np.linalg.norm(res, axis=1)
        better = nrm < best
        history.append(float(np.where(better, nrm, best).max()))
        if not better.any():
            break
        best_cmd[better], best_tw[better], best[better] = cmd[better], tw[better], nrm[better]
        if not (best > 0).any():
            break
        cmd = np.where(better[:, None], target - tw[:, :3], cmd)
    kin_c = inverse_kinematics(params, best_cmd)
    R_def = deflected_orientation(kin_c.R, best_tw)
    return Compensation(
        target=target,
        command=best_cmd,
        q_target=kin_t.q,
        q_command=kin_c.q,
        twist_uncompensated=tw_t,
        twist_command=best_tw,
        residual_translation=best_cmd + best_tw[:, :3] - target,
        rotation_uncompensated=rotation_error(deflected_orientation(kin_t.R, tw_t), kin_t.R),
        residual_rotation=rotation_error(R_def, kin_t.R),
        iterations=it,
        history=np.array(history),
    )


def motion_twist(params: Params, poses: object, v: np.ndarray) -> np.ndarray:
    """(N, 6) the rigid-body twist [v; w] of the platform whose P moves by v: Jc [v; w] = 0 (Eq. 12)."""
    kin = inverse_kinematics(params, poses)
    J = jacobian(kin)
    Jc = J[:, 3:, :]
    v = np.broadcast_to(np.asarray(v, dtype=float), kin.r.shape)
    w = np.linalg.solve(Jc[:, :, 3:], -np.einsum("nij,nj->ni", Jc[:, :, :3], v)[..., None])[..., 0]
    return np.concatenate([v, w], axis=1)


def linear_correction(params: Params, targets: object, twist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First-order compensation: (dq (N, 3), residual rotation (N, 3)) for the deflection ``twist``.

    The commanded motion is the rigid twist T = [-dp; w] (:func:`motion_twist`); dq = Ja T (Eq. 12)
    and the rotation left is dtheta + w.
    """
    kin = inverse_kinematics(params, targets)
    T = motion_twist(params, kin.r, -twist[:, :3])
    Ja = jacobian(kin)[:, :3, :]
    return np.einsum("nij,nj->ni", Ja, T), twist[:, 3:] + T[:, 3:]

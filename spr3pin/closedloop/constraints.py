"""Loop closures and frame kinematics of a closed-loop Pinocchio model, written once. Generic.

A closed-loop mechanism is a kinematic tree (``pin.Model``) plus closure constraints
(``pin.FrameAnchorConstraintModel`` 6D, ``pin.PointAnchorConstraintModel`` 3D): pairs of frames that
coincide in every assembled configuration. The closure residual r(q) stacks each constraint's position
error (6D: ``log6`` of the relative placement, [linear; angular]); Jc = dr/dv its Jacobian. Frame
Jacobians are LOCAL_WORLD_ALIGNED: twists [v of the frame origin; omega] in world axes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InputError

__all__ = ["calc_closures", "closure_jacobian", "closure_residual", "configuration", "frame_anchors", "frame_displacement", "frame_id", "frame_jacobian", "frame_placement", "null_space", "stacked_jacobian", "stacked_residual"]


def frame_id(model: pin.Model, frame: int | str) -> int:
    """The index of a frame given by name or index (InputError if unknown)."""
    if isinstance(frame, str):
        if not model.existFrame(frame):
            raise InputError(f"the model has no frame {frame!r}")
        return int(model.getFrameId(frame))
    if not 0 <= int(frame) < model.nframes:
        raise InputError(f"frame index {frame} outside 0..{model.nframes - 1}")
    return int(frame)


def frame_anchors(model: pin.Model, pairs: Sequence[Sequence[str]], kinds: Sequence[str]) -> list[Any]:
    """The 6D closure constraints of frame pairs [(frame A, frame B), ...] with kinds ["6d", ...]
    (the extended-URDF keys ``closed_loop`` and ``type``)."""
    out = []
    for (fa, fb), kind in zip(pairs, kinds):
        if str(kind).lower() != "6d":
            raise InputError(f"closure {fa}-{fb}: only 6d closures are supported, got {kind!r}")
        A, B = model.frames[frame_id(model, fa)], model.frames[frame_id(model, fb)]
        out.append(pin.FrameAnchorConstraintModel(model, A.parentJoint, A.placement, B.parentJoint, B.placement))
    return out


def configuration(model: pin.Model, q: Any) -> np.ndarray:
    """``q`` as the (nq,) float configuration of ``model``; :class:`InputError` of one line otherwise (Pinocchio's
    own error for a wrong size is a multi-line C++ message). The common case, a float array of the right size,
    is returned as is."""
    if isinstance(q, np.ndarray) and q.dtype == np.float64 and q.shape == (model.nq,):
        return q
    try:
        arr = np.asarray(q)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"entries of type {arr.dtype}")
        arr = arr.astype(float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"a configuration q must be {model.nq} real numbers ({exc})") from None
    if arr.shape != (model.nq,):
        raise InputError(f"a configuration q has {model.nq} values (the model's nq), got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("a configuration q must be finite")
    return arr


def calc_closures(model: pin.Model, data: pin.Data, q: np.ndarray, constraints: Sequence[Any],
                  datas: Sequence[Any] | None = None) -> list[Any]:
    """Forward kinematics, joint Jacobians and frame placements at q, then each constraint's calc;
    returns the constraint datas (``datas`` reused when given, e.g. a model's cached ones)."""
    pin.computeJointJacobians(model, data, configuration(model, q))
    pin.updateFramePlacements(model, data)
    cds = [cm.createData() for cm in constraints] if datas is None else list(datas)
    for cm, cd in zip(constraints, cds):
        cm.calc(model, data, cd)
    return cds


def stacked_residual(datas: Sequence[Any]) -> np.ndarray:
    """(nc,) the stacked position errors of calculated constraint datas (see :func:`calc_closures`)."""
    out = [np.array(cd.constraint_position_error).ravel() for cd in datas]
    return np.concatenate(out) if out else np.zeros(0)


def stacked_jacobian(model: pin.Model, data: pin.Data, constraints: Sequence[Any], datas: Sequence[Any]) -> np.ndarray:
    """(nc, nv) the stacked constraint Jacobians after :func:`calc_closures` (d residual = Jc dv)."""
    out = [np.array(cm.jacobian(model, data, cd)).reshape(-1, model.nv) for cm, cd in zip(constraints, datas)]
    return np.vstack(out) if out else np.zeros((0, model.nv))


def closure_residual(model: pin.Model, data: pin.Data, q: np.ndarray, constraints: Sequence[Any],
                     datas: Sequence[Any] | None = None) -> np.ndarray:
    """The stacked constraint position errors of the closures at q (runs the forward kinematics)."""
    return stacked_residual(calc_closures(model, data, q, constraints, datas))


def closure_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, constraints: Sequence[Any],
                     datas: Sequence[Any] | None = None) -> np.ndarray:
    """(nc, nv) stacked closure Jacobians at q (d residual = Jc dq)."""
    cds = calc_closures(model, data, q, constraints, datas)
    return stacked_jacobian(model, data, constraints, cds)


def world_jacobian(model: pin.Model, data: pin.Data, fid: int) -> np.ndarray:
    """(6, nv) Jacobian of frame ``fid`` in LOCAL_WORLD_ALIGNED from the joint Jacobians already in ``data``
    (after ``computeJointJacobians``): always two-dimensional (Pinocchio returns shape (6,) when nv = 1)."""
    return np.array(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)).reshape(6, model.nv)


def frame_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, fid: int) -> np.ndarray:
    """(6, nv) Jacobian of the frame in LOCAL_WORLD_ALIGNED: [v of its origin; omega], world axes."""
    pin.computeJointJacobians(model, data, configuration(model, q))
    pin.updateFramePlacements(model, data)
    return world_jacobian(model, data, fid)


def frame_placement(model: pin.Model, q: np.ndarray, fid: int, data: pin.Data | None = None) -> pin.SE3:
    """Placement of frame ``fid`` in the world at q (a copy)."""
    data = model.createData() if data is None else data
    pin.framesForwardKinematics(model, data, configuration(model, q))
    return pin.SE3(data.oMf[fid])


def frame_displacement(model: pin.Model, q0: np.ndarray, q: np.ndarray, fid: int) -> np.ndarray:
    """(6,) finite displacement of a frame from q0 to q: [p - p0; log3(R R0^T)], world axes."""
    M0, M = frame_placement(model, q0, fid), frame_placement(model, q, fid)
    return np.concatenate([M.translation - M0.translation, pin.log3(M.rotation @ M0.rotation.T)])


def null_space(A: np.ndarray, nv: int, rtol: float = 1e-10) -> np.ndarray:
    """(nv, nv - rank A) orthonormal basis of ker A by SVD (``scipy.linalg.null_space``: the rank counts the
    singular values above ``rtol`` times the largest)."""
    if A.shape[0] == 0:
        return np.eye(nv)
    from scipy.linalg import null_space as scipy_null_space

    return np.ascontiguousarray(scipy_null_space(A, rcond=rtol))

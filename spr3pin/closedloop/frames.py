"""A model re-expressed in one of its fixed frames: the frame the machine's numbers are given and reported in.

The shipped descriptions are z-up (REP-103: the URDF's world has gravity along -z, Pinocchio's, pybullet's
and MuJoCo's default), while a machine's numbers may belong to another frame fixed in the world, e.g. the
3-SPR's {R} of the paper (y up), the URDF frame ``paper_R``. :func:`express_in` gives the same tree with
that frame as its world: every joint and frame attached to the universe placed by M^-1 X (M the frame's
placement in the world), the universe's merged inertia moved with them and the gravity turned into the
frame's axes, R^T g. Joint values, joint-space quantities and every placement relative to a moving joint are
unchanged, so a configuration of one model is a configuration of the other; positions, twists and
``LOCAL_WORLD_ALIGNED`` Jacobians come out in the frame's axes (about its origin). Generic: knows no machine.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InputError

__all__ = ["WORLD", "express_in", "fixed_placement", "placed"]

#: the name outputs give the URDF's own world axes
WORLD = "world"


def fixed_placement(model: pin.Model, frame: str) -> pin.SE3:
    """The placement in the world of ``frame``, a frame fixed to the universe (:class:`InputError` otherwise)."""
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise InputError(f"no frame {frame!r} in the model")
    f = model.frames[model.getFrameId(frame)]
    if f.parentJoint != 0:
        raise InputError(f"frame {frame!r} moves with joint {model.names[f.parentJoint]!r}: the frame of a machine's "
                         f"numbers must be fixed in the world")
    return pin.SE3(f.placement)


def express_in(model: pin.Model, frame: str) -> tuple[pin.Model, pin.SE3]:
    """(a copy of ``model`` whose world is ``frame``, M = the frame's placement in ``model``'s world). The copy's
    gravity is R^T g (R = M's rotation); :data:`WORLD` (or the frame at the identity) returns a copy unchanged."""
    if frame == WORLD:
        return pin.Model(model), pin.SE3.Identity()
    M = fixed_placement(model, frame)
    return placed(model, M.inverse()), M


def placed(model: pin.Model, T: pin.SE3) -> pin.Model:
    """A copy of ``model`` with everything attached to the universe placed by T X (joints, frames, the universe's
    inertia) and the gravity turned by T's rotation: the model in a world whose placement in the old one is
    T^-1. ``placed(express_in(model, f)[0], M)`` is ``model`` again (M = the frame's placement)."""
    out = pin.Model(model)
    for j in range(1, out.njoints):
        if out.parents[j] == 0:
            out.jointPlacements[j] = T * out.jointPlacements[j]
    for k in range(out.nframes):
        f = out.frames[k]
        if f.parentJoint == 0:
            f.placement = T * f.placement
            out.frames[k] = f
    out.inertias[0] = T.act(out.inertias[0])
    out.gravity = pin.Motion(T.rotation @ np.asarray(model.gravity.linear, float), np.zeros(3))
    return out

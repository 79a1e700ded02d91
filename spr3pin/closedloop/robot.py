"""A closed-loop machine as a ``pinocchio.RobotWrapper``: the tree, its geometry, its loop closures and an
assembled configuration, in the shape ``robot_descriptions`` and ``example-robot-data`` give their robots.

:func:`from_urdf` reads the geometry of a URDF (and the collision pairs an SRDF leaves, when one is given)
for a model built elsewhere (the loop closures and the gravity are the caller's).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

__all__ = ["Robot", "closure_residual", "from_urdf"]


class Robot(pin.RobotWrapper):
    """``pin.RobotWrapper`` of a closed-loop machine: ``model`` (gravity set), ``collision_model``,
    ``visual_model``, one persistent ``data`` (and ``collision_data``, ``visual_data``), ``constraint_models``
    (``pin.FrameAnchorConstraintModel`` pairs), ``q0`` (an assembled configuration: every loop closed),
    ``name`` (the machine's) and ``source`` (the spr3pin object it was built from: a
    :class:`spr3pin.closedloop.description.Machine` or the 3-SPR's :class:`spr3pin.spr3.model.Spr3Model`)."""

    name: str
    source: object

    def __init__(self, name: str, model: pin.Model, collision_model: pin.GeometryModel, visual_model: pin.GeometryModel,
                 constraint_models: Sequence[object], q0: NDArray[np.float64], source: object = None) -> None:
        super().__init__(model, collision_model, visual_model)
        self.name = name
        self.constraint_models = list(constraint_models)
        self.q0 = np.array(q0, float)
        self.source = source

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}: nq={self.model.nq}, nv={self.model.nv}, {len(self.constraint_models)} loop closures, "
                f"{self.collision_model.ngeoms} collision geometries)")


def closure_residual(model: pin.Model, data: pin.Data, constraint_models: Sequence[object], q: NDArray[np.float64]) -> float:
    """max |r(q)| of the loop closures (m and rad) at ``q``."""
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    worst = 0.0
    for cm in constraint_models:
        cd = cm.createData()  # type: ignore[attr-defined]
        cm.calc(model, data, cd)  # type: ignore[attr-defined]
        worst = max(worst, float(np.abs(np.asarray(cd.constraint_position_error)).max()))
    return worst


def from_urdf(name: str, model: pin.Model, urdf: str | Path, constraint_models: Sequence[object], q0: NDArray[np.float64],
              source: object = None, *, urdf_text: str | None = None, srdf: str | Path | None = None) -> Robot:
    """The :class:`Robot` of ``model`` with the collision and visual geometry of ``urdf`` (or of ``urdf_text``);
    with ``srdf``, every collision pair (``addAllCollisionPairs``) but those the SRDF disables."""
    kinds = (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
    if urdf_text is None:
        geoms = [pin.buildGeomFromUrdf(model, str(urdf), t) for t in kinds]
    else:
        geoms = [pin.buildGeomFromUrdfString(model, urdf_text, t) for t in kinds]
    if srdf is not None:
        geoms[0].addAllCollisionPairs()
        pin.removeCollisionPairs(model, geoms[0], str(srdf))
    return Robot(name, model, geoms[0], geoms[1], constraint_models, q0, source)

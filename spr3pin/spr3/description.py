"""The installed robot description of the 3-SPR and a one-call loader, as ``example-robot-data`` has.

The package ships the generated files of the paper's parameters (``spr3pin/data/``: the URDF, its loop
closures and the MJCF twin; ``urdf/`` in the repository is the same folder, and a test keeps both identical
to :mod:`spr3pin.spr3.robot`)::

    import spr3pin
    spr3pin.description.path("urdf")        # .../spr3pin/data/spr3.urdf, from any working directory
    robot = spr3pin.load()                  # Pinocchio model, geometry models, loop closures
    from pinocchio.visualize import MeshcatVisualizer
    viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)

:func:`load` with ``params`` builds the description of other parameters in memory instead.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np

from ..closedloop.constraints import frame_anchors
from ..closedloop.robot import Robot
from ..closedloop.writers import urdf_text
from ..errors import InputError
from . import robot as urdf_mod
from .model import Spr3Model
from .params import Params

__all__ = ["FILES", "LoadedRobot", "directory", "load", "path"]

#: The shipped files by kind.
FILES: dict[str, str] = {"urdf": urdf_mod.URDF_NAME, "closures": urdf_mod.CLOSURES_NAME, "mjcf": urdf_mod.MJCF_NAME}

#: the collision pairs that may touch (see scripts/make_srdf.py)
SRDF_NAME = "spr3.srdf"

Kind = Literal["urdf", "closures", "mjcf"]


def directory() -> Path:
    """The folder of the installed description files (``spr3pin/data``)."""
    return Path(str(resources.files("spr3pin") / "data"))


def path(kind: Kind = "urdf") -> Path:
    """The installed file of ``kind``: ``"urdf"`` (spr3.urdf), ``"closures"`` (spr3.closures.yaml) or
    ``"mjcf"`` (spr3.xml, the MJCF twin)."""
    if kind not in FILES:
        raise InputError(f"kind must be one of {', '.join(FILES)}, not {kind!r}")
    return directory() / FILES[kind]


class LoadedRobot(Robot):
    """The 3-SPR in Pinocchio (a ``pin.RobotWrapper``), ready for ``pinocchio.visualize.MeshcatVisualizer(model,
    collision_model, visual_model)``: the tree in the URDF's z-up world (gravity -g z, Pinocchio's default; the
    paper's {R} is its frame ``paper_R``), its geometry, one persistent ``data``, the two
    6D loop closures (``pin.FrameAnchorConstraintModel`` between ``closure<k>_A`` and ``closure<k>_B``) and q0, the
    assembled configuration (1) (the neutral configuration). ``robot`` is the :class:`spr3pin.spr3.model.Spr3Model`
    (assembly, forward kinematics, statics), which computes in {R}: the same joint values, positions and twists in
    the paper's axes."""

    @property
    def robot(self) -> Spr3Model:
        """The :class:`spr3pin.spr3.model.Spr3Model` the robot was built from."""
        assert isinstance(self.source, Spr3Model)
        return self.source


def load(params: Params | None = None) -> LoadedRobot:
    """The 3-SPR of the installed files (``params=None``; with the collision pairs ``spr3.srdf`` leaves, when it
    exists) or of ``params`` (generated in memory; every collision pair)."""
    import pinocchio as pin

    from . import model as model_mod

    if params is not None and not isinstance(params, Params):
        raise InputError(f"params must be None (the installed files) or a Params (spr3pin.spr3.params.load(path)), "
                         f"got {type(params).__name__} {str(params)[:40]!r}")
    if params is None:
        robot = model_mod.load(path("urdf"), path("closures"))
        text = path("urdf").read_text(encoding="utf-8")
    else:
        robot = model_mod.build(params)
        text = urdf_text(urdf_mod.build_robot(params))
    # the URDF's own z-up world (what Pinocchio, pybullet and MuJoCo users expect); ``robot`` computes in {R}
    model = pin.buildModelFromXML(text)
    model.gravity = pin.Motion(robot.world_gravity, np.zeros(3))
    geoms = [pin.buildGeomFromUrdfString(model, text, t) for t in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)]
    srdf = directory() / SRDF_NAME
    if params is None and srdf.is_file():
        geoms[0].addAllCollisionPairs()
        pin.removeCollisionPairs(model, geoms[0], str(srdf))
    constraints = frame_anchors(model, robot.closures, ["6d"] * len(robot.closures))
    return LoadedRobot("spr3", model, geoms[0], geoms[1], constraints, pin.neutral(model), robot)

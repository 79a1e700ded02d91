"""Checks of the files :func:`spr3pin.spr3.model.load` reads: the loader trusts nothing it loads.

* the closure file (``spr3.closures.yaml``) against its schema: every key present with the right type and
  size, names that exist in the URDF;
* the URDF's inertials and origins: finite numbers, positive masses, positive semi-definite inertias (a
  ``<mass value="nan">`` that Pinocchio would drop, or a negative mass, is an error, not a lighter robot);
* the URDF's kinematics against the parameters: every joint placement and axis, and the tool frame, equal
  to those of the model generated from the parameters (a moved base joint or tool is an error).

Each failure is an :class:`~spr3pin.errors.InputError` (or ParameterError) naming the file, key or element.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from pathlib import Path
from typing import Any

import pinocchio as pin

from ..closedloop.description import MAX_GRAVITY, closures_problem
from ..closedloop.urdfload import check_urdf, read_urdf
from ..errors import InputError, ParameterError

#: Tolerance (m, rad, relative) of the comparison of the URDF's kinematics with the parameters'.
KINEMATICS_TOL = 1e-9

_OTHER = " was generated with other parameters or edited"

_LISTS = {"closed_loop": "a list of [frame, frame] pairs", "type": "a list of closure types",
          "name_mot": "a list of joint names"}


def check_closures(spec: Any, model: pin.Model, path: Path) -> dict:
    """``spec`` (the parsed closure YAML) if it fits the schema and names frames/joints of ``model``."""
    where = f"closure file {path}"
    if not isinstance(spec, dict):
        raise InputError(f"{where}: must be a mapping of keys (closed_loop, type, name_mot, ...), got {type(spec).__name__}")
    if (problem := closures_problem(spec)) is not None:
        raise InputError(f"{where}: {problem[0]}: {problem[1]}")
    for key, what in _LISTS.items():
        if not isinstance(spec.get(key), list):
            raise InputError(f"{where}: {key} must be {what}, got {spec.get(key)!r}")
    pairs = spec["closed_loop"]
    if not all(isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p) for p in pairs):
        raise InputError(f"{where}: closed_loop must be {_LISTS['closed_loop']}, got {pairs!r}")
    if len(spec["type"]) != len(pairs):
        raise InputError(f"{where}: type has {len(spec['type'])} entries for {len(pairs)} closures")
    for name in (n for p in pairs for n in p):
        if not model.existFrame(name):
            raise InputError(f"{where}: closed_loop names the frame {name!r}, which the URDF does not have")
    virtual = spec.get("name_virtual") or []
    if not isinstance(virtual, list):
        raise InputError(f"{where}: name_virtual must be a list of joint names, got {virtual!r}")
    for key, names in (("name_mot", spec["name_mot"]), ("name_virtual", virtual)):
        for n in names:
            if not isinstance(n, str) or not model.existJointName(n):
                raise InputError(f"{where}: {key} names the joint {n!r}, which the URDF does not have")
    tool = spec.get("tool_frame", "tool")
    if not isinstance(tool, str) or not model.existFrame(tool):
        raise InputError(f"{where}: tool_frame {tool!r} is not a frame of the URDF")
    for key in ("gravity", "reference_pose", "reference_lengths"):
        v = spec.get(key)
        if not (isinstance(v, list) and len(v) == 3 and all(_is_number(x) for x in v)):
            raise InputError(f"{where}: {key} must be a list of 3 finite numbers, got {str(v)[:80]}")
        if max(abs(x) for x in v) > MAX_GRAVITY:
            raise InputError(f"{where}: {key} must be a list of 3 numbers of magnitude at most {MAX_GRAVITY:g} (SI units)")
    return spec


def check_urdf_numbers(path: Path) -> None:
    """Every inertial of the URDF: finite positive mass (or an all-zero inertial: a massless frame link), finite PSD
    inertia; every origin finite (:func:`spr3pin.closedloop.urdfload.check_urdf`, the one check of a URDF)."""
    check_urdf(read_urdf(path), path, Path(path).parent)


def check_kinematics(model: pin.Model, reference: pin.Model, path: Path, ignore: Collection[str] = ()) -> None:
    """The joints (names, types, placements, axes) and frames of ``model`` equal those of ``reference``
    (the model generated from the parameters), but the frames named in ``ignore``; else :class:`ParameterError`
    naming the first difference."""
    names = list(model.names)
    if names != list(reference.names):
        raise ParameterError(f"URDF {path}{_OTHER}: its joints {names[1:]} are not those the parameters give {list(reference.names)[1:]}")
    for k in range(1, model.njoints):
        a, b = model.joints[k], reference.joints[k]
        if a.shortname() != b.shortname():
            raise ParameterError(f"URDF {path}{_OTHER}: joint {names[k]} is {a.shortname()}, the parameters give {b.shortname()}")
        if not model.jointPlacements[k].isApprox(reference.jointPlacements[k], KINEMATICS_TOL):
            raise ParameterError(f"URDF {path}{_OTHER}: joint {names[k]} is placed differently from the parameters' model "
                                 f"(translation {model.jointPlacements[k].translation.tolist()} m, the parameters give "
                                 f"{reference.jointPlacements[k].translation.tolist()} m)")
    for f in reference.frames:
        if f.name in ignore:
            continue
        if not model.existFrame(f.name):
            raise ParameterError(f"URDF {path}{_OTHER}: the frame {f.name} of the parameters' model is missing")
        g = model.frames[model.getFrameId(f.name)]
        if not g.placement.isApprox(f.placement, KINEMATICS_TOL):
            raise ParameterError(f"URDF {path}{_OTHER}: frame {f.name} is placed differently from the parameters' model "
                                 f"(translation {g.placement.translation.tolist()} m, the parameters give "
                                 f"{f.placement.translation.tolist()} m)")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


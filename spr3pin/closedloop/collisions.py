"""The collision pairs of a machine that may touch, as an SRDF (the ``disable_collisions`` of MoveIt's setup
assistant): links joined by a URDF joint (reason ``Adjacent``) and links whose geometries are in contact at the
assembled reference configuration q0 (reason ``Default``: they touch by design, e.g. the parts of a spherical
joint, the two sides of a loop closure, a body inside its actuator's cylinder). With it,
``addAllCollisionPairs`` + ``pin.removeCollisionPairs(model, geom, srdf)`` leaves no pair in collision at q0,
and every other pair is checked (hpp-fcl/coal of Pinocchio's wheels)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

__all__ = ["adjacent_links", "colliding_links", "srdf_text"]


def adjacent_links(urdf_text: str) -> list[tuple[str, str]]:
    """(parent, child) link names of every joint of the URDF, in file order."""
    root = ET.fromstring(urdf_text)
    return [(j.find("parent").attrib["link"], j.find("child").attrib["link"])  # type: ignore[union-attr]
            for j in root.iter("joint") if j.find("parent") is not None and j.find("child") is not None]


def _link(model: pin.Model, geom: pin.GeometryModel, k: int) -> str:
    return str(model.frames[geom.geometryObjects[k].parentFrame].name)


def colliding_links(model: pin.Model, geom: pin.GeometryModel, q: NDArray[np.float64]) -> list[tuple[str, str]]:
    """The link pairs (sorted, unique) of the active collision pairs of ``geom`` in collision at ``q``."""
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.computeCollisions(model, data, geom, gdata, np.asarray(q, float), False)
    out = set()
    for cp, res in zip(geom.collisionPairs, gdata.collisionResults):
        if res.isCollision():
            a, b = sorted((_link(model, geom, cp.first), _link(model, geom, cp.second)))
            out.add((a, b))
    return sorted(out)


def _xml(name: str, pairs: Iterable[tuple[str, str, str]]) -> str:
    root = ET.Element("robot", name=name)
    for a, b, reason in pairs:
        ET.SubElement(root, "disable_collisions", link1=a, link2=b, reason=reason)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def srdf_text(name: str, model: pin.Model, urdf_text: str, q0: NDArray[np.float64]) -> str:
    """The SRDF of the robot ``name`` (its URDF text and a model of it, assembled at ``q0``): the adjacent links,
    then the pairs still in collision at q0."""
    adjacent = sorted({tuple(sorted(p)) for p in adjacent_links(urdf_text) if p[0] != p[1]})
    geom = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    pin.removeCollisionPairsFromXML(model, geom, _xml(name, [(a, b, "Adjacent") for a, b in adjacent]))
    touching = colliding_links(model, geom, q0)
    head = ("<!-- the collision pairs that may touch, written by scripts/make_srdf.py "
            "(spr3pin.closedloop.collisions): Adjacent = joined by a joint, Default = in contact at the reference "
            "configuration q0 by design -->\n")
    return head + _xml(name, [(a, b, "Adjacent") for a, b in adjacent] + [(a, b, "Default") for a, b in touching])

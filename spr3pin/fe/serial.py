"""A serial chain of rigid bodies on bushings attached to a node of an FE frame (e.g. a spindle head on the
3-SPR's platform at P): the FE counterpart of a head's joints and springs, given as data.

Body k is rigid; it hangs on its parent (the frame's ``attach`` node for k = 0, else body k - 1) by a
zero-length bushing at the point ``at`` (world), with a translational and a rotational 3x3 stiffness in
world axes (a zero eigenvalue is a free direction). In the frame: a node at ``at`` on the parent (rigid
link from the parent's master node), a node at ``at`` on the body (the body's master), the bushing between
them, and rigid links from the body's master to its centre of mass and to its named points (e.g. the
tool tip). Its weight is a nodal load at the centre of mass. Rigid links chain from master to slave only
(a slave is never a master), as OpenSees' ``Transformation`` handler wants.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np

from .opensees import Frame, LoadCase, Spring


@dataclass(frozen=True)
class SerialBody:
    """One rigid body of the chain: its bushing to the parent and its mass (see the module docstring)."""

    name: str
    at: np.ndarray  # (3,) bushing point, world (m)
    lin: np.ndarray | None  # (3, 3) translational stiffness, world axes (N/m)
    ang: np.ndarray | None  # (3, 3) rotational stiffness, world axes (N m/rad)
    mass: float = 0.0
    com: np.ndarray | None = None  # (3,) world (m)
    points: Mapping[str, np.ndarray] = field(default_factory=dict)  # name -> (3,) world, rigidly on the body


def attach(frame: Frame, attach_node: int, bodies: Sequence[SerialBody]) -> tuple[Frame, dict[str, int], tuple[int, ...]]:
    """(the frame with the chain, label -> node of every body's points and centre of mass, the bodies'
    centre-of-mass nodes (-1 for a massless body))."""
    nodes = [np.asarray(n, float) for n in frame.nodes]
    rigid = list(frame.rigid)
    springs = list(frame.springs)
    labels = dict(frame.labels)

    def add(xyz: np.ndarray, label: str) -> int:
        nodes.append(np.asarray(xyz, float))
        labels[label] = len(nodes) - 1
        return len(nodes) - 1

    parent = attach_node
    coms = []
    for b in bodies:
        on_parent = add(b.at, f"{b.name}_bushing_parent")
        rigid.append((parent, on_parent))
        master = add(b.at, f"{b.name}_bushing")
        springs.append(Spring(on_parent, master, lin=b.lin, ang=b.ang, name=f"{b.name} bushing"))
        if b.mass > 0:
            coms.append(add(b.com, f"{b.name}_com"))
            rigid.append((master, coms[-1]))
        else:
            coms.append(-1)
        for pname, xyz in b.points.items():
            rigid.append((master, add(xyz, pname)))
        parent = master
    out = replace(frame, nodes=np.array(nodes), springs=tuple(springs), rigid=tuple(rigid), labels=labels)
    return out, labels, tuple(coms)


def weight_case(bodies: Sequence[SerialBody], coms: Sequence[int], gravity: np.ndarray) -> LoadCase:
    """The chain's weight: m g at each body's centre of mass (N)."""
    g = np.asarray(gravity, float)
    return LoadCase(nodal=tuple((n, np.concatenate([b.mass * g, np.zeros(3)])) for b, n in zip(bodies, coms) if n >= 0))

"""The poses a study of a machine from files evaluates, assembled once: the quadrature nodes of its workspace
cylinder (volume means, the second Eq. 33's weighting), optionally a boundary-including grid (worst cases)
and a pose of the user's; and the total twist there for any parameter set of the same machine.

The named parameters (:mod:`spr3pin.closedloop.parameters`: spring scales, beam properties, masses, gravity)
change the springs and the loads, never the kinematics, so the configurations assembled on the nominal
machine hold for every parameter set: a study assembles once and solves the linear statics per set
(:func:`twists`: the springs at q, :func:`spr3pin.closedloop.statics.prepare`, gravity and the wrench with
every gravity rest, = ``deflect(...).parts["total"]``). :func:`twists_over` does that for many parameter sets
of one machine, one task per set on an :class:`~spr3pin.studies.parallel.Executor` (a worker loads the
machine from its files once and applies the set's named parameters, as a map's task does: the same bits as
in this process).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..closedloop import statics as st
from ..closedloop.description import Machine
from ..closedloop.machine import Pose, assemble, springs_at
from .machine_map import configurations, loaded_machine, local_cylinder, to_world, use_here, workspace_of
from .parallel import SERIAL, Executor
from .quadrature import cylinder_grid, cylinder_rule

__all__ = ["Nodes", "nodes", "twist_at", "twists", "twists_over"]


@dataclass(frozen=True)
class Nodes:
    """World points (n, 3) and their configurations: first the pose of the user's (if any), then the
    quadrature nodes (weights ``weights``, sizes ``sizes``), then the grid points (if any)."""

    points: np.ndarray
    q: tuple[np.ndarray, ...]
    weights: np.ndarray
    sizes: tuple[int, int, int]
    has_pose: bool
    n_grid: int

    @property
    def quadrature(self) -> slice:
        start = int(self.has_pose)
        return slice(start, start + len(self.weights))

    @property
    def grid(self) -> slice:
        start = int(self.has_pose) + len(self.weights)
        return slice(start, start + self.n_grid)

    def mean(self, values: np.ndarray) -> np.ndarray:
        """The volume mean of ``values`` (n, ...) over the quadrature nodes."""
        return np.tensordot(self.weights, np.asarray(values)[self.quadrature], axes=1)


def nodes(m: Machine, sizes: Sequence[int] = (4, 8, 2), *, pose: Pose | None = None, grid: Sequence[int] | None = None,
          progress: bool = False) -> Nodes:
    """The :class:`Nodes` of ``m``: the quadrature of ``sizes`` (n_rho, n_theta, n_z) in its workspace cylinder
    (:func:`spr3pin.studies.quadrature.cylinder_rule` in the cylinder's own coordinates), ``grid`` (n_rho,
    n_theta, n_z) of :func:`~spr3pin.studies.quadrature.cylinder_grid`, and ``pose``."""
    ws = workspace_of(m)
    shape = local_cylinder(ws)
    rule = cylinder_rule(shape, *sizes)
    pts = [to_world(ws, rule.points)]
    if grid is not None:
        pts.append(to_world(ws, cylinder_grid(shape, *grid)))
    world = np.concatenate(pts)
    qs = list(configurations(m, world, progress, "nodes"))
    if pose is not None:
        world = np.concatenate([pose.position[None], world])
        qs.insert(0, assemble(m, pose))
    return Nodes(points=world, q=tuple(qs), weights=rule.weights, sizes=rule.sizes, has_pose=pose is not None,
                 n_grid=0 if grid is None else len(world) - len(rule.weights) - int(pose is not None))


def twist_at(m: Machine, q: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(6,) the total twist (gravity with every rest, and ``wrench`` at the tool) of ``m`` at configuration q."""
    springs, _ = springs_at(m, q)
    ls = st.prepare(m.model, q, m.constraints, springs, m.tool_id, data=m.data)
    return ls.respond(wrench, 1.0).twist


def twists(m: Machine, nd: Nodes, wrench: np.ndarray | None = None) -> np.ndarray:
    """(n, 6) :func:`twist_at` at every node."""
    return np.array([twist_at(m, q, wrench) for q in nd.q])


def _twists_task(item: tuple[str, tuple, dict[str, float], tuple[np.ndarray, ...], np.ndarray | None]) -> np.ndarray:
    urdf, key, settings, qs, wrench = item
    m = loaded_machine(urdf, key, settings)
    return np.array([twist_at(m, q, wrench) for q in qs])


def twists_over(m: Machine, machines: Sequence[Machine], nd: Nodes, wrench: np.ndarray | None = None, *,
                executor: Executor = SERIAL, progress: bool = False, desc: str = "") -> list[np.ndarray]:
    """:func:`twists` of each of ``machines`` (``m`` at other named parameter settings, e.g. the points of a
    sweep) at the nodes ``nd``: one task per machine on ``executor``, in order. Each task carries the files'
    path and the settings; the worker loads the files (readable at the same path there) and applies the
    settings (:func:`spr3pin.studies.machine_map.loaded_machine`); ``m`` is registered as this process's own
    (:func:`~spr3pin.studies.machine_map.use_here`), so that a serial run applies them to ``m``."""
    key = use_here(m)
    items = [(str(mm.files["urdf"]), key, dict(mm.settings), nd.q, wrench) for mm in machines]
    return executor.map(_twists_task, items, progress=progress, desc=desc)

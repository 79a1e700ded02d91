"""Workspace maps and volume means of a machine from files (the workspace cylinder of its springs file).

The cylinder (centre c, unit axis n, radius R, height h) is sampled with the 3-SPR's own grid and
quadrature (:func:`spr3pin.studies.workspace.layer_grid`, :func:`~spr3pin.studies.workspace.cylinder_quadrature`)
in cylinder coordinates about its centre (local z along n, from -h/2 to h/2), mapped to the world by
p = c + Q p_local (Q e_z = n). At every node the tool is put at p (with the file's ``tool_axis`` or ``tool_rpy`` if it
gives one) and the linear statics gives the twist of every load (the batched
:func:`spr3pin.closedloop.machine_path.deflect_path` over the grid, then over the quadrature nodes); the map
holds them on the three layers z = -h/2, 0, h/2, the means are the volume means.

The nodes are evaluated in chunks of :data:`CHUNK` (each assembled from the reference configuration, then
pose after pose), serially or on local processes or a Dask cluster (:class:`spr3pin.studies.parallel.Executor`):
the same chunks whatever the executor, so the same numbers bitwise. A worker loads the machine from its
files (the paths must be readable there: a shared file system), once per process, and applies the machine's
parameter settings (:func:`spr3pin.closedloop.parameters.with_values`) to it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..closedloop.description import Machine, Workspace
from ..closedloop.machine import Pose
from ..closedloop.machine_path import assemble_path, deflect_path
from ..closedloop.parameters import with_values
from ..errors import InputError
from ..io import MANIFEST, jsonable, remove_stale_temporaries, write_json_atomic, write_manifest, write_with_atomic
from ..spr3.params import Workspace as CylinderShape
from .parallel import SERIAL, Executor, chunk_slices
from .plots import write_csv
from .workspace import LayerGrid, cylinder_quadrature, layer_grid

__all__ = ["CHUNK", "MachineMap", "along_gravity", "axis_rotation", "configurations", "files_key", "loaded_machine", "local_cylinder", "machine_map", "sweep", "sweep_chunks", "to_world", "use_here", "workspace_of", "write"]


def local_cylinder(ws: Workspace) -> CylinderShape:
    """The cylinder in its own coordinates: axis z through the origin, z from -h/2 to h/2."""
    return CylinderShape(H=-0.5 * ws.height, R=ws.radius, h=ws.height, f=0.0)


def axis_rotation(n: np.ndarray) -> np.ndarray:
    """A rotation Q with Q e_z = n."""
    z = np.asarray(n, float) / np.linalg.norm(n)
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def to_world(ws: Workspace, local: np.ndarray) -> np.ndarray:
    """(n, 3) local cylinder points -> world."""
    return ws.centre + np.asarray(local) @ axis_rotation(ws.axis).T


def along_gravity(m: Machine) -> int:
    """The translation (0, 1, 2: dx, dy, dz) most nearly along gravity in the machine's axes (its model's
    gravity, in the springs file's [report] frame): dy in the paper's {R}, dz in a z-up world."""
    return int(np.argmax(np.abs(np.asarray(m.model.gravity.linear))))


def workspace_of(m: Machine) -> Workspace:
    if m.workspace is None:
        raise InputError(f"{m.files['springs']}: workspace: missing (a [workspace] table is needed for a map)")
    return m.workspace


def configurations(m: Machine, points: np.ndarray, progress: bool | None = False, desc: str = "map") -> np.ndarray:
    """(n, nq) the assembled configurations at the world points with the workspace's tool axis and orientation,
    in order (:func:`spr3pin.closedloop.machine_path.assemble_path`: each pose from the previous one)."""
    ws = workspace_of(m)
    return assemble_path(m, [Pose(p, ws.tool_axis, ws.tool_rotation) for p in points], progress=progress)


def sweep(m: Machine, points: np.ndarray, wrench: Sequence[float] | None, progress: bool | None = False) -> dict[str, np.ndarray]:
    """part -> (n, 6) twists at the world points: the batched statics of a tool path
    (:func:`spr3pin.closedloop.machine_path.deflect_path`, each pose assembled from the previous one)."""
    ws = workspace_of(m)
    return dict(deflect_path(m, [Pose(p, ws.tool_axis, ws.tool_rotation) for p in points], wrench, progress=progress).parts)


#: Poses per task of a map (the unit of work handed to a worker, and of the progress bar).
CHUNK = 64

#: Machines loaded in this process: (urdf path, the files' sizes and modification times) -> Machine.
_LOADED: dict[tuple, Machine] = {}


def files_key(m: Machine) -> tuple:
    """The identity of a machine's files: their paths, sizes and modification times (a task names the machine
    by its URDF path and this key, :func:`loaded_machine`)."""
    stats = [(str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in (Path(m.files[k]) for k in sorted(m.files))]
    return tuple(stats)


def use_here(m: Machine) -> tuple:
    """Make ``m`` the machine of its files in this process (the caller computes with the machine it was given,
    not a fresh load); returns its :func:`files_key`."""
    key = files_key(m)
    _LOADED[key] = m
    return key


def loaded_machine(urdf: str, key: tuple, settings: dict[str, float]) -> Machine:
    """The machine of the files at ``urdf`` in this process (loaded once while the files do not change, or the
    one :func:`use_here` registered) with its named parameters at ``settings``
    (:func:`spr3pin.closedloop.parameters.with_values`): what a task of a machine from files computes with."""
    if key not in _LOADED:
        from ..closedloop.description import load

        _LOADED[key] = load(urdf)
    m = _LOADED[key]
    return with_values(m, settings) if settings and m.settings != settings else m


def _sweep_task(item: tuple[str, tuple, dict[str, float], np.ndarray, Sequence[float] | None]) -> dict[str, np.ndarray]:
    urdf, key, settings, points, wrench = item
    return sweep(loaded_machine(urdf, key, settings), points, wrench)


def sweep_chunks(m: Machine, points: np.ndarray, wrench: Sequence[float] | None, executor: Executor = SERIAL,
                 progress: bool = False, desc: str = "") -> dict[str, np.ndarray]:
    """:func:`sweep` over the chunks of :data:`CHUNK` points, on ``executor``, concatenated in order."""
    key = use_here(m)
    items = [(str(m.files["urdf"]), key, dict(m.settings), points[sl], wrench) for sl in chunk_slices(len(points), CHUNK)]
    parts = executor.map(_sweep_task, items, progress=progress, desc=desc or f"{m.name} map")
    if not parts:
        return {}
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


@dataclass(frozen=True)
class MachineMap:
    """The maps (part -> (layers, n_rho, n_theta, 6)) on a polar grid and the volume means (part -> (6,))."""

    machine: str
    grid: LayerGrid
    points: np.ndarray  # (layers * n_rho * n_theta, 3) world points, C order
    twists: dict[str, np.ndarray]
    means: dict[str, np.ndarray]
    order: int
    wrench: np.ndarray
    axes: str = "world"  # the frame of points and twists: the machine's [report] frame (closedloop.frames)


def machine_map(m: Machine, n_rho: int = 11, n_theta: int | None = None, wrench: Sequence[float] | None = None,
                order: int = 4, progress: bool = False, executor: Executor = SERIAL) -> MachineMap:
    """The maps and volume means of the module docstring (quadrature of order ``order``)."""
    ws = workspace_of(m)
    shape = local_cylinder(ws)
    grid = layer_grid(shape, n_rho, n_theta)
    pts = to_world(ws, grid.poses)
    quad = cylinder_quadrature(shape, order)
    qp, qw = quad.points()
    with executor.connected() as ex:  # one client or pool for the grid and the nodes
        tw = sweep_chunks(m, pts, wrench, ex, progress, f"{m.name} map")
        qt = sweep_chunks(m, to_world(ws, qp), wrench, ex, progress, f"{m.name} means")
    return MachineMap(machine=m.name, axes=m.frame, grid=grid, points=pts, twists={k: grid.unflatten(v) for k, v in tw.items()},
                      means={k: qw @ v for k, v in qt.items()}, order=order,
                      wrench=np.zeros(6) if wrench is None else np.asarray(wrench, float))


#: The files :func:`write` writes (the manifest last).
FILES = ("maps.npz", "map.csv", "means.json", "map_gravity.png", "map_external.png", MANIFEST)


def write(mp: MachineMap, out: Path, with_figures: bool = True) -> list[Path]:
    """maps.npz, map.csv (one row per grid point), means.json and, with figures, one PNG per load; then
    manifest.json (:func:`spr3pin.io.write_manifest`), the old one removed first."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out, FILES)
    (out / MANIFEST).unlink(missing_ok=True)
    arrays: dict[str, Any] = {"points": mp.points, **{k.replace("/", "_"): v for k, v in mp.twists.items()}}
    paths = [write_with_atomic(out / "maps.npz", lambda f: np.savez(f, **arrays))]
    parts = list(mp.twists)
    header = ["x", "y", "z"] + [f"{p}_{c}" for p in parts for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")]
    rows = np.hstack([mp.points] + [mp.twists[p].reshape(-1, 6) for p in parts])
    paths.append(write_csv(out / "map.csv", header, rows))
    summary = {"machine": mp.machine, "axes": mp.axes, "quadrature_order": mp.order, "wrench": mp.wrench, "volume_means": mp.means,
               "max_abs_on_grid": {k: np.abs(v).reshape(-1, 6).max(axis=0) for k, v in mp.twists.items()},
               "units": "m and rad, in the axes of the frame 'axes', at the tool frame"}
    paths.append(write_json_atomic(out / "means.json", jsonable(summary)))
    if with_figures:
        from .workspace_plots import layers_figure

        for part in ("gravity", "external"):
            if part == "external" and not np.any(mp.wrench):
                continue
            fig = layers_figure(mp.grid, mp.twists[part], f"{mp.machine}: {part} twist at the tool "
                                "(layers about the workspace centre)", "$t")
            paths.append(write_with_atomic(out / f"map_{part}.png", partial(fig.savefig, format="png", dpi=90)))
    paths.append(write_manifest(out, paths, __version__))
    return paths

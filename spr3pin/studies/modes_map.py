"""The natural frequencies over the task workspace: layer maps of the first frequency (in the style of
Fig. 9), its workspace minimum and volume mean, and its sensitivity to the inertias.

Maps: the polar grid of :func:`spr3pin.studies.workspace.layer_grid` on the three layers (31 radii x 120
angles x 3 layers = 11,160 poses by default), modes by :func:`spr3pin.spr3.modes.machine_modes`
(lumped springs: batched). Minimum: over the map poses. Mean: the volume mean (second Eq. 33's
weighting) by :func:`spr3pin.studies.workspace.cylinder_quadrature` of order ``order``.
Inertia sensitivity: the minimum and mean of the first frequency with ``inertia.limb`` and
``inertia.platform`` (factors on the URDF's tube/cylinder approximations) at 1 +- ``delta``.

A machine from files (:func:`compute_machine`): the same grid and quadrature in its workspace cylinder's
own coordinates (:mod:`spr3pin.studies.machine_map`), each pose assembled from the previous one, modes
by :func:`spr3pin.closedloop.machine_modes.machine_modes`, shares per the file's component groups.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..io import jsonable, write_json_atomic, write_text_atomic, write_with_atomic
from ..spr3.components import GROUPS
from ..spr3.modes import machine_modes
from ..spr3.params import Params, dumps
from ..spr3.paramspace import with_value
from .parallel import SERIAL, Executor, chunk_slices
from .plots import csv_text
from .workspace import LayerGrid, cylinder_quadrature, layer_grid

if TYPE_CHECKING:  # imported where used: the CLI's parser reads MEAN_ORDER without Pinocchio or Matplotlib
    from matplotlib.figure import Figure

    from ..closedloop.description import Machine

__all__ = ["CHUNK", "INERTIAS", "MEAN_ORDER", "ModeMap", "compute", "compute_machine", "figure", "inertia_sensitivity", "summary", "volume_mean", "write"]

#: Quadrature order (n_rho; n_theta = 4 n_rho, n_z = n_rho) of the volume mean.
MEAN_ORDER = 8
#: The inertia factors varied by :func:`inertia_sensitivity`.
INERTIAS: tuple[str, ...] = ("inertia.limb", "inertia.platform")
CHUNK = 2048


@dataclass(frozen=True)
class ModeMap:
    """Frequencies over the layers: ``frequency`` (n_layers, n_rho, n_theta, m) Hz, ``groups`` group ->
    (n_layers, n_rho, n_theta) strain-energy share of the first mode; the minimum of each frequency over
    the map poses and where it is; the volume mean of each by the quadrature of ``order``. ``params``: the
    3-SPR's (None for a machine from files, ``machine`` its name, ``points`` the world points of the grid;
    the grid is then in the workspace cylinder's own coordinates)."""

    params: Params | None
    springs: str
    grid: LayerGrid
    frequency: np.ndarray
    groups: dict[str, np.ndarray]
    minimum: np.ndarray  # (m,) Hz
    argmin: np.ndarray  # (m, 3) poses (m)
    mean: np.ndarray  # (m,) Hz
    order: int
    machine: str = "3-SPR"
    points: np.ndarray | None = None  # (poses, 3) world points of a machine from files (C order of the grid)


def _modes_task(item: tuple[Params, np.ndarray, int, str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The frequencies (k, n) and the first mode's energy shares (group -> (k,)) at one chunk of poses."""
    params, poses, n, springs = item
    md = machine_modes(params, poses, n, springs=springs)
    return md.frequency, {g: md.groups[g][:, 0] for g in GROUPS}


def _frequencies(params: Params, poses: np.ndarray, n: int, springs: str, progress: bool,
                 desc: str, executor: Executor = SERIAL) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """:func:`_modes_task` over the chunks of :data:`CHUNK` poses on ``executor``, concatenated in order."""
    items = [(params, poses[sl], n, springs) for sl in chunk_slices(len(poses), CHUNK)]
    res = executor.map(_modes_task, items, progress=progress, desc=desc)
    return np.concatenate([f for f, _ in res]), {g: np.concatenate([gr[g] for _, gr in res]) for g in GROUPS}


def volume_mean(params: Params, n: int = 1, order: int = MEAN_ORDER, springs: str = "lumped",
                executor: Executor = SERIAL) -> np.ndarray:
    """(n,) volume means of the first n frequencies over the task workspace (Hz)."""
    quad = cylinder_quadrature(params.workspace, order)
    pts, w = quad.points(slice(None))
    f, _ = _frequencies(params, pts, n, springs, False, "", executor)
    return w @ f


def compute(params: Params, n_rho: int = 31, n_theta: int | None = None, n: int = 6, *, order: int = MEAN_ORDER,
            springs: str = "lumped", progress: bool = False, executor: Executor = SERIAL) -> ModeMap:
    """The :class:`ModeMap` of the first ``n`` modes."""
    grid = layer_grid(params.workspace, n_rho, n_theta)
    poses = grid.poses
    f, g = _frequencies(params, poses, n, springs, progress, "modes map", executor)
    k = np.argmin(f, axis=0)
    return ModeMap(params=params, springs=springs, grid=grid, frequency=grid.unflatten(f),
                   groups={name: grid.unflatten(v) for name, v in g.items()}, minimum=f.min(axis=0), argmin=poses[k],
                   mean=volume_mean(params, f.shape[1], order, springs, executor), order=order)


def inertia_sensitivity(params: Params, delta: float = 0.3, n_rho: int = 31, order: int = MEAN_ORDER,
                        springs: str = "lumped", executor: Executor = SERIAL) -> list[dict[str, Any]]:
    """Rows {parameter, factor, min_hz, mean_hz}: the first frequency's minimum over the map poses and its
    volume mean with each inertia factor of :data:`INERTIAS` at 1 - delta, 1 and 1 + delta."""
    poses = layer_grid(params.workspace, n_rho).poses
    rows = []
    for name in INERTIAS:
        for fac in (1.0 - delta, 1.0, 1.0 + delta):
            p = with_value(params, name, fac)
            f, _ = _frequencies(p, poses, 1, springs, False, "", executor)
            rows.append({"parameter": name, "factor": fac, "min_hz": float(f[:, 0].min()),
                         "mean_hz": float(volume_mean(p, 1, order, springs, executor)[0])})
    return rows


def _file_frequencies(m: Machine, points: np.ndarray, n: int, progress: bool, desc: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    from ..closedloop.machine_modes import machine_modes as file_modes
    from .machine_map import configurations

    recs = [file_modes(m, n=n, q=q) for q in configurations(m, points, progress, desc)]
    k = min(r.frequency.shape[1] for r in recs)
    groups = sorted({g for r in recs for g in r.groups})
    f = np.array([r.frequency[0, :k] for r in recs])
    return f, {g: np.array([r.groups[g][0, 0] if g in r.groups else 0.0 for r in recs]) for g in groups}


def compute_machine(m: Machine, n_rho: int = 11, n_theta: int | None = None, n: int = 6, *, order: int = 4,
                    progress: bool = False) -> ModeMap:
    """The :class:`ModeMap` of the first ``n`` modes of a machine from files over its workspace cylinder."""
    from .machine_map import local_cylinder, to_world, workspace_of

    ws = workspace_of(m)
    shape = local_cylinder(ws)
    grid = layer_grid(shape, n_rho, n_theta)
    pts = to_world(ws, grid.poses)
    f, g = _file_frequencies(m, pts, n, progress, "modes map")
    qp, qw = cylinder_quadrature(shape, order).points()
    fq, _ = _file_frequencies(m, to_world(ws, qp), n, progress, "modes mean")
    k = min(f.shape[1], fq.shape[1])
    f = f[:, :k]
    return ModeMap(params=None, springs="file", grid=grid, frequency=grid.unflatten(f),
                   groups={name: grid.unflatten(v) for name, v in g.items()}, minimum=f.min(axis=0),
                   argmin=pts[np.argmin(f, axis=0)], mean=qw @ fq[:, :k], order=order, machine=m.name, points=pts)


def figure(mm: ModeMap, mode: int = 0) -> Figure:
    """The frequency of mode ``mode`` (0-based) on the three layers, one colour scale (Hz)."""
    from matplotlib.figure import Figure

    from .workspace_plots import colour_limits, layer_panel

    g = mm.grid
    vals = mm.frequency[..., mode]
    vmin, vmax, cmap = colour_limits(vals)
    fig = Figure(figsize=(12, 4.4), layout="constrained")
    axes = fig.subplots(1, len(g.z), squeeze=False)[0]
    for layer, ax in enumerate(axes):
        mesh = layer_panel(ax, g, vals[layer], vmin, vmax, cmap)
        ax.set_title(f"z = {g.z[layer] * 1e3:.0f} mm", fontsize=10)
        ax.set_xlabel("x (mm)", fontsize=9)
        if layer == 0:
            ax.set_ylabel("y (mm)", fontsize=9)
    cb = fig.colorbar(mesh, ax=list(axes), location="right", shrink=0.9)
    cb.set_label(f"f{mode + 1} (Hz)", fontsize=9)
    fig.suptitle(f"Natural frequency f{mode + 1} over the task workspace ({mm.springs + ' springs' if mm.params is not None else mm.machine}): min {mm.minimum[mode]:.2f} Hz, "
                 f"volume mean {mm.mean[mode]:.2f} Hz", fontsize=11)
    return fig


def summary(mm: ModeMap) -> dict[str, Any]:
    """The JSON summary: per mode the minimum (and where), the volume mean, the range of each layer."""
    return {
        **({} if mm.params is not None else {"machine": mm.machine}), "springs": mm.springs, "poses": int(np.prod(mm.frequency.shape[:3])), "mean_order": mm.order,
        "units": "Hz; poses in m",
        "modes": [{"mode": k + 1, "min_hz": mm.minimum[k], "argmin": mm.argmin[k], "mean_hz": mm.mean[k],
                   "max_hz": float(mm.frequency[..., k].max()),
                   "layers": [{"z": z, "min_hz": float(mm.frequency[layer, ..., k].min()), "max_hz": float(mm.frequency[layer, ..., k].max())}
                              for layer, z in enumerate(mm.grid.z)]}
                  for k in range(mm.frequency.shape[-1])],
        "first_mode_energy_share_mean": {g: float(v.mean()) for g, v in mm.groups.items()},
    }


#: The files :func:`write` writes.
FILES = ("modes.npz", "modes.csv", "modes.json", "params.toml", "fig_modes_f1.png")


def write(mm: ModeMap, out: Path, *, with_figures: bool = True, dpi: int = 110) -> list[Path]:
    """modes.npz (the maps), modes.csv (one row per pose), modes.json (:func:`summary`), params.toml and
    fig_modes_f1.png into ``out``."""
    out = Path(out)
    g = mm.grid
    x, y = g.xy
    arrays: dict[str, Any] = {"rho": g.rho, "theta": g.theta, "z": g.z, "x": x, "y": y, "frequency": mm.frequency,
                              **{f"share_{k}": v for k, v in mm.groups.items()},
                              "layout": np.array("frequency: (layer, rho, theta, mode) Hz")}
    paths = [write_with_atomic(out / "modes.npz", lambda p: np.savez_compressed(p, **arrays))]
    m = mm.frequency.shape[-1]
    rows = np.column_stack([g.poses if mm.points is None else mm.points, mm.frequency.reshape(-1, m)])
    paths.append(write_text_atomic(out / "modes.csv", csv_text(["x_m", "y_m", "z_m"] + [f"f{k + 1}_hz" for k in range(m)], rows)))
    paths.append(write_json_atomic(out / "modes.json", jsonable(summary(mm))))
    if mm.params is not None:
        paths.append(write_text_atomic(out / "params.toml", dumps(mm.params)))
    if with_figures:
        fig = figure(mm)
        paths.append(write_with_atomic(out / "fig_modes_f1.png", lambda p: fig.savefig(p, dpi=dpi)))
    return paths

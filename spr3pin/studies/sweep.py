"""Design sweeps: workspace-mean and worst-case deflection over a grid of one or two parameters.

Each grid point is a parameter set (:func:`spr3pin.spr3.paramspace.with_values`, validated before anything
runs) evaluated by :func:`workspace_summary`: the volume means of the six twist components over the task
cylinder (second Eq. 33, :mod:`spr3pin.studies.quadrature`) and the worst cases over a boundary-including grid
(the largest |dp|, |dtheta|, |dy|, |dthx| at the grid nodes, not a proven maximum). The points run on all
local cores or on a Dask cluster (:mod:`spr3pin.studies.parallel`); any :data:`DeflectionModel` can be swept.

A machine from files (:func:`machine_sweep`): the axes are its named parameters
(:mod:`spr3pin.closedloop.parameters`), each grid point a machine of :func:`spr3pin.closedloop.parameters.with_values`
(checked before anything runs); the same summary over the quadrature nodes of its workspace cylinder and a
boundary-including grid of it, assembled once (:mod:`.machine_nodes`), the statics solved per point (serially).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..registry import DeflectionModel, closed_form
from ..spr3.params import Params
from ..spr3.paramspace import get_value, with_values
from .parallel import SERIAL, Executor, map_tasks
from .quadrature import cylinder_grid, cylinder_rule

if TYPE_CHECKING:
    from ..closedloop.description import Machine

__all__ = ["GRID_SIZES", "MACHINE_GRID_SIZES", "MACHINE_RULE_SIZES", "RULE_SIZES", "SUMMARY_KEYS", "Axis", "SweepResult", "grid_params",
           "machine_sweep", "parse_axis", "run_sweep", "summary_of", "workspace_summary"]

SUMMARY_KEYS: tuple[str, ...] = (
    "mean_dx", "mean_dy", "mean_dz", "mean_dthx", "mean_dthy", "mean_dthz", "max_dp", "max_rot", "max_abs_dy", "max_abs_dthx",
)
RULE_SIZES = (8, 16, 4)
#: Most grid points of one sweep (each is a workspace mean and a worst case: about 10 ms).
MAX_POINTS = 10_000
GRID_SIZES = (7, 24, 5)
#: A machine from files: quadrature and worst-case grid (each node a pose of the generic statics per point).
MACHINE_RULE_SIZES = (4, 8, 2)
MACHINE_GRID_SIZES = (3, 8, 3)


def summary_of(mean: np.ndarray, tw: np.ndarray) -> np.ndarray:
    """(len(SUMMARY_KEYS),) the means (6,) and the worst cases over the twists ``tw`` (n, 6)."""
    return np.concatenate([
        mean,
        [np.linalg.norm(tw[:, :3], axis=1).max(), np.linalg.norm(tw[:, 3:], axis=1).max(), np.abs(tw[:, 1]).max(), np.abs(tw[:, 3]).max()],
    ])


def workspace_summary(
    params: Params, wrench: ArrayLike | None = None, model: DeflectionModel = closed_form,
    rule_sizes: tuple[int, int, int] = RULE_SIZES, grid_sizes: tuple[int, int, int] = GRID_SIZES,
) -> np.ndarray:
    """(len(SUMMARY_KEYS),) means (Eq. 33) and grid worst cases of the total twist (SI units)."""
    rule = cylinder_rule(params.workspace, *rule_sizes)
    pts = np.concatenate([rule.points, cylinder_grid(params.workspace, *grid_sizes)])
    tw = np.asarray(model(params, pts, wrench), dtype=float)
    return summary_of(rule.mean(tw[: len(rule.weights)]), tw)


@dataclass(frozen=True)
class Axis:
    """A swept parameter and its values (floats, or option strings for a reading)."""

    name: str
    values: tuple


def parse_axis(text: str, base: Params | Callable[[str], float | str]) -> Axis:
    """``NAME=START:STOP:N`` (N evenly spaced values, ends included) or ``NAME=V1,V2,...``; ``base``: the
    3-SPR's parameters or a lookup name -> value (:func:`spr3pin.studies.uncertainty.machine_value`)."""
    if "=" not in text:
        raise InputError(f"a swept parameter is NAME=START:STOP:N or NAME=V1,V2,...; got {text!r}")
    name, spec = text.split("=", 1)
    name = name.strip()
    cur = get_value(base, name) if isinstance(base, Params) else base(name)
    try:
        if ":" in spec:
            start, stop, count = spec.split(":")
            n = int(count)
            if not 1 <= n <= MAX_POINTS:
                raise ValueError(f"N must be an integer from 1 to {MAX_POINTS:,}")
            values: tuple = tuple(float(v) for v in np.linspace(float(start), float(stop), n))
        elif isinstance(cur, str):
            values = tuple(v.strip() for v in spec.split(","))
        else:
            values = tuple(float(v) for v in spec.split(","))
    except ValueError as exc:
        raise InputError(f"bad values for {name}: {spec!r} ({exc})") from None
    if not isinstance(cur, str) and not np.all(np.isfinite(values)):
        raise InputError(f"bad values for {name}: {spec!r} (the values must be finite numbers)")
    return Axis(name, values)


@dataclass(frozen=True)
class SweepResult:
    axes: tuple[Axis, ...]
    points: list[tuple]  # the parameter values of each row, in grid order (first axis slowest)
    table: np.ndarray  # (len(points), len(SUMMARY_KEYS))


def _task(item: tuple) -> np.ndarray:
    params, wrench, model, rule_sizes, grid_sizes = item
    return workspace_summary(params, wrench, model, rule_sizes, grid_sizes)


def grid_params(base: Params, axes: tuple[Axis, ...]) -> tuple[list[tuple], list[Params]]:
    """The grid points and their validated parameter sets (a bad point is an error naming it)."""
    points = list(itertools.product(*(a.values for a in axes)))
    names = [a.name for a in axes]
    sets = [with_values(base, names, pt, what="sweep point") for pt in points]
    return points, sets


def _check_axes(axes: tuple[Axis, ...]) -> None:
    if not 1 <= len(axes) <= 2:
        raise InputError("a sweep takes one or two parameters")
    if len({a.name for a in axes}) != len(axes):
        raise InputError(f"a sweep takes two different parameters; {axes[0].name} is given twice")
    total = int(np.prod([len(a.values) for a in axes]))
    if total > MAX_POINTS:
        raise InputError(f"the sweep has {total:,} grid points; the limit is {MAX_POINTS:,}")


def machine_sweep(m: Machine, axes: tuple[Axis, ...], wrench: ArrayLike | None = None, *,
                  rule_sizes: tuple[int, int, int] = MACHINE_RULE_SIZES, grid_sizes: tuple[int, int, int] = MACHINE_GRID_SIZES,
                  progress: bool = False, executor: Executor = SERIAL) -> SweepResult:
    """The summary of :data:`SUMMARY_KEYS` of a machine from files over the grid of ``axes`` (1 or 2 of its
    named parameters; module docstring): the nodes assembled once here, the statics of each point one task on
    ``executor`` (:func:`spr3pin.studies.machine_nodes.twists_over`: the same bits whatever the executor)."""
    from ..closedloop.parameters import with_values as machine_with_values  # Pinocchio only for a machine
    from .machine_nodes import nodes, twists_over

    _check_axes(axes)
    if any(isinstance(v, str) for a in axes for v in a.values):
        raise InputError("a machine's named parameters are numbers")
    points = list(itertools.product(*(a.values for a in axes)))
    names = [a.name for a in axes]
    sets = [machine_with_values(m, dict(zip(names, pt))) for pt in points]  # every point checked before computing
    w = None if wrench is None else np.asarray(wrench, dtype=float)
    nd = nodes(m, rule_sizes, grid=grid_sizes, progress=progress)
    with executor.connected() as ex:
        tws = twists_over(m, sets, nd, w, executor=ex, progress=progress, desc="sweep")
    rows = [summary_of(nd.mean(tw), tw) for tw in tws]
    return SweepResult(axes=tuple(axes), points=points, table=np.array(rows))


def run_sweep(
    base: Params, axes: tuple[Axis, ...], wrench: ArrayLike | None = None, *, model: DeflectionModel = closed_form,
    workers: int | None = 1, scheduler: object = None, progress: bool = False,
    rule_sizes: tuple[int, int, int] = RULE_SIZES, grid_sizes: tuple[int, int, int] = GRID_SIZES,
) -> SweepResult:
    """Evaluate :func:`workspace_summary` over the grid of ``axes`` (1 or 2) serially (``workers=1``), on
    local processes, or on the Dask cluster ``scheduler``."""
    _check_axes(axes)
    points, sets = grid_params(base, axes)
    w = None if wrench is None else np.asarray(wrench, dtype=float)
    items = [(p, w, model, tuple(rule_sizes), tuple(grid_sizes)) for p in sets]
    rows = map_tasks(_task, items, workers=workers, scheduler=scheduler, progress=progress, desc="sweep")
    return SweepResult(axes=tuple(axes), points=points, table=np.array(rows))

"""``spr3pin sweep``: workspace-mean and worst-case deflection over one or two parameters (table + plot), of
the built-in 3-SPR or of a machine from files (``--robot``: its named parameters)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..registry import get_model
from ..studies.plots import plot_sweep, write_csv
from ..studies.sweep import SUMMARY_KEYS, SweepResult, machine_sweep, parse_axis, run_sweep
from ..studies.uncertainty import machine_value
from ._common import (
    add_json_arg,
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    add_wrench_arg,
    check_output_prefix,
    executor_from,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, robot_from

__all__ = ["PLOTTED", "add_parser", "robot_plotted", "run", "run_robot"]

PLOTTED = {"mean_dy": ("mean dy (mm)", 1e3), "mean_dthx": ("mean dthx (1e-4 rad)", 1e4),
           "max_dp": ("worst |dp| (mm)", 1e3), "max_rot": ("worst |dtheta| (1e-4 rad)", 1e4)}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sweep", help="design sweep over one or two parameters",
        description="Workspace-mean (second Eq. 33) and worst-case deflection of P under gravity (and --wrench) over a grid "
        "of one or two parameters, written as PREFIX.csv and PREFIX.png. Parameters are section.field "
        "(e.g. mass.m_P, compliance.c_y4y4_lbody_max, compliance.s_joint.1.xx, readings.self_weight). Runs on all local "
        "cores, or on a Dask cluster with --scheduler. With --robot: over one or two of the machine's named parameters "
        "(spr3pin params --robot), the means over its [workspace] cylinder and the worst cases over a grid of it that "
        "includes the boundary, at the tool frame: the nodes assembled once, each point one task on --workers or --scheduler "
        "(the same files bitwise).",
    )
    p.add_argument("--param", action="append", required=True, metavar="NAME=START:STOP:N",
                   help="swept parameter, NAME=START:STOP:N (SI units, ends included) or NAME=V1,V2,...; give it once or twice")
    p.add_argument("--out", default="sweep", metavar="PREFIX", help="output prefix (default: sweep)")
    add_parallel_args(p, default_workers=None)
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    add_robot_arg(p, axis=False, rpy=False)
    return p


def robot_plotted(table: np.ndarray, length: float) -> dict[str, tuple[str, float]]:
    """The plotted columns of a machine: the mean translation and rotation components of the largest |mean|
    (over the sweep; which ones depends on the machine), each only if it is above round-off somewhere against the
    whole table (:func:`spr3pin.studies.roundoff.negligible`, rotations times ``length``, the workspace radius:
    a symmetric platform's mean rotations are zero), and the worst |dp| and |dtheta|."""
    from ..studies.roundoff import negligible

    means = np.abs(table[:, :6])
    ok = ~np.all(negligible(means, length) | (means == 0.0), axis=0)  # above round-off at some point (g = 0: all zero)
    peak = np.where(ok, means.max(axis=0), -1.0)
    out = {}
    for unit, scale, comps in (("mm", 1e3, range(3)), ("1e-4 rad", 1e4, range(3, 6))):
        best = max(comps, key=lambda i: peak[i])
        if peak[best] >= 0.0:
            out[SUMMARY_KEYS[best]] = (f"{SUMMARY_KEYS[best].replace('_', ' ')} ({unit})", scale)
    return {**out, "max_dp": ("worst |dp| (mm)", 1e3), "max_rot": ("worst |dtheta| (1e-4 rad)", 1e4)}


def _left_out(plotted: dict[str, tuple[str, float]]) -> str | None:
    """The line saying which kind of mean is not plotted (zero to round-off), or None."""
    kinds = [w for w, keys in (("translations", SUMMARY_KEYS[:3]), ("rotations", SUMMARY_KEYS[3:6]))
             if not any(k in plotted for k in keys)]
    return f"mean {' and '.join(kinds)}: zero to round-off at every point (not plotted; in the CSV)" if kinds else None


def _write_and_print(args: argparse.Namespace, res: SweepResult, plotted: dict[str, tuple[str, float]], head: dict, title: str) -> int:
    names = [a.name for a in res.axes]
    prefix = Path(args.out)
    rows = [[*(v if isinstance(v, str) else float(v) for v in pt), *row] for pt, row in zip(res.points, res.table)]
    csv = write_csv(prefix.with_name(prefix.name + ".csv"), [*names, *SUMMARY_KEYS], rows)
    ax_vals = [np.arange(len(a.values)) if isinstance(a.values[0], str) else np.array(a.values) for a in res.axes]
    series = {lab: res.table[:, SUMMARY_KEYS.index(k)] * s for k, (lab, s) in plotted.items()}
    png = plot_sweep(prefix.with_name(prefix.name + ".png"), names, ax_vals, series, title + " (gravity" + (" + wrench)" if args.wrench else ")"))
    if args.json:
        print_json({**head, "parameters": names, "columns": [*names, *SUMMARY_KEYS], "rows": rows, "csv": str(csv), "png": str(png)})
        return 0
    wn = [max(12, len(n) + 2) for n in names]
    wl = [len(lab) + 2 for lab, _ in plotted.values()]
    print("".join(f"{n:>{w}s}" for n, w in zip(names, wn)) + "".join(f"{lab:>{w}s}" for (lab, _), w in zip(plotted.values(), wl)))
    for pt, row in zip(res.points, res.table):
        vals = "".join(f"{v:>{w}s}" if isinstance(v, str) else f"{v:>{w}.5g}" for v, w in zip(pt, wn))
        print(vals + "".join(f"{row[SUMMARY_KEYS.index(k)] * s:>{w}.5g}" for (k, (_, s)), w in zip(plotted.items(), wl)))
    note = _left_out(plotted)
    if note:
        print(note)
    print(f"wrote {csv} and {png}")
    return 0


def run_robot(args: argparse.Namespace) -> int:
    """``sweep --robot PATH``: the summary over one or two of the machine's named parameters."""
    from ..studies.machine_map import workspace_of

    m = robot_from(args, ("params",))
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    radius = workspace_of(m).radius  # the round-off test of the plotted means: checked before computing
    axes = tuple(parse_axis(t, machine_value(m)) for t in args.param)
    res = machine_sweep(m, axes, args.wrench, progress=sys.stderr.isatty(), executor=executor_from(args))
    return _write_and_print(args, res, robot_plotted(res.table, radius), {"robot": m.name, "axes": m.frame},
                            f"spr3pin sweep --robot {m.name}")


def run(args: argparse.Namespace) -> int:
    check_output_prefix(args.out, (".csv", ".png"))
    executor_from(args)  # --scheduler checked before computing
    if args.robot is not None:
        return run_robot(args)
    params = params_from(args)
    model = get_model(model_from(args))
    axes = tuple(parse_axis(t, params) for t in args.param)
    res = run_sweep(params, axes, args.wrench, model=model, workers=args.workers, scheduler=args.scheduler, progress=sys.stderr.isatty())
    return _write_and_print(args, res, PLOTTED, {"model": args.model}, "spr3pin sweep")

"""``spr3pin sweep``: workspace-mean and worst-case deflection over one or two parameters (table + plot)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..registry import get_model
from ..studies.plots import plot_sweep, write_csv
from ..studies.sweep import SUMMARY_KEYS, parse_axis, run_sweep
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

__all__ = ["PLOTTED", "add_parser", "run"]

PLOTTED = {"mean_dy": ("mean dy (mm)", 1e3), "mean_dthx": ("mean dthx (1e-4 rad)", 1e4),
           "max_dp": ("worst |dp| (mm)", 1e3), "max_rot": ("worst |dtheta| (1e-4 rad)", 1e4)}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sweep", help="design sweep over one or two parameters",
        description="Workspace-mean (second Eq. 33) and worst-case deflection of P under gravity (and --wrench) over a grid "
        "of one or two parameters, written as PREFIX.csv and PREFIX.png. Parameters are section.field "
        "(e.g. mass.m_P, compliance.c_y4y4_lbody_max, compliance.s_joint.1.xx, readings.self_weight). Runs on all local "
        "cores, or on a Dask cluster with --scheduler.",
    )
    p.add_argument("--param", action="append", required=True, metavar="NAME=START:STOP:N",
                   help="swept parameter, NAME=START:STOP:N (SI units, ends included) or NAME=V1,V2,...; give it once or twice")
    p.add_argument("--out", default="sweep", metavar="PREFIX", help="output prefix (default: sweep)")
    add_parallel_args(p, default_workers=None)
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    check_output_prefix(args.out, (".csv", ".png"))
    executor_from(args)  # --scheduler checked before computing
    params = params_from(args)
    model = get_model(model_from(args))
    axes = tuple(parse_axis(t, params) for t in args.param)
    res = run_sweep(params, axes, args.wrench, model=model, workers=args.workers, scheduler=args.scheduler, progress=True)
    names = [a.name for a in axes]
    prefix = Path(args.out)
    rows = [[*(v if isinstance(v, str) else float(v) for v in pt), *row] for pt, row in zip(res.points, res.table)]
    csv = write_csv(prefix.with_name(prefix.name + ".csv"), [*names, *SUMMARY_KEYS], rows)
    ax_vals = [np.arange(len(a.values)) if isinstance(a.values[0], str) else np.array(a.values) for a in axes]
    series = {lab: res.table[:, SUMMARY_KEYS.index(k)] * s for k, (lab, s) in PLOTTED.items()}
    png = plot_sweep(prefix.with_name(prefix.name + ".png"), names, ax_vals, series, "spr3pin sweep (gravity" + (" + wrench)" if args.wrench else ")"))
    if args.json:
        print_json({"model": args.model, "parameters": names, "columns": [*names, *SUMMARY_KEYS], "rows": rows, "csv": str(csv), "png": str(png)})
        return 0
    wn = [max(12, len(n) + 2) for n in names]
    wl = [len(lab) + 2 for lab, _ in PLOTTED.values()]
    print("".join(f"{n:>{w}s}" for n, w in zip(names, wn)) + "".join(f"{lab:>{w}s}" for (lab, _), w in zip(PLOTTED.values(), wl)))
    for pt, row in zip(res.points, res.table):
        vals = "".join(f"{v:>{w}s}" if isinstance(v, str) else f"{v:>{w}.5g}" for v, w in zip(pt, wn))
        print(vals + "".join(f"{row[SUMMARY_KEYS.index(k)] * s:>{w}.5g}" for (k, (_, s)), w in zip(PLOTTED.items(), wl)))
    print(f"wrote {csv} and {png}")
    return 0

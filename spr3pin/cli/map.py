"""``spr3pin map``: deflection maps over the task workspace (the paper's Figs. 9-12), global indices
(second Eq. 33) with their convergence, and the mirror-symmetry check."""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from ..errors import InputError
from ..io import check_output_dir
from ..paper.closedform import CUTTING_WRENCH
from ..paper.reproduce import PAPER_SCALE
from ..studies.machine_map import FILES as MACHINE_MAP_FILES
from ..studies.workspace import DEFAULT_CHUNK, parse_grid
from ..studies.workspace_report import (
    CONVERGENCE_ORDERS,
    DATA,
    FIGURES,
    INDEX_ORDER,
    MANIFEST,
    SYMMETRY_ORDER,
    compute,
    format_tables,
    write,
)
from ._common import (
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    bounded_int,
    check_size,
    executor_from,
    finite_float,
    model_from,
    params_from,
)
from .machine_args import add_robot_arg, robot_from

__all__ = ["add_parser", "run", "run_robot"]


def _orders(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--orders must be comma-separated integers >= 1 (e.g. 1,2,4,8,16), got {text!r}") from None
    if not vals or min(vals) < 1 or max(vals) > 400:
        raise InputError(f"--orders must be integers from 1 to 400, got {text!r}")
    return vals


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "map", help="deflection maps over the task workspace, global indices, symmetry check",
        description="Closed-form deflection (--model paper or completed) over the task workspace: the six components of $t,G on the layers z = H, "
        "H + h/2, H + h (Fig. 9), $t,G(2..4) split into platform and limb weight (Fig. 10) and the limb part into "
        "$t,GL' and $t,GL'' (Fig. 11) at z = H + h/2, the contribution of each component group to the workspace "
        "means (Fig. 12); the same for the external wrench. Global indices (second Eq. 33) by Gauss-Legendre in "
        "radius and height and the trapezoid rule in angle, with a convergence table; the y-O-z mirror parity. "
        "Writes PNG figures, maps.npz, CSV tables, indices.json, tables.md and params.toml into --out.",
    )
    p.add_argument("--grid", default="31", metavar="N|NRxNT",
                   help="polar map grid per layer: N radii from 0 to R and 4(N-1) angles, or NR radii x NT angles (default 31; "
                   "11 with --robot)")
    p.add_argument("--out", default="maps", metavar="DIR", help="output folder (default ./maps)")
    add_params_arg(p)
    p.add_argument("--wrench", nargs=6, type=finite_float, metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"), default=None,
                   help="external wrench at P in the base frame (N, N m); default the paper's cutting wrench 215 -10 -25 1 21.5 0")
    p.add_argument("--order", type=bounded_int(1), default=INDEX_ORDER, help=f"quadrature order of the global indices (default {INDEX_ORDER}; 4 with --robot)")
    p.add_argument("--orders", default=",".join(map(str, CONVERGENCE_ORDERS)),
                   help="orders of the convergence table, comma separated (default %(default)s)")
    p.add_argument("--symmetry-order", type=bounded_int(1), default=SYMMETRY_ORDER,
                   help=f"quadrature order of the symmetry check (default {SYMMETRY_ORDER})")
    p.add_argument("--chunk", type=bounded_int(1, "chunk"), default=DEFAULT_CHUNK, help=f"poses per batch (default {DEFAULT_CHUNK})")
    p.add_argument("--no-figures", action="store_true", help="write the data files only")
    add_model_arg(p, accepts=("paper", "completed"),
                  why="the maps need a batched closed form with the decomposition of Eqs. (21)-(22) and the group "
                  "contributions of Fig. 12 (1e4-1e7 poses)")
    add_robot_arg(p, axis=False, rpy=False)
    add_parallel_args(p)
    return p


def run_robot(args: argparse.Namespace) -> int:
    """``map --robot PATH``: the twists at the tool over the workspace of the machine's springs file."""
    from ..studies.machine_map import machine_map
    from ..studies.machine_map import write as write_map

    m = robot_from(args, ("params",))
    ex = executor_from(args)
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    if (args.orders != ",".join(map(str, CONVERGENCE_ORDERS)) or args.symmetry_order != SYMMETRY_ORDER
            or args.chunk != DEFAULT_CHUNK):
        raise InputError("--orders, --symmetry-order and --chunk are options of the built-in 3-SPR's map, not of --robot")
    n_rho, n_theta = parse_grid("11" if args.grid == "31" else args.grid)
    grid = args.grid if args.grid != "31" else "11"
    check_size(f"--grid {grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), "machine_poses")
    check_size(f"--order {args.order}", 4 * args.order**3, "machine_poses")
    out = check_output_dir(args.out, "--out", names=MACHINE_MAP_FILES)
    t0 = time.perf_counter()
    mp = machine_map(m, n_rho, n_theta, args.wrench, order=min(args.order, 4) if args.order == INDEX_ORDER else args.order,
                     progress=sys.stderr.isatty(), executor=ex)
    paths = write_map(mp, out, with_figures=not args.no_figures)
    print(f"{m.name}: volume means over the workspace (quadrature order {mp.order}), mm and 1e-4 rad")
    for k, v in mp.means.items():
        print(f"  {k:<20s}" + "".join(f"{x:>12.5g}" for x in v * PAPER_SCALE))
    print(f"wrote {len(paths)} files to {args.out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    ex = executor_from(args)
    n_rho, n_theta = parse_grid(args.grid)
    orders = _orders(args.orders)
    check_size(f"--grid {args.grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), "poses_closed_form")
    # cylinder_quadrature of order n: n radii x 4n angles x n heights
    for opt, n in (("--order", args.order), ("--symmetry-order", args.symmetry_order), *(("--orders", o) for o in orders)):
        check_size(f"{opt} {n}", 4 * n**3, "poses_closed_form")
    out = check_output_dir(args.out, "--out", names=(*DATA, *FIGURES, MANIFEST))
    model = model_from(args)
    params = params_from(args)
    wrench = CUTTING_WRENCH if args.wrench is None else np.array(args.wrench)
    t0 = time.perf_counter()
    report = compute(params, n_rho, n_theta, wrench, index_order=args.order, orders=orders, symmetry_order=args.symmetry_order,
                     chunk=args.chunk, progress=sys.stderr.isatty(), model=model, executor=ex)
    paths = write(report, out, with_figures=not args.no_figures, progress=sys.stderr.isatty(), executor=ex)
    print(format_tables(report))
    print(f"wrote {len(paths)} files to {args.out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
    return 0

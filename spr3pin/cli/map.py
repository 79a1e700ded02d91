"""``spr3pin map``: deflection maps over the task workspace (the paper's Figs. 9-12), global indices
(second Eq. 33) with their convergence, and the mirror-symmetry check."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io import check_output_dir
from ..paper.closedform import CUTTING_WRENCH
from ..paper.reproduce import PAPER_SCALE
from ..registry import decomposed_names, split_names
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
    left_out_figures,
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

__all__ = ["CLOSED_FORM_DEFAULTS", "ROUTE_DEFAULTS", "MapDefaults", "add_parser", "run", "run_robot"]


@dataclass(frozen=True)
class MapDefaults:
    """The map's grid, quadrature orders and chunk when the options are not given."""

    grid: str
    order: int
    orders: str
    symmetry_order: int
    chunk: int


#: For the batched closed forms (--model paper, completed).
CLOSED_FORM_DEFAULTS = MapDefaults(grid="31", order=INDEX_ORDER, orders=",".join(map(str, CONVERGENCE_ORDERS)),
                                   symmetry_order=SYMMETRY_ORDER, chunk=DEFAULT_CHUNK)
#: For the models evaluated pose after pose (--model pinocchio, pinocchio-component, fe): 3,864 poses in all (1,320 on
#: the grid, 256 nodes, 1,264 in the convergence table, 4 x 256 in the symmetry check), in
#: chunks of 64 poses (the tasks spread over --workers or a cluster). The grid and order also of --robot.
ROUTE_DEFAULTS = MapDefaults(grid="11", order=4, orders="1,2,3,4,6", symmetry_order=4, chunk=64)
#: The size limit of a map by each kind of model (cli._common.LIMITS).
_LIMIT = {"fe": "machine_poses"}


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
        description="Deflection over the task workspace by --model (the closed forms paper or completed, the Pinocchio "
        "routes pinocchio or pinocchio-component, the FE frame fe): the six components of $t,G on the layers z = H, "
        "H + h/2, H + h (Fig. 9), $t,G(2..4) split into platform and limb weight (Fig. 10) and the limb part into "
        "$t,GL' and $t,GL'' (Fig. 11) at z = H + h/2, the contribution of each component group to the workspace "
        "means (Fig. 12); the same for the external wrench. Global indices (second Eq. 33) by Gauss-Legendre in "
        "radius and height and the trapezoid rule in angle, with a convergence table; the y-O-z mirror parity. "
        "The FE frame does not split the limbs' part nor give group shares: no Fig. 11, no Fig. 12. "
        "Writes PNG figures, maps.npz, CSV tables, indices.json, tables.md and params.toml into --out. "
        "--workers N or --scheduler ADDRESS spread the chunks of poses (the same files, bitwise).",
    )
    cf, rt = CLOSED_FORM_DEFAULTS, ROUTE_DEFAULTS
    p.add_argument("--grid", default=None, metavar="N|NRxNT",
                   help=f"polar map grid per layer: N radii from 0 to R and 4(N-1) angles, or NR radii x NT angles (default "
                   f"{cf.grid}; {rt.grid} with --robot and the models of Pinocchio and FE)")
    p.add_argument("--out", default="maps", metavar="DIR", help="output folder (default ./maps)")
    add_params_arg(p)
    p.add_argument("--wrench", nargs=6, type=finite_float, metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"), default=None,
                   help="external wrench at P in the base frame (N, N m); default the paper's cutting wrench 215 -10 -25 1 21.5 0")
    p.add_argument("--order", type=bounded_int(1), default=None,
                   help=f"quadrature order of the global indices (default {cf.order}; {rt.order} with --robot and the "
                   "models of Pinocchio and FE)")
    p.add_argument("--orders", default=None,
                   help=f"orders of the convergence table, comma separated (default {cf.orders}; {rt.orders} with the "
                   "models of Pinocchio and FE)")
    p.add_argument("--symmetry-order", type=bounded_int(1), default=None,
                   help=f"quadrature order of the symmetry check (default {cf.symmetry_order}; {rt.symmetry_order} with "
                   "the models of Pinocchio and FE)")
    p.add_argument("--chunk", type=bounded_int(1, "chunk"), default=None,
                   help=f"poses per batch, the unit of work handed to --workers or a cluster (default {cf.chunk}; "
                   f"{rt.chunk} with the models of Pinocchio and FE)")
    p.add_argument("--no-figures", action="store_true", help="write the data files only")
    add_model_arg(p, accepts=split_names(), why="the maps need the model's parts")
    add_robot_arg(p, axis=False, rpy=False)
    add_parallel_args(p)
    return p


def run_robot(args: argparse.Namespace) -> int:
    """``map --robot PATH``: the twists at the tool over the workspace of the machine's springs file."""
    from ..studies.machine_map import FILES as MACHINE_MAP_FILES
    from ..studies.machine_map import machine_map, workspace_of
    from ..studies.machine_map import write as write_map

    m = robot_from(args, ("params",))
    ex = executor_from(args)
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    if args.orders is not None or args.symmetry_order is not None or args.chunk is not None:
        raise InputError("--orders, --symmetry-order and --chunk are options of the built-in 3-SPR's map, not of --robot")
    grid = ROUTE_DEFAULTS.grid if args.grid is None else args.grid
    order = ROUTE_DEFAULTS.order if args.order is None else args.order
    n_rho, n_theta = parse_grid(grid)
    check_size(f"--grid {grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), "machine_poses")
    check_size(f"--order {order}", 4 * order**3, "machine_poses")
    out = check_output_dir(args.out, "--out", names=MACHINE_MAP_FILES)
    t0 = time.perf_counter()
    mp = machine_map(m, n_rho, n_theta, args.wrench, order=order, progress=sys.stderr.isatty(), executor=ex)
    paths = write_map(mp, out, with_figures=not args.no_figures)
    from ..studies.roundoff import cells, footnote, negligible

    print(f"{m.name}: volume means over the workspace (quadrature order {mp.order}), mm and 1e-4 rad, axes {mp.axes}")
    print(f"  {'':<20s}" + "".join(f"{c:>12s}" for c in ("dx", "dy", "dz", "dthx", "dthy", "dthz")))
    rows = list(mp.means.items())
    radius = workspace_of(m).radius
    zero = negligible(np.array([v for _, v in rows]), radius)
    for (k, v), z in zip(rows, zero):
        print(f"  {k:<20s}" + cells(v * PAPER_SCALE, z))
    if zero.any():
        print(footnote(radius, "means.json has"))
    print(f"wrote {len(paths)} files to {args.out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    ex = executor_from(args)
    model = model_from(args)
    closed = model in decomposed_names()
    d = CLOSED_FORM_DEFAULTS if closed else ROUTE_DEFAULTS
    grid: str = d.grid if args.grid is None else args.grid
    order: int = d.order if args.order is None else args.order
    symmetry_order: int = d.symmetry_order if args.symmetry_order is None else args.symmetry_order
    chunk: int = d.chunk if args.chunk is None else args.chunk
    n_rho, n_theta = parse_grid(grid)
    orders = _orders(d.orders if args.orders is None else args.orders)
    limit = "poses_closed_form" if closed else _LIMIT.get(model, "poses_pinocchio_map")
    check_size(f"--grid {grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), limit)
    # cylinder_quadrature of order n: n radii x 4n angles x n heights
    for opt, n in (("--order", order), ("--symmetry-order", symmetry_order), *(("--orders", o) for o in orders)):
        check_size(f"{opt} {n}", 4 * n**3, limit)
    out = check_output_dir(args.out, "--out", names=(*DATA, *FIGURES, MANIFEST))
    params = params_from(args)
    wrench = CUTTING_WRENCH if args.wrench is None else np.array(args.wrench)
    t0 = time.perf_counter()
    report = compute(params, n_rho, n_theta, wrench, index_order=order, orders=orders, symmetry_order=symmetry_order,
                     chunk=chunk, progress=sys.stderr.isatty(), model=model, executor=ex)
    paths = write(report, out, with_figures=not args.no_figures, progress=sys.stderr.isatty(), executor=ex)
    print(format_tables(report))
    for name, why in ({} if args.no_figures else left_out_figures(report)).items():
        print(f"not drawn: {name} ({why})")
    print(f"wrote {len(paths)} files to {args.out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
    return 0

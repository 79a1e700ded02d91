"""``spr3pin uncertainty``: deflection bands under the paper's uncertain readings and user tolerances, or
(``--robot``) under tolerances on a machine's named parameters."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..errors import InputError
from ..registry import get_model
from ..studies.uncertainty import READING_RANGES, Bands, machine_uncertainty, machine_value, parse_tolerance, uncertainty
from ._common import (
    LIMITS,
    add_json_arg,
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    check_size,
    checked_pose,
    executor_from,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, pose_from, refuse_axis_without_robot, robot_from

__all__ = ["ROBOT_GRID", "add_parser", "run", "run_robot"]

#: The quadrature of --robot (n_rho, n_theta, n_z): each node is a pose of the generic statics per scenario.
ROBOT_GRID = (4, 8, 2)


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "uncertainty", help="deflection bands under the uncertain readings and tolerances",
        description="Bands of the deflection at a pose and of the workspace means (second Eq. 33) over the readings the "
        "paper leaves open: " + "; ".join(
            f"{r.name} in [{r.lo:g}, {r.hi:g}]" if r.options is None else f"{r.name} in {{{', '.join(r.options)}}}" for r in READING_RANGES
        ) + ", and over --tol ranges. --method interval (vertex enumeration: exact for compliances and masses) or montecarlo. "
        "With --robot: over --tol ranges of the machine's named parameters (spr3pin params --robot), the twist at the tool "
        "(--pose, --axis) and the volume means over its [workspace] cylinder; the interval band is exact for link masses "
        "and gravity, a vertex band otherwise. --workers N or --scheduler ADDRESS spread the scenarios (with --robot "
        "the nodes are assembled once, each scenario one task); the Monte Carlo draws are made once from --seed: the "
        "same bands bitwise.",
    )
    add_pose_arg(p, required=False)
    p.add_argument("--tol", action="append", default=[], metavar="NAME=RANGE",
                   help="a tolerance: NAME=LO:HI (SI), NAME=5%% (nominal +- 5 %%), NAME=+-X, or NAME=A,B (reading options); a lone "
                   "sign (-5%%) is refused: a one-sided range is LO:HI; repeatable")
    p.add_argument("--no-readings", action="store_true", help="keep the settled readings fixed (only the --tol ranges)")
    p.add_argument("--method", choices=("interval", "montecarlo"), default="interval", help="default: interval")
    p.add_argument("--samples", type=bounded_int(1, "samples"), default=200, metavar="N", help=f"Monte Carlo samples (default 200, at most {LIMITS['samples']:,})")
    p.add_argument("--seed", type=bounded_int(0, "seed"), default=0, help="Monte Carlo seed (default 0)")
    add_parallel_args(p)
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    add_robot_arg(p)
    p.add_argument("--grid", nargs=3, type=bounded_int(1), default=None, metavar=("NRHO", "NTHETA", "NZ"),
                   help=f"with --robot: the quadrature nodes of the means (default {' '.join(map(str, ROBOT_GRID))})")
    return p


def _report(b: Bands, args: argparse.Namespace, model: str | None, robot: str | None, axes: str | None = None,
            length: float = 1.0) -> None:
    """The bands as JSON or a table; with ``robot``, in the machine's ``axes``, a pose's or mean's twist
    components that are zero to round-off at the nominal (:func:`spr3pin.studies.roundoff.significant`,
    rotations times ``length``) printed ``~0`` (the JSON keeps the computed values)."""
    stats = {"nominal": b.nominal, "lo": b.lo, "hi": b.hi, "mean": b.mean, "std": b.std, "p2.5": b.percentile(2.5), "p97.5": b.percentile(97.5)}
    if args.json:
        head = {"model": model} if robot is None else {"robot": robot, "axes": axes}
        print_json({
            **head, "method": b.method, "exact": b.exact, "scenarios": len(b.scenarios),
            "ranges": [{"name": r.name, "lo": r.lo, "hi": r.hi, "options": r.options} for r in b.ranges],
            "outputs": {k: {s: v[i] for s, v in stats.items()} for i, k in enumerate(b.keys)},
            "units": "SI: m, rad",
        })
        return
    kind = "exact interval" if b.exact else ("vertex band (not a guaranteed bound)" if b.method == "interval" else f"Monte Carlo, seed {args.seed}")
    out = ([] if robot is None else [f"robot {robot}: twist at the tool frame, axes {axes}"]) + [f"{len(b.scenarios)} scenarios ({kind}) over: " + "; ".join(
        f"{r.name} [{r.lo:g}, {r.hi:g}]" if r.options is None else f"{r.name} {{{', '.join(r.options)}}}" for r in b.ranges)]
    out.append(f"  {'output [mm, 1e-4 rad]':<22s}" + "".join(f"{s:>11s}" for s in stats))
    from ..studies.roundoff import cells, footnote

    zero = _round_off(b, length) if robot is not None else set()
    for i, k in enumerate(b.keys):
        sc = 1e3 if k[-2:] in ("dx", "dy", "dz") else 1e4
        out.append(f"  {k:<22s}" + cells([v[i] * sc for v in stats.values()], [k in zero] * len(stats), 11, ".4g"))
    if zero:
        out.append(footnote(length).replace("largest entry", "largest component of its twist at the nominal"))
    print("\n".join(out))


def _round_off(b: Bands, length: float) -> set[str]:
    """The keys ``<prefix>_<component>`` whose nominal is round-off within its (6,) twist (same prefix)."""
    from ..studies.roundoff import significant

    comps = ("dx", "dy", "dz", "dthx", "dthy", "dthz")
    out: set[str] = set()
    for prefix in {k.rsplit("_", 1)[0] for k in b.keys}:
        keys = [f"{prefix}_{c}" for c in comps]
        if all(k in b.keys for k in keys):
            ok = significant(np.array([b.nominal[b.keys.index(k)] for k in keys]), length)
            out |= {k for k, good in zip(keys, ok) if not good}
    return out


def run_robot(args: argparse.Namespace) -> int:
    """``uncertainty --robot PATH``: bands over tolerances on the machine's named parameters."""
    m = robot_from(args, ("params", "allow_outside", "no_readings"))
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    if not args.tol:
        raise InputError("give at least one --tol NAME=RANGE of the machine's named parameters (spr3pin params --robot lists them)")
    grid = ROBOT_GRID if args.grid is None else tuple(args.grid)
    check_size("--grid " + " ".join(map(str, grid)), int(np.prod(grid)), "poses_pinocchio")
    ranges = tuple(parse_tolerance(t, machine_value(m)) for t in args.tol)
    pose = None if args.pose is None else pose_from(args)
    b = machine_uncertainty(m, ranges, pose=pose, wrench=args.wrench, method=args.method, n=args.samples, seed=args.seed,
                            sizes=grid, progress=sys.stderr.isatty(), executor=executor_from(args))
    _report(b, args, None, m.name, m.frame, 1.0 if m.workspace is None else m.workspace.radius)
    return 0


def run(args: argparse.Namespace) -> int:
    executor_from(args)  # --scheduler checked before computing
    if args.robot is not None:
        return run_robot(args)
    refuse_axis_without_robot(args)
    if args.grid is not None:
        raise InputError("--grid needs --robot (the 3-SPR's means use the converged quadrature)")
    params = params_from(args)
    model = get_model(model_from(args))
    tols = [parse_tolerance(t, params) for t in args.tol]
    given = {r.name for r in tols}
    ranges = tuple(tols) if args.no_readings else tuple(r for r in READING_RANGES if r.name not in given) + tuple(tols)
    b = uncertainty(params, ranges, pose=None if args.pose is None else checked_pose(args, params), wrench=args.wrench,
                    method=args.method, n=args.samples, seed=args.seed, model=model, workers=args.workers,
                    scheduler=args.scheduler, progress=sys.stderr.isatty())
    _report(b, args, args.model, None)
    return 0

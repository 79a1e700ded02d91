"""``spr3pin uncertainty``: deflection bands under the paper's uncertain readings and user tolerances."""

from __future__ import annotations

import argparse

from ..registry import get_model
from ..studies.uncertainty import READING_RANGES, parse_tolerance, uncertainty
from ._common import (
    LIMITS,
    add_json_arg,
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    add_pose_arg,
    add_wrench_arg,
    bounded_int,
    checked_pose,
    executor_from,
    model_from,
    params_from,
    print_json,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "uncertainty", help="deflection bands under the uncertain readings and tolerances",
        description="Bands of the deflection at a pose and of the workspace means (second Eq. 33) over the readings the "
        "paper leaves open: " + "; ".join(
            f"{r.name} in [{r.lo:g}, {r.hi:g}]" if r.options is None else f"{r.name} in {{{', '.join(r.options)}}}" for r in READING_RANGES
        ) + ", and over --tol ranges. --method interval (vertex enumeration: exact for compliances and masses) or montecarlo.",
    )
    add_pose_arg(p, required=False)
    p.add_argument("--tol", action="append", default=[], metavar="NAME=RANGE",
                   help="a tolerance: NAME=LO:HI (SI), NAME=5%% (nominal +- 5 %%), NAME=+-X, or NAME=A,B (reading options); repeatable")
    p.add_argument("--no-readings", action="store_true", help="keep the settled readings fixed (only the --tol ranges)")
    p.add_argument("--method", choices=("interval", "montecarlo"), default="interval", help="default: interval")
    p.add_argument("--samples", type=bounded_int(1, "samples"), default=200, metavar="N", help=f"Monte Carlo samples (default 200, at most {LIMITS['samples']:,})")
    p.add_argument("--seed", type=bounded_int(0, "seed"), default=0, help="Monte Carlo seed (default 0)")
    add_parallel_args(p)
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    return p


def run(args: argparse.Namespace) -> int:
    executor_from(args)  # --scheduler checked before computing
    params = params_from(args)
    model = get_model(model_from(args))
    tols = [parse_tolerance(t, params) for t in args.tol]
    given = {r.name for r in tols}
    ranges = tuple(tols) if args.no_readings else tuple(r for r in READING_RANGES if r.name not in given) + tuple(tols)
    b = uncertainty(params, ranges, pose=None if args.pose is None else checked_pose(args, params), wrench=args.wrench,
                    method=args.method, n=args.samples, seed=args.seed, model=model, workers=args.workers,
                    scheduler=args.scheduler, progress=True)
    stats = {"nominal": b.nominal, "lo": b.lo, "hi": b.hi, "mean": b.mean, "std": b.std, "p2.5": b.percentile(2.5), "p97.5": b.percentile(97.5)}
    if args.json:
        print_json({
            "model": args.model, "method": b.method, "exact": b.exact, "scenarios": len(b.scenarios),
            "ranges": [{"name": r.name, "lo": r.lo, "hi": r.hi, "options": r.options} for r in b.ranges],
            "outputs": {k: {s: v[i] for s, v in stats.items()} for i, k in enumerate(b.keys)},
            "units": "SI: m, rad",
        })
        return 0
    kind = "exact interval" if b.exact else ("vertex band (not a guaranteed bound)" if b.method == "interval" else f"Monte Carlo, seed {args.seed}")
    out = [f"{len(b.scenarios)} scenarios ({kind}) over: " + "; ".join(
        f"{r.name} [{r.lo:g}, {r.hi:g}]" if r.options is None else f"{r.name} {{{', '.join(r.options)}}}" for r in b.ranges)]
    out.append(f"  {'output [mm, 1e-4 rad]':<22s}" + "".join(f"{s:>11s}" for s in stats))
    for i, k in enumerate(b.keys):
        sc = 1e3 if k[-2:] in ("dx", "dy", "dz") else 1e4
        out.append(f"  {k:<22s}" + "".join(f"{v[i] * sc:>11.4g}" for v in stats.values()))
    print("\n".join(out))
    return 0

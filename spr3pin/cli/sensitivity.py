"""``spr3pin sensitivity``: ranked exact sensitivities of the workspace-mean deflections (Eq. 33), of the
built-in 3-SPR or of a machine from files (``--robot``: its named parameters)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..errors import InputError
from ..paper.closedform import PAPER_SCALE
from ..studies.quadrature import cylinder_rule
from ..studies.sensitivity import COMPONENT_NAMES, EQ33, GROUP_OF, mean_sensitivity
from ._common import (
    add_json_arg,
    add_model_arg,
    add_params_arg,
    add_wrench_arg,
    bounded_int,
    check_size,
    model_from,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, robot_from

__all__ = ["ROBOT_GRID", "SCALE", "UNIT", "add_parser", "run", "run_robot"]

#: Default quadrature of --robot (n_rho, n_theta, n_z): each node is a pose of the generic statics.
ROBOT_GRID = (4, 8, 2)
_GRID = (8, 16, 4)

SCALE = PAPER_SCALE
UNIT = ("mm", "mm", "mm", "1e-4 rad", "1e-4 rad", "1e-4 rad")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sensitivity", help="which part to stiffen or lighten first: ranked sensitivities of the workspace means",
        description="Exact derivatives (from the model's linear structure) of the workspace-mean deflections, the second "
        "Eq. (33): volume means of dy, dz, dthx over the task cylinder, with respect to every compliance coefficient and "
        "mass, with the elasticities d ln|mean| / d ln p (a 1 %% softer part -> e %% more mean deflection), ranked, and "
        "summed per component group. Exact for the closed forms (--model paper, completed); central finite "
        "differences for the other models (2 evaluations per parameter over the quadrature nodes). With --robot: the "
        "volume means of the six twist components over the machine's [workspace] cylinder and their exact derivatives in "
        "its named parameters (spr3pin params --robot: spring scales, beam EI/EA/GJ, link masses, gravity), through the "
        "linear structure of its statics (unit-load shares), ranked, and summed per kind of parameter.",
    )
    p.add_argument("--rank-by", choices=list(COMPONENT_NAMES), default=None,
                   help="mean component to rank by: dy, dz or dthx for the built-in 3-SPR (default dy, Eq. 33); any of "
                   "dx dy dz dthx dthy dthz with --robot (default: the translation along gravity in the machine's axes)")
    p.add_argument("--top", type=bounded_int(1), default=None, metavar="N", help="print only the N first rows, N >= 1 (default: all)")
    p.add_argument("--grid", nargs=3, type=bounded_int(1), default=_GRID, metavar=("NRHO", "NTHETA", "NZ"),
                   help="quadrature nodes (Gauss-Legendre x trapezoid x Gauss-Legendre); default 8 16 4, converged to ~1e-8 "
                   f"({' '.join(map(str, ROBOT_GRID))} with --robot)")
    add_wrench_arg(p)
    add_model_arg(p)
    add_params_arg(p)
    add_json_arg(p)
    add_robot_arg(p, axis=False, rpy=False)
    return p


def _defined(v: np.ndarray) -> dict[str, float | None]:
    return {c: float(x) if np.isfinite(x) else None for c, x in zip(COMPONENT_NAMES, v)}


def _cell(v: float) -> str:
    return f"{v:>+10.4f}" if np.isfinite(v) else f"{'-':>10s}"


def run_robot(args: argparse.Namespace) -> int:
    """``sensitivity --robot PATH``: the workspace means' exact derivatives in the machine's named parameters."""
    from ..studies.machine_map import along_gravity
    from ..studies.machine_sensitivity import machine_sensitivity

    m = robot_from(args, ("params",))
    if args.model != "paper":
        raise InputError("--model is an option of the built-in 3-SPR, not of --robot")
    grid = ROBOT_GRID if tuple(args.grid) == _GRID else tuple(args.grid)
    check_size("--grid " + " ".join(map(str, grid)), int(np.prod(grid)), "poses_pinocchio")
    s = machine_sensitivity(m, None, args.wrench, grid, progress=sys.stderr.isatty())
    if args.rank_by is None:
        args.rank_by = COMPONENT_NAMES[along_gravity(m)]
    comp = COMPONENT_NAMES.index(args.rank_by)
    order = s.ranked(comp)[: args.top] if args.top else s.ranked(comp)
    by = "elasticity" if s.has_elasticity(comp) else "derivative per 1 % of p"
    el = s.elasticity
    if args.json:
        print_json({
            "robot": m.name, "axes": m.frame, "method": "exact", "mean": dict(zip(COMPONENT_NAMES, s.mean)), "rank_by": args.rank_by,
            "quadrature": s.sizes,
            "rows": [{"parameter": k, "kind": k.split(".", 1)[0], "value": s.value[k], "unit": s.unit[k],
                      "derivative": dict(zip(COMPONENT_NAMES, s.derivative[k])),
                      "elasticity": _defined(el[k])} for k in order],
            "kind_elasticity": {g: _defined(v) for g, v in s.kind_elasticity().items()},
            "units": "SI; mean in m and rad (the tool frame's twist, in the axes 'axes'); derivative in (m or rad) per unit of the parameter",
        })
        return 0
    means = ", ".join(f"{c} {v * SCALE[i]:+.5g} {UNIT[i]}" for i, (c, v) in enumerate(zip(COMPONENT_NAMES, s.mean)))
    w = max([30] + [len(k) + 1 for k in order])
    out = [f"{m.name}: derivatives exact (unit-load shares of the statics), {len(s.derivative)} named parameters, axes {m.frame}",
           f"workspace means ({s.sizes} nodes): {means}",
           f"ranked by |{by}| of mean {args.rank_by}"
           + ("" if by == "elasticity" else f" (mean {args.rank_by} is zero to round-off: it has no elasticity)")
           + f"; elasticity = d ln|mean| / d ln p, derivative of mean {args.rank_by} per 1 % of p",
           f"  {'rank':>4s} {'parameter':<{w}s} {'value':>11s} {'unit':<6s} {'d mean/1%':>12s}"
           + "".join(f"{'e(' + c + ')':>10s}" for c in COMPONENT_NAMES)]
    for r, k in enumerate(order, 1):
        d1 = 0.01 * s.value[k] * s.derivative[k][comp] * SCALE[comp]
        out.append(f"  {r:>4d} {k:<{w}s} {s.value[k]:>11.4g} {s.unit[k]:<6s} {d1:>+12.4g}"
                   + "".join(_cell(v) for v in el[k]))
    out.append(f"  (d mean/1% in {UNIT[comp]}; '-': a mean component that is zero to round-off has no elasticity)")
    out.append("per kind (sum of the elasticities: scaling all of a kind's parameters by 1 + x):")
    for g, v in s.kind_elasticity().items():
        out.append(f"  {g:<10s}" + "".join(f"{c:>6s} {x:+.4f}" if np.isfinite(x) else f"{c:>6s} {'-':>7s}" for c, x in zip(COMPONENT_NAMES, v)))
    print("\n".join(out))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    if args.rank_by is None:
        args.rank_by = "dy"
    if COMPONENT_NAMES.index(args.rank_by) not in EQ33:
        raise InputError(f"--rank-by {args.rank_by}: the built-in 3-SPR ranks the means of Eq. (33), "
                         + ", ".join(COMPONENT_NAMES[i] for i in EQ33) + " (any component with --robot)")
    check_size("--grid " + " ".join(map(str, args.grid)), int(np.prod(args.grid)), "poses_unchunked")
    model = model_from(args)
    params = params_from(args)
    s = mean_sensitivity(params, args.wrench, cylinder_rule(params.workspace, *args.grid), model=model,
                         progress=sys.stderr.isatty())
    comp = COMPONENT_NAMES.index(args.rank_by)
    order = s.ranked(comp)
    if args.top:
        order = order[: args.top]
    el = s.elasticity
    if args.json:
        print_json({
            "model": model, "method": s.method,
            "mean": dict(zip(COMPONENT_NAMES, s.mean)), "rank_by": args.rank_by, "quadrature": s.rule_sizes,
            "rows": [{"parameter": k, "group": GROUP_OF[k], "value": s.value[k], "derivative": dict(zip(COMPONENT_NAMES, s.derivative[k])),
                      "elasticity": dict(zip(COMPONENT_NAMES, el[k]))} for k in order],
            "group_elasticity": {g: dict(zip(COMPONENT_NAMES, v)) for g, v in s.group_elasticity().items()},
            "units": "SI; derivative in (m or rad) per unit of the parameter",
        })
        return 0
    means = ", ".join(f"{COMPONENT_NAMES[i]} {s.mean[i] * SCALE[i]:+.5g} {UNIT[i]}" for i in EQ33)
    out = [f"model {model}, derivatives: {s.method}",
           f"workspace means (Eq. 33, {s.rule_sizes} nodes): {means}",
           f"ranked by |elasticity| of mean {args.rank_by}; elasticity = d ln|mean| / d ln p, derivative of mean {args.rank_by} per 1 % of p",
           f"  {'rank':>4s} {'parameter':<30s} {'group':<10s} {'value':>11s} {'d mean/1%':>12s}"
           + "".join(f"{'e(' + COMPONENT_NAMES[i] + ')':>10s}" for i in EQ33)]
    for r, k in enumerate(order, 1):
        d1 = 0.01 * s.value[k] * s.derivative[k][comp] * SCALE[comp]
        out.append(f"  {r:>4d} {k:<30s} {GROUP_OF[k]:<10s} {s.value[k]:>11.4g} {d1:>+12.4g}" + "".join(f"{el[k][i]:>+10.4f}" for i in EQ33))
    out.append(f"  (d mean/1% in {UNIT[comp]})")
    out.append("per group (sum of the elasticities: scaling all of a group's compliances, or both masses, by 1 + x):")
    for g, v in sorted(s.group_elasticity().items(), key=lambda kv: -abs(kv[1][comp])):
        out.append(f"  {g:<10s}" + "".join(f"{COMPONENT_NAMES[i]:>6s} {v[i]:+.4f}" for i in EQ33))
    print("\n".join(out))
    return 0

"""``spr3pin paper``: reproduce the paper's Table 7 and the twists at configurations (1) and (2)."""

from __future__ import annotations

import argparse

from ..paper.reproduce import COMPONENTS, PAPER_SCALE, reproduce
from ..spr3.twists import gravity_of
from ._common import add_json_arg, add_params_arg, params_from, print_json

__all__ = ["PART_LABELS", "add_parser", "run"]

PART_LABELS = {
    "external": "$t,E   cutting wrench",
    "gravity_platform": "$t,GP  platform weight",
    "gravity_limbs_lumped": "$t,GL' limb weight at P (C $w,GL)",
    "gravity_limbs_distributed": "$t,GL'' limb self-weight (J^-1 rho'')",
    "gravity": "$t,G   all weight",
    "total": "$t     total",
}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "paper", help="reproduce the paper's Table 7 and configurations (1), (2)",
        description="Reproduce Table 7 of Wang et al. (2015) at configuration (1) r = (0, -f, H + h/2), side by side "
        "with the paper's values, the decomposition of the twist there, and the twists at configuration (2) "
        "r = (R, -f, H + h/2). Units as in the paper: mm and 1e-4 rad (SI in --json).",
    )
    add_params_arg(p)
    add_json_arg(p)
    return p


def _row(label: str, t) -> str:
    vals = "".join(f"{v:>12.5g}" for v in t * PAPER_SCALE)
    return f"  {label:<40s}{vals}"


def run(args: argparse.Namespace) -> int:
    params = params_from(args)
    res = reproduce(params)
    if args.json:
        print_json(res)
        return 0
    out = []
    out.append("Table 7 at configuration (1), r = (0, -f, H + h/2), cutting wrench [215, -10, -25, 1, 21.5, 0] N, N m")
    out.append(f"c_motor = {res['c_motor']:.3g} rad/(N m) (recovered from Table 7); readings: "
               + ", ".join(f"{k}={v}" for k, v in res["readings"].items()))
    qmin, qmax = res["limb_length_range"]
    if res["readings"]["lbody_q_rule"] == "linear":
        out.append(f"Table 2 limb-body compliances: linear in q between q_min = {qmin:.4f} m and q_max = {qmax:.4f} m "
                   "(extreme limb lengths over the task workspace)")
    out.append(f"  {'row':<9s}{'component':<17s}{'paper':>12s}{'computed':>12s}{'rel. error':>12s}{'completed':>12s}{'rel. error':>12s}")
    for r in res["table7"]:
        mark = "  *" if r["dominant"] else ""
        out.append(f"  {r['row']:<9s}{r['component']:<17s}{r['paper']:>12.5g}{r['computed']:>12.5g}{r['relative_error']:>+11.1%}"
                   f"{r['completed']:>13.5g}{r['completed_relative_error']:>+11.1%}{mark}")
    out.append("  * dominant components; the others are small remainders of cancelling terms (the README's section "
               "\"The paper's Table 7, reproduced\", also the package's description on PyPI).")
    out.append("  computed: the paper's closed form (Eqs. 9-34); completed: plus the three terms of spr3pin/data/docs/fe.md "
               "(spr3pin deflect --model completed)")
    header = f"  {'':<40s}" + "".join(f"{c.split(' ')[0]:>12s}" for c in COMPONENTS)
    for key, title in (("1", "configuration (1)"), ("2", "configuration (2)")):
        c = res["configurations"][key]
        out.append("")
        pose = ", ".join(f"{v:.3f}" for v in c["pose"])
        q = ", ".join(f"{v:.4f}" for v in c["limb_lengths"])
        out.append(f"Decomposition at {title}, r = ({pose}) m, q = ({q}) m  [mm, 1e-4 rad]")
        out.append(header)
        for part, label in PART_LABELS.items():
            out.append(_row(label, c["twist"][part]))
    c = res["configurations"]["1"]["contributions"]
    out.append("")
    out.append("Contributions of the component groups to $t,G at configuration (1)  [mm, 1e-4 rad]")
    out.append(header)
    for g, parts in c.items():
        out.append(_row(g, gravity_of(parts)))
    print("\n".join(out))
    return 0

"""The paper's Table 8 (semi-analytic against FEA; garbled in our copy) regenerated: dy and dz of P under the
weight of the platform, of the limbs and of both, at configurations (1) and (2), by the semi-analytic route
(spr3pin.paper), the Pinocchio component route (spr3pin.spr3.routes.dispatch, component springs) and the FE frame model
(spr3pin.fe), with the differences in percent; then the full 6-component twists and the named differences.

    python scripts/table8.py                  # print the markdown
    python scripts/table8.py --write docs/fe.md   # replace the block between the table8 markers
    python scripts/table8.py --check docs/fe.md   # exit 1 if that block differs
    python scripts/table8.py --json out.json      # also the numbers (SI units)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import _docblock
import numpy as np

from spr3pin.fe.opensees import DIFFERENCES, compare
from spr3pin.io import write_json_atomic
from spr3pin.paper.reproduce import PAPER_SCALE, configurations
from spr3pin.spr3.params import Params, paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect

PARTS = ("gravity", "gravity_platform", "gravity_limbs")
SYMBOL = {"gravity": "$t,G", "gravity_platform": "$t,GP", "gravity_limbs": "$t,GL"}
COMP = ("dx (mm)", "dy (mm)", "dz (mm)", "dthx (1e-4 rad)", "dthy (1e-4 rad)", "dthz (1e-4 rad)")
#: Beam segments per limb body of the component route (the convergence table of docs/compliance_tables.md).
SEGMENTS = 20
#: Relative differences below this are round-off (measured 1e-10 on this machine) and printed as a bound.
ROUNDOFF = 1e-8
#: The only Table 8 number that survives in our copy: semi-analytic $t,G(2) at configuration (1), mm.
PAPER_T8 = {("1", "gravity", 1): -0.328}


def component_route(params: Params, pose: np.ndarray) -> dict[str, np.ndarray]:
    """The gravity twists of the Pinocchio component route (spr3pin.spr3.routes.dispatch.pinocchio_deflect with
    springs="component", SEGMENTS beam pieces per limb body; its limbs carry their own distributed weight)."""
    d = pinocchio_deflect(params, pose, None, springs="component", segments=SEGMENTS)
    parts = {"gravity_platform": d.parts["gravity_platform"], "gravity_limbs": d.gravity_limbs, "gravity": d.gravity}
    return {k: np.asarray(v, float).reshape(-1, 6)[0] for k, v in parts.items()}


def compute(params: Params) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, pose in configurations(params).items():
        rec = compare(params, pose)
        out[key] = {"pose": pose, "record": rec, "component": component_route(params, pose)}
    return out


def _pct(a: float, ref: float) -> str:
    if ref == 0:
        return "—"
    x = (a - ref) / abs(ref) * 100
    if abs(x) < ROUNDOFF * 100:
        return "0 (round-off)"
    return f"{x:+.2f} %" if abs(x) >= 0.01 else f"{x:+.0e} %"


def _small(x: float) -> str:
    """A relative size; below ROUNDOFF printed as a bound, so that the table does not depend on the BLAS."""
    return f"< {ROUNDOFF:.0e}" if abs(x) < ROUNDOFF else f"{x:.1e}"


def checks(params: Params) -> dict[str, Any]:
    """The round-off agreement of the Cartesian compliance (Eq. 20) and the rho'' sign test, per configuration."""
    from spr3pin.fe.opensees import fe_compliance, fe_deflect, named_differences
    from spr3pin.paper.closedform import deflect

    out: dict[str, Any] = {}
    for key, pose in configurations(params).items():
        C_fe, C_cf = fe_compliance(params, pose), deflect(params, pose).compliance[0]
        row: dict[str, Any] = {"compliance_rel": float(np.abs(C_fe - C_cf).max() / np.abs(C_cf).max())}
        for sign in ("minus", "printed"):
            p = params.replace(readings__rho2_sign=sign)
            f, d = fe_deflect(p, pose), deflect(p, pose)
            pred = d.gravity_limbs[0] + sum(named_differences(p, f, d).values())
            row[sign] = {"closed_dthx": float(d.gravity_limbs[0][3]), "closed_plus_named_dthx": float(pred[3]),
                         "rel_after_named": float(np.abs(f.gravity_limbs - pred).max() / np.abs(f.gravity_limbs).max()),
                         "rel_raw": float(np.abs(f.gravity_limbs - d.gravity_limbs[0]).max() / np.abs(f.gravity_limbs).max())}
        row["fe_dthx"] = float(f.gravity_limbs[3])
        out[key] = row
    return out


def markdown(res: dict[str, Any], chk: dict[str, Any]) -> str:
    L: list[str] = []
    cols = [(p, i) for i in (1, 2) for p in PARTS]
    head = " | ".join(f"{SYMBOL[p]}({i + 1})" for p, i in cols)
    L.append("Table 8 layout: deflection of P (mm) under the weight of the platform (GP), of the limbs (GL) and of "
             "both (G); component 2 is y, component 3 is z.")
    L.append("")
    L.append(f"| configuration | route | {head} |")
    L.append("| --- | --- |" + " ---: |" * len(cols))
    for key, c in res.items():
        rec = c["record"]
        semi, fe_t, comp = rec["closed_form"], rec["fe"], c["component"]
        name = f"({key}) r = ({', '.join(f'{v:g}' for v in c['pose'])}) m"
        L.append(f"| {name} | semi-analytic | " + " | ".join(f"{semi[p][i] * 1e3:.5g}" for p, i in cols) + " |")
        L.append(f"| | component route (N = {SEGMENTS}) | " + " | ".join(f"{comp[p][i] * 1e3:.5g}" for p, i in cols) + " |")
        L.append("| | FE (OpenSees) | " + " | ".join(f"{fe_t[p][i] * 1e3:.5g}" for p, i in cols) + " |")
        L.append("| | FE vs semi-analytic | " + " | ".join(_pct(fe_t[p][i], semi[p][i]) for p, i in cols) + " |")
        L.append("| | component vs semi-analytic | " + " | ".join(_pct(comp[p][i], semi[p][i]) for p, i in cols) + " |")
        L.append("| | component vs FE | " + " | ".join(_pct(comp[p][i], fe_t[p][i]) for p, i in cols) + " |")
        paper = [f"{PAPER_T8[(key, p, i)]:g}" if (key, p, i) in PAPER_T8 else "" for p, i in cols]
        if any(paper):
            L.append("| | paper (surviving) | " + " | ".join(paper) + " |")
    L.append("")
    L.append("Full twists at P in {R} (mm and 1e-4 rad):")
    L.append("")
    L.append("| configuration | part | route | " + " | ".join(COMP) + " |")
    L.append("| --- | --- | --- |" + " ---: |" * 6)
    for key, c in res.items():
        rec = c["record"]
        for p in PARTS:
            routes = [("semi-analytic", rec["closed_form"][p]), ("component", c["component"][p]), ("FE", rec["fe"][p])]
            for k, (route, t) in enumerate(routes):
                L.append(f"| {f'({key})' if p == PARTS[0] and k == 0 else ''} | {SYMBOL[p] if k == 0 else ''} | {route} | "
                         + " | ".join(f"{v:.5g}" for v in t * PAPER_SCALE) + " |")
    L.append("")
    L.append("FE minus semi-analytic under the limbs' weight, split into the named modelling differences "
             "(mm and 1e-4 rad); *left* is what remains after them:")
    L.append("")
    L.append("| configuration | term | " + " | ".join(COMP) + " |")
    L.append("| --- | --- |" + " ---: |" * 6)
    for key, c in res.items():
        rec = c["record"]
        first = True
        floor = ROUNDOFF * np.abs(rec["fe"]["gravity_limbs"] * PAPER_SCALE).max()
        for name, t in [("FE − semi-analytic", rec["difference"]["gravity_limbs"]), *rec["named_differences"].items()]:
            cells = ("0" if abs(v) < floor else f"{v:.3g}" for v in t * PAPER_SCALE)  # zero by symmetry at (1)
            L.append(f"| {f'({key})' if first else ''} | {name} | " + " | ".join(cells) + " |")
            first = False
        left = np.abs(rec["residual_after_named"]["gravity_limbs"]).max() / np.abs(rec["fe"]["gravity_limbs"]).max()
        L.append("| | left (relative to the largest component) | " + " | ".join(_small(left) for _ in range(6)) + " |")
    L.append("")
    for name, text in DIFFERENCES.items():
        L.append(f"- `{name}`: {text}.")
    L.append("")
    L.append("Checks: the FE Cartesian compliance against Eq. (20) (largest difference relative to the largest "
             "entry), and the sign of rho'' under the limbs' weight: FE against the closed form with either "
             "reading, raw and after the named differences (largest difference relative to the largest "
             "component of the FE $t,GL); dthx of $t,GL in 1e-4 rad.")
    L.append("")
    L.append("| configuration | C_FE vs Eq. (20) | FE dthx | reading | closed dthx | + named | FE vs closed, raw | after named |")
    L.append("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    for key, row in chk.items():
        for k, sign in enumerate(("minus", "printed")):
            r = row[sign]
            conf = f"({key})" if k == 0 else ""
            comp = _small(row["compliance_rel"]) if k == 0 else ""
            fe_dthx = f"{row['fe_dthx'] * 1e4:.5g}" if k == 0 else ""
            L.append(f"| {conf} | {comp} | {fe_dthx} | {sign} | {r['closed_dthx'] * 1e4:.5g} | "
                     f"{r['closed_plus_named_dthx'] * 1e4:.5g} | {r['rel_raw']:.2%} | {_small(r['rel_after_named'])} |")
    return "\n".join(L)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _docblock.add_arguments(ap, "table8")
    ap.add_argument("--json", metavar="PATH", help="write the numbers (SI units) as JSON")
    args = ap.parse_args()
    params = paper_params()
    res = compute(params)
    chk = checks(params)
    table = markdown(res, chk)
    if args.json:
        from spr3pin.io import jsonable

        write_json_atomic(Path(args.json), jsonable({"table8": res, "checks": chk}))
    # as numbers (spr3pin.numtext), 5 significant digits written: a rounding boundary may fall either way
    return _docblock.finish(args, "table8", table, digits=5)


if __name__ == "__main__":
    sys.exit(main())

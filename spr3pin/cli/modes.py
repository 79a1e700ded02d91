"""``spr3pin modes``: natural frequencies and mode shapes at a pose, or the first frequency over the
task workspace (``--map``)."""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from ..errors import InputError
from ..io import check_output_dir
from ..spr3.components import GROUPS
from ..spr3.modes import N_MODES, machine_modes
from ..studies import modes_map
from ..studies.workspace import parse_grid
from ._common import (
    add_json_arg,
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    add_pose_arg,
    bounded_int,
    check_size,
    checked_pose,
    executor_from,
    model_from,
    params_from,
    print_json,
)
from .check import SPRINGS_OF  # --model -> spring kind of the Pinocchio routes

__all__ = ["UNITS", "add_parser", "record", "run"]

UNITS = ("frequency_hz: Hz; omega: rad/s; twist: modal displacement of P at unit modal mass, [dx dy dz] m/sqrt(kg), "
         "[dthx dthy dthz] rad/sqrt(kg), base frame {R}; effective_mass: kg along x, y, z of {R}; energy shares: "
         "fractions of the mode's strain energy")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "modes", help="natural frequencies and mode shapes (at a pose, or mapped over the workspace)",
        description="Natural frequencies and mode shapes of the 3-SPR on its Pinocchio model: the CRBA mass matrix "
        "reduced through the loop closures to the spring coordinates, the stiffness of the static routes' springs, "
        "the generalized symmetric eigenproblem. Per mode: the frequency, the modal displacement of P at unit modal "
        "mass, the effective modal masses along x, y, z and the share of strain energy per component group. "
        "With --map: the first frequency over the task workspace on the three layers (figure, data, minimum and "
        "volume mean) into --out.",
    )
    add_pose_arg(p, required=False)
    add_model_arg(p, accepts=tuple(SPRINGS_OF), why="the modes need the Pinocchio model's masses", default="pinocchio",
                  default_text="pinocchio (the lumped springs: rigid limbs, six modes); pinocchio-component: a spring "
                  "per component and each limb body a beam (its own bending modes)")
    p.add_argument("--segments", type=bounded_int(1, "segments"), default=20, metavar="N", help="beam segments of each limb body (pinocchio-component)")
    p.add_argument("--n", type=bounded_int(1, 100), default=N_MODES, metavar="N", help=f"number of modes (default {N_MODES})")
    p.add_argument("--map", action="store_true",
                   help="map the frequencies over the task workspace instead (with --model; the component springs take "
                   "about 35 ms per pose)")
    p.add_argument("--out", default="modes", metavar="DIR", help="with --map: output folder (default ./modes)")
    p.add_argument("--grid", default="31", metavar="N|NRxNT",
                   help="with --map: polar grid per layer, N radii and 4(N-1) angles or NR x NT (default 31: 11,160 poses)")
    p.add_argument("--order", type=bounded_int(1), default=modes_map.MEAN_ORDER,
                   help=f"with --map: quadrature order of the volume mean (default {modes_map.MEAN_ORDER})")
    p.add_argument("--sensitivity", action="store_true",
                   help="with --map: also the first frequency's minimum and mean with each inertia factor at 0.7 and 1.3")
    p.add_argument("--no-figures", action="store_true", help="with --map: write the data files only")
    add_parallel_args(p)
    add_params_arg(p)
    add_json_arg(p)
    return p


def record(params, pose, springs: str, n: int, segments: int) -> dict:
    """The JSON record of one pose (SI units, see UNITS)."""
    mm = machine_modes(params, np.asarray(pose, float).reshape(1, 3), n, springs=springs, segments=segments)
    md = mm.modes
    modes = []
    for k in range(md.omega2.shape[1]):
        modes.append({
            "mode": k + 1, "frequency_hz": float(md.frequency[0, k]), "omega": float(md.omega[0, k]),
            "twist": md.twist[0, :, k], "effective_mass": md.effective_mass[0, :, k],
            "energy_share": {g: float(mm.groups[g][0, k]) for g in GROUPS},
            "spring_energy_share": {b: float(e[0, k]) for b, e in md.energy.items()},
        })
    return {"pose": mm.kin.r[0], "model": springs, "segments": mm.segments, "massless_directions": md.massless[0],
            "units": UNITS, "modes": modes}


def _text(rec: dict) -> str:
    lines = [f"modes at P = ({', '.join(f'{v:.4g}' for v in rec['pose'])}) m, {rec['model']} springs"
             + (f", {rec['segments']} beam segments per limb" if rec["segments"] else "")]
    lines.append(f"{'mode':>4} {'f (Hz)':>10} {'m_eff,x':>9} {'m_eff,y':>9} {'m_eff,z':>9} (kg)  strain energy: "
                 + " ".join(f"{g:>9}" for g in GROUPS))
    for m in rec["modes"]:
        lines.append(f"{m['mode']:>4} {m['frequency_hz']:>10.3f} " + " ".join(f"{v:9.2f}" for v in m["effective_mass"])
                     + " " * 21 + " ".join(f"{100 * m['energy_share'][g]:8.1f}%" for g in GROUPS))
    lines.append("modal twist of P at unit modal mass ([dx dy dz] mm/sqrt(kg), [dthx dthy dthz] 1e-4 rad/sqrt(kg)):")
    for m in rec["modes"]:
        t = np.asarray(m["twist"])
        lines.append(f"{m['mode']:>4} " + " ".join(f"{v:+10.4g}" for v in np.concatenate([t[:3] * 1e3, t[3:] * 1e4])))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    springs = SPRINGS_OF[model_from(args)]
    if springs == "lumped" and args.n > 6:
        raise InputError(f"the lumped springs give six modes; --n {args.n} needs --model pinocchio-component")
    params = params_from(args)
    if not args.map and (args.workers != 1 or args.scheduler is not None):
        raise InputError("--workers and --scheduler spread --map (one pose is one evaluation)")
    if args.map:
        if args.pose is not None:
            raise InputError("--map maps the whole workspace: drop --pose")
        if args.order < 1:
            raise InputError(f"--order must be at least 1, not {args.order}")
        n_rho, n_theta = parse_grid(args.grid)
        ex = executor_from(args)
        check_size(f"--grid {args.grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), "poses_pinocchio_map")
        check_size(f"--order {args.order}", 4 * args.order**3, "poses_pinocchio_map")
        out = check_output_dir(args.out, "--out")
        t0 = time.perf_counter()
        mm = modes_map.compute(params, n_rho, n_theta, args.n, order=args.order, springs=springs, progress=sys.stderr.isatty(),
                              executor=ex)
        paths = modes_map.write(mm, out, with_figures=not args.no_figures)
        summary = modes_map.summary(mm)
        if args.sensitivity:
            summary["inertia_sensitivity"] = modes_map.inertia_sensitivity(params, 0.3, n_rho, args.order, springs, ex)
        if args.json:
            print_json(summary)
        else:
            for m in summary["modes"]:
                print(f"f{m['mode']}: min {m['min_hz']:.3f} Hz at ({', '.join(f'{v:.3f}' for v in m['argmin'])}) m, "
                      f"volume mean {m['mean_hz']:.3f} Hz, max {m['max_hz']:.3f} Hz")
            for r in summary.get("inertia_sensitivity", []):
                print(f"{r['parameter']} x {r['factor']:.2f}: f1 min {r['min_hz']:.3f} Hz, mean {r['mean_hz']:.3f} Hz")
            print(f"wrote {len(paths)} files to {out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
        return 0
    if args.pose is None:
        raise InputError("give --pose X Y Z (or --map)")
    rec = record(params, checked_pose(args, params), springs, args.n, args.segments)
    if args.json:
        print_json(rec)
    else:
        print(_text(rec))
    return 0

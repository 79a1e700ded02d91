"""``spr3pin modes``: natural frequencies and mode shapes at a pose, or the first frequency over the
task workspace (``--map``); of the built-in 3-SPR or of a machine from files (``--robot``)."""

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
    check_pose_segments,
    check_size,
    checked_pose,
    executor_from,
    model_from,
    parallel_given,
    params_from,
    print_json,
)
from .check import SPRINGS_OF  # --model -> spring kind of the Pinocchio routes
from .machine_args import add_robot_arg, joint_values, pose_from, refuse_axis_without_robot, robot_from, tool_pose

__all__ = ["ROBOT_UNITS", "UNITS", "add_parser", "record", "robot_record", "run", "run_robot"]

UNITS = ("frequency_hz: Hz; omega: rad/s; twist: modal displacement of P at unit modal mass, [dx dy dz] m/sqrt(kg), "
         "[dthx dthy dthz] rad/sqrt(kg), base frame {R}; effective_mass: kg along x, y, z of {R}; energy shares: "
         "fractions of the mode's strain energy")
ROBOT_UNITS = ("frequency_hz: Hz; omega: rad/s; twist: modal displacement of the tool frame at unit modal mass, "
               "[dx dy dz] m/sqrt(kg), [dthx dthy dthz] rad/sqrt(kg), base axes; effective_mass: kg along the base "
               "x, y, z; energy_share (component groups) and spring_energy_share (blocks): fractions of the mode's "
               "strain energy")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "modes", help="natural frequencies and mode shapes (at a pose, or mapped over the workspace)",
        description="Natural frequencies and mode shapes of the 3-SPR on its Pinocchio model: the CRBA mass matrix "
        "reduced through the loop closures to the spring coordinates, the stiffness of the static routes' springs, "
        "the generalized symmetric eigenproblem. Per mode: the frequency, the modal displacement of P at unit modal "
        "mass, the effective modal masses along x, y, z and the share of strain energy per component group. "
        "With --map: the first frequency over the task workspace on the three layers (figure, data, minimum and "
        "volume mean) into --out. With --robot: the same for a machine from files (mass matrix from its URDF through "
        "its closures, stiffness from its springs file at the assembled pose, shares per block and component group; "
        "--map over its [workspace] cylinder).",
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
    add_robot_arg(p)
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


def _table(head: str, modes: list[dict], groups: list[str], frame: str, w: int = 9) -> str:
    """The text of a record: ``head``, per mode its frequency, effective masses and energy share per group
    (columns ``w`` wide), then the modal twists of ``frame``."""
    lines = [head, f"{'mode':>4} {'f (Hz)':>10} {'m_eff,x':>9} {'m_eff,y':>9} {'m_eff,z':>9} (kg)  strain energy: "
             + " ".join(f"{g:>{w}}" for g in groups)]
    for m in modes:
        lines.append(f"{m['mode']:>4} {m['frequency_hz']:>10.3f} " + " ".join(f"{v:9.2f}" for v in m["effective_mass"])
                     + " " * 21 + " ".join(f"{100 * m['energy_share'][g]:{w - 1}.1f}%" for g in groups))
    lines.append(f"modal twist of {frame} at unit modal mass ([dx dy dz] mm/sqrt(kg), [dthx dthy dthz] 1e-4 rad/sqrt(kg)):")
    from ..studies.roundoff import significant

    marked = False
    for m in modes:
        t = np.asarray(m["twist"], float)
        ok = significant(t, 1.0) if np.any(t) else np.ones(6, bool)
        marked |= not ok.all()
        lines.append(f"{m['mode']:>4} " + " ".join(f"{v:+10.4g}" if good else f"{'~0':>10s}"
                                                    for v, good in zip(np.concatenate([t[:3] * 1e3, t[3:] * 1e4]), ok)))
    if marked:
        lines.append("  (~0: below 1e-06 of the mode's largest twist component, rotations times 1 m: round-off or negligible; "
                     "the JSON has the computed values)")
    return "\n".join(lines)


def _text(rec: dict) -> str:
    head = (f"modes at P = ({', '.join(f'{v:.4g}' for v in rec['pose'])}) m, {rec['model']} springs"
            + (f", {rec['segments']} beam segments per limb" if rec["segments"] else ""))
    return _table(head, rec["modes"], list(GROUPS), "P")


def robot_record(m, pose, n: int) -> dict:
    """The JSON record of ``modes --robot`` at one pose (SI units, see ROBOT_UNITS)."""
    from ..closedloop.machine import tool_placement  # Pinocchio only when computing
    from ..closedloop.machine_modes import machine_modes as file_modes
    from ..closedloop.modes import clusters

    mm = file_modes(m, pose, n)
    md = mm.modes
    modes = [{"mode": k + 1, "frequency_hz": float(md.frequency[0, k]), "omega": float(md.omega[0, k]),
              "twist": md.twist[0, :, k], "effective_mass": md.effective_mass[0, :, k],
              "energy_share": {g: float(v[0, k]) for g, v in mm.groups.items()},
              "spring_energy_share": {b: float(e[0, k]) for b, e in md.energy.items()}}
             for k in range(md.omega2.shape[1])]
    return {"robot": m.name, "files": {k: str(v) for k, v in m.files.items()}, "tool_frame": m.tool_frame, "axes": m.frame,
            "pose": pose.position, "axis": pose.axis, "tool": tool_pose(m, np.array(tool_placement(m, mm.q).homogeneous)),
            "actuated": joint_values(m, mm.q),
            "massless_directions": md.massless[0], "units": ROBOT_UNITS, "modes": modes,
            "repeated": [list(range(a + 1, b + 1)) for a, b in clusters(md.omega2[0])]}


def _robot_text(rec: dict) -> str:
    head = (f"modes of {rec['robot']} at the tool position ({', '.join(f'{v:.4g}' for v in rec['pose'])}) m"
             f", tool axis ({', '.join(f'{v:+.4f}' for v in rec['tool']['axis'])}), rpy ({', '.join(f'{v:+.4f}' for v in rec['tool']['rpy'])}) rad"
             f", tool frame {rec['tool_frame']}; {rec['massless_directions']} massless direction(s) condensed")
    groups = list(rec["modes"][0]["energy_share"]) if rec["modes"] else []
    text = _table(head, rec["modes"], groups, "the tool frame", max([9] + [len(g) + 1 for g in groups]))
    if rec["repeated"]:
        text += ("\nrepeated frequencies: modes " + ", ".join("=".join(map(str, c)) for c in rec["repeated"])
                 + " (a symmetry); each set's shapes are oriented by its effective mass along x, then y, then z, then the"
                 " tool frame's twist (spr3pin.closedloop.modes.orient_clusters), so its split of mass and energy is fixed")
    return text


def _print_map_summary(summary: dict) -> None:
    for m in summary["modes"]:
        print(f"f{m['mode']}: min {m['min_hz']:.3f} Hz at ({', '.join(f'{v:.3f}' for v in m['argmin'])}) m, "
              f"volume mean {m['mean_hz']:.3f} Hz, max {m['max_hz']:.3f} Hz")


def run_robot(args: argparse.Namespace) -> int:
    """``modes --robot PATH``: the modes of a machine from files at a tool pose, or mapped (``--map``)."""
    from ..studies.machine_map import workspace_of  # Pinocchio only when computing

    m = robot_from(args, ("params", "allow_outside", "sensitivity"))
    if args.model != "pinocchio" or args.segments != 20:
        raise InputError("--model and --segments are options of the built-in 3-SPR, not of --robot")
    if args.map:
        if args.pose is not None or args.axis is not None or args.rpy is not None:
            raise InputError("--map maps the machine's workspace (its tool orientation from the springs file): drop --pose, --axis and --rpy")
        n_rho, n_theta = parse_grid("11" if args.grid == "31" else args.grid)
        order = 4 if args.order == modes_map.MEAN_ORDER else args.order
        check_size(f"--grid {args.grid}", 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta), "poses_pinocchio_map")
        check_size(f"--order {order}", 4 * order**3, "poses_pinocchio_map")
        workspace_of(m)
        out = check_output_dir(args.out, "--out", names=modes_map.FILES)
        t0 = time.perf_counter()
        mm = modes_map.compute_machine(m, n_rho, n_theta, args.n, order=order, progress=sys.stderr.isatty())
        paths = modes_map.write(mm, out, with_figures=not args.no_figures)
        summary = modes_map.summary(mm)
        if args.json:
            print_json(summary)
            return 0
        _print_map_summary(summary)
        print(f"wrote {len(paths)} files to {out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
        return 0
    refuse_map_options_without_map(args)
    if args.pose is None:
        raise InputError("give --pose X Y Z (the tool position; or --map)")
    rec = robot_record(m, pose_from(args), args.n)
    if args.json:
        print_json(rec)
    else:
        print(_robot_text(rec))
    return 0


def refuse_map_options_without_map(args: argparse.Namespace) -> None:
    """The options of ``--map`` (``--out``, ``--grid``, ``--order``, ``--sensitivity``, ``--no-figures``) are an error
    without it, never silently ignored."""
    given = [opt for opt, on in (("--out", args.out != "modes"), ("--grid", args.grid != "31"),
                                 ("--order", args.order != modes_map.MEAN_ORDER), ("--sensitivity", args.sensitivity),
                                 ("--no-figures", args.no_figures)) if on]
    if given:
        raise InputError(f"{', '.join(given)} belong{'s' if len(given) == 1 else ''} to --map")


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return run_robot(args)
    refuse_axis_without_robot(args)
    springs = SPRINGS_OF[model_from(args)]
    if springs == "lumped" and args.n > 6:
        raise InputError(f"the lumped springs give six modes; --n {args.n} needs --model pinocchio-component")
    params = params_from(args)
    if not args.map and parallel_given(args):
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
        if args.segments != 20:
            raise InputError(f"--segments {args.segments}: --map uses 20 beam segments per limb body (pinocchio-component)")
        if springs != "lumped":  # every pose x segment, once per inertia factor with --sensitivity (1 + 9 maps)
            n_map = 3 * n_rho * (4 * (n_rho - 1) if n_theta is None else n_theta) + 4 * args.order**3
            check_pose_segments(f"--map --model {args.model}" + (" --sensitivity" if args.sensitivity else ""),
                                n_map * 20 * (10 if args.sensitivity else 1))
        out = check_output_dir(args.out, "--out", names=modes_map.FILES)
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
            _print_map_summary(summary)
            for r in summary.get("inertia_sensitivity", []):
                print(f"{r['parameter']} x {r['factor']:.2f}: f1 min {r['min_hz']:.3f} Hz, mean {r['mean_hz']:.3f} Hz")
            print(f"wrote {len(paths)} files to {out}/ in {time.perf_counter() - t0:.1f} s: " + ", ".join(p.name for p in paths))
        return 0
    if args.pose is None:
        raise InputError("give --pose X Y Z (or --map)")
    refuse_map_options_without_map(args)
    rec = record(params, checked_pose(args, params), springs, args.n, args.segments)
    if len(rec["modes"]) < args.n:
        raise InputError(f"--n {args.n}: the model has {len(rec['modes'])} modes here"
                         + (f" with --segments {args.segments}" if springs != "lumped" else "") + f"; give --n {len(rec['modes'])} or less")
    if args.json:
        print_json(rec)
    else:
        print(_text(rec))
    return 0

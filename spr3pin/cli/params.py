"""``spr3pin params``: the named parameters of a machine (values, units), optionally set and written back."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..io import check_output_dir
from ..spr3.paramspace import get_value, scalar_names
from ._common import add_json_arg, add_params_arg, params_from, print_json
from .machine_args import add_robot_arg, robot_from

__all__ = ["add_parser", "parse_setting", "run"]


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "params", help="list a machine's named parameters (values, units); set some and write the machine back",
        description="With --robot: the named parameters of a machine from files (spring.NAME the scale of a spring "
        "block, spring.NAME.GROUP of its terms in one group, beam.NAME.EI/EI2/EA/GJ, mass.LINK in kg, gravity in m/s^2; "
        "spr3pin/data/docs/identify.md), the names identify, sensitivity, uncertainty and sweep take. --set NAME=VALUE changes one "
        "(repeatable) and --out DIR writes the changed machine as NAME.urdf, NAME.closures.yaml and a complete "
        "NAME.springs.toml, which every --robot command reads. Without --robot: the dotted parameter names of the "
        "built-in 3-SPR (--params FILE) and their values.",
    )
    add_robot_arg(p, axis=False)
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="with --robot: set a parameter (e.g. spring.head/C_drive=1.2, mass.head_spindle=70); repeatable")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="with --robot: write the machine (with the --set values) into this folder (created if missing)")
    add_params_arg(p)
    add_json_arg(p)
    return p


def parse_setting(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` -> (name, value); InputError for another shape or a value that is not a number."""
    if "=" not in text:
        raise InputError(f"a setting is NAME=VALUE (e.g. spring.NAME=1.2); got {text!r}")
    name, value = (s.strip() for s in text.split("=", 1))
    try:
        return name, float(value)
    except ValueError:
        raise InputError(f"{name}: expected a number, got {value!r}") from None


def run(args: argparse.Namespace) -> int:
    from ..closedloop.export import write_machine  # Pinocchio only when run
    from ..closedloop.parameters import parameters, with_values

    if args.robot is None:
        if args.set or args.out is not None:
            raise InputError("--set and --out need --robot (for the built-in 3-SPR, edit the TOML file given to --params)")
        return _builtin(args)
    if args.out is not None:
        check_output_dir(args.out, "--out")
    m = robot_from(args, conflicts=("params",))
    if args.set:
        m = with_values(m, dict(parse_setting(t) for t in args.set))
    files = write_machine(m, args.out) if args.out is not None else {}
    ps = parameters(m)
    if args.json:
        print_json({"robot": m.name, "files": {k: str(v) for k, v in m.files.items()},
                    "parameters": [{"name": p.name, "value": p.value, "file_value": p.file_value, "unit": p.unit,
                                    "description": p.description} for p in ps],
                    "written": {k: str(v) for k, v in files.items()}})
        return 0
    width = max(len(p.name) for p in ps)
    lines = [f"{len(ps)} parameters of {m.name} ({m.files['springs']}):"]
    for p in ps:
        changed = f"  (file: {p.file_value:.10g})" if p.value != p.file_value else ""
        lines.append(f"  {p.name:<{width}s}  {p.value:>14.10g} {p.unit:<6s} {p.description}{changed}")
    lines += [f"wrote {v}" for v in files.values()]
    print("\n".join(lines))
    return 0


def _builtin(args: argparse.Namespace) -> int:
    params = params_from(args)
    names = scalar_names(params)
    vals = {n: get_value(params, n) for n in names}
    if args.json:
        print_json({"robot": "3-SPR (built in)", "parameters": [{"name": n, "value": v} for n, v in vals.items()],
                    "units": "SI (m, kg, m/N, rad/(N m), ...; see docs/parameters of spr3.params)"})
        return 0
    width = max(len(n) for n in names)
    lines = [f"{len(names)} parameters of the built-in 3-SPR (SI units; --robot DIR for a machine from files):"]
    lines += [f"  {n:<{width}s}  {v!s:>14s}" if isinstance(v, str) else f"  {n:<{width}s}  {float(v):>14.10g}" for n, v in vals.items()]
    print("\n".join(lines))
    return 0

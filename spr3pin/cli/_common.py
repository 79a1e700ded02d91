"""Argument helpers shared by the subcommands: poses, wrenches, parameter files, JSON output."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from ..io import jsonable
from ..spr3.params import Params, load, paper_params

TWIST_UNITS = "[dx, dy, dz] in m, [dthx, dthy, dthz] in rad, in the base frame {R}, at P"
WRENCH_UNITS = "[Fx, Fy, Fz] in N, [Mx, My, Mz] in N m, at P, in the base frame {R}"


def add_params_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="TOML parameter file (SI units; only the values it changes). Default: the paper's data")


def add_pose_arg(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument("--pose", nargs=3, type=float, metavar=("X", "Y", "Z"), required=required, help="position of P in the base frame (m)")


def add_wrench_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--wrench", nargs=6, type=float, metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"), default=None,
        help="external wrench at P in the base frame (N, N m); default zero. The paper's cutting wrench is 215 -10 -25 1 21.5 0",
    )


def add_json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")


def params_from(args: argparse.Namespace) -> Params:
    return load(args.params) if getattr(args, "params", None) else paper_params()


def print_json(obj: Any) -> None:
    json.dump(jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def fmt_twist_paper_units(t: np.ndarray) -> list[str]:
    """A twist as the paper prints it: mm and 1e-4 rad."""
    return [f"{v * 1e3:+.5g}" for v in t[:3]] + [f"{v * 1e4:+.5g}" for v in t[3:]]


def add_model_arg(p: argparse.ArgumentParser, accepts: tuple[str, ...] | None = None, why: str = "",
                  default: str | None = "paper", default_text: str = "paper (the closed form)") -> None:
    """The one ``--model NAME`` option of every command (:mod:`spr3pin.registry`). ``accepts``: the models this
    command can run (None: every registered one), ``why``: the reason for the others, for the error of
    :func:`model_from`."""
    from ..registry import model_names

    names = model_names() if accepts is None else accepts
    p.add_argument("--model", default=default, metavar="NAME",
                   help=f"deflection model: {', '.join(names)} (spr3pin.registry); default: {default_text}")
    p.set_defaults(_model_accepts=accepts, _model_why=why)


def model_from(args: argparse.Namespace, name: str | None = None) -> str:
    """The validated ``--model`` name (or ``name``): :class:`InputError` for a model that is not registered or
    that this command cannot run (one line naming the models it accepts)."""
    from ..errors import InputError
    from ..registry import model_info

    name = args.model if name is None else name
    model_info(name)  # unknown names: the registry's own error
    accepts = getattr(args, "_model_accepts", None)
    if accepts is not None and name not in accepts:
        why = getattr(args, "_model_why", "")
        raise InputError(f"--model {name}: {why + '; ' if why else ''}this command accepts --model {', '.join(accepts)}")
    return name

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


def add_model_arg(p: argparse.ArgumentParser) -> None:
    from ..registry import model_names

    p.add_argument("--model", default="paper", metavar="NAME",
                   help=f"deflection model (registered: {', '.join(model_names())}); default: paper (the closed form)")

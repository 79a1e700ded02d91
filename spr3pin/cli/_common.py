"""Argument helpers shared by the subcommands: poses, wrenches, parameter files, JSON output, and the
checks every command applies to its input (float spellings, size limits, output locations)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io import check_output_file, jsonable
from ..spr3.params import MAGNITUDE, Params, load, paper_params

#: Size limits of the commands' inputs: beyond them a run would not fit in memory or not end in minutes on
#: a workstation (measured by scripts/hostile_limits.py, docs/limits.md). Each refusal names the limit.
LIMITS = {
    "poses_closed_form": 2_000_000,  # poses of one chunked closed-form pass (map grids, quadratures)
    "poses_unchunked": 100_000,  # poses evaluated at once (compensate --map, sensitivity)
    "poses_pinocchio": 2_000,  # poses on the Pinocchio routes (check)
    "poses_pinocchio_map": 20_000,  # poses of a map on the Pinocchio model (modes --map: ~1-35 ms each; map --model pinocchio*)
    "poses_path": 20_000,  # rows of a --poses tool path on a machine from files (batched: ~10 kB of output each)
    "segments": 50,  # beam segments per limb body (component springs; 1.3 GB at one pose with --nonlinear)
    "pose_segments": 200_000,  # poses x segments on the component route (check)
    "fe_elements": 100,  # FE beam elements per limb part
    "load_steps": 200,  # non-linear load increments
    "samples": 10_000,  # Monte Carlo samples
    "workers": 256,  # local worker processes
    "chunk": 1_000_000,  # poses per batch
    "seed": 2**63 - 1,  # numpy seeds are non-negative integers
    "measurement_rows": 20_000,  # identify --data rows (the fit's Jacobian: ~12 kB per row)
    "predict_poses": 20_000,  # identify --predict poses (one line of stdout each, ~6 kB of memory each)
    "machine_poses": 5_000,  # poses of a map on a machine from files (map --robot: ~10-80 ms each, docs/limits.md; map --model fe)
    "mode_pose_segments": 50_000,  # poses x beam segments of modes --map on the component springs (~2-5 ms each)
}


def finite_float(text: str) -> float:
    """argparse type: any float spelling (1, -2e-1, .5, 1E+3), finite and of magnitude at most
    ``MAGNITUDE[1]`` (1e12: a pose in m, a wrench in N, a factor; the bound of the parameters too)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    if abs(v) > MAGNITUDE[1]:
        raise argparse.ArgumentTypeError(f"{text} is out of range: |value| must be at most {MAGNITUDE[1]:g} (SI units)")
    return v


def bounded_int(lo: int, hi: int | str | None = None) -> Callable[[str], int]:
    """argparse type: an integer in [lo, hi]; ``hi`` a number or a key of :data:`LIMITS`."""
    top = LIMITS[hi] if isinstance(hi, str) else hi

    def parse(text: str) -> int:
        try:
            v = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid integer value: {text!r}") from None
        if v < lo or (top is not None and v > top):
            raise argparse.ArgumentTypeError(f"must be an integer from {lo} to {top:,}, got {v}" if top is not None
                                             else f"must be an integer >= {lo}, got {v}")
        return v

    parse.__name__ = "int"
    return parse


def check_size(what: str, n: int, limit: str) -> None:
    """Refuse ``n`` items of ``what`` beyond ``LIMITS[limit]`` (a run that would not fit or not end)."""
    if n > LIMITS[limit]:
        raise InputError(f"{what} makes {n:,} poses or points; the limit is {LIMITS[limit]:,}")


def check_pose_segments(what: str, n: int) -> None:
    """Refuse a modes map on the component springs beyond ``LIMITS["mode_pose_segments"]`` poses x segments."""
    if n > LIMITS["mode_pose_segments"]:
        raise InputError(f"{what} makes {n:,} poses x beam segments; the limit is {LIMITS['mode_pose_segments']:,} "
                         "(reduce --grid or --order)")


def check_poses(params: Params, poses: np.ndarray, what: str, limit: str, allow_outside: bool = False) -> np.ndarray:
    """``poses`` a command read (a file, a grid): at most ``LIMITS[limit]`` of them, and each in the stroke
    (:func:`spr3pin.spr3.kinematics.check_stroke`) unless ``allow_outside``; errors name ``what`` (e.g. the file)."""
    from ..errors import StrokeError
    from ..spr3.kinematics import check_stroke

    check_size(what, len(poses), limit)
    if not allow_outside:
        try:
            check_stroke(params, poses)
        except StrokeError as exc:
            raise StrokeError(f"{what}: {exc}") from None
    return poses


def check_output_prefix(prefix: str, suffixes: tuple[str, ...], what: str = "--out") -> list[Path]:
    """The files ``PREFIX + suffix``, each checked by :func:`spr3pin.io.check_output_file`."""
    if not str(prefix).strip() or str(prefix).endswith(("/", os.sep)):
        raise InputError(f"{what}: a prefix of file names is needed (e.g. results/sweep), got {prefix!r}")
    p = Path(prefix)
    return [check_output_file(p.with_name(p.name + s), what) for s in suffixes]

TWIST_UNITS = "[dx, dy, dz] in m, [dthx, dthy, dthz] in rad, in the base frame {R}, at P"
WRENCH_UNITS = "[Fx, Fy, Fz] in N, [Mx, My, Mz] in N m, at P, in the base frame {R}"


def add_params_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="TOML parameter file (SI units; only the values it changes). Default: the paper's data")


def add_pose_arg(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument("--pose", nargs=3, type=finite_float, metavar=("X", "Y", "Z"), required=required, help="position of P in the base frame (m)")
    p.add_argument("--allow-outside", action="store_true",
                   help="accept a pose whose limb lengths leave the stroke (the limb-length range over the task workspace)")


def add_wrench_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--wrench", nargs=6, type=finite_float, metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"), default=None,
        help="external wrench at P in the base frame (N, N m); default zero. The paper's cutting wrench is 215 -10 -25 1 21.5 0",
    )


def add_json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")


def add_parallel_args(p: argparse.ArgumentParser, default_workers: int | None = 1) -> None:
    """``--workers N`` (local processes) and ``--scheduler ADDRESS`` (a Dask cluster): where the run's
    independent chunks are computed (:mod:`spr3pin.studies.parallel`; the results equal the serial run's)."""
    dflt = "all cores" if default_workers is None else str(default_workers)
    p.add_argument("--workers", type=bounded_int(1, "workers"), default=default_workers, metavar="N",
                   help=f"local worker processes (default: {dflt}; 1 = serial)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster at ADDRESS (e.g. tcp://10.0.0.5:8786; see spr3pin/data/docs/cluster.md)")


def parallel_given(args: argparse.Namespace) -> bool:
    """True if the run asks to be spread: ``--scheduler``, or ``--workers`` other than one process (None, the
    default of some commands, is one process here)."""
    return getattr(args, "scheduler", None) is not None or getattr(args, "workers", 1) not in (None, 1)


def executor_from(args: argparse.Namespace):
    """The :class:`spr3pin.studies.parallel.Executor` of ``--workers`` / ``--scheduler`` (the address
    checked now, before any computing)."""
    from ..studies.parallel import Executor, parse_scheduler

    scheduler = getattr(args, "scheduler", None)
    if scheduler is not None:
        parse_scheduler(scheduler)
    return Executor(workers=getattr(args, "workers", 1), scheduler=scheduler)


def params_from(args: argparse.Namespace) -> Params:
    path = getattr(args, "params", None)
    if path is None:
        return paper_params()
    if not str(path).strip():
        raise InputError("--params must name a file, got an empty string")
    return load(path)


def checked_pose(args: argparse.Namespace, params: Params) -> np.ndarray:
    """``--pose`` as an array, checked against the stroke unless ``--allow-outside``
    (:func:`spr3pin.spr3.kinematics.check_stroke`)."""
    from ..errors import StrokeError
    from ..spr3.kinematics import (
        WARN_JACOBIAN_CONDITION,
        check_stroke,
        condition_number,
        inverse_kinematics,
    )

    pose = np.array(args.pose, dtype=float)
    cond = float(condition_number(inverse_kinematics(params, pose))[0])
    if cond > WARN_JACOBIAN_CONDITION:
        warnings.warn(f"the pose is near-singular: cond(J) = {cond:.3g} > {WARN_JACOBIAN_CONDITION:g}; "
                      "the linear model's deflection there is unreliable", stacklevel=2)
    if not getattr(args, "allow_outside", False):
        try:
            check_stroke(params, pose)
        except StrokeError as exc:
            raise StrokeError(f"{exc}; --allow-outside accepts it") from None
    return pose


def require_finite(obj: Any, what: str = "the result") -> Any:
    """``obj`` unchanged if every number in it is finite; else :class:`InputError` (an overflow, e.g. a
    wrench of 1e308, is an error, never a NaN printed as a number)."""
    bad = _first_nonfinite(jsonable(obj), "")
    if bad is not None:
        raise InputError(f"{what} is not finite ({bad}): the input is beyond what the model can compute "
                         "(check the magnitudes of the wrench, pose and parameters)")
    return obj


def _first_nonfinite(obj: Any, path: str) -> str | None:
    if isinstance(obj, float):
        return None if math.isfinite(obj) else f"{path.lstrip('.') or 'value'} = {obj}"
    items: Iterable[tuple[Any, Any]]
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, list):
        items = enumerate(obj)
    else:
        return None
    for k, v in items:
        bad = _first_nonfinite(v, f"{path}.{k}")
        if bad is not None:
            return bad
    return None


def print_json(obj: Any) -> None:
    """Strict JSON (no NaN or Infinity tokens): a non-finite number is an error (:func:`require_finite`)."""
    data = jsonable(require_finite(obj))
    sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")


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

"""Hostile input: every command keeps the README's promise for bad input (issue 13).

Each bad input is run through the real entry point (``cli.main`` in-process for the matrix, ``python -m
spr3pin`` in a subprocess for a sample) and must give: exit status 2, exactly one line on stderr starting
with ``spr3pin CMD: error:``, no traceback, no non-finite number on stdout, and no file created or changed
in the output location. The matrix is generated over the classes of the issue: bad parameter files, bad
output locations, sizes beyond the limits, non-finite or overflowing numbers, poses the machine cannot
take, silent wrong results, Dask addresses; hypothesis adds random pose/wrench spellings.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin import cli

NONFINITE = re.compile(r"(?<![\w.])[-+]?(nan|inf|infinity)(?![\w.])", re.IGNORECASE)
POSE = ["--pose", "0", "-0.2", "1.42"]
WRENCH = ["--wrench", "215", "-10", "-25", "1", "21.5", "0"]
HYBRID = str(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
BIG_WRENCH = ["--wrench", "1e12", "1e12", "-1e12", "1e12", "1e12", "1e12"]
M3 = "[[1e-9, 0.0, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-9]]"

#: Every command, run with arguments that succeed; ``{out}`` is the output location in a fresh folder.
BASE: dict[str, list[str]] = {
    "paper": ["paper"],
    "deflect": ["deflect", *POSE],
    "map": ["map", "--grid", "3", "--order", "2", "--orders", "1,2", "--symmetry-order", "2", "--no-figures", "--out", "{out}/maps"],
    "check": ["check", "--poses", "1", "--springs", "lumped"],
    "urdf": ["urdf", "--out", "{out}/robot"],
    "viz": ["viz", *POSE, "--html", "{out}/scene.html"],
    "fe": ["fe", *POSE],
    "compensate": ["compensate", *POSE],
    "sensitivity": ["sensitivity", "--grid", "2", "2", "2"],
    "uncertainty": ["uncertainty", "--no-readings", "--tol", "mass.m_P=5%"],
    "sweep": ["sweep", "--param", "mass.m_P=100:150:2", "--workers", "1", "--out", "{out}/sweep"],
    "identify": ["identify", "--design", "4", "--out", "{out}/plan.csv"],
    "modes": ["modes", *POSE],
    "params": ["params"],
}
HYBRID5 = str(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
#: Commands on a machine from files (--robot), with arguments that succeed.
ROBOT_BASE: dict[str, list[str]] = {
    "modes": ["modes", "--robot", HYBRID5, "--pose", "0.1", "-0.3", "1.9"],
    "sensitivity": ["sensitivity", "--robot", HYBRID5, "--grid", "1", "4", "1"],
    "uncertainty": ["uncertainty", "--robot", HYBRID5, "--grid", "1", "4", "1", "--tol", "gravity=1%"],
    "sweep": ["sweep", "--robot", HYBRID5, "--param", "gravity=9:10:2", "--out", "{out}/sw"],
    "fe": ["fe", "--robot", HYBRID5, "--pose", "0", "-0.2226", "1.8786", "--axis", "0", "0", "1"],
}
#: Options of the built-in 3-SPR that --robot refuses, per command (with their values).
ROBOT_REFUSES: dict[str, list[list[str]]] = {
    "modes": [["--params", "{params}/long_L0.toml"], ["--model", "pinocchio-component"], ["--segments", "4"], ["--allow-outside"],
              ["--sensitivity"]],
    "sensitivity": [["--params", "{params}/long_L0.toml"], ["--model", "completed"]],
    "uncertainty": [["--params", "{params}/long_L0.toml"], ["--model", "completed"], ["--no-readings"], ["--allow-outside"],
                    ["--scheduler", "tcp://127.0.0.1:1"]],  # spread like the 3-SPR's: a scheduler nobody listens at
    "sweep": [["--params", "{params}/long_L0.toml"], ["--model", "completed"], ["--scheduler", "tcp://127.0.0.1:1"]],
    "fe": [["--params", "{params}/long_L0.toml"], ["--elements", "3", "3"], ["--allow-outside"]],
}
POSE_COMMANDS = ("deflect", "viz", "fe", "compensate", "uncertainty", "modes")
WRENCH_COMMANDS = ("deflect", "map", "viz", "fe", "compensate", "sensitivity", "uncertainty", "sweep")

#: Parameter files that must be refused at load time (content as bytes).
BAD_PARAM_FILES: dict[str, bytes] = {
    "binary": bytes(range(256)),
    "latin1": "[mass]\n# caf\xe9\nm_P = 100.0\n".encode("latin-1"),
    "utf16": "[mass]\nm_P = 100.0\n".encode("utf-16"),
    "not_toml": b"[mass\nm_P = ",
    "list_for_scalar": b"[mass]\nm_P = [1.0, 2.0]\n",
    "table_for_scalar": b"[mass]\nm_P = {a = 1.0}\n",
    "string_for_scalar": b"[geometry]\na1 = '0.2'\n",
    "bool_for_scalar": b"[geometry]\na1 = true\n",
    "date_for_scalar": b"[geometry]\na1 = 1979-05-27\n",
    "scalar_for_matrices": b"[compliance]\ns_joint = 1e-9\n",
    "two_matrices": f"[compliance]\ns_joint = [{M3}, {M3}]\n".encode(),
    "four_matrices": f"[compliance]\ns_joint = [{M3}, {M3}, {M3}, {M3}]\n".encode(),
    "ragged_matrix": f"[compliance]\ns_joint = [{M3}, {M3}, [[1e-9, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-9]]]\n".encode(),
    "asymmetric_matrix": f"[compliance]\ns_joint = [{M3}, {M3}, [[1e-9, 1e-10, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-9]]]\n".encode(),
    "indefinite_matrix": f"[compliance]\ns_joint = [{M3}, {M3}, [[1e-9, 0.0, 0.0], [0.0, -1e-9, 0.0], [0.0, 0.0, 1e-9]]]\n".encode(),
    "scalar_gamma": b"[geometry]\ngamma = 0.5\n",
    "two_gamma": b"[geometry]\ngamma = [0.5, 1.0]\n",
    "scalar_r_G0": b"[mass]\nr_G0 = 0.1\n",
    "nested_r_G0": b"[mass]\nr_G0 = [[0.1], [0.2], [0.3]]\n",
    "huge_length": b"[geometry]\na1 = 1e300\n",
    "huge_mass": b"[mass]\nm_P = 1e300\n",
    "tiny_length": b"[workspace]\nR = 1e-300\n",
    "huge_compliance": b"[compliance]\nc_motor = 1e200\n",
    "nan": b"[mass]\nm_P = nan\n",
    "inf": b"[mass]\nm_L = inf\n",
    "negative_mass": b"[mass]\nm_P = -1.0\n",
    "zero_gravity_length": b"[mass]\nl_L = 0.0\n",
    "unknown_key": b"[mass]\nm_Q = 1.0\n",
    "unknown_section": b"[masses]\nm_P = 1.0\n",
    "section_not_table": b"mass = 1.0\n",
    "bad_option": b"[readings]\nrho2_sign = 'plus'\n",
    "list_option": b"[readings]\nrho2_sign = ['minus']\n",
    "d_not_below_e": b"[geometry]\nd = 0.5\n",
    "lbody_min_above_max": b"[compliance]\nc_y4y4_lbody_min = 1e-8\n",
}


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")}


def run_main(argv: list[str]) -> tuple[int, str, str]:
    """cli.main in this process with its streams captured; warnings that escape it count as stderr lines."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # --help/--version only; a bad argument returns 2
            code = exc.code
    extra = "".join(f"{w.category.__name__}: {w.message}\n" for w in caught)
    return code, out.getvalue(), err.getvalue() + extra


def assert_refused(command: str, argv: list[str], watched: Path, code: int, out: str, err: str) -> None:
    lines = err.splitlines()
    assert code == 2, f"{argv}: exit {code}, stderr {err!r}"
    assert len(lines) == 1, f"{argv}: stderr has {len(lines)} lines: {err!r}"
    assert lines[0].startswith(f"spr3pin {command}: error: "), f"{argv}: {lines[0]!r}"
    assert "Traceback" not in err and "Traceback" not in out
    assert not NONFINITE.search(out), f"{argv}: non-finite number on stdout: {out!r}"


def refused(command: str, argv: list[str], tmp: Path) -> None:
    """Run ``argv`` (``{out}`` -> tmp/out) and assert the promise; nothing in tmp/out created or changed."""
    outdir = tmp / "out"
    outdir.mkdir(exist_ok=True)
    argv = [a.replace("{out}", str(outdir)) for a in argv]
    before = _snapshot(outdir)
    code, out, err = run_main(argv)
    assert_refused(command, argv, outdir, code, out, err)
    assert _snapshot(outdir) == before, f"{argv}: files created or changed: {set(_snapshot(outdir)) ^ set(before)}"


def _with(command: str, *extra: str, drop: tuple[str, ...] = ()) -> list[str]:
    """The base arguments of ``command`` without the options in ``drop`` (and their values), plus ``extra``."""
    base, out, skip = BASE[command], [], 0
    nargs = {"--pose": 3, "--wrench": 6, "--html": 1, "--out": 1, "--grid": None, "--param": 1}
    i = 0
    while i < len(base):
        a = base[i]
        if a in drop:
            n = nargs.get(a)
            if n is None:  # --grid: 1 value for map, 3 for the others
                n = 1 if command == "map" else 3
            i += 1 + n
            continue
        out.append(a)
        i += 1
    del skip
    return [*out, *extra]


# ------------------------------------------------------------------------------------------ the matrix

def _cases() -> list[tuple[str, str, list[str]]]:
    cases: list[tuple[str, str, list[str]]] = []

    def add(cls: str, command: str, argv: list[str]) -> None:
        cases.append((cls, command, argv))

    # parameter files that pass TOML but not the physics, on every command
    for name in BAD_PARAM_FILES:
        for command in BASE:
            add("params", command, _with(command, "--params", "{params}/" + name + ".toml"))
    for command in BASE:
        for path in ("", " ", "{params}/missing.toml", "{params}", "/dev/zero", "/proc/self/mem", "{params}/../bad.toml/x"):
            add("params-path", command, _with(command, "--params", path))
    # every other input file (measurements, poses to predict, machine descriptions): devices, folders, missing
    inputs = {
        "identify-data": ["identify", "--data", "{path}", "--out", "{out}/fitted.toml"],
        "identify-predict": ["identify", "--design", "4", "--predict", "{path}", "--out", "{out}/plan.csv"],
        "robot": ["deflect", "--robot", "{path}", "--pose", "0", "-0.2", "1.42"],
        "poses": ["deflect", "--robot", HYBRID, "--poses", "{path}"],
    }
    for name, argv in inputs.items():
        for path in ("", "{params}/missing.csv", "{params}", "/dev/zero", "/proc/self/mem", "/dev/null"):
            if name == "robot" and path == "{params}":
                continue  # a folder is what --robot takes; its missing files are the "robot" class below
            add("input-files", argv[0], [path if a == "{path}" else a for a in argv])
    # output locations
    files = {"viz": ("--html",), "sweep": ("--out",), "compensate": ("--out",), "identify": ("--out",)}
    for command, opts in files.items():
        for opt in opts:
            base = _with(command, "--map") if command == "compensate" else BASE[command]
            for target in ("", " ", "{out}/missing/x", "/proc/x", "/proc/self/x", "/sys/x", "{out}/afile/x", "{out}/adir",
                           "{out}/adir/"):
                argv = [a for a in base]
                if opt in argv:
                    argv[argv.index(opt) + 1] = target
                else:
                    argv += [opt, target]
                if command == "compensate":
                    argv += ["--grid", "2", "1", "1"]
                if target.endswith("adir") and command not in ("viz", "identify"):
                    continue  # a prefix "adir" writes adir.csv next to the folder: valid
                add("output", command, argv)
    for target in ("", " ", "{out}/missing/x", "/proc/x", "/proc/self/x", "/sys/x", "{out}/afile/x", "{out}/adir", "{out}/adir/"):
        add("output", "deflect", ["deflect", "--robot", HYBRID, "--poses", "{params}/path_ok.csv", "--csv", target])
    add("output", "deflect", ["deflect", "--robot", HYBRID, "--pose", "0", "-0.2226", "1.8786", "--csv", "{out}/x.csv"])
    for command in ("urdf", "map"):
        for target in ("", " ", "{out}/missing/x", "/proc/x", "/sys/x", "{out}/afile", "{out}/afile/x"):
            argv = list(BASE[command])
            argv[argv.index("--out") + 1] = target
            add("output", command, argv)
    # sizes beyond the limits
    sizes = {
        "map": [["--order", "100000"], ["--order", "80"], ["--symmetry-order", "1000"], ["--orders", "1,2,400"], ["--grid", "1001x4001"],
                ["--grid", "100000"], ["--chunk", "0"], ["--chunk", "10000000"], ["--order", "0"], ["--order", "-1"], ["--orders", "0"],
                ["--model", "pinocchio", "--order", "20"], ["--model", "pinocchio-component", "--orders", "1,24"],
                ["--model", "fe", "--grid", "31"]],  # the limits of the models evaluated pose after pose
        "check": [["--poses", "100000000"], ["--poses", "0"], ["--segments", "100000"], ["--segments", "0"], ["--seed", "-1"]],
        "compensate": [["--map", "--grid", "1000", "1000", "1000"], ["--map", "--grid", "1", "24", "5"], ["--map", "--grid", "0", "1", "1"]],
        "sensitivity": [["--grid", "1000", "1000", "1000"], ["--grid", "0", "1", "1"], ["--top", "0"], ["--top", "-3"]],
        "uncertainty": [["--method", "montecarlo", "--samples", "100000000"], ["--method", "montecarlo", "--samples", "0"],
                        ["--workers", "0"], ["--workers", "100000"], ["--seed", "-5"]],
        "fe": [["--elements", "100000", "100000"], ["--elements", "0", "2"], ["--elements", "4", "-1"]],
        "deflect": [["--route", "pinocchio", "--springs", "component", "--segments", "100000"], ["--segments", "0"],
                    ["--route", "pinocchio", "--nonlinear", "--load-steps", "10000000"]],
        "modes": [["--n", "0"], ["--n", "1000"], ["--segments", "100000"], ["--map", "--grid", "1001", "--out", "{out}/m"],
                  ["--map", "--order", "1000", "--out", "{out}/m"], ["--map", "--out", "/proc/x"]],
        "identify": [["--design", "0"], ["--design", "100000000"]],
        "sweep": [["--param", "mass.m_P=1:2:100000000"], ["--param", "mass.m_P=1:2:10001"], ["--workers", "0"],
                  ["--param", "mass.m_P=1:2:0"]],
    }
    for command, extras in sizes.items():
        for extra in extras:
            drop = ("--grid",) if "--grid" in extra and command != "modes" else ()
            if command == "modes" and "--map" in extra:
                drop = ("--pose",)  # a map takes no pose
            if command == "sweep" and "--param" in extra:
                add("size", command, _with(command, *extra, drop=("--param",)))
            else:
                add("size", command, _with(command, *extra, drop=drop))
    # a tool path beyond the row limit; bad pose files (one line naming the file, line and column)
    add("size", "deflect", ["deflect", "--robot", HYBRID, "--poses", "{params}/path_too_long.csv", "--csv", "{out}/p.csv"])
    for name in BAD_POSE_FILES:
        add("number", "deflect", ["deflect", "--robot", HYBRID, "--poses", "{params}/path_" + name + ".csv", "--csv", "{out}/p.csv"])
    add("pose", "deflect", ["deflect", "--robot", HYBRID, "--poses", "{params}/path_unreachable.csv", "--csv", "{out}/p.csv"])
    for extra in (["--nonlinear"], ["--pose", "0", "-0.2226", "1.8786"], ["--axis", "0", "0", "1"]):
        add("argv", "deflect", ["deflect", "--robot", HYBRID, "--poses", "{params}/path_axes.csv", *extra])
    add("argv", "deflect", ["deflect", "--poses", "{params}/path_ok.csv"])
    add("argv", "deflect", ["deflect", "--robot", HYBRID])
    # a second sweep axis beyond the limit together with the first
    add("size", "sweep", _with("sweep", "--param", "mass.m_L=100:200:6000"))
    # non-finite or overflowing numbers
    for command in POSE_COMMANDS:
        for pose in (["nan", "0", "1"], ["inf", "0", "1"], ["0", "-inf", "1"], ["1e300", "1e300", "1e300"], ["0", "-0.2", "1e400"],
                     ["0x1", "0", "1"], ["1,5", "0", "1"], ["", "0", "1"]):
            add("number", command, _with(command, "--pose", *pose, drop=("--pose",)))
    for command in WRENCH_COMMANDS:
        for w in (["1e308"] * 6, ["nan"] + ["0"] * 5, ["-inf"] + ["0"] * 5, ["1e13"] + ["0"] * 5, ["1"] * 5):
            add("number", command, _with(command, "--wrench", *w))
    add("number", "deflect", _with("deflect", "--route", "pinocchio", "--nonlinear", "--gravity-scale", "1e308"))
    add("number", "deflect", _with("deflect", "--route", "pinocchio", "--nonlinear", "--gravity-scale", "nan"))
    add("number", "viz", _with("viz", "--scale", "inf"))
    add("number", "viz", _with("viz", "--scale", "-2e-1"))
    for spec in ("mass.m_P=1:inf:3", "mass.m_P=nan,1", "mass.m_P=-inf:1:2", "mass.m_P=1e300,2", "mass.m_P=", "mass.m_P=a:b:c",
                 "nosuch.m_P=1,2", "mass=1,2", "mass.m_P"):
        add("number", "sweep", _with("sweep", "--param", spec, drop=("--param",)))
    for tol in ("mass.m_P=1:inf", "mass.m_P=nan%", "mass.m_P=+-inf", "mass.m_P=2:1", "mass.m_P=-5:-1", "nosuch=1:2", "mass.m_P",
                "mass.m_P=-5%", "mass.m_P=+5%", "mass.m_P=-2"):  # a lone sign: one-sided? refused, not read as +-
        add("number", "uncertainty", _with("uncertainty", "--tol", tol, drop=()))
    # the tool orientation of a machine from files: non-finite, with --axis, without --robot, unreachable
    hybrid = str(Path(__file__).resolve().parents[2] / "machines" / "hybrid5")
    for command in ("deflect", "viz", "compensate", "fe"):
        robot = _with(command, "--robot", hybrid, "--pose", "0", "-0.2", "1.88", drop=("--pose",))
        for rpy in (["nan", "0", "0"], ["0", "inf", "0"], ["0", "0", "-inf"], ["1e400", "0", "0"], ["0x1", "0", "0"], ["0", "0"]):
            add("number", command, [*robot, "--rpy", *rpy])
        add("argv", command, [*robot, "--rpy", "0", "0", "0", "--axis", "0", "0", "1"])
        add("argv", command, _with(command, "--rpy", "0", "0", "0"))
        add("pose", command, [*robot, "--rpy", "0", "0", "0.3"])  # a 5-axis machine cannot turn the tool about it
    # poses the machine cannot take (outside the stroke without --allow-outside, unreachable, singular)
    for command in POSE_COMMANDS:
        for pose in (["5", "5", "5"], ["0", "-0.2", "0.05"], ["0", "-0.2", "-1"], ["0", "0", "0"], ["0.75", "-0.2", "3.0"]):
            add("pose", command, _with(command, "--pose", *pose, drop=("--pose",)))
    # silent wrong results
    add("silent", "sweep", _with("sweep", "--param", "mass.m_P=100,110", drop=()))
    add("silent", "sweep", _with("sweep", "--param", "mass.m_P=100,110", "--param", "mass.m_L=1,2", drop=()))
    add("silent", "uncertainty", _with("uncertainty", "--tol", "mass.m_P=3%"))
    add("silent", "check", _with("check", "--params", "{params}/zero_compliance.toml"))
    for command in ("deflect", "fe", "compensate"):
        add("silent", command, _with(command, "--params", "{params}/long_L0.toml"))
    add("silent", "deflect", _with("deflect", "--params", "{params}/long_L0.toml", "--route", "pinocchio"))
    add("silent", "deflect", _with("deflect", "--params", "{params}/long_L0.toml", "--route", "pinocchio", "--springs", "component",
                                   "--segments", "2"))
    # Dask scheduler strings
    for addr in ("", "not a url", "foo://x:1", "tcp://", "tcp://host", "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999", "tcp://127.0.0.1:1"):
        add("dask", "sweep", _with("sweep", "--scheduler", addr))
    # a machine from files (--robot): the built-in 3-SPR's options, sizes, numbers, poses, outputs, the files
    for command, base in ROBOT_BASE.items():
        for extra in ROBOT_REFUSES[command]:
            add("robot-flags", command, [*base, *extra])
        for path in ("", "{params}/missing", "/dev/zero", "/dev/null"):
            add("input-files", command, [command, "--robot", path, *base[3:]])
    mode_map = ["modes", "--robot", HYBRID5, "--map", "--no-figures"]
    add("robot-flags", "modes", [*mode_map, "--pose", "0.1", "-0.3", "1.9", "--out", "{out}/m"])
    add("robot-flags", "modes", [*mode_map, "--axis", "0", "0", "1", "--out", "{out}/m"])
    add("robot-flags", "modes", [*mode_map, "--rpy", "0", "0", "0", "--out", "{out}/m"])
    add("robot-flags", "modes", [*ROBOT_BASE["modes"], "--axis", "0", "0", "1", "--rpy", "0", "0", "0"])
    for command in ("sensitivity", "sweep"):
        add("argv", command, [*ROBOT_BASE[command], "--rpy", "0", "0", "0"])  # no pose: no orientation
    add("robot-flags", "modes", ["modes", "--robot", HYBRID5])  # no pose
    for extra in (["--grid", "1001"], ["--grid", "0"], ["--order", "1000"], ["--order", "0"], ["--n", "0"]):
        add("size", "modes", [*mode_map, *extra, "--out", "{out}/m"])
    for target in ("", "/proc/x", "{out}/afile", "{out}/missing/x"):
        add("output", "modes", [*mode_map, "--grid", "2x4", "--order", "1", "--out", target])
    for pose in (["nan", "0", "1"], ["1e400", "0", "1"], ["0x1", "0", "1"]):
        add("number", "modes", ["modes", "--robot", HYBRID5, "--pose", *pose])
    for axis in (["0", "0", "0"], ["nan", "0", "1"], ["inf", "0", "0"]):
        add("number", "modes", [*ROBOT_BASE["modes"], "--axis", *axis])
    for pose in (["5", "5", "5"], ["0", "-0.2", "0.05"], ["0", "0", "0"]):
        add("pose", "modes", ["modes", "--robot", HYBRID5, "--pose", *pose, "--axis", "0", "0", "1"])
        add("pose", "uncertainty", [*ROBOT_BASE["uncertainty"], "--pose", *pose, "--axis", "0", "0", "1"])
    # the named parameters: unknown names, values they cannot take, ranges and sweeps without numbers
    for tol in ("mass.m_P=5%", "spring.nosuch=1:2", "gravity=1:inf", "gravity=nan%", "gravity=2:1", "spring.head/C_drive=-1:1",
                "mass.platform=-200:1", "gravity", "gravity=a,b", "gravity=-5%"):
        add("number", "uncertainty", ["uncertainty", "--robot", HYBRID5, "--grid", "1", "4", "1", "--tol", tol])
    for spec in ("mass.m_P=1:2:2", "spring.head/C_drive=0:1:2", "gravity=-1,1", "gravity=1:inf:2", "gravity=a:b:c", "gravity"):
        add("number", "sweep", ["sweep", "--robot", HYBRID5, "--param", spec, "--out", "{out}/sw"])
    for extra in (["--grid", "1000", "1000", "1000"], ["--grid", "0", "1", "1"], ["--top", "0"]):
        add("size", "sensitivity", ["sensitivity", "--robot", HYBRID5, *extra])
    add("size", "uncertainty", [*ROBOT_BASE["uncertainty"][:3], "--tol", "gravity=1%", "--grid", "1000", "1000", "1000"])
    add("size", "uncertainty", [*ROBOT_BASE["uncertainty"], "--method", "montecarlo", "--samples", "0"])
    add("size", "sweep", ["sweep", "--robot", HYBRID5, "--param", "gravity=1:2:10001", "--out", "{out}/sw"])
    add("robot-flags", "uncertainty", ["uncertainty", "--robot", HYBRID5])  # no range
    for target in ("", "/proc/x", "{out}/missing/x", "{out}/afile/x"):
        add("output", "sweep", ["sweep", "--robot", HYBRID5, "--param", "gravity=9:10:2", "--out", target])
    for w in (["nan"] + ["0"] * 5, ["1e13"] + ["0"] * 5):
        for command in ("sensitivity", "uncertainty", "sweep"):
            add("number", command, [*ROBOT_BASE[command], "--wrench", *w])
    # the named parameters of a machine from files: bad settings, bad output folders, options without --robot
    robot = ["params", "--robot", HYBRID5]
    for setting in ("spring.head/C_drive=nan", "spring.head/C_drive=inf", "spring.head/C_drive=-1", "spring.head/C_drive=0",
                    "mass.head_spindle=-5", "gravity=1e400", "gravity=abc", "spring.head/C_drive", "=1", "nosuch.x=1",
                    "spring.head/C_driv=1"):
        add("number", "params", [*robot, "--set", setting])
    for target in ("", " ", "{out}/missing/x", "/proc/x", "/sys/x", "{out}/afile", HYBRID5):
        add("output", "params", [*robot, "--set", "gravity=9.7", "--out", target])
    add("argv", "params", ["params", "--set", "mass.m_P=1"])
    add("argv", "params", ["params", "--out", "{out}/m"])
    add("argv", "params", [*robot, "--params", "{params}/nan.toml"])
    # identify --robot: input files, output locations (a folder for the fitted machine, a file for a plan), names,
    # sizes, options of the built-in 3-SPR
    ident = ["identify", "--robot", HYBRID5]
    for path in ("", "{params}/missing.csv", "{params}", "/dev/zero", "/proc/self/mem", "/dev/null"):
        add("input-files", "identify", [*ident, "--data", path, "--out", "{out}/fitted"])
        add("input-files", "identify", [*ident, "--data", "{params}/missing.csv", "--predict", path, "--out", "{out}/fitted"])
    for target in ("", " ", "{out}/missing/x", "/proc/x", "/sys/x", "{out}/afile", HYBRID5):
        add("output", "identify", [*ident, "--data", "{params}/missing.csv", "--out", target])
    for target in ("", "{out}/missing/x", "/proc/x", "{out}/adir"):
        add("output", "identify", [*ident, "--design", "2", "--out", target])
    for extra in (["--fit", "spring.nosuch"], ["--fit", "compliance.c_motor"], ["--prior", "spring.head/C_drive=nan%"],
                  ["--prior-default", "-5%"], ["--sigma", "nan", "1e-6"], ["--fit", "mass.tip"]):
        add("number", "identify", [*ident, "--design", "2", "--out", "{out}/plan.csv", *extra])
    for n in ("0", "100000000", "-1"):
        add("size", "identify", [*ident, "--design", n, "--out", "{out}/plan.csv"])
    for extra in (["--model", "paper"], ["--jacobian", "fd"], ["--params", "{params}/nan.toml"], ["--loads", "dm_L=5"]):
        add("argv", "identify", [*ident, "--design", "2", "--out", "{out}/plan.csv", *extra])
    # argparse-level mistakes on every command
    for command in BASE:
        add("argv", command, [command, "--no-such-option"])
        if command in POSE_COMMANDS:
            add("argv", command, _with(command, "--pose", "1", "2", drop=("--pose",)))
    return cases


#: Tool path files (deflect --robot --poses) that must be refused (content as bytes).
BAD_POSE_FILES: dict[str, bytes] = {
    "empty": b"",
    "bom_only": b"\xef\xbb\xbf",
    "binary": bytes(range(256)),
    "utf16": "x,y,z\n0,-0.2226,1.8786\n".encode("utf-16"),
    "header_only": b"x,y,z\n",
    "missing_column": b"x,y\n0,-0.2226\n",
    "unknown_column": b"x,y,z,w\n0,-0.2226,1.8786,1\n",
    "partial_rpy": b"x,y,z,roll\n0,-0.2226,1.8786,0\n",
    "axes_and_rpy": b"x,y,z,roll,pitch,yaw,ax,ay,az\n0,-0.2226,1.8786,0,0,0,0,0,1\n",
    "bad_cell": b"x,y,z\n0,-0.2226,1.8786\n0,abc,1.8786\n",
    "empty_cell": b"x,y,z\n0,,1.8786\n",
    "nan_cell": b"x,y,z\n0,nan,1.8786\n",
    "inf_cell": b"x,y,z\n0,-0.2226,inf\n",
    "huge_cell": b"x,y,z\n0,-0.2226,1e400\n",
    "ragged_row": b"x,y,z\n0,-0.2226\n",
    "zero_axis": b"x,y,z,ax,ay,az\n0,-0.2226,1.8786,0,0,0\n",
    "nan_rpy": b"x,y,z,roll,pitch,yaw\n0,-0.2226,1.8786,0,nan,0\n",
}
CASES = _cases()


@pytest.fixture(scope="module")
def hostile_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("hostile")
    (d / "params").mkdir()
    for name, data in BAD_PARAM_FILES.items():
        (d / "params" / f"{name}.toml").write_bytes(data)
    zero = ["[compliance]"] + [f"{k} = 0.0" for k in (
        "c_y4y4_lbody_min", "c_y4y4_lbody_max", "c_z4z4_lbody", "c_y4z4_lbody_min", "c_y4z4_lbody_max", "c_y5y5_rjoint",
        "c_z5z5_rjoint", "c_x5a5_rjoint", "c_bearing", "c_nut", "c_motor", "c_y4y4_pjoint")]
    zero += ["s_joint = [" + ", ".join(["[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]"] * 3) + "]", "EA = 1e12"]
    (d / "params" / "zero_compliance.toml").write_text("\n".join(zero) + "\n")
    (d / "params" / "long_L0.toml").write_text("[compliance]\nL0 = 1.2\n")
    for name, data in BAD_POSE_FILES.items():
        (d / "params" / f"path_{name}.csv").write_bytes(data)
    (d / "params" / "path_ok.csv").write_text("x,y,z\n0,-0.2226,1.8786\n")
    (d / "params" / "path_axes.csv").write_text("x,y,z,ax,ay,az\n0,-0.2226,1.8786,0,0,1\n")
    (d / "params" / "path_unreachable.csv").write_text("x,y,z\n0,-0.2226,1.8786\n5,5,5\n")
    from spr3pin.cli._common import LIMITS

    (d / "params" / "path_too_long.csv").write_text("x,y,z\n" + "0,-0.2226,1.8786\n" * (LIMITS["poses_path"] + 1))
    return d


@pytest.mark.parametrize("cls, command, argv", CASES, ids=[f"{c}-{m}-{i}" for i, (c, m, _) in enumerate(CASES)])
def test_bad_input_is_one_line_exit_2(cls, command, argv, hostile_dir, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "afile").write_text("a file, not a folder\n")
    (out / "adir").mkdir()
    argv = [a.replace("{params}", str(hostile_dir / "params")) for a in argv]
    refused(command, argv, tmp_path)


def test_the_matrix_covers_every_command_and_class():
    assert {m for _, m, _ in CASES} == set(cli.COMMANDS)
    assert {c for c, _, _ in CASES} == {"params", "params-path", "output", "size", "number", "pose", "silent", "dask", "argv", "input-files",
                                         "robot-flags"}
    assert len(CASES) >= 500


# ---------------------------------------------------------------------------- valid input still works

@pytest.mark.parametrize("argv", [
    ["deflect", "--pose", "0", "-2e-1", "1.42", "--json"],
    ["deflect", "--pose", "0", "-.2", "1.42E0", "--wrench", "215", "-1e1", "-25", "1", "21.5", "-0e0", "--json"],
    ["deflect", "--pose", "0", "-0.2", "1.42", "--route", "pinocchio", "--nonlinear", "--gravity-scale", "-1e1", "--load-steps", "2", "--json"],
])
def test_every_float_spelling_is_accepted(argv):
    code, out, err = run_main(argv)
    assert code == 0, err
    json.loads(out)  # strict JSON


def test_outside_the_stroke_needs_allow_outside_and_reports_the_condition_number():
    code, out, err = run_main(["deflect", "--pose", "0.9", "-0.2", "1.42", "--json"])
    assert code == 2 and "outside the stroke" in err and "--allow-outside" in err
    code, out, err = run_main(["deflect", "--pose", "0.9", "-0.2", "1.42", "--allow-outside", "--json"])
    rec = json.loads(out)
    assert code == 0 and err == "" and not rec["in_workspace"] and 1 < rec["condition_number"] < 1e3


def test_json_is_strict_and_finite_at_the_largest_accepted_wrench():
    code, out, err = run_main(["deflect", *POSE, *BIG_WRENCH, "--json"])
    assert code == 0, err
    rec = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON token {c}"))
    assert all(math.isfinite(v) for v in rec["twist"]["total"])


def test_sensitivity_top_n_prints_n_rows():
    code, out, _ = run_main(["sensitivity", "--grid", "2", "2", "2", "--top", "2", "--json"])
    assert code == 0 and len(json.loads(out)["rows"]) == 2


# ------------------------------------------------------------------------------- hypothesis: spellings

_token = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-2.0, 2.0).map(lambda v: f"{v:e}"),
    st.text(alphabet="0123456789.eE+-xXinfa ,_", min_size=0, max_size=8),
)


@settings(max_examples=150, deadline=None)
@given(pose=st.lists(_token, min_size=3, max_size=3), command=st.sampled_from(["deflect", "compensate"]))
def test_random_pose_spellings_either_work_or_are_refused(pose, command):
    code, out, err = run_main([command, "--pose", *pose, "--json"])
    if code == 0:
        rec = json.loads(out)  # strict
        assert not NONFINITE.search(out) and err.count("error") == 0
        assert all(math.isfinite(float(v)) for v in pose) and rec
    else:
        assert_refused(command, pose, Path("."), code, out, err)


@settings(max_examples=100, deadline=None)
@given(wrench=st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e13, 1e13)), min_size=6, max_size=6))
def test_random_wrenches_give_a_finite_result_or_one_line(wrench):
    code, out, err = run_main(["deflect", *POSE, "--wrench", *map(repr, wrench), "--json"])
    if code == 0:
        json.loads(out)
        assert all(math.isfinite(v) and abs(v) <= 1e12 for v in wrench)
    else:
        assert_refused("deflect", wrench, Path("."), code, out, err)


# ------------------------------------------------------------------------ the real process, end to end

SUBPROCESS_SAMPLE = [
    ("deflect", ["deflect", "--pose", "1e300", "1e300", "1e300"]),
    ("deflect", ["deflect", "--pose", "0", "-0.2", "1.42", "--wrench", "1e308", "0", "0", "0", "0", "0"]),
    ("deflect", ["deflect", "--pose", "5", "5", "5"]),
    ("urdf", ["urdf", "--out", "/proc/spr3pin", "--params", "{params}/four_matrices.toml"]),
    ("urdf", ["urdf", "--out", "{out}/robot", "--params", "{params}/binary.toml"]),
    ("viz", ["viz", *POSE, "--html", ""]),
    ("fe", ["fe", *POSE, "--elements", "100000", "100000"]),
    ("map", ["map", "--order", "100000", "--out", "{out}/maps"]),
    ("sweep", ["sweep", "--param", "mass.m_P=1:2:100000000", "--out", "{out}/sweep"]),
    ("sweep", ["sweep", "--param", "mass.m_P=100:150:2", "--scheduler", "not a url", "--out", "{out}/sweep"]),
    ("sensitivity", ["sensitivity", "--top", "0"]),
]


@pytest.mark.parametrize("command, argv", SUBPROCESS_SAMPLE, ids=[" ".join(a[:3]) for _, a in SUBPROCESS_SAMPLE])
def test_bad_input_in_a_real_process(command, argv, hostile_dir, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    argv = [a.replace("{params}", str(hostile_dir / "params")).replace("{out}", str(out)) for a in argv]
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    p = subprocess.run([sys.executable, "-m", "spr3pin", *argv], capture_output=True, text=True, timeout=120, env=env)
    assert_refused(command, argv, out, p.returncode, p.stdout, p.stderr)
    assert p.stdout == "" and list(out.iterdir()) == []


# --------------------------------------------------------------------------------------- interrupted map

MAP_SMALL = ["map", "--grid", "3", "--order", "2", "--orders", "1,2", "--symmetry-order", "2", "--no-figures"]


def test_map_writes_its_manifest_last_and_cleans_stale_temporaries(tmp_path):
    out = tmp_path / "maps"
    out.mkdir()
    stale = [out / ".maps.csv.k1ll3d.tmp", out / ".maps.npz.x7.tmp.npz"]
    for p in stale:
        p.write_text("left by a killed run")
    foreign = out / ".notes.tmp"
    foreign.write_text("the user's")
    code, _, err = run_main([*MAP_SMALL, "--out", str(out)])
    assert code == 0, err
    assert not any(p.exists() for p in stale) and foreign.exists()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] and set(manifest["files"]) == {p.name for p in out.iterdir()} - {"manifest.json", ".notes.tmp"}
    for name, entry in manifest["files"].items():
        assert (out / name).stat().st_size == entry["bytes"]


def test_an_interrupted_map_leaves_no_manifest(tmp_path, monkeypatch):
    from spr3pin.studies import workspace_report

    out = tmp_path / "maps"
    assert run_main([*MAP_SMALL, "--out", str(out)])[0] == 0
    assert (out / "manifest.json").exists()
    real = workspace_report.write_text_atomic

    def interrupted(path, text):
        if Path(path).name == "symmetry.csv":
            raise KeyboardInterrupt
        return real(path, text)

    monkeypatch.setattr(workspace_report, "write_text_atomic", interrupted)
    code, _, err = run_main([*MAP_SMALL, "--out", str(out)])
    assert code == 130 and err.strip() == "spr3pin map: interrupted"
    assert not (out / "manifest.json").exists()  # the folder now holds a mix: no manifest marks it
    assert not list(out.glob(".*"))


def test_sigkill_during_map_leaves_a_folder_without_manifest_that_the_next_run_repairs(tmp_path):
    import signal
    import time

    out = tmp_path / "maps"
    env = {**os.environ}
    p = subprocess.Popen([sys.executable, "-m", "spr3pin", "map", "--grid", "31", "--out", str(out)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out.is_dir() and any(out.iterdir())):
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (out / "manifest.json").exists()
    code, _, err = run_main([*MAP_SMALL, "--out", str(out)])
    assert code == 0, err
    assert (out / "manifest.json").exists() and not list(out.glob(".*.tmp*"))


def test_the_readme_states_the_limits_the_code_enforces():
    from spr3pin.cli._common import LIMITS
    from spr3pin.spr3 import kinematics, params
    from spr3pin.studies.sweep import MAX_POINTS

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for key in ("poses_closed_form", "poses_unchunked", "poses_pinocchio", "segments", "fe_elements", "samples"):
        assert f"{LIMITS[key]:,}" in readme, key
    assert f"{MAX_POINTS:,} sweep points" in readme
    assert f"[{params.MAGNITUDE[0]:g}, {params.MAGNITUDE[1]:g}]" in readme and f"most {params.MAGNITUDE[1]:g} in magnitude" in readme
    assert f"at most {params.MAX_FILE_SIZE >> 20} MiB" in readme
    assert f"cond(J) = {kinematics.WARN_JACOBIAN_CONDITION:g}" in readme and f"cond(J) < {kinematics.MAX_JACOBIAN_CONDITION:g}" in readme


def test_a_near_singular_pose_warns_once_in_one_line(monkeypatch):
    from spr3pin.spr3 import kinematics
    from spr3pin.spr3.params import paper_params

    pose = [0.0, -0.2, 1.42]
    cond = float(kinematics.condition_number(kinematics.inverse_kinematics(paper_params(), pose))[0])
    monkeypatch.setattr(kinematics, "WARN_JACOBIAN_CONDITION", cond / 2)  # this pose counts as near-singular
    code, out, err = run_main(["deflect", "--pose", *map(str, pose), "--json"])
    assert code == 0 and json.loads(out)["condition_number"] == pytest.approx(cond)
    assert err.splitlines() == [f"spr3pin deflect: warning: the pose is near-singular: cond(J) = {cond:.3g} > {cond / 2:g}; "
                                "the linear model's deflection there is unreliable"]

#!/usr/bin/env python
"""Speed of the closed-form routes, on one core: poses/s of the closed forms through the registry
(``get_model("paper")``, ``get_model("completed")``: spr3pin.paper.fast, the compiled kernel where numba is
installed) and through spr3pin.studies.workspace.evaluate (chunks), of the numpy reference in chunks
(spr3pin.paper.fast with kernel="numpy") and in one unchunked call, of a plain per-pose Python loop, and of the
Pinocchio lumped route as the registry serves it (get_model("pinocchio"): the generic machine path on the
3-SPR's files, spr3pin.spr3.routes.generic), with their ratios, all measured in
this run and timed alternately (best of --repeat) so that they see the same load; each rate per second of wall
time and per second of this process's CPU time (the machine may be shared: the CPU rate is the one the load
disturbs least). Then the start-up of the kernel, the paper-resolution map and its figures, the streamed global
indices of 10^7 quadrature nodes with the peak resident memory, and the modes (spr3pin.spr3.modes).

    python scripts/benchmark.py [--n 400000] [--loop 2000] [--big 10000000] [--no-modes] [--no-figures]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"  # one core: set before numpy loads its BLAS

import argparse
import builtins
import platform
import resource
import sys
import time

import _docblock
import numpy as np

from spr3pin import __version__
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.spr3.kinematics import limb_length_range, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.studies.workspace import (
    DEFAULT_CHUNK,
    cylinder_quadrature,
    evaluate,
    global_indices,
    layer_grid,
)


def pin_one_core() -> str:
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return "not pinned"


def best_time(fun, repeat: int) -> float:
    return best_times(fun, repeat)[0]


def best_times(fun, repeat: int) -> tuple[float, float]:
    """(best wall time, best CPU time of this process) over ``repeat`` runs (s)."""
    best, best_cpu = np.inf, np.inf
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fun()
        best, best_cpu = min(best, time.perf_counter() - t), min(best_cpu, time.process_time() - c)
    return best, best_cpu


def random_poses(params, n: int, seed: int = 0) -> np.ndarray:
    return random_workspace_poses(params.workspace, n, seed)


def pinocchio_route():
    """The lumped Pinocchio route as the registry serves it: ``spr3pin.registry.get_model("pinocchio")(params,
    poses, wrench)`` (the generic machine path on the 3-SPR's machine files, spr3pin.spr3.routes.generic)."""
    from spr3pin.registry import get_model

    return get_model("pinocchio"), 'spr3pin.registry.get_model("pinocchio")'


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=400_000, help="poses of the batched runs")
    ap.add_argument("--loop", type=int, default=2000, help="poses of the per-pose loop")
    ap.add_argument("--pin", type=int, default=1000, help="poses of the Pinocchio route")
    ap.add_argument("--big", type=int, default=10_000_000, help="quadrature nodes of the streamed run (0: skip)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    ap.add_argument("--chunk", type=int, default=DEFAULT_CHUNK)
    ap.add_argument("--modes", action=argparse.BooleanOptionalAction, default=True,
                    help="also time the modes (one pose, the 11,160-pose map, one component pose)")
    ap.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                    help="also time the figures of spr3pin map (spr3pin.studies.workspace_report.write)")
    ap.add_argument("--save", metavar="FILE", help="also write the report to FILE (atomically)")
    ap.add_argument("--doc", metavar="MD", help="also put the report between <!-- benchmark:begin/end --> in MD")
    args = ap.parse_args()
    lines: list[str] = []

    def print(*a: object) -> None:  # noqa: A001 - the script's report goes to stdout and to --save
        text = " ".join(str(x) for x in a)
        lines.append(text)
        builtins.print(text, flush=True)

    where = pin_one_core()
    p = paper_params()
    limb_length_range(p)  # cached once (part of setting up a parameter set, not of a pose)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"spr3pin {__version__}, numpy {np.__version__}, Python {platform.python_version()}, {where}, BLAS threads 1, "
          f"{os.cpu_count()} CPUs, load average {load:.2f} at start")
    if args.big:
        n = max(1, round((args.big / 4) ** (1 / 3)))
        big = cylinder_quadrature(p.workspace, n)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # before any large array
        t = time.perf_counter()
        gi = global_indices(p, big, CUTTING_WRENCH, chunk=args.chunk, progress=sys.stderr.isatty())
        dt = time.perf_counter() - t
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"streamed global indices, order {n} ({big.size:,} nodes, with contributions): {dt:.1f} s "
              f"= {big.size / dt:,.0f} poses/s; peak RSS of the process {rss:.0f} MB (before it: {rss0:.0f} MB)")
        print(f"  Phi_G(2) = {gi.gravity[1] * 1e3:.12f} mm, Phi_G(4) = {gi.gravity[3] * 1e4:.12f} 1e-4 rad")
    poses = random_poses(p, args.n)
    from spr3pin.paper import fast
    from spr3pin.registry import get_model

    t, c = time.perf_counter(), time.process_time()
    has_kernel = fast.kernel_available()  # imports numba and the kernel module
    fast.total(p, poses[:2], CUTTING_WRENCH, kernel="numba" if has_kernel else "numpy")  # loads (or compiles) the kernel
    fast.total(p, poses[:2], CUTTING_WRENCH, model="completed", kernel="numba" if has_kernel else "numpy")
    t, c = time.perf_counter() - t, time.process_time() - c
    print(f"kernel: {'numba ' + __import__('numba').__version__ if has_kernel else 'none (numba not installed): the numpy reference'}; "
          f"start-up (import, load or compile, both models) {t:.2f} s wall, {c:.2f} s CPU")
    paper_model, completed_model = get_model("paper"), get_model("completed")
    evaluate(p, poses[:1000], CUTTING_WRENCH)  # warm-up
    evaluate(p, poses[:1000], CUTTING_WRENCH, model="completed")
    n_ref = min(args.n, 100_000)
    runs = {
        "registry paper": (args.n, lambda: paper_model(p, poses, CUTTING_WRENCH)),
        "registry completed": (args.n, lambda: completed_model(p, poses, CUTTING_WRENCH)),
        "evaluate paper": (args.n, lambda: evaluate(p, poses, CUTTING_WRENCH, chunk=args.chunk)),
        "evaluate completed": (args.n, lambda: evaluate(p, poses, CUTTING_WRENCH, chunk=args.chunk, model="completed")),
        "reference paper": (n_ref, lambda: fast.total(p, poses[:n_ref], CUTTING_WRENCH, chunk=args.chunk, kernel="numpy")),
        "reference completed": (n_ref, lambda: fast.total(p, poses[:n_ref], CUTTING_WRENCH, chunk=args.chunk, model="completed",
                                                          kernel="numpy")),
    }
    wall = dict.fromkeys(runs, np.inf)
    cpu = dict.fromkeys(runs, np.inf)
    for _ in range(args.repeat):  # alternate, best of each: side by side under the same load
        for k, (_n, fun) in runs.items():
            w_, c_ = best_times(fun, 1)
            wall[k], cpu[k] = min(wall[k], w_), min(cpu[k], c_)
    rate = {k: runs[k][0] / wall[k] for k in runs}
    rate_cpu = {k: runs[k][0] / cpu[k] for k in runs}
    t_one = best_time(lambda: deflect(p, poses[:n_ref], CUTTING_WRENCH), 1)
    rss_one = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    loop_poses = poses[: args.loop]

    def loop() -> None:
        for r in loop_poses:
            deflect(p, r, CUTTING_WRENCH)

    t_loop = best_time(loop, args.repeat)
    rate_loop = args.loop / t_loop
    rate_batch = rate["registry paper"]
    print(f"\n{'':44s} {'poses/s':>12s} {'per CPU s':>12s}")
    for k in runs:
        how = f"{runs[k][0]} poses" + (f", chunks of {args.chunk}" if k.startswith(("evaluate", "reference")) else ", one call")
        print(f"closed form, {k:31s}: {rate[k]:12,.0f} {rate_cpu[k]:12,.0f}  ({how})")
    print(f"closed form, reference, one unchunked call  : {n_ref / t_one:12,.0f} {'':12s}  ({n_ref} poses; peak RSS after it {rss_one:.0f} MB)")
    print(f"closed form, per-pose Python loop           : {rate_loop:12,.0f} {'':12s}  ({args.loop} poses)")
    print(f"ratio completed / paper, registry           : {rate['registry completed'] / rate['registry paper']:12.2f} "
          f"{rate_cpu['registry completed'] / rate_cpu['registry paper']:12.2f}")
    print(f"ratio completed / paper, evaluate           : {rate['evaluate completed'] / rate['evaluate paper']:12.2f} "
          f"{rate_cpu['evaluate completed'] / rate_cpu['evaluate paper']:12.2f}")
    print(f"ratio registry / reference (paper)          : {rate['registry paper'] / rate['reference paper']:12.2f} "
          f"{rate_cpu['registry paper'] / rate_cpu['reference paper']:12.2f}")
    print(f"ratio registry / reference (completed)      : {rate['registry completed'] / rate['reference completed']:12.2f} "
          f"{rate_cpu['registry completed'] / rate_cpu['reference completed']:12.2f}")
    print(f"ratio registry paper / per-pose loop        : {rate_batch / rate_loop:12.1f}")

    fun, name = pinocchio_route()
    if fun is None:
        print(f"Pinocchio lumped route                      : not available yet: {name}")
    else:
        pp = poses[: args.pin]
        fun(p, pp[:2], CUTTING_WRENCH)
        t_pin, c_pin = best_times(lambda: fun(p, pp, CUTTING_WRENCH), args.repeat)
        rate_pin = args.pin / t_pin
        print(f"Pinocchio lumped route ({name}): {rate_pin:12,.0f} poses/s, {args.pin / c_pin:,.0f} per CPU s  ({args.pin} poses)")
        print(f"ratio Pinocchio / closed-form loop          : {rate_pin / rate_loop:12.2f}")
        print(f"ratio batched closed form / Pinocchio       : {rate_batch / rate_pin:12.1f}")

    grid = layer_grid(p.workspace, 31)
    gp = grid.poses
    t_map = best_time(lambda: evaluate(p, gp, CUTTING_WRENCH, chunk=args.chunk), args.repeat)
    print(f"\nmap grid of spr3pin map (31 radii x 120 angles x 3 layers = {len(gp)} poses): {t_map:.3f} s")
    quad = cylinder_quadrature(p.workspace, 16)
    t_idx = best_time(lambda: global_indices(p, quad, CUTTING_WRENCH, chunk=args.chunk), args.repeat)
    print(f"global indices with contributions, order 16 ({quad.size} nodes): {t_idx:.3f} s")
    if args.figures:
        import tempfile
        from pathlib import Path

        from spr3pin.studies import workspace_report

        t, c = time.perf_counter(), time.process_time()
        report = workspace_report.compute(p)
        t_c, c_c = time.perf_counter() - t, time.process_time() - c
        with tempfile.TemporaryDirectory() as tmp:
            t_d, c_d = best_times(lambda: workspace_report.write(report, Path(tmp), with_figures=False), 1)
            t_f, c_f = best_times(lambda: workspace_report.write(report, Path(tmp)), 1)
        print(f"spr3pin map's products (paper model, default grid and orders): computed in {t_c:.2f} s ({c_c:.2f} s CPU); "
              f"data files {t_d:.2f} s ({c_d:.2f} s CPU); the {len(workspace_report.FIGURES)} figures "
              f"{t_f - t_d:.2f} s ({c_f - c_d:.2f} s CPU)")

    if args.modes:
        from spr3pin.spr3.modes import machine_modes

        one = poses[0]
        machine_modes(p, one)  # warm-up (builds the cached lumped model)
        reps = 200
        t_pose = best_time(lambda: [machine_modes(p, one) for _ in range(reps)], args.repeat) / reps
        t_mmap = best_time(lambda: machine_modes(p, gp), 1)
        machine_modes(p, one, springs="component")  # warm-up (loads the component model once)
        t_comp = best_time(lambda: machine_modes(p, poses[:20], springs="component"), 1) / 20
        print(f"\nmodes, lumped springs, one pose (first six, spr3pin.spr3.modes.machine_modes): {t_pose * 1e3:.2f} ms")
        print(f"modes, lumped springs, the map grid ({len(gp)} poses, batched): {t_mmap:.2f} s = {t_mmap / len(gp) * 1e3:.3f} ms/pose")
        print(f"modes, component springs (20 segments), per pose (20 poses, model loaded): {t_comp * 1e3:.0f} ms")
        print(f"ratio one-pose / batched per-pose time (lumped): {t_pose / (t_mmap / len(gp)):.1f}")

    if args.save:
        from spr3pin.io import write_text_atomic

        cmd = "python scripts/benchmark.py " + " ".join(sys.argv[1:])
        write_text_atomic(args.save, f"$ {cmd.strip()}\n" + "\n".join(lines) + "\n")
    if args.doc:
        cmd = "python scripts/benchmark.py " + " ".join(sys.argv[1:])
        _docblock.write(args.doc, "benchmark", f"```text\n$ {cmd.strip()}\n" + "\n".join(lines) + "\n```")
    return 0


if __name__ == "__main__":
    sys.exit(main())

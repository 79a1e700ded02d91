#!/usr/bin/env python
"""Speed of the closed-form routes, on one core: poses/s of the closed forms through the registry
(``get_model("paper")``, ``get_model("completed")``: spr3pin.paper.fast, the compiled kernel where numba is
installed) and through spr3pin.studies.workspace.evaluate (chunks), of the numpy reference in chunks
(spr3pin.paper.fast with kernel="numpy") and in one unchunked call, of a plain per-pose Python loop, and of the
Pinocchio lumped route as the registry serves it (get_model("pinocchio"): the generic machine path on the
3-SPR's files, spr3pin.spr3.routes.generic), with their ratios, all measured in this run: --repeat rounds,
each timing every path's two models back to back (A/B, in alternating order) so that both see the same load.
Each rate is the best of the rounds, per second of wall time and per second of this process's CPU time (the
machine may be shared: the CPU rate is the one the load disturbs least); the ratio completed / paper is also
the median (and range) over the rounds of each A/B pair's ratio, of CPU time and of user time alone (the system
time, mostly the first touch of the output's pages, varies with the machine's memory). Then the start-up of the
kernel, the paper-resolution map and its figures, the streamed global indices of 10^7 quadrature nodes with
the peak resident memory, and the modes (spr3pin.spr3.modes).

    python scripts/benchmark.py [--n 400000] [--loop 2000] [--big 10000000] [--repeat 9] [--no-modes] [--no-figures]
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
from collections.abc import Callable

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


def ab_times(pairs: dict[str, dict[str, Callable[[], object]]], repeat: int) -> dict[str, dict[str, list[float]]]:
    """Interleaved A/B repetitions: ``repeat`` rounds, each running every pair's runs back to back (in the given
    order on even rounds, reversed on odd ones, so that neither side always runs first); "PAIR RUN" -> "wall",
    "user", "system" -> the times (s) of each round, in round order ("user", "system": this process's CPU time,
    getrusage)."""
    out: dict[str, dict[str, list[float]]] = {}
    for r in range(repeat):
        for k, funs in pairs.items():
            for name in (list(funs) if r % 2 == 0 else list(funs)[::-1]):
                ru, t = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
                funs[name]()
                dt, ru1 = time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF)
                d = out.setdefault(f"{k} {name}", {"wall": [], "user": [], "system": []})
                d["wall"].append(dt)
                d["user"].append(ru1.ru_utime - ru.ru_utime)
                d["system"].append(ru1.ru_stime - ru.ru_stime)
    return out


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
    ap.add_argument("--repeat", type=int, default=9, help="rounds: best (and for the ratios median) of this many runs")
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
    paths = {  # path -> (poses, {model: run}): each path's two models are timed as an A/B pair
        "registry": (args.n, {m: (lambda f=f: f(p, poses, CUTTING_WRENCH)) for m, f in
                              (("paper", paper_model), ("completed", completed_model))}),
        "evaluate": (args.n, {m: (lambda m=m: evaluate(p, poses, CUTTING_WRENCH, chunk=args.chunk, model=m))
                              for m in ("paper", "completed")}),
        "reference": (n_ref, {m: (lambda m=m: fast.total(p, poses[:n_ref], CUTTING_WRENCH, chunk=args.chunk, model=m,
                                                         kernel="numpy")) for m in ("paper", "completed")}),
    }
    ab = ab_times({k: funs for k, (_n, funs) in paths.items()}, args.repeat)
    cpus = {k: [u + s for u, s in zip(v["user"], v["system"])] for k, v in ab.items()}
    runs = {f"{k} {m}": n for k, (n, funs) in paths.items() for m in funs}
    rate = {k: runs[k] / min(ab[k]["wall"]) for k in runs}
    rate_cpu = {k: runs[k] / min(cpus[k]) for k in runs}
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
        how = f"{runs[k]} poses" + (f", chunks of {args.chunk}" if k.startswith(("evaluate", "reference")) else ", one call")
        print(f"closed form, {k:31s}: {rate[k]:12,.0f} {rate_cpu[k]:12,.0f}  ({how})")
    print(f"closed form, reference, one unchunked call  : {n_ref / t_one:12,.0f} {'':12s}  ({n_ref} poses; peak RSS after it {rss_one:.0f} MB)")
    print(f"closed form, per-pose Python loop           : {rate_loop:12,.0f} {'':12s}  ({args.loop} poses)")
    print(f"\nratio completed / paper, {args.repeat} A/B pairs in this process (the two models back to back, in alternating order):")
    print(f"{'':44s} {'best wall':>10s} {'best CPU':>10s} {'median CPU':>11s} {'(range)':>13s} {'median user':>12s} {'(range)':>13s}")
    for k in paths:
        a, b = f"{k} paper", f"{k} completed"
        pair_cpu = [x / y for x, y in zip(cpus[a], cpus[b])]
        pair_user = [x / y for x, y in zip(ab[a]["user"], ab[b]["user"])]
        print(f"ratio completed / paper, {k:19s}: {rate[b] / rate[a]:10.2f} {rate_cpu[b] / rate_cpu[a]:10.2f} "
              f"{float(np.median(pair_cpu)):11.2f} {f'({min(pair_cpu):.2f}-{max(pair_cpu):.2f})':>13s} "
              f"{float(np.median(pair_user)):12.2f} {f'({min(pair_user):.2f}-{max(pair_user):.2f})':>13s}")
    print("  best: the ratio of the best-of-rounds rates; median (range): of each round's A/B pair, the two run under one")
    print("  load; CPU = user + system time of this process; user: without the system time, mostly the first touch of")
    print("  the pages of the output (evaluate: all parts, 4 x 6 floats a pose for paper, 7 x 6 for completed; registry")
    print("  and reference: the total), which varies with the machine's memory, not with the model's arithmetic")
    print("  system time per run, median (range) of the rounds: " + "; ".join(
        f"{k} {1e3 * float(np.median(v['system'])):.0f} ms ({1e3 * min(v['system']):.0f}-{1e3 * max(v['system']):.0f})"
        for k, v in ab.items()))
    print("")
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

    if hasattr(os, "getloadavg"):
        print(f"\nload average {os.getloadavg()[0]:.2f} at the end")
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

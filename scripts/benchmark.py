#!/usr/bin/env python
"""Speed of the closed-form routes, on one core: poses/s of the batched closed form (spr3pin.paper.deflect,
chunked by spr3pin.studies.workspace.evaluate), of the batched completed model (spr3pin.paper.completed.deflect,
the same chunks, timed alternately with the paper's form so that both see the same load), of a plain per-pose
Python loop over the closed form, and of the Pinocchio lumped route (spr3pin.spr3.routes.dispatch.pinocchio_deflect,
picked up automatically where it exists), with their
ratios, all measured in this run; then the paper-resolution map and the streamed global indices of
10^7 quadrature nodes with the peak resident memory; the modes (spr3pin.spr3.modes) at one pose and over the map.

    python scripts/benchmark.py [--n 200000] [--loop 2000] [--big 10000000] [--no-modes]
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
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fun()
        best = min(best, time.perf_counter() - t)
    return best


def random_poses(params, n: int, seed: int = 0) -> np.ndarray:
    return random_workspace_poses(params.workspace, n, seed)


def pinocchio_route():
    """The lumped Pinocchio route: ``spr3pin.spr3.routes.dispatch.pinocchio_deflect(params, poses, wrench,
    springs="lumped")``."""
    from spr3pin.spr3.routes.dispatch import pinocchio_deflect

    return pinocchio_deflect, "spr3pin.spr3.routes.dispatch.pinocchio_deflect"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=200_000, help="poses of the batched run")
    ap.add_argument("--loop", type=int, default=2000, help="poses of the per-pose loop")
    ap.add_argument("--pin", type=int, default=200, help="poses of the Pinocchio route")
    ap.add_argument("--big", type=int, default=10_000_000, help="quadrature nodes of the streamed run (0: skip)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    ap.add_argument("--chunk", type=int, default=DEFAULT_CHUNK)
    ap.add_argument("--modes", action=argparse.BooleanOptionalAction, default=True,
                    help="also time the modes (one pose, the 11,160-pose map, one component pose)")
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
    evaluate(p, poses[:1000], CUTTING_WRENCH)  # warm-up

    evaluate(p, poses[:1000], CUTTING_WRENCH, model="completed")  # warm-up
    t_batch = t_completed = np.inf
    for _ in range(args.repeat):  # alternate, best of each: side by side under the same load
        t_batch = min(t_batch, best_time(lambda: evaluate(p, poses, CUTTING_WRENCH, chunk=args.chunk), 1))
        t_completed = min(t_completed, best_time(
            lambda: evaluate(p, poses, CUTTING_WRENCH, chunk=args.chunk, model="completed"), 1))
    rate_batch = args.n / t_batch
    rate_completed = args.n / t_completed
    t_one = best_time(lambda: deflect(p, poses, CUTTING_WRENCH), 1)
    rss_one = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    loop_poses = poses[: args.loop]

    def loop() -> None:
        for r in loop_poses:
            deflect(p, r, CUTTING_WRENCH)

    t_loop = best_time(loop, args.repeat)
    rate_loop = args.loop / t_loop
    print(f"\nclosed form, batched (chunks of {args.chunk}): {rate_batch:12,.0f} poses/s  ({args.n} poses in {t_batch:.3f} s)")
    print(f"completed model, batched (same chunks)      : {rate_completed:12,.0f} poses/s  ({args.n} poses in {t_completed:.3f} s)")
    print(f"ratio completed / closed form, batched      : {rate_completed / rate_batch:12.2f}")
    print(f"closed form, one unchunked call             : {args.n / t_one:12,.0f} poses/s  (peak RSS after it {rss_one:.0f} MB)")
    print(f"closed form, per-pose Python loop           : {rate_loop:12,.0f} poses/s  ({args.loop} poses)")
    print(f"ratio batched / loop                        : {rate_batch / rate_loop:12.1f}")

    fun, name = pinocchio_route()
    if fun is None:
        print(f"Pinocchio lumped route                      : not available yet: {name}")
    else:
        pp = poses[: args.pin]
        fun(p, pp[:2], CUTTING_WRENCH)
        t_pin = best_time(lambda: fun(p, pp, CUTTING_WRENCH), 1)
        rate_pin = args.pin / t_pin
        print(f"Pinocchio lumped route ({name}): {rate_pin:12,.0f} poses/s  ({args.pin} poses)")
        print(f"ratio Pinocchio / closed-form loop          : {rate_pin / rate_loop:12.2f}")
        print(f"ratio batched closed form / Pinocchio       : {rate_batch / rate_pin:12.1f}")

    grid = layer_grid(p.workspace, 31)
    gp = grid.poses
    t_map = best_time(lambda: evaluate(p, gp, CUTTING_WRENCH, chunk=args.chunk), args.repeat)
    print(f"\nmap grid of spr3pin map (31 radii x 120 angles x 3 layers = {len(gp)} poses): {t_map:.3f} s")
    quad = cylinder_quadrature(p.workspace, 16)
    t_idx = best_time(lambda: global_indices(p, quad, CUTTING_WRENCH, chunk=args.chunk), args.repeat)
    print(f"global indices with contributions, order 16 ({quad.size} nodes): {t_idx:.3f} s")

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
        from pathlib import Path

        from spr3pin.io import write_text_atomic

        begin, end = "<!-- benchmark:begin -->", "<!-- benchmark:end -->"
        doc = Path(args.doc)
        head, rest = doc.read_text(encoding="utf-8").split(begin, 1)
        tail = rest.split(end, 1)[1]
        cmd = "python scripts/benchmark.py " + " ".join(sys.argv[1:])
        block = f"{begin}\n```text\n$ {cmd.strip()}\n" + "\n".join(lines) + f"\n```\n{end}"
        write_text_atomic(doc, head + block + tail)
    return 0


if __name__ == "__main__":
    sys.exit(main())

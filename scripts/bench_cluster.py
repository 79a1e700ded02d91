"""Time ``map --robot`` of a machine from files (or, with ``--model NAME``, the built-in 3-SPR's map by that
registered model: the layer grid, the indices, the convergence table over ``1..order`` and the symmetry check
of that order, in chunks of 64 poses) serially, on N local processes and on a Dask cluster of N workers started
here (127.0.0.1, one process of one thread each), and check the three maps are bitwise equal.

    PYTHONPATH=. python scripts/bench_cluster.py [--robot machines/hybrid5] [--grid 5] [--order 2] [--workers 2]
    PYTHONPATH=. python scripts/bench_cluster.py --model pinocchio [--grid 5] [--order 2] [--workers 2]

Prints the machine load with the times: on a shared machine the speed-up is what the free cores give.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from spr3pin.closedloop.description import load
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3.params import paper_params
from spr3pin.studies.machine_map import machine_map
from spr3pin.studies.parallel import Executor
from spr3pin.studies.workspace_report import MapReport, compute

ROOT = Path(__file__).resolve().parents[1]


def _cluster(n: int) -> tuple[str, list[subprocess.Popen]]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    procs += [subprocess.Popen([*dask, "worker", f"tcp://127.0.0.1:{port}", "--host", "127.0.0.1", "--nworkers", "1",
                                "--nthreads", "1", "--no-nanny", "--no-dashboard"], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for _ in range(n)]
    return f"tcp://127.0.0.1:{port}", procs


def _warm(model: str) -> None:
    """One pose by ``model`` in this process: its imports and its per-parameter-set models built before timing."""
    from spr3pin.registry import get_split

    get_split(model)(paper_params(), np.array([[0.0, -0.2, 1.42]]), CUTTING_WRENCH)


def _same(a, b) -> bool:
    """Bitwise equal maps and means (a machine's map) or maps, indices, convergence and symmetry (the 3-SPR's)."""
    if not isinstance(a, MapReport):
        return (all(np.array_equal(a.twists[k], b.twists[k]) for k in a.twists)
                and all(np.array_equal(a.means[k], b.means[k]) for k in a.means))
    same = all(np.array_equal(a.maps[k], b.maps[k]) for k in a.maps)
    for x, y in zip((a.indices, *a.convergence), (b.indices, *b.convergence), strict=True):
        same &= all(np.array_equal(x.parts[k], y.parts[k]) for k in x.parts)
        same &= all(np.array_equal(x.contributions[g][k], y.contributions[g][k]) for g in x.contributions for k in x.contributions[g])
    for c in a.symmetry:
        for f, s in a.symmetry[c].items():
            t = b.symmetry[c][f]
            same &= np.array_equal(s.rms_fraction, t.rms_fraction) and np.array_equal(s.max_abs, t.max_abs)
    return bool(same)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default=str(ROOT / "machines" / "hybrid5"))
    ap.add_argument("--grid", type=int, default=5)
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--model", default=None, help="a registered model of the built-in 3-SPR instead of --robot")
    a = ap.parse_args()
    m = load(a.robot)
    address, procs = _cluster(a.workers)
    try:
        from distributed import Client

        with Client(address, timeout=120, set_as_default=False) as c:
            c.wait_for_workers(a.workers, timeout=120)
            c.run(lambda: __import__("spr3pin.studies.machine_map"))  # imports done before timing
            if a.model is not None:
                c.run(_warm, a.model)
        if a.model is not None:
            _warm(a.model)  # the serial run's process too (the local processes are new: they pay it in their time)
        runs = {}
        for name, ex in (("serial", Executor()), (f"{a.workers} local processes", Executor(workers=a.workers)),
                         (f"Dask, {a.workers} workers", Executor(scheduler=address))):
            t0 = time.perf_counter()
            if a.model is None:
                runs[name] = machine_map(m, a.grid, order=a.order, executor=ex)
                n = len(runs[name].points) + 4 * a.order**3
            else:
                runs[name] = compute(paper_params(), a.grid, None, CUTTING_WRENCH, index_order=a.order,
                                     orders=tuple(range(1, a.order + 1)), symmetry_order=a.order, chunk=64, model=a.model,
                                     executor=ex)
                # the grid, the indices, the convergence table, the symmetry check (two data sets, each node and its mirror)
                n = runs[name].grid.poses.shape[0] + 4 * a.order**3 + sum(4 * k**3 for k in range(1, a.order + 1)) + 16 * a.order**3
            dt = time.perf_counter() - t0
            print(f"{name:<24s} {dt:7.2f} s  ({n} poses, {n / dt:6.1f} poses/s)")
    finally:
        for p in reversed(procs):  # the workers first, then the scheduler
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:  # a worker still closing (e.g. reconnecting): ended, not left behind
                p.kill()
                p.wait(timeout=30)
    ref = runs["serial"]
    same = all(_same(ref, r) for r in runs.values())
    print(f"bitwise equal to the serial map: {same}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; command: {' '.join(sys.argv)}")


if __name__ == "__main__":
    main()

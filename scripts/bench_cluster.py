"""Time ``map --robot`` of a machine from files serially, on N local processes and on a Dask cluster of N
workers started here (127.0.0.1, one process of one thread each), and check the three maps are bitwise equal.

    PYTHONPATH=. python scripts/bench_cluster.py [--robot machines/hybrid5] [--grid 5] [--order 2] [--workers 2]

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
from spr3pin.studies.machine_map import machine_map
from spr3pin.studies.parallel import Executor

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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default=str(ROOT / "machines" / "hybrid5"))
    ap.add_argument("--grid", type=int, default=5)
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    m = load(a.robot)
    address, procs = _cluster(a.workers)
    try:
        from distributed import Client

        with Client(address, timeout=120, set_as_default=False) as c:
            c.wait_for_workers(a.workers, timeout=120)
            c.run(lambda: __import__("spr3pin.studies.machine_map"))  # imports done before timing
        runs = {}
        for name, ex in (("serial", Executor()), (f"{a.workers} local processes", Executor(workers=a.workers)),
                         (f"Dask, {a.workers} workers", Executor(scheduler=address))):
            t0 = time.perf_counter()
            runs[name] = machine_map(m, a.grid, order=a.order, executor=ex)
            dt = time.perf_counter() - t0
            n = len(runs[name].points) + a.order * 4 * a.order * a.order
            print(f"{name:<24s} {dt:7.2f} s  ({n} poses, {n / dt:6.1f} poses/s)")
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    ref = runs["serial"]
    same = all(all(np.array_equal(ref.twists[k], r.twists[k]) for k in ref.twists)
               and all(np.array_equal(ref.means[k], r.means[k]) for k in ref.means) for r in runs.values())
    print(f"bitwise equal to the serial map: {same}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; command: {' '.join(sys.argv)}")


if __name__ == "__main__":
    main()

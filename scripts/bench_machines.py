"""Speed of the statics of machines from files (--robot): the batched tool path against the per-pose path and
the built-in lumped route, single-threaded, measured in one run.

    python scripts/bench_machines.py [--poses 2000] [--per-pose 30] [--repeat 2] [--out docs/benchmark_machines.txt]

For each machine (machines/hybrid5, the 3-SPR's own files written by spr3pin.spr3.machine_files, and
machines/stewart) on a smooth tool path of --poses poses through its workspace (the 3-SPR: a
path through the task workspace), cutting wrench, gravity, every part, compliance and share computed:

* per pose, before: the one-pose statics as they were before the batched path (kept as the tests' reference,
  tests/closedloop/reference_machine.py: springs and SpringBlocks built and checked per pose, statics.prepare
  per load part) after machine.assemble, in a loop over the first --per-pose poses;
* per pose, now: spr3pin.closedloop.machine.deflect(m, pose, w) in that loop (what a loop of one-pose
  commands computes: each pose assembled from the reference configuration, the batched statics with N = 1);
* batched: spr3pin.closedloop.machine_path.deflect_path(m, poses, w) (assembly warm-started from the
  neighbouring pose, statics over all poses as arrays), also split into its assembly (assemble_path) and its
  statics (deflect_path at the assembled configurations);
* map --robot machines/hybrid5 at its default grid and order (spr3pin.studies.machine_map.machine_map), wall time;
* the 3-SPR's built-in lumped model as the registry serves it (get_model("pinocchio"): the generic path on
  the 3-SPR's files, the assembly started from the closed-form inverse kinematics, the limbs' equivalent
  wrench a reduced part of the same statics; spr3pin.spr3.routes.generic), the same with every field of the
  result, and the generic path started from the neighbour instead, on the same poses, CPU and wall time,
  each run in turn in rounds (max(--repeat, 5)), the best of each.
Each rate is the best of --repeat runs in CPU time of the process (the machine is shared: time spent waiting
for a core is not counted). BLAS threads are pinned to 1.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from spr3pin.closedloop import description, machine  # noqa: E402
from spr3pin.closedloop.machine_path import assemble_path, deflect_path  # noqa: E402
from spr3pin.io import write_text_atomic  # noqa: E402
from spr3pin.paper.closedform import CUTTING_WRENCH  # noqa: E402
from spr3pin.registry import get_model  # noqa: E402
from spr3pin.spr3 import machine_files  # noqa: E402
from spr3pin.spr3.params import paper_params  # noqa: E402
from spr3pin.spr3.routes import generic  # noqa: E402
from spr3pin.studies.machine_map import local_cylinder, machine_map  # noqa: E402
from spr3pin.studies.workspace import cylinder_quadrature  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.closedloop.reference_machine import reference_deflect  # noqa: E402  (the one-pose statics of before)


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """The least CPU time of this process (s) over ``repeat`` runs of ``fn`` (one BLAS thread: the CPU time is
    the wall time of an idle machine; the machine this runs on is shared, and waiting for a core is not counted)."""
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def interleaved(fns: list[Callable[[], object]], repeat: int) -> list[tuple[float, float]]:
    """[(the least CPU time, the least wall time)] of each of ``fns`` over ``repeat`` rounds that run each once in
    turn (a changing load on the shared machine falls on all of them alike)."""
    best = [[np.inf, np.inf] for _ in fns]
    for _ in range(repeat):
        for b, fn in zip(best, fns):
            t, w = time.process_time(), time.perf_counter()
            fn()
            b[0], b[1] = min(b[0], time.process_time() - t), min(b[1], time.perf_counter() - w)
    return [(c, w) for c, w in best]


def tool_path(centre: np.ndarray, radius: float, height: float, n: int) -> np.ndarray:
    """(n, 3) a smooth closed path: two turns of a Lissajous curve inside the cylinder (0.6 R, 0.4 h)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return centre + np.stack([0.6 * radius * np.cos(2 * t), 0.6 * radius * np.sin(3 * t), 0.4 * height * np.sin(t)], axis=1)


def bench(name: str, m: description.Machine, pts: np.ndarray, axis: np.ndarray | None, per_pose: int, repeat: int,
          lines: list[str]) -> dict[str, float]:
    poses = [machine.Pose(p, axis) for p in pts]
    w = CUTTING_WRENCH
    n = len(poses)
    t_one = best_time(lambda: [machine.deflect(m, pq, w) for pq in poses[:per_pose]], repeat) / per_pose
    t_old = best_time(lambda: [reference_deflect(m, machine.assemble(m, pq), w) for pq in poses[:per_pose]], repeat) / per_pose
    t_path = best_time(lambda: deflect_path(m, poses, w), repeat) / n
    qs = assemble_path(m, poses)
    t_asm = best_time(lambda: assemble_path(m, poses), repeat) / n
    t_st = best_time(lambda: deflect_path(m, wrench=w, qs=qs), repeat) / n
    lines += [f"{name} (nv = {m.model.nv}, {len(m.blocks)} spring blocks, {n} poses):",
              f"  {'per pose, before (assemble + the one-pose statics of before)':<62s}{1 / t_old:>8.0f} poses/s",
              f"  {'per pose, now (machine.deflect in a loop)':<62s}{1 / t_one:>8.0f} poses/s",
              (f"  {'batched (deflect_path)':<62s}{1 / t_path:>8.0f} poses/s   x{t_old / t_path:.1f} the per-pose path of "
              f"before, x{t_one / t_path:.1f} the one of now"),
              (f"  {'  of which the assembly (assemble_path)':<62s}{1 / t_asm:>8.0f} poses/s   "
              f"({100 * t_asm / (t_asm + t_st):.0f} % of the time)"),
              f"  {'  of which the statics (deflect_path at the configurations)':<62s}{1 / t_st:>8.0f} poses/s",
              f"  (the per-pose loops over the first {per_pose} poses)"]
    return {"one": 1 / t_one, "path": 1 / t_path, "assembly": 1 / t_asm, "statics": 1 / t_st}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=2000, help="poses of each tool path")
    ap.add_argument("--per-pose", type=int, default=30, help="poses of the per-pose loops")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="also write the report here (e.g. docs/benchmark_machines.txt)")
    args = ap.parse_args()
    lines = [(f"spr3pin machines from files: speed of the statics along a tool path (scripts/bench_machines.py --poses "
             f"{args.poses} --per-pose {args.per_pose} --repeat {args.repeat})"),
             (f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, 1 BLAS thread; "
             "CPU time of the process, best of the repeats"), ""]
    h5 = description.load(ROOT / "machines" / "hybrid5")
    assert h5.workspace is not None
    ws = h5.workspace
    bench("machines/hybrid5 (tool axis along z)", h5, tool_path(ws.centre, ws.radius, ws.height, args.poses), ws.tool_axis,
          args.per_pose, args.repeat, lines)
    lines.append("")
    with tempfile.TemporaryDirectory() as d:
        params = paper_params()
        machine_files.write(params, Path(d))
        spr3 = description.load(Path(d))
        pts = tool_path(np.array([0.0, -0.2, 1.42]), 0.75, 0.24, args.poses)
        bench("the 3-SPR from its files (spr3pin.spr3.machine_files)", spr3, pts, None, args.per_pose, args.repeat, lines)
        pin_model = get_model("pinocchio")
        (t_l, w_l), (t_g, w_g), (t_p, w_p) = interleaved(
            [lambda: pin_model(params, pts, CUTTING_WRENCH), lambda: generic.deflect(params, pts, CUTTING_WRENCH),
             lambda: deflect_path(spr3, [machine.Pose(p) for p in pts], CUTTING_WRENCH)], max(args.repeat, 5))
        n = len(pts)
        lines += ["  side by side, CPU and wall time of each (the built-in model: the generic path started from the closed form):",
                  (f"  {'  the pinocchio model (registry, total twist)':<62s}{n / t_l:>8.0f} poses/s CPU "
                   f"{n / w_l:>7.0f} wall"),
                  (f"  {'  the same with every field (spr3.routes.generic.deflect)':<62s}{n / t_g:>8.0f} poses/s CPU "
                   f"{n / w_g:>7.0f} wall   (x{t_l / t_g:.2f} the registry's speed)"),
                  (f"  {'  the generic path from the neighbour (deflect_path)':<62s}{n / t_p:>8.0f} poses/s CPU "
                   f"{n / w_p:>7.0f} wall   (x{t_l / t_p:.2f}: Newton from the neighbour, no closed-form start)")]
    t = time.process_time()
    mp = machine_map(h5)
    t_map = time.process_time() - t
    n_map = len(mp.points) + len(cylinder_quadrature(local_cylinder(ws), mp.order).points()[0])
    lines += ["", (f"map --robot machines/hybrid5 at the defaults (grid 11, order 4: {n_map} poses): {t_map:.1f} s CPU "
              f"({n_map / t_map:.0f} poses/s, one run)")]
    st = description.load(ROOT / "machines" / "stewart")
    lines.append("")
    c = st.workspace.centre if st.workspace is not None else machine.tool_placement(st, np.zeros(st.model.nq)).translation
    rad, hgt = (st.workspace.radius, st.workspace.height) if st.workspace is not None else (0.08, 0.05)
    bench("machines/stewart", st, tool_path(c, rad, hgt, args.poses), None, args.per_pose, args.repeat, lines)
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out is not None:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env python
"""Time of `spr3pin map`'s figures, this checkout against a base revision (default ``main``), in one run.

    python scripts/bench_figures.py [--base main] [--rounds 4] [--inner 1] [--workers 2] [--cli-rounds 3] [--save docs/figures_benchmark.txt]

The base's package is extracted with ``git archive`` into a temporary folder; each round runs one fresh
interpreter per version, alternately (base, then this checkout), each pinned to one CPU like
scripts/benchmark.py. An interpreter computes the paper map's report at the default grid and orders
(``workspace_report.compute``, not timed), imports matplotlib (timed apart: "import"), writes the data files
alone (``write(..., with_figures=False)``) and then everything (``write``) ``--inner`` times; the figure time is
the difference, as in scripts/benchmark.py. The phases of the best write come from timers put around
matplotlib's own calls: "build" the figure makers of ``workspace_report.figure_makers`` (panels, meshes,
contours, colour bars), "draw" ``FigureCanvasAgg.draw`` (and the refilled frames' ``FrameCanvas.draw``, which
calls it for the fixed part), of which "layout" the layout engine (``LayoutEngine.execute``; none since the fixed
layout), and "encode" the PNG writer (Pillow's ``Image.save``, which ``matplotlib.image.imsave`` and
``workspace_plots.save_png`` call). Best of all rounds, wall
and CPU time of the interpreter; the load average before and after, since the machine may be shared (the CPU
times are what the load disturbs least). With ``--workers N`` (default 2), each round also times this checkout's
figures drawn on N worker processes (``write(..., executor=...)``, as ``spr3pin map --workers N`` does), wall time.

The command line's own figure time (``--cli-rounds``, default 3): ``python -m spr3pin map --out DIR`` less
``python -m spr3pin map --out DIR --no-figures`` (default arguments: the paper model, the default grid), each a
fresh process pinned to one CPU, base and this checkout alternately, a pair per round; wall time and the
processes' CPU time (user + system, from the operating system's accounting of the finished child). This is
the number a user sees: matplotlib's import, the figures' module imports and the atomic writes of the PNG
files included.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PHASES = ("import", "build", "draw", "layout", "encode", "figures")


def child(inner: int, workers: int) -> None:
    """One interpreter's measurement, printed as one JSON line; ``workers`` > 1: the figures drawn by
    ``write(..., executor=Executor(workers=workers))`` on that many processes, the interpreter not pinned."""
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[v] = "1"
    try:
        if workers == 1:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        pass
    from spr3pin.spr3.params import paper_params
    from spr3pin.studies import workspace_report

    report = workspace_report.compute(paper_params())
    acc = {k: [0.0, 0.0] for k in PHASES}

    def clock():
        return time.perf_counter(), time.process_time()

    def add(key: str, t0: tuple[float, float]) -> None:
        t1 = clock()
        acc[key][0] += t1[0] - t0[0]
        acc[key][1] += t1[1] - t0[1]

    t0 = clock()
    import matplotlib.image  # noqa: F401  (Pillow's PNG writer imported with it, as by save_png)
    import matplotlib.layout_engine as mlayout
    import PIL.Image
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure  # noqa: F401

    add("import", t0)

    active: set[str] = set()

    def timed(key, fun):
        def wrapper(*a, **k):
            if key in active:  # inside a call timed under the same key (a canvas's draw calling its base class's)
                return fun(*a, **k)
            active.add(key)
            t = clock()
            try:
                return fun(*a, **k)
            finally:
                add(key, t)
                active.discard(key)
        return wrapper

    FigureCanvasAgg.draw = timed("draw", FigureCanvasAgg.draw)
    try:  # the canvas of the refilled frames (it draws the changing part itself, after FigureCanvasAgg.draw)
        from spr3pin.studies.frame_canvas import FrameCanvas

        FrameCanvas.draw = timed("draw", FrameCanvas.draw)
    except ImportError:  # a base revision without it
        pass
    for cls in (mlayout.ConstrainedLayoutEngine, mlayout.TightLayoutEngine):
        cls.execute = timed("layout", cls.execute)
    PIL.Image.Image.save = timed("encode", PIL.Image.Image.save)
    makers = workspace_report.figure_makers
    workspace_report.figure_makers = lambda *a, **k: {n: timed("build", f) for n, f in makers(*a, **k).items()}

    with tempfile.TemporaryDirectory() as tmp:
        t = clock()
        workspace_report.write(report, Path(tmp) / "data", with_figures=False)
        data = [a - b for a, b in zip(clock(), t)]
        best: dict[str, list[float]] | None = None
        for _ in range(inner):
            for k in PHASES[1:]:
                acc[k] = [0.0, 0.0]
            t = clock()
            if workers == 1:
                workspace_report.write(report, Path(tmp) / "all")
            else:
                from spr3pin.studies.parallel import Executor

                workspace_report.write(report, Path(tmp) / "all", executor=Executor(workers=workers))
            acc["figures"] = [a - b - d for a, b, d in zip(clock(), t, data)]
            if best is None or acc["figures"][0] < best["figures"][0]:
                best = {k: list(v) for k, v in acc.items()}
        sizes = {p.name: p.stat().st_size for p in (Path(tmp) / "all").glob("*.png")}
    import spr3pin

    print(json.dumps({"phases": best, "png_bytes": sizes, "package": str(Path(spr3pin.__file__).parent)}))


def run_child(tree: Path, inner: int, workers: int = 1) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", "--inner", str(inner),
                          "--workers", str(workers)], env=env,
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    if out.returncode:
        raise SystemExit(f"the interpreter for {tree} failed:\n{out.stderr}")
    res = json.loads(out.stdout.strip().splitlines()[-1])
    if Path(res["package"]) != tree / "spr3pin":
        raise SystemExit(f"the interpreter for {tree} imported spr3pin from {res['package']}")
    return res


def cli_run(tree: Path, out: Path, figures: bool) -> tuple[float, float]:
    """Wall and CPU seconds of one ``python -m spr3pin map`` (default arguments) of ``tree``'s package, pinned to
    one CPU (the lowest this process may use)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    cpu = min(os.sched_getaffinity(0))
    cmd = [sys.executable, "-m", "spr3pin", "map", "--out", str(out), *([] if figures else ["--no-figures"])]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir(),
                          preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise SystemExit(f"spr3pin map of {tree} failed:\n{done.stderr}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _median(vals: list[float]) -> float:
    v = sorted(vals)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="main", help="git revision to compare with (default main)")
    ap.add_argument("--rounds", type=int, default=4, help="interpreters per version, run alternately (default 3)")
    ap.add_argument("--inner", type=int, default=1, help="writes per interpreter (default 1: the first, as in spr3pin map)")
    ap.add_argument("--save", type=Path, default=None, help="also write the report to this file")
    ap.add_argument("--workers", type=int, default=2,
                    help="also time this checkout's figures drawn on N worker processes (write's executor; 1: not)")
    ap.add_argument("--cli-rounds", type=int, default=3,
                    help="pairs of `spr3pin map` with and without --no-figures per version, alternately (default 3; 0: not)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.inner, args.workers)
        return 0
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()
    base = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.base], capture_output=True, text=True,
                          check=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "spr3pin"], capture_output=True, text=True,
                           check=True).stdout.strip()
    load0 = os.getloadavg()
    results: dict[str, list[dict]] = {"base": [], "this": [], "spread": []}
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "-C", str(ROOT), "archive", args.base, "spr3pin"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", tmp], input=arch.stdout, check=True)
        for _ in range(args.rounds):
            results["base"].append(run_child(Path(tmp), args.inner))
            results["this"].append(run_child(ROOT, args.inner))
            if args.workers > 1:
                results["spread"].append(run_child(ROOT, args.inner, args.workers))
        cli: dict[str, list[tuple[float, float]]] = {"base": [], "this": []}
        for _ in range(args.cli_rounds):
            for which, tree in (("base", Path(tmp)), ("this", ROOT)):
                full = cli_run(tree, Path(tmp) / f"cli_{which}", True)
                bare = cli_run(tree, Path(tmp) / f"cli_{which}_bare", False)
                cli[which].append((full[0] - bare[0], full[1] - bare[1]))
    load1 = os.getloadavg()

    def best(which: str) -> dict:
        return min(results[which], key=lambda r: r["phases"]["figures"][0])

    b, n = best("base"), best("this")

    def median(which: str, col: int) -> float:
        vals = sorted(r["phases"]["figures"][col] for r in results[which])
        return vals[len(vals) // 2] if len(vals) % 2 else 0.5 * (vals[len(vals) // 2 - 1] + vals[len(vals) // 2])

    lines = [f"$ python scripts/bench_figures.py --base {args.base} --rounds {args.rounds} --inner {args.inner} --workers {args.workers} "
             f"--cli-rounds {args.cli_rounds}",
             f"base {args.base} = {base}; this checkout {head}{' with uncommitted changes' if dirty else ''}; "
             f"Python {platform.python_version()}, {os.cpu_count()} CPUs, each interpreter pinned to one; "
             f"load average {load0[0]:.2f} before, {load1[0]:.2f} after",
             "", "spr3pin map's 7 figures (paper model, default grid), best of "
             f"{args.rounds} x {args.inner} writes, s:", "",
             f"{'phase':<10s}{'base wall':>11s}{'base CPU':>10s}{'this wall':>11s}{'this CPU':>10s}{'ratio CPU':>11s}"]
    for k in PHASES:
        bw, bc = b["phases"][k]
        nw, nc = n["phases"][k]
        lines.append(f"{k:<10s}{bw:11.2f}{bc:10.2f}{nw:11.2f}{nc:10.2f}{bc / nc if nc > 0.005 else float('nan'):11.2f}")
    tb, tn = b["phases"]["figures"], n["phases"]["figures"]
    lines += ["", f"figures (the write with figures minus the data files, matplotlib's import not included): "
              f"{tb[0]:.2f} s -> {tn[0]:.2f} s wall ({tb[0] / tn[0]:.2f}x), {tb[1]:.2f} s -> {tn[1]:.2f} s CPU "
              f"({tb[1] / tn[1]:.2f}x); with the import {tb[0] + b['phases']['import'][0]:.2f} s -> "
              f"{tn[0] + n['phases']['import'][0]:.2f} s wall",
              f"medians over the rounds: {median('base', 0):.2f} s -> {median('this', 0):.2f} s wall, "
              f"{median('base', 1):.2f} s -> {median('this', 1):.2f} s CPU ({median('base', 1) / median('this', 1):.2f}x)",
              *([f"this checkout with the figures on {args.workers} worker processes (not pinned; the workers' CPU "
                 f"not counted): best {best('spread')['phases']['figures'][0]:.2f} s wall, median {median('spread', 0):.2f} s"]
                if results["spread"] else []),
              "PNG sizes (kB), base -> this: " + ", ".join(f"{k} {b['png_bytes'][k] / 1e3:.0f} -> {v / 1e3:.0f}"
                                                           for k, v in sorted(n["png_bytes"].items()))]
    if args.cli_rounds:
        cb, cn = ([_median([p[k] for p in cli[w]]) for k in (0, 1)] for w in ("base", "this"))
        lines += ["", f"spr3pin map's figures as the command line spends them (`python -m spr3pin map` less `... --no-figures`, "
                  f"default arguments, fresh processes pinned to one CPU), median of {args.cli_rounds} pairs per version: "
                  f"{cb[0]:.2f} s -> {cn[0]:.2f} s wall ({cb[0] / cn[0]:.2f}x), {cb[1]:.2f} s -> {cn[1]:.2f} s CPU "
                  f"({cb[1] / cn[1]:.2f}x)",
                  "  pairs (wall, CPU), base: " + ", ".join(f"({w:.2f}, {c:.2f})" for w, c in cli["base"])
                  + "; this: " + ", ".join(f"({w:.2f}, {c:.2f})" for w, c in cli["this"])]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.save:
        args.save.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

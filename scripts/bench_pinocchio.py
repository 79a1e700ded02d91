"""Speed of the Pinocchio routes against the closed form, single-threaded, measured in one run.

    python scripts/bench_pinocchio.py [--poses 2000] [--old-poses 100] [--component-poses 1000] [--oracle-poses 10]
                                      [--repeat 3] [--json PATH]

Routes (random workspace poses, cutting wrench, gravity; every route returns all parts, C and the group
shares):
* pinocchio lumped (URDF): spr3pin.spr3.routes.dispatch.pinocchio_deflect(springs="lumped") -> spr3pin.spr3.routes.generic,
  the generic machine path on the 3-SPR's machine files, written and loaded once per parameter set (its
  one-off build time is printed separately, the rate is with the machine loaded), the limbs' self-weight sag
  as the files' gravity rests;
* pinocchio lumped (in code): spr3pin.spr3.routes.oracle.in_code_deflect(springs="lumped"), a model per pose;
* pinocchio component: pinocchio_deflect(springs="component", segments=N) (spr3pin.spr3.routes.generic: the
  generic machine path on the 3-SPR's component machine files, loaded once, the limb beams laid out per pose by
  the loader, the statics batched), side by side with the lumped route on the same poses; its oracles
  component.oracle_deflect (a URDF per pose) and in_code_deflect(springs="component") (a model built in code per
  pose). (The fast route on the URDF model it replaced was measured beside it by this script at the commit that
  switched the model, "pinocchio-component = the generic path ...": docs/design.md.)
* closed form, batched: spr3pin.paper.deflect on all poses at once; and a plain per-pose loop of it.
Each rate is the best of --repeat runs (the machine is shared). BLAS threads are pinned to 1.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from spr3pin.io import write_text_atomic
from spr3pin.paper import closedform
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import component, dispatch, generic, oracle


def rate(fn, n: int, repeat: int) -> float:
    """Best poses/s of ``fn()`` (which evaluates n poses) over ``repeat`` runs."""
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=2000, help="poses for the URDF lumped route and the closed form")
    ap.add_argument("--old-poses", type=int, default=100, help="poses for the in-code lumped route")
    ap.add_argument("--component-poses", type=int, default=1000, help="poses for the component route (fast)")
    ap.add_argument("--oracle-poses", type=int, default=10, help="poses for the per-pose component oracles")
    ap.add_argument("--segments", type=int, default=20, help="beam segments of the component route")
    ap.add_argument("--closed-poses", type=int, default=100_000, help="poses for the batched closed form")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, help="also write the numbers as JSON")
    a = ap.parse_args()
    load_start = os.getloadavg()[0]
    p = paper_params()
    w = closedform.CUTTING_WRENCH
    poses = random_workspace_poses(p.workspace, max(a.poses, a.closed_poses), 0)
    pl = poses[: a.poses]
    kin = inverse_kinematics(p, pl)

    generic.clear_cache()
    t = time.perf_counter()
    generic.machine(p)
    build_s = time.perf_counter() - t
    dispatch.pinocchio_deflect(p, pl[:5], w)  # warm-up (imports, first calls)
    t = time.perf_counter()
    generic.machine(p, "component", a.segments)
    build_c = time.perf_counter() - t
    dispatch.pinocchio_deflect(p, pl[:5], w, springs="component", segments=a.segments)
    pc = pl[: a.component_poses]
    kc = inverse_kinematics(p, pc)
    res = {
        "pinocchio lumped (URDF, built once)": rate(lambda: dispatch.pinocchio_deflect(p, pl, w, kin=kin), a.poses, a.repeat),
        "pinocchio lumped (URDF, incl. IK)": rate(lambda: dispatch.pinocchio_deflect(p, pl, w), a.poses, a.repeat),
        "pinocchio lumped (in code, per pose)": rate(
            lambda: oracle.in_code_deflect(p, pl[: a.old_poses], w, springs="lumped"), a.old_poses, a.repeat),
        "pinocchio lumped (URDF, same poses as component)": rate(
            lambda: dispatch.pinocchio_deflect(p, pc, w, kin=kc), a.component_poses, a.repeat),
        f"pinocchio component (URDF once, N = {a.segments})": rate(
            lambda: dispatch.pinocchio_deflect(p, pc, w, springs="component", segments=a.segments, kin=kc),
            a.component_poses, a.repeat),
        f"pinocchio component (URDF per pose, N = {a.segments})": rate(
            lambda: component.oracle_deflect(p, pl[: a.oracle_poses], w, segments=a.segments), a.oracle_poses,
            max(1, a.repeat - 1)),
        f"pinocchio component (in code per pose, N = {a.segments})": rate(
            lambda: oracle.in_code_deflect(p, pl[: a.oracle_poses], w, springs="component", segments=a.segments),
            a.oracle_poses, max(1, a.repeat - 1)),
        "closed form, batched": rate(lambda: closedform.deflect(p, poses[: a.closed_poses], w), a.closed_poses, a.repeat),
        "closed form, per-pose loop": rate(lambda: [closedform.deflect(p, x, w) for x in pl[: a.old_poses]], a.old_poses, a.repeat),
    }
    loop = res["closed form, per-pose loop"]
    print(f"spr3pin Pinocchio routes, one thread ({platform.processor() or platform.machine()}, "
          f"best of {a.repeat}); URDF model build: lumped {build_s * 1e3:.1f} ms, component (N = {a.segments}) "
          f"{build_c * 1e3:.1f} ms (once per parameter set); load average {load_start:.1f} at start, "
          f"{os.getloadavg()[0]:.1f} at end")
    print(f"  {'route':<44s} {'poses/s':>12s} {'x per-pose closed form':>24s}")
    for k, v in res.items():
        print(f"  {k:<44s} {v:>12.1f} {v / loop:>24.3g}")
    new, old = res["pinocchio lumped (URDF, built once)"], res["pinocchio lumped (in code, per pose)"]
    print(f"  URDF lumped / in-code lumped: {new / old:.1f} x; issue 5 target >= 2000 poses/s: "
          f"{'met' if new >= 2000 else 'NOT met'}")
    comp = res[f"pinocchio component (URDF once, N = {a.segments})"]
    lump = res["pinocchio lumped (URDF, same poses as component)"]
    print(f"  component / lumped (same {a.component_poses} poses): {comp / lump:.2f} x; component / its per-pose URDF: "
          f"{comp / res[f'pinocchio component (URDF per pose, N = {a.segments})']:.0f} x; issue 11 target >= 1000 poses/s: "
          f"{'met' if comp >= 1000 else 'NOT met'}")
    if a.json:
        rec = {"poses_per_second": res, "build_seconds": build_s, "component_build_seconds": build_c,
               "load_average": [load_start, os.getloadavg()[0]],
               "args": vars(a) | {"json": str(a.json)}}
        write_text_atomic(a.json, json.dumps(rec, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

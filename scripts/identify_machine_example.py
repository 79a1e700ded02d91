"""identify --robot on synthetic data: machines/hybrid5 whose spring data differ from its files.

The truth: hybrid5 with every spring block's scale changed by -20 ... +40 % (spread over the seven blocks).
The data: 24 poses drawn in the workspace (tool axis tilted up to 0.15 rad from the file's) x 4 load cases at
the tool (1 kN along x, y, z; 100 N m about each axis at once), the truth's loaded-minus-unloaded twists plus
Gaussian noise of 0.5 um and 1 urad. The fit: every spring block's scale from the files' values with the
default prior (30 % one-sigma of ln s). Reported: for the first noise draw, each block's true and fitted
scale with its posterior one-sigma (recovered: within 2 sigma) and chi2/dof; over DRAWS noise draws (same
truth, same poses), how often the scales are within 1 and 2 posterior sigmas of the truth and the coverage of
the predicted gravity bands at 12 other poses (the fraction of the true gravity twist's components within 1
and 2 posterior sigmas; the draw is the unit of the standard error, its poses being correlated).

Writes the block between the markers of docs/identify.md (``--check``: only compare, exit 1 if it differs).

    PYTHONPATH=. python scripts/identify_machine_example.py
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import _docblock  # noqa: E402

from spr3pin.closedloop.description import load  # noqa: E402
from spr3pin.closedloop.machine import Pose, assemble  # noqa: E402
from spr3pin.errors import ReachError  # noqa: E402
from spr3pin.studies.identify_machine import (  # noqa: E402
    MachineModel,
    block_scale_names,
    fit_machine,
    machine_prior,
    predict_machine_gravity,
)
from spr3pin.studies.machine_map import axis_rotation, to_world  # noqa: E402
from spr3pin.studies.measurements import Measurements  # noqa: E402

DOC = ROOT / "docs" / "identify.md"
SEED = 21
NOISE = (0.5e-6, 1e-6)
N_POSES, N_OTHER = 24, 12
DRAWS = 40
LOADS = np.array([[1000.0, 0, 0, 0, 0, 0], [0, 1000.0, 0, 0, 0, 0], [0, 0, 1000.0, 0, 0, 0], [0, 0, 0, 100.0, 100.0, 100.0]])
COMPONENTS = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def random_poses(m, rng, n):
    """n reachable poses in the workspace cylinder, tool axis tilted up to 0.15 rad from the workspace's."""
    ws = m.workspace
    out = []
    while len(out) < n:
        rho, th, z = ws.radius * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi), rng.uniform(-0.5, 0.5) * ws.height
        p = to_world(ws, np.array([[rho * np.cos(th), rho * np.sin(th), z]]))[0]
        tilt, az = rng.uniform(0, 0.15), rng.uniform(0, 2 * np.pi)
        a = axis_rotation(ws.tool_axis) @ np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
        pose = Pose(p, a / np.linalg.norm(a))
        try:
            assemble(m, pose)
        except ReachError:
            continue
        out.append(pose)
    return out


def run() -> dict:
    m = load(ROOT / "machines" / "hybrid5")
    rng = np.random.default_rng(SEED)
    names = block_scale_names(m)
    true = dict(zip(names, rng.permutation(np.linspace(0.8, 1.4, len(names)))))
    prior = machine_prior(m, names)
    poses = random_poses(m, rng, N_POSES)
    other = random_poses(m, rng, N_OTHER)
    rows = [p for p in poses for _ in LOADS]
    wrenches = np.tile(LOADS, (N_POSES, 1))
    theta_true = np.log([true[n] for n in names])
    model = MachineModel(m, prior, rows)
    exact = model.predict(theta_true, wrenches)
    g_true, _ = MachineModel(m, prior, other).gravity(theta_true)
    sd = np.tile([NOISE[0]] * 3 + [NOISE[1]] * 3, (len(rows), 1))
    fits, z_par, z_grav = [], [], []
    for _ in range(DRAWS):
        meas = Measurements(np.array([p.position for p in rows]), wrenches, np.zeros(len(rows)),
                            exact + rng.normal(size=sd.shape) * sd, sd, tuple(range(2, len(rows) + 2)), np.array([p.axis for p in rows]))
        f = fit_machine(m, prior, meas, model)
        pred = predict_machine_gravity(m, f, other)
        fits.append(f)
        z_par.append(np.abs(f.theta - theta_true) / f.sd)
        z_grav.append(np.abs(pred.gravity - g_true) / pred.sd)
        if len(fits) == 1:
            first_pred = pred
    return {"names": names, "true": true, "fits": fits, "pred": first_pred, "z_par": np.array(z_par), "z_grav": np.array(z_grav),
            "rows": len(rows)}


def _cover(z: np.ndarray, k: float) -> str:
    """Mean fraction within k sigma over the draws (axis 0) +- its standard error over the draws."""
    per = np.mean(z.reshape(len(z), -1) <= k, axis=1)
    return f"{per.mean():.1%} ± {per.std(ddof=1) / np.sqrt(len(per)):.1%}"


def block(r: dict) -> str:
    f = r["fits"][0]
    lines = ["", f"Written by `scripts/identify_machine_example.py` (seed {SEED}): hybrid5 with its spring blocks scaled,",
             (f"{N_POSES} poses x {len(LOADS)} loads = {r['rows']} rows, noise {NOISE[0] * 1e6:g} um / {NOISE[1] * 1e6:g} urad. "
              f"First noise draw: chi2/dof = {f.chi2:.1f}/{f.dof:.1f} = {f.chi2 / f.dof:.3f} ({f.nfev} evaluations)."), "",
             "| block scale | true | fitted | posterior 1 sigma (of ln s) | (fitted - true) / sigma |", "| --- | ---: | ---: | ---: | ---: |"]
    inside = 0
    for k, n in enumerate(r["names"]):
        zt = (f.theta[k] - np.log(r["true"][n])) / f.sd[k]
        inside += abs(zt) <= 2
        lines.append(f"| `{n}` | {r['true'][n]:.4f} | {f.values[k]:.4f} | {f.sd[k]:.2%} | {zt:+.2f} |")
    chi = np.array([g.chi2 / g.dof for g in r["fits"]])
    lines += ["", f"{inside} of {len(r['names'])} scales within 2 sigma of the truth in this draw.", "",
              f"Over {DRAWS} noise draws (same truth and poses), the fraction within 1 and 2 posterior sigmas (± one standard",
              f"error over the draws; a Gaussian: 68.3 %, 95.4 %), chi2/dof {chi.mean():.3f} ± {chi.std(ddof=1):.3f}:", "",
              "| quantity | within 1 sigma | within 2 sigma |", "| --- | ---: | ---: |",
              f"| the {len(r['names'])} block scales | {_cover(r['z_par'], 1)} | {_cover(r['z_par'], 2)} |"]
    for j, c in enumerate(COMPONENTS):
        lines.append(f"| gravity {c} at {N_OTHER} other poses | {_cover(r['z_grav'][:, :, j], 1)} | {_cover(r['z_grav'][:, :, j], 2)} |")
    lines.append(f"| gravity, all components | {_cover(r['z_grav'], 1)} | {_cover(r['z_grav'], 2)} |")
    lines += ["", "The predicted gravity bands of the first draw against the prior's (median over the 12 poses):", "",
              "| component | posterior 1 sigma | prior 1 sigma |", "| --- | ---: | ---: |"]
    for j, c in enumerate(COMPONENTS):
        unit = "um" if j < 3 else "urad"
        lines.append(f"| {c} | {np.median(r['pred'].sd[:, j]) * 1e6:.3g} {unit} | {np.median(r['pred'].prior_sd[:, j]) * 1e6:.3g} {unit} |")
    lines += [""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="compare with docs/identify.md instead of writing it")
    args = ap.parse_args()
    text = block(run())
    print(text)
    if args.check:
        return _docblock.check(DOC, "identify_machine_example", text, exact=True)
    _docblock.write(DOC, "identify_machine_example", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

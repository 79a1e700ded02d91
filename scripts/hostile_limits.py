"""The size limits of the commands (spr3pin.cli._common.LIMITS, spr3pin.studies.sweep.MAX_POINTS) against
measured costs on this machine, and the near-singular warning threshold against the task workspace.

For each limit: the measured time (and memory, where it grows with the size) of a small run, the projected
cost at the limit, and the largest condition number of J over the workspace. Writes docs/limits.md.

    python scripts/hostile_limits.py
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from benchmark import best_time  # noqa: E402  (scripts/benchmark.py)

from spr3pin.cli._common import LIMITS  # noqa: E402
from spr3pin.closedloop.description import load as load_machine  # noqa: E402
from spr3pin.closedloop.machine import Pose  # noqa: E402
from spr3pin.closedloop.machine_path import deflect_path  # noqa: E402
from spr3pin.paper.closedform import deflect  # noqa: E402
from spr3pin.spr3.kinematics import (  # noqa: E402
    WARN_JACOBIAN_CONDITION,
    condition_number,
    inverse_kinematics,
    random_workspace_poses,
)
from spr3pin.spr3.modes import machine_modes  # noqa: E402
from spr3pin.spr3.params import paper_params  # noqa: E402
from spr3pin.spr3.routes.dispatch import pinocchio_deflect  # noqa: E402
from spr3pin.studies.sweep import MAX_POINTS, workspace_summary  # noqa: E402

#: A chain of N revolute links, built by Pinocchio in a child process (it may crash: the exit status is the answer).
_CHAIN = """
import sys, pinocchio as pin
n = int(sys.argv[1])
inertial = '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
links = "".join(f'<link name="l{k}">{inertial}</link>' for k in range(n + 1))
joints = "".join(f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/><axis xyz="0 0 1"/>'
                 f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for k in range(n))
pin.buildModelFromXML(f'<robot name="chain">{links}{joints}</robot>')
"""


def _identify_rows() -> tuple[float, float]:
    """(time per measurement row of the fit, per --predict pose) on the default fit of the completed model."""
    from spr3pin.registry import get_model
    from spr3pin.studies.experiment import DEFAULT_LOADS, candidates
    from spr3pin.studies.identify import default_fit_names, fit, make_prior, predict_gravity, predict_measurements
    from spr3pin.studies.measurements import Measurements

    p = paper_params()
    model = get_model("completed")
    m0 = candidates(p, DEFAULT_LOADS, random_workspace_poses(p.workspace, 50, seed=1))
    meas = Measurements(m0.poses, m0.wrenches, m0.added_mass, predict_measurements(model, p, m0), m0.sd, m0.lines)
    prior = make_prior(p, default_fit_names(p, model))
    f = fit(model, p, prior, meas)
    t_fit = best_time(lambda: fit(model, p, prior, meas), 1) / meas.size
    poses = random_workspace_poses(p.workspace, 2000, seed=2)
    t_pred = best_time(lambda: predict_gravity(model, f, poses), 1) / len(poses)
    return t_fit, t_pred


def _machine_pose() -> float:
    """Seconds per pose of the deflection of machines/hybrid5 (map --robot)."""
    from spr3pin.closedloop.description import load
    from spr3pin.closedloop.machine import as_pose
    from spr3pin.closedloop.machine import deflect as machine_deflect

    m = load(ROOT / "machines" / "hybrid5")
    pose = as_pose([0.0, -0.2, 1.42])
    machine_deflect(m, pose)
    return best_time(lambda: machine_deflect(m, pose), 3)


def main() -> int:
    p = paper_params()
    ws = p.workspace
    rows = []
    poses = random_workspace_poses(ws, 20_000, 0)
    deflect(p, poses[:10])
    t = best_time(lambda: deflect(p, poses), 3) / len(poses)
    rows.append(("closed form, one batch (compensate --map, sensitivity)", "poses_unchunked", LIMITS["poses_unchunked"], t))
    rows.append(("closed form, chunked (map grids, quadratures)", "poses_closed_form", LIMITS["poses_closed_form"], t))
    pin_poses = poses[:5]
    pinocchio_deflect(p, pin_poses[:1])
    t_pin = best_time(lambda: pinocchio_deflect(p, pin_poses), 1) / len(pin_poses)
    rows.append(("Pinocchio lumped route (check, per pose)", "poses_pinocchio", LIMITS["poses_pinocchio"], t_pin))
    seg = 10
    pinocchio_deflect(p, pin_poses[:1], springs="component", segments=seg)
    t_comp = best_time(lambda: pinocchio_deflect(p, pin_poses[:2], springs="component", segments=seg), 1) / (2 * seg)
    rows.append((f"Pinocchio component route (check, per pose and segment, at {seg} segments)", "pose_segments",
                 LIMITS["pose_segments"], t_comp))
    machine_modes(p, pin_poses[:1], 6, springs="lumped")
    t_modes = best_time(lambda: machine_modes(p, pin_poses, 6, springs="lumped"), 1) / len(pin_poses)
    rows.append(("modes, lumped springs (modes --map, per pose)", "poses_pinocchio_map", LIMITS["poses_pinocchio_map"], t_modes))
    h5 = load_machine(ROOT / "machines" / "hybrid5")
    assert h5.workspace is not None
    th = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    path = [Pose(h5.workspace.centre + 0.3 * np.array([np.cos(t), np.sin(t), 0.0]), h5.workspace.tool_axis) for t in th]
    deflect_path(h5, path[:2])
    t_path = best_time(lambda: deflect_path(h5, path), 1) / len(path)
    rows.append(("tool path on a machine from files (deflect --robot machines/hybrid5 --poses, per pose)", "poses_path",
                 LIMITS["poses_path"], t_path))
    seg = 20
    machine_modes(p, pin_poses[:1], 6, springs="component", segments=seg)
    t_cmodes = best_time(lambda: machine_modes(p, pin_poses[:2], 6, springs="component", segments=seg), 1) / (2 * seg)
    rows.append((f"modes, component springs (modes --map, per pose and segment, at {seg} segments)", "mode_pose_segments",
                 LIMITS["mode_pose_segments"], t_cmodes))
    rows.append(("machine from files, hybrid5 (map --robot, per pose)", "machine_poses", LIMITS["machine_poses"], _machine_pose()))
    t_fit, t_pred = _identify_rows()
    rows.append(("identify fit, completed model (per --data row, 300 rows)", "measurement_rows",
                 LIMITS["measurement_rows"], t_fit))
    rows.append(("identify --predict (per pose, with its one-sigma band)", "predict_poses", LIMITS["predict_poses"], t_pred))
    t_sum = best_time(lambda: workspace_summary(p), 2)
    rows.append(("workspace summary (sweep point)", "MAX_POINTS", MAX_POINTS, t_sum))
    rows.append(("workspace mean (Monte Carlo sample)", "samples", LIMITS["samples"], t_sum))
    cond = condition_number(inverse_kinematics(p, poses))
    lines = ["# Size limits and the near-singular threshold", "",
             "Generated by `python scripts/hostile_limits.py`. Beyond these sizes a command refuses the input with one line "
             "naming the limit (README, *Bad input*). Costs measured on this machine (best of a few runs, one core).", "",
             "| what | limit | value | measured per unit | projected at the limit |", "|---|---|---:|---:|---:|"]
    for what, key, limit, per in rows:
        lines.append(f"| {what} | `{key}` | {limit:,} | {per * 1e3:.3g} ms | {per * limit:.0f} s |")
    lines += ["", f"cond(J) over {len(poses):,} random workspace poses: {cond.min():.2f} .. {cond.max():.2f}; the commands warn "
              f"above {WARN_JACOBIAN_CONDITION:g} ({WARN_JACOBIAN_CONDITION / cond.max():.0f} x the workspace's largest) and "
              "refuse above 1e6 (kinematics.MAX_JACOBIAN_CONDITION).", ""]
    from spr3pin.closedloop.urdfload import MAX_LINKS

    lines += ["## Links of a URDF", "",
              f"`closedloop.urdfload.MAX_LINKS` = {MAX_LINKS:,} links (and joints) per URDF, checked before Pinocchio parses "
              "it. Pinocchio building a chain of N revolute links in a child process:", "",
              "| links | exit status |", "|---:|---|"]
    for n in (MAX_LINKS, 2 * MAX_LINKS, 5 * MAX_LINKS):
        rc = subprocess.run([sys.executable, "-c", _CHAIN, str(n)], capture_output=True).returncode
        lines.append(f"| {n:,} | {rc if rc >= 0 else f'killed by signal {-rc}'}{' (crash)' if rc else ' (loads)'} |")
    lines.append("")
    out = ROOT / "docs" / "limits.md"
    out.write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Self-checks of a machine from files over random workspace poses (``spr3pin check --robot``).

At each pose (uniform in the workspace cylinder, seeded; the file's tool axis or tool orientation if it gives one):

* ``assembly``: the largest closure residual and tool position error of the assembled configuration (m, rad),
  and its tool axis or orientation error when the file gives one (rad);
* ``definiteness``: -min(eig C) / max(eig C) of the Cartesian compliance at the tool (< 0 when C is
  positive definite; the worst pose is reported);
* ``energy``: |w^T C w - 2 U| / (w^T C w) for a random unit-scaled wrench, U the springs' strain energy
  (Clapeyron: the work of the load equals twice the stored energy);
* ``shares``: max |sum of the component groups' shares - twist| / max |twist| (unit-load method).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..closedloop import statics as st
from ..closedloop.constraints import closure_residual
from ..closedloop.description import Machine
from ..closedloop.machine import Pose, assemble, deflect, springs_at, tool_placement
from ..spr3.kinematics import random_workspace_poses
from .machine_map import local_cylinder, to_world, workspace_of

__all__ = ["TOLERANCES", "check"]

TOLERANCES = {"assembly": 1e-10, "definiteness": 1e-12, "energy": 1e-10, "shares": 1e-10}


def check(m: Machine, n: int, seed: int = 0) -> dict[str, float]:
    """The largest value of each check of the module docstring over ``n`` random poses."""
    ws = workspace_of(m)
    pts = to_world(ws, random_workspace_poses(local_cylinder(ws), n, seed))
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(TOLERANCES, -np.inf)
    for p in pts:
        q = assemble(m, Pose(p, ws.tool_axis, ws.tool_rotation))
        M = tool_placement(m, q)
        err = max(np.abs(closure_residual(m.model, m.data, q, m.constraints)).max(initial=0.0),
                  np.abs(M.translation - p).max())
        if ws.tool_axis is not None:
            err = max(err, float(np.abs(M.rotation @ m.tool_axis - ws.tool_axis).max()))
        if ws.tool_rotation is not None:
            err = max(err, float(np.abs(pin.log3(M.rotation @ ws.tool_rotation.T)).max()))
        w = rng.normal(size=6) * np.array([100.0, 100.0, 100.0, 10.0, 10.0, 10.0])
        d = deflect(m, q=q, wrench=w, gravity=0.0)
        C = d.compliance
        ev = np.linalg.eigvalsh(0.5 * (C + C.T))
        springs, _ = springs_at(m, q)
        sol = st.StaticsSolution(dq=d.dq["external"], lam=np.zeros(0), twist=d.parts["external"],
                                 spring_forces=d.spring_forces["external"])
        work = w @ C @ w
        shares = sum(s["external"] for s in d.group_shares.values())
        vals = {"assembly": err, "definiteness": -ev.min() / ev.max(),
                "energy": abs(work - 2 * sol.strain_energy(springs)) / work,
                "shares": np.abs(shares - d.parts["external"]).max() / np.abs(d.parts["external"]).max()}
        for k, v in vals.items():
            worst[k] = max(worst[k], float(v))
    return worst

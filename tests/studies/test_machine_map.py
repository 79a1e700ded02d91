"""studies.machine_map on the 3-SPR from its files: the nodes are the 3-SPR's own quadrature nodes and the
volume means are the built-in lumped route's, weighted the same way."""

from __future__ import annotations

import numpy as np

from spr3pin.closedloop import description as cd
from spr3pin.spr3 import machine_files
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies.machine_map import local_cylinder, machine_map, to_world
from spr3pin.studies.workspace import cylinder_quadrature, layer_grid


def test_nodes_and_means_are_the_3spr_ones(tmp_path):
    params = paper_params()
    machine_files.write(params, tmp_path)
    m = cd.load(tmp_path)
    ws = m.workspace
    pts, w = cylinder_quadrature(params.workspace, 2).points()
    local, w_local = cylinder_quadrature(local_cylinder(ws), 2).points()
    assert np.abs(to_world(ws, local) - pts).max() < 1e-15 and np.array_equal(w, w_local)
    grid = layer_grid(params.workspace, 3)
    mp = machine_map(m, 3, None, None, order=2)
    assert np.abs(mp.points - grid.poses).max() < 1e-15
    ref = pinocchio_deflect(params, pts, None, springs="lumped")
    assert np.abs(mp.means["gravity"] - w @ ref.gravity).max() < 1e-10 * np.abs(w @ ref.gravity).max()
    g = pinocchio_deflect(params, grid.poses, None, springs="lumped").gravity
    assert np.abs(mp.twists["gravity"].reshape(-1, 6) - g).max() < 1e-10 * np.abs(g).max()

"""Demonstrates a workspace map: the gravity sag dy of P over the mid-height layer of the task workspace
(the paper's Fig. 9, one panel), from the batched closed form.

    python examples/workspace_map.py [--out dy_map.png] [--grid 21]
"""

from __future__ import annotations

import argparse

import numpy as np
from matplotlib.figure import Figure

from spr3pin.spr3.params import paper_params
from spr3pin.studies.workspace import evaluate, layer_grid


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="dy_map.png", help="PNG to write")
    ap.add_argument("--grid", type=int, default=21, help="radii on the disc (angles: 4 (N - 1))")
    args = ap.parse_args()
    p = paper_params()
    ws = p.workspace
    grid = layer_grid(ws, args.grid, z=np.array([ws.H + ws.h / 2]))  # the mid-height layer
    parts = evaluate(p, grid.poses)  # part -> (N, 6), closed form, gravity only
    dy = grid.unflatten(sum(parts.values())[:, 1])[0] * 1e3  # (n_rho, n_theta) in mm
    x, y = grid.xy
    fig = Figure(figsize=(5.5, 4.5), layout="constrained")
    ax = fig.subplots()
    # close the polar grid (theta wraps) so that the map has no gap
    mesh = ax.pcolormesh(np.c_[x, x[:, :1]] * 1e3, np.c_[y, y[:, :1]] * 1e3, np.c_[dy, dy[:, :1]], shading="gouraud", cmap="viridis")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"gravity sag dy of P at z = {grid.z[0] * 1e3:.0f} mm")
    fig.colorbar(mesh, ax=ax, label="dy (mm)")
    fig.savefig(args.out, dpi=100)
    print(f"dy from {dy.min():.4f} to {dy.max():.4f} mm over {dy.size} poses; wrote {args.out}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python
"""A map panel drawn both ways: the Gouraud shading of Agg (``tripcolor``'s TriMesh, as the map figures drew their
fields until the image of ``spr3pin.studies.panel_field``) and the field as one image (``PolarMeshField``, as
they draw it now); the same panel otherwise (Fig. 10's first panel: the platform's part of $t,G(2) at
z = H + h/2, with its contours, outline and centre mark, at the maps' 110 dpi). Writes the pair and their
difference (10 x, white = equal) under docs/img/ and prints how the pixels differ and the time each way takes to
draw the field.

    python scripts/panel_shading_pair.py [--out docs/img]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import TriMesh
from matplotlib.figure import Figure
from matplotlib.tri import Triangulation
from PIL import Image

from spr3pin.paper.closedform import PAPER_SCALE
from spr3pin.spr3.params import paper_params
from spr3pin.studies import workspace_plots
from spr3pin.studies.panel_field import PolarMeshField, mesh_triangles
from spr3pin.studies.workspace_report import compute

ROOT = Path(__file__).resolve().parents[1]


def panel(report, gouraud: bool) -> tuple[np.ndarray, float, float, float, float]:
    """The panel's pixels (RGB), the disc's centre and radius in pixels, and the field's best time to draw (s, of
    seven draws of the field's artist alone on the drawn canvas)."""
    g = report.grid
    vals = report.maps["gravity_platform"][1][..., 1] * PAPER_SCALE[1]
    vmin, vmax, cmap = workspace_plots.colour_limits(vals)
    fig = Figure(figsize=(3.6, 3.6), dpi=110)
    ax = fig.add_axes((0.2, 0.15, 0.75, 0.75))
    workspace_plots.layer_panel(ax, g, vals, vmin, vmax, cmap)
    if gouraud:  # the field of before: Agg's Gouraud shading of the same triangles and vertex colours
        field = next(a for a in ax.artists if isinstance(a, PolarMeshField))
        field.remove()
        x, y = g.xy  # the panel's mesh (mm), the first angle repeated to close the disc
        X, Y, V = (np.concatenate([a, a[:, :1]], axis=1) for a in (x * 1e3, y * 1e3, vals))
        tri = mesh_triangles(*X.shape)
        x, y = X.ravel()[tri], Y.ravel()[tri]
        area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
        # drawn first, as tripcolor was (added before the outline, of the same zorder 1)
        mesh = TriMesh(Triangulation(X.ravel(), Y.ravel(), tri[area != 0]), zorder=0.999)
        mesh.set_cmap(cmap)
        mesh.set_clim(vmin, vmax)
        mesh.set_array(V.ravel())
        ax.add_collection(mesh)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    cx, cy = ax.transData.transform((0.0, -g.ws.f * 1e3))
    r = ax.transData.transform((g.ws.R * 1e3, -g.ws.f * 1e3))[0] - cx
    field_artist = mesh if gouraud else next(a for a in ax.artists if isinstance(a, PolarMeshField))
    renderer = canvas.get_renderer()
    times = []
    for _ in range(7):
        t0 = time.process_time()
        field_artist.draw(renderer)
        times.append(time.process_time() - t0)
    return pixels, cx, fig.bbox.height - cy, r, min(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    args = ap.parse_args(argv)
    report = compute(paper_params())
    before, cx, cy, r, t_before = panel(report, gouraud=True)
    after, *_, t_after = panel(report, gouraud=False)
    d = np.abs(before.astype(int) - after.astype(int)).max(axis=-1)
    rows, cols = np.mgrid[0:d.shape[0], 0:d.shape[1]]
    dist = np.hypot(cols + 0.5 - cx, rows + 0.5 - cy)
    inner, rim = dist < r - 1.5, np.abs(dist - r) <= 1.5
    args.out.mkdir(parents=True, exist_ok=True)
    names = ("panel_shading_gouraud.png", "panel_shading_image.png", "panel_shading_difference.png")
    Image.fromarray(before).save(args.out / names[0])
    Image.fromarray(after).save(args.out / names[1])
    Image.fromarray(np.repeat((255 - np.minimum(10 * d, 255)).astype(np.uint8)[..., None], 3, axis=2)).save(args.out / names[2])
    print(f"wrote {', '.join(names)} to {args.out}")
    print(f"pixels of the panel ({d.size}): {np.mean(d > 0) * 100:.1f} % differ; inside the disc (more than 1.5 px from "
          f"its edge, {inner.sum()} px) by {d[inner].mean():.2f} levels of 255 on average, 99th percentile "
          f"{np.percentile(d[inner], 99):.0f}, at most {d[inner].max()}; on its edge (within 1.5 px, under the outline, "
          f"{rim.sum()} px) by {d[rim].mean():.1f} on average, at most {d[rim].max()}; elsewhere (axes, ticks, labels) "
          f"{'identical' if d[~inner & ~rim].max() == 0 else f'at most {d[~inner & ~rim].max()}'}")
    print(f"the field drawn (best of 7, CPU): Gouraud {t_before * 1e3:.1f} ms, image {t_after * 1e3:.1f} ms "
          f"({t_before / t_after:.2f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

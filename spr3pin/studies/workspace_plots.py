"""Figures of the workspace maps (the paper's Figs. 9-12) with matplotlib's Agg canvas (no GUI, no pyplot
state). Plots are in the paper's units: positions in mm, deflections in mm and 1e-4 rad."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..paper.closedform import PAPER_SCALE
from ..spr3.components import GROUPS
from .figure_layout import axes_at, suptitle_at_top
from .workspace import COMPONENTS, PAPER_UNITS, GlobalIndices, LayerGrid

__all__ = ["COMPONENT_NAMES", "GROUP_COLOURS", "GROUP_LABELS", "PNG_COMPRESS_LEVEL", "colour_limits", "component_title", "contributions_figure", "convergence_figure", "layer_panel", "layers_figure", "save_png", "split_figure"]

COMPONENT_NAMES = ("δx", "δy", "δz", "δθx", "δθy", "δθz")


#: zlib level of the PNG files: 1 writes the maps' smooth colour fields ~3x faster than Pillow's default 6, the
#: files ~20 % larger, the same pixels (PNG is lossless).
PNG_COMPRESS_LEVEL = 1


def save_png(fig: Figure, path: str | os.PathLike[str], dpi: float, compress_level: int = PNG_COMPRESS_LEVEL) -> None:
    """Write ``fig`` as a PNG at ``dpi``: the pixels of ``fig.savefig(path, dpi=dpi)``, drawn once.

    ``savefig`` on a figure with a layout engine draws it twice (once with rendering disabled, to run the
    layout, then for real); here one draw on an Agg canvas (which runs a layout engine, if any, inside it, as
    matplotlib's Figure.draw does), then the buffer is written as ``savefig`` writes it
    (``matplotlib.image.imsave``, the same metadata) at zlib level ``compress_level``
    (tests/studies/test_workspace_plots.py: the same pixels as ``savefig``).
    """
    import matplotlib.image as mimage
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    mimage.imsave(path, canvas.buffer_rgba(), format="png", origin="upper", dpi=dpi,
                  pil_kwargs={"compress_level": compress_level})


def _esc(text: str) -> str:
    """Escape "$" (the paper's screw symbol) so that matplotlib does not read it as mathtext."""
    return text.replace("$", r"\$")


def component_title(symbol: str, c: int) -> str:
    """E.g. ``δy = $t,G(2)`` for symbol "$t,G" and c = 1 (0-based)."""
    return f"{COMPONENT_NAMES[c]} = {symbol}({c + 1})"
GROUP_LABELS = {"s_joint": "S joint", "p_joint": "P joint\n(lead screw)", "limb_body": "limb body", "r_joint": "R joint"}
GROUP_COLOURS = {"s_joint": "#4C72B0", "p_joint": "#DD8452", "limb_body": "#55A868", "r_joint": "#C44E52"}


def _closed(grid: LayerGrid, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mesh x, y (mm) and ``values`` (n_rho, n_theta) with the first angle repeated to close the disc."""
    x, y = grid.xy
    close = lambda a: np.concatenate([a, a[:, :1]], axis=1)  # noqa: E731
    return close(x) * 1e3, close(y) * 1e3, close(values)


def layer_panel(ax, grid: LayerGrid, values: np.ndarray, vmin: float, vmax: float, cmap: str):
    """One colour map of ``values`` (n_rho, n_theta), in paper units, on the polar layer grid; returns the mesh."""
    X, Y, V = _closed(grid, values)
    mesh = ax.pcolormesh(X, Y, V, shading="gouraud", cmap=cmap, vmin=vmin, vmax=vmax, rasterized=True)
    if np.ptp(V) > 0:
        ax.contour(X, Y, V, levels=7, colors="k", linewidths=0.4, alpha=0.6)
    radius, centre = grid.ws.R * 1e3, -grid.ws.f * 1e3
    ax.add_patch(Circle((0.0, centre), radius, fill=False, lw=0.8, color="k"))
    ax.plot([0.0], [centre], "k+", ms=5, mew=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-radius * 1.04, radius * 1.04)
    ax.set_ylim(centre - radius * 1.04, centre + radius * 1.04)
    ax.tick_params(labelsize=7)
    return mesh


def colour_limits(values: np.ndarray) -> tuple[float, float, str]:
    """Colour limits and map: a diverging map centred on 0 if the values change sign."""
    finite = values[np.isfinite(values)]
    lo, hi = float(finite.min()), float(finite.max())
    if lo < 0 < hi:
        m = max(-lo, hi)
        return -m, m, "RdBu_r"
    if lo == hi:
        lo, hi = lo - 1e-12, hi + 1e-12
    return lo, hi, "viridis"


def layers_figure(grid: LayerGrid, twist: np.ndarray, title: str, symbol: str) -> Figure:
    """Fig. 9: rows = the layers, columns = the six components of ``twist`` (n_layers, n_rho, n_theta, 6) in SI;
    one colour scale per component (shared by the layers), in mm or 1e-4 rad, its bar under the column.

    Fixed layout (:mod:`.figure_layout`), in inches: square panels, 0.85 in on the left for the layers' labels,
    0.55 in between columns for the tick labels, the colour bars in the bottom 1.2 in."""
    nl = len(grid.z)
    W, H = 19.0, 3.2 * nl + 1.6
    fig = Figure(figsize=(W, H))
    left, right, gap, top, bottom, min_row_gap = 0.85, 0.12, 0.55, 0.7, 1.2, 0.5
    s = min((W - left - right - 5 * gap) / 6, (H - top - bottom - (nl - 1) * min_row_gap) / nl)
    row_gap = (H - top - bottom - nl * s) / (nl - 1) if nl > 1 else 0.0
    x0 = left + (W - left - right - 6 * s - 5 * gap) / 2
    for c in range(6):
        vals = twist[..., c] * PAPER_SCALE[c]
        vmin, vmax, cmap = colour_limits(vals)
        xc = x0 + c * (s + gap)
        for layer in range(nl):
            ax = axes_at(fig, xc, H - top - s - layer * (s + row_gap), s, s)
            mesh = layer_panel(ax, grid, vals[layer], vmin, vmax, cmap)
            if layer == 0:
                ax.set_title(_esc(f"{component_title(symbol, c)} ({PAPER_UNITS[c]})"), fontsize=10, y=1.0)
            if c == 0:
                ax.set_ylabel(f"z = {grid.z[layer] * 1e3:.0f} mm\ny (mm)", fontsize=9)
            if layer == nl - 1:
                ax.set_xlabel("x (mm)", fontsize=9)
        cax = axes_at(fig, xc + 0.05 * s, 0.5, 0.9 * s, 0.9 * s / 25)
        cb = fig.colorbar(mesh, cax=cax, orientation="horizontal")
        cb.set_label(f"{COMPONENTS[c]} ({PAPER_UNITS[c]})", fontsize=9)
        cb.ax.tick_params(labelsize=7)
    suptitle_at_top(fig, _esc(title), 12)
    return fig


def split_figure(grid: LayerGrid, rows: list[tuple[str, str, np.ndarray]], components: tuple[int, ...], title: str) -> Figure:
    """Figs. 10-11: rows = (label, symbol, twist field (n_rho, n_theta, 6)) on one layer, columns = ``components``
    (0-based); one colour bar per panel, on its right.

    Fixed layout (:mod:`.figure_layout`): cells of 4.6 x 4.0 in, each 0.75 in for the y labels, a square panel,
    its colour bar and 0.75 in for the bar's tick labels and unit."""
    nr, nc = len(rows), len(components)
    W, H = 4.6 * nc + 0.6, 4.0 * nr + 0.8
    fig = Figure(figsize=(W, H))
    cell_w, cell_h, margin, top, ylab, pad, cbar_r, title_h = 4.6, 4.0, 0.3, 0.55, 0.75, 0.12, 0.75, 0.35
    s = (cell_w - ylab - pad - cbar_r) / (1 + 0.85 / 20)
    for r, (label, symbol, tw) in enumerate(rows):
        for j, c in enumerate(components):
            vals = tw[..., c] * PAPER_SCALE[c]
            vmin, vmax, cmap = colour_limits(vals)
            x, y = margin + j * cell_w + ylab, H - top - r * cell_h - title_h - s
            ax = axes_at(fig, x, y, s, s)
            mesh = layer_panel(ax, grid, vals, vmin, vmax, cmap)
            ax.set_title(_esc(f"{label}: {component_title(symbol, c)}"), fontsize=10, y=1.0)
            ax.set_xlabel("x (mm)", fontsize=9)
            ax.set_ylabel("y (mm)", fontsize=9)
            cax = axes_at(fig, x + s + pad, y + 0.075 * s, 0.85 * s / 20, 0.85 * s)
            cb = fig.colorbar(mesh, cax=cax)
            cb.set_label(PAPER_UNITS[c], fontsize=9)
            cb.ax.tick_params(labelsize=7)
            cb.ax.yaxis.get_offset_text().set_horizontalalignment("left")  # a power of ten over the tick labels, not the panel
    suptitle_at_top(fig, _esc(title), 12)
    return fig


def contributions_figure(indices: GlobalIndices, kind: str, components: tuple[int, ...], title: str) -> Figure:
    """Fig. 12: the contribution of each component group to the workspace mean of $t,G (``kind`` =
    "gravity") or $t,E ("external"), one panel per component (0-based), in paper units; the bars of a
    panel sum to the mean, drawn as a dashed line. Fixed layout (:mod:`.figure_layout`): cells of 4.4 x 3.9 in,
    three to a row."""
    nc = len(components)
    ncols = min(nc, 3)
    nrows = -(-nc // ncols)
    W, H = 4.4 * ncols + 0.4, 3.9 * nrows + 0.6
    fig = Figure(figsize=(W, H))
    cell_w, cell_h, margin, top, ylab, right, title_h, xlab = 4.4, 3.9, 0.2, 0.5, 0.8, 0.2, 0.4, 0.5
    axes = [axes_at(fig, margin + (k % ncols) * cell_w + ylab, H - top - (k // ncols + 1) * cell_h + xlab,
                    cell_w - ylab - right, cell_h - title_h - xlab) for k in range(nc)]
    for ax, c in zip(axes, components):
        if kind == "gravity":
            vals = np.array([indices.group_gravity(g)[c] for g in GROUPS])
            total = indices.gravity[c]
        else:
            vals = np.array([indices.contributions[g]["external"][c] for g in GROUPS])
            total = indices.external[c]
        vals, total = vals * PAPER_SCALE[c], total * PAPER_SCALE[c]
        xs = np.arange(len(GROUPS))
        bars = ax.bar(xs, vals, color=[GROUP_COLOURS[g] for g in GROUPS])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axhline(total, color="k", lw=0.9, ls="--", label=f"mean = {total:.4g}")
        span = max(np.abs(vals).max(), abs(total), 1e-300)
        for b, v in zip(bars, vals):
            share = v / total * 100 if total != 0 else np.nan
            ax.annotate(f"{v:.3g}\n({share:.0f} %)", (b.get_x() + b.get_width() / 2, v),
                        xytext=(0, 3 if v >= 0 else -3), textcoords="offset points", ha="center",
                        va="bottom" if v >= 0 else "top", fontsize=8)
        lo, hi = min(0.0, vals.min(), total), max(0.0, vals.max(), total)
        ax.set_ylim(lo - 0.28 * span * (lo < 0), hi + 0.28 * span * (hi > 0) + 1e-300)
        ax.set_xticks(xs, [GROUP_LABELS[g] for g in GROUPS], fontsize=8)
        ax.set_ylabel(f"mean {COMPONENTS[c]} ({PAPER_UNITS[c]})", fontsize=9)
        symbol = "$t,G" if kind == "gravity" else "$t,E"
        ax.set_title(_esc(f"workspace mean of {component_title(symbol, c)}"), fontsize=10)
        ax.legend(fontsize=8, loc="best")
        ax.tick_params(labelsize=8)
    suptitle_at_top(fig, _esc(title), 12)
    return fig


def convergence_figure(orders: list[int], means: np.ndarray, labels: list[str], title: str) -> Figure:
    """|Phi(n) - Phi(n_max)| / |Phi(n_max)| against the order n (log scale), one line per quantity (fixed
    layout: 0.9 in on the left for the labels, 0.55 in below)."""
    fig = Figure(figsize=(6.4, 4.4))
    ax = axes_at(fig, 0.9, 0.55, 6.4 - 0.9 - 0.15, 4.4 - 0.55 - 0.35)
    ref = means[-1]
    for k, lab in enumerate(labels):
        err = np.abs(means[:-1, k] - ref[k]) / abs(ref[k])
        ax.semilogy(orders[:-1], np.maximum(err, 1e-17), "o-", label=lab)
    ax.set_xlabel("quadrature order n (n_ρ = n_z = n, n_θ = 4n)")
    ax.set_ylabel(f"relative difference to n = {orders[-1]}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(_esc(title), fontsize=11)
    return fig

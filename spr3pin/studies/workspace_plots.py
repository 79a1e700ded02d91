"""Figures of the workspace maps (the paper's Figs. 9-12) with matplotlib's Agg canvas (no GUI, no pyplot
state). Plots are in the paper's units: positions in mm, deflections in mm and 1e-4 rad."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import BinaryIO

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colorbar import Colorbar
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import AutoLocator, FuncFormatter, MaxNLocator

from ..paper.closedform import PAPER_SCALE
from ..spr3.components import GROUPS
from .figure_layout import axes_at, suptitle_at_top
from .frame_canvas import FrameCanvas
from .panel_field import PolarMeshField
from .workspace import COMPONENTS, PAPER_UNITS, GlobalIndices, LayerGrid

__all__ = ["COMPONENT_NAMES", "GROUP_COLOURS", "GROUP_LABELS", "PNG_COMPRESS_LEVEL", "TICK_LABELSIZE", "FrameCache", "InViewLocator", "MapFrame", "colour_limits", "component_title", "contributions_figure", "convergence_figure", "layer_panel", "layers_figure", "power_of_ten_label", "save_png", "split_figure"]

COMPONENT_NAMES = ("δx", "δy", "δz", "δθx", "δθy", "δθz")


#: zlib level of the PNG files: 1 writes the maps' smooth colour fields faster than Pillow's default 6 (the
#: "encode" phase of scripts/bench_figures.py), the files somewhat larger, the same pixels (PNG is lossless).
PNG_COMPRESS_LEVEL = 1


def save_png(fig: Figure, path: str | os.PathLike[str] | BinaryIO, dpi: float, compress_level: int = PNG_COMPRESS_LEVEL) -> None:
    """Write ``fig`` as a PNG at ``dpi``: the pixels of ``fig.savefig(path, dpi=dpi)``, drawn once.

    ``savefig`` on a figure with a layout engine draws it twice (once with rendering disabled, to run the
    layout, then for real); here one draw on an Agg canvas (which runs a layout engine, if any, inside it, as
    matplotlib's Figure.draw does), then the buffer is written as ``savefig`` writes it
    (``matplotlib.image.imsave``: Pillow, the same metadata) at zlib level ``compress_level``, in RGB when
    every pixel is opaque (the maps' figures: a quarter less to compress, the same colours), else in RGBA
    (tests/studies/test_workspace_plots.py: the same pixels as ``savefig``).
    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image, PngImagePlugin

    canvas = fig.canvas if isinstance(fig.canvas, FrameCanvas) else FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    image = Image.frombuffer("RGBA", (rgba.shape[1], rgba.shape[0]), rgba, "raw", "RGBA", 0, 1)
    if bool((rgba[..., 3] == 255).all()):
        image = image.convert("RGB")
    info = PngImagePlugin.PngInfo()  # what matplotlib.image.imsave writes
    info.add_text("Software", f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/")
    image.save(path, format="png", pnginfo=info, dpi=(dpi, dpi), compress_level=compress_level)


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


class InViewLocator(AutoLocator):
    """matplotlib's default locator of a linear axis (``AutoLocator``) that returns only the ticks in the view
    interval (to within 1e-10 of its width, as ``Axis`` keeps them to draw): the same ticks drawn, but no tick
    artists made, labelled and laid out for the one or two beyond each end that the default returns and the
    axis never draws (a fifth of the maps' panels' ticks)."""

    def __call__(self):
        lo, hi = sorted(self.axis.get_view_interval())
        tol = 1e-10 * (hi - lo)
        locs = super().__call__()
        return locs[(locs >= lo - tol) & (locs <= hi + tol)]


#: Font size of the maps' tick labels (panels and colour bars).
TICK_LABELSIZE = 7.0
#: Intervals between the ticks of a horizontal colour bar (Fig. 9's), at most.
BAR_TICKS = 4


def layer_panel(ax, grid: LayerGrid, values: np.ndarray, vmin: float, vmax: float, cmap: str,
                tick_labelsize: float | None = TICK_LABELSIZE) -> ScalarMappable:
    """One colour map of ``values`` (n_rho, n_theta), in paper units, on the polar layer grid; returns its colour
    scale (for a colour bar). ``tick_labelsize``: the tick labels' font size, None to leave it (a
    :class:`MapFrame`'s panels have it from their build: setting it again walks every tick of both axes).

    Colours interpolated linearly (Gouraud) over two triangles per grid cell -- the field of ``tripcolor``
    (half the triangles of ``pcolormesh(shading="gouraud")``, which splits each cell into four about its
    centre) -- drawn as one image at the canvas's pixels (:class:`~.panel_field.PolarMeshField`)."""
    X, Y, V = _closed(grid, values)
    scale = ScalarMappable(norm=Normalize(vmin=vmin, vmax=vmax), cmap=cmap)
    radius, centre = grid.ws.R * 1e3, -grid.ws.f * 1e3
    ax.add_artist(PolarMeshField(X, Y, scale.to_rgba(V.ravel()), (0.0, centre), grid.rho * 1e3, grid.theta))
    if np.ptp(V) > 0:
        ax.contour(X, Y, V, levels=7, colors="k", linewidths=0.4, alpha=0.6)
    ax.add_patch(Circle((0.0, centre), radius, fill=False, lw=0.8, color="k"))
    ax.plot([0.0], [centre], "k+", ms=5, mew=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-radius * 1.04, radius * 1.04)
    ax.set_ylim(centre - radius * 1.04, centre + radius * 1.04)
    for axis in (ax.xaxis, ax.yaxis):
        if not isinstance(axis.get_major_locator(), InViewLocator):
            axis.set_major_locator(InViewLocator())
    if tick_labelsize is not None:
        ax.tick_params(labelsize=tick_labelsize)
    return scale


def _empty_labels_placed(fig: Figure) -> Figure:
    """Every axis of ``fig`` without a label gets its (empty) label's place given: matplotlib then skips
    measuring that axis's tick labels a second time, at every draw, to move the label clear of them. The same
    pixels (there is nothing to draw); an axis that has a label keeps its automatic place."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.label.get_text():
                axis.set_label_coords(0.5, 0.5)
    return fig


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


@dataclass
class MapFrame:
    """A figure of map panels and colour bars, placed once. :meth:`clear` takes the panels' data away (meshes,
    contours, outlines) so that the frame is filled again; the axes with their ticks and the colour bars stay,
    which is most of the cost of a figure of many panels. The panels' and the bars' tick labels are given
    their size (:data:`TICK_LABELSIZE`) once, when the frame is built and when a bar is made.

    The figure's canvas is a :class:`~.frame_canvas.FrameCanvas`: the panels' axes (ticks, tick labels, axis
    labels, spines) are drawn once and their pixels kept while the panels' places, limits and axis labels stay
    (:meth:`fixed_key`); a refill draws only the data, the titles and the colour bars over them."""

    fig: Figure
    panels: list[Axes]
    bars: list[Axes]
    colorbars: list[Colorbar] = field(default_factory=list)

    def __post_init__(self) -> None:
        FrameCanvas(self.fig, self.panels, self.fixed_key)

    def fixed_key(self) -> tuple[object, ...]:
        """What the panels' fixed part (drawn once) depends on as the figure functions set it: each panel's place,
        limits, and axis labels with their font sizes."""
        return tuple((tuple(ax.get_position().bounds), ax.get_xlim(), ax.get_ylim(),
                      ax.get_xlabel(), ax.xaxis.label.get_fontsize(), ax.get_ylabel(), ax.yaxis.label.get_fontsize())
                     for ax in self.panels)

    def clear(self) -> None:
        for ax in self.panels:
            for artist in [*ax.artists, *ax.collections, *ax.patches, *ax.lines]:
                artist.remove()

    def colorbar(self, k: int, mesh, **kw) -> Colorbar:
        """The ``k``-th colour bar, made for ``mesh`` or, in a frame filled before, made to follow it. A
        horizontal bar has at most :data:`BAR_TICKS` + 1 ticks (matplotlib's default gives six or seven, whose
        labels run into each other when they are long, e.g. -0.00140 on a field of one sign)."""
        if k < len(self.colorbars):
            self.colorbars[k].update_normal(mesh)  # a new norm resets the bar's locator
        else:
            self.colorbars.append(self.fig.colorbar(mesh, cax=self.bars[k], **kw))
            self.colorbars[k].ax.tick_params(labelsize=TICK_LABELSIZE)
        cb = self.colorbars[k]
        if cb.orientation == "horizontal":
            cb.locator = MaxNLocator(nbins=BAR_TICKS, steps=[1, 2, 2.5, 5, 10])
        return cb


class FrameCache:
    """The last frame of each layout (:class:`MapFrame`): :func:`layers_figure` and :func:`split_figure` given
    one refill the frame of the same layout rather than build a new figure, so a figure drawn with a cache is
    valid until the next figure of its layout is made with it (``spr3pin map`` saves each before the next).
    A refilled figure has the pixels of a new one (tests/studies/test_workspace_plots.py)."""

    def __init__(self) -> None:
        self._frames: dict[tuple[str, int, int], MapFrame] = {}

    def get(self, key: tuple[str, int, int], build: Callable[[], MapFrame]) -> MapFrame:
        if key in self._frames:
            self._frames[key].clear()
        else:
            self._frames[key] = build()
        return self._frames[key]


def _layers_frame(nl: int) -> MapFrame:
    """Fixed layout of Fig. 9 (:mod:`.figure_layout`), in inches: square panels, 0.85 in on the left for the
    layers' labels, 0.55 in between columns for the tick labels, the colour bars in the bottom 1.2 in; panels
    column by column (component c, layer l at c * nl + l)."""
    W, H = 19.0, 3.2 * nl + 1.6
    fig = Figure(figsize=(W, H))
    left, right, gap, top, bottom, min_row_gap = 0.85, 0.12, 0.55, 0.7, 1.2, 0.5
    s = min((W - left - right - 5 * gap) / 6, (H - top - bottom - (nl - 1) * min_row_gap) / nl)
    row_gap = (H - top - bottom - nl * s) / (nl - 1) if nl > 1 else 0.0
    x0 = left + (W - left - right - 6 * s - 5 * gap) / 2
    xs = [x0 + c * (s + gap) for c in range(6)]
    panels = [axes_at(fig, xc, H - top - s - layer * (s + row_gap), s, s) for xc in xs for layer in range(nl)]
    for ax in panels:
        ax.tick_params(labelsize=TICK_LABELSIZE)
    return MapFrame(fig, panels, [axes_at(fig, xc + 0.05 * s, 0.5, 0.9 * s, 0.9 * s / 25) for xc in xs])


def layers_figure(grid: LayerGrid, twist: np.ndarray, title: str, symbol: str, frames: FrameCache | None = None) -> Figure:
    """Fig. 9: rows = the layers, columns = the six components of ``twist`` (n_layers, n_rho, n_theta, 6) in SI;
    one colour scale per component (shared by the layers), in mm or 1e-4 rad, its bar under the column
    (layout: :func:`_layers_frame`). With ``frames``, the last such figure of as many layers is refilled."""
    nl = len(grid.z)
    frame = (frames or FrameCache()).get(("layers", nl, 6), partial(_layers_frame, nl))
    for c in range(6):
        vals = twist[..., c] * PAPER_SCALE[c]
        vmin, vmax, cmap = colour_limits(vals)
        for layer in range(nl):
            ax = frame.panels[c * nl + layer]
            mesh = layer_panel(ax, grid, vals[layer], vmin, vmax, cmap, tick_labelsize=None)
            if layer == 0:
                ax.set_title(_esc(f"{component_title(symbol, c)} ({PAPER_UNITS[c]})"), fontsize=10, y=1.0)
            if c == 0:
                ax.set_ylabel(f"z = {grid.z[layer] * 1e3:.0f} mm\ny (mm)", fontsize=9)
            if layer == nl - 1:
                ax.set_xlabel("x (mm)", fontsize=9)
        cb = frame.colorbar(c, mesh, orientation="horizontal")
        cb.set_label(f"{COMPONENTS[c]} ({PAPER_UNITS[c]})", fontsize=9)
    suptitle_at_top(frame.fig, _esc(title), 12)
    return _empty_labels_placed(frame.fig)


def _split_frame(nr: int, nc: int) -> MapFrame:
    """Fixed layout of Figs. 10-11 (:mod:`.figure_layout`): cells of 4.6 x 4.0 in, each 0.75 in for the y labels,
    a square panel, its colour bar and 0.75 in for the bar's tick labels and unit; panels row by row."""
    W, H = 4.6 * nc + 0.6, 4.0 * nr + 0.8
    fig = Figure(figsize=(W, H))
    cell_w, cell_h, margin, top, ylab, pad, cbar_r, title_h = 4.6, 4.0, 0.3, 0.55, 0.75, 0.12, 0.75, 0.35
    s = (cell_w - ylab - pad - cbar_r) / (1 + 0.85 / 20)
    corners = [(margin + j * cell_w + ylab, H - top - r * cell_h - title_h - s) for r in range(nr) for j in range(nc)]
    panels = [axes_at(fig, x, y, s, s) for x, y in corners]
    for ax in panels:
        ax.tick_params(labelsize=TICK_LABELSIZE)
    return MapFrame(fig, panels,
                    [axes_at(fig, x + s + pad, y + 0.075 * s, 0.85 * s / 20, 0.85 * s) for x, y in corners])


def split_figure(grid: LayerGrid, rows: list[tuple[str, str, np.ndarray]], components: tuple[int, ...], title: str,
                 frames: FrameCache | None = None) -> Figure:
    """Figs. 10-11: rows = (label, symbol, twist field (n_rho, n_theta, 6)) on one layer, columns = ``components``
    (0-based); one colour bar per panel, on its right (layout: :func:`_split_frame`). With ``frames``, the last
    such figure of as many rows and columns is refilled."""
    nr, nc = len(rows), len(components)
    frame = (frames or FrameCache()).get(("split", nr, nc), partial(_split_frame, nr, nc))
    for r, (label, symbol, tw) in enumerate(rows):
        for j, c in enumerate(components):
            vals = tw[..., c] * PAPER_SCALE[c]
            vmin, vmax, cmap = colour_limits(vals)
            ax = frame.panels[r * nc + j]
            mesh = layer_panel(ax, grid, vals, vmin, vmax, cmap, tick_labelsize=None)
            ax.set_title(_esc(f"{label}: {component_title(symbol, c)}"), fontsize=10, y=1.0)
            ax.set_xlabel("x (mm)", fontsize=9)
            ax.set_ylabel("y (mm)", fontsize=9)
            cb = frame.colorbar(r * nc + j, mesh)
            cb.set_label(PAPER_UNITS[c], fontsize=9)
            cb.ax.yaxis.get_offset_text().set_horizontalalignment("left")  # a power of ten over the tick labels, not the panel
    suptitle_at_top(frame.fig, _esc(title), 12)
    return _empty_labels_placed(frame.fig)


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
        ax.set_title(_esc(f"workspace mean of {component_title(symbol, c)}"), fontsize=10, y=1.0)
        ax.legend(fontsize=8, loc="best")
        ax.tick_params(labelsize=8)
    suptitle_at_top(fig, _esc(title), 12)
    return _empty_labels_placed(fig)


_SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def power_of_ten_label(value: float, _pos: object = None) -> str:
    """A log axis's tick label in plain text, e.g. ``10⁻⁴`` for 1e-4: the label matplotlib's default
    (``LogFormatterSciNotation``) writes as mathtext ``$\\mathdefault{10^{-4}}$`` -- the same number, without
    the mathtext parser (most of the time of a figure of one panel). A value that is not a power of ten
    is not labelled (the major ticks of a log axis are powers of ten; the minor ones keep the default
    formatter, which labels them only when the axis spans about one decade or less)."""
    if not np.isfinite(value) or value <= 0:
        return ""
    exponent = np.log10(value)
    k = round(exponent)
    return f"10{str(k).translate(_SUPERSCRIPTS)}" if abs(exponent - k) < 1e-10 else ""


def convergence_figure(orders: list[int], means: np.ndarray, labels: list[str], title: str) -> Figure:
    """|Phi(n) - Phi(n_max)| / |Phi(n_max)| against the order n (log scale), one line per quantity (fixed
    layout: 0.9 in on the left for the labels, 0.55 in below)."""
    fig = Figure(figsize=(6.4, 4.4))
    ax = axes_at(fig, 0.9, 0.55, 6.4 - 0.9 - 0.15, 4.4 - 0.55 - 0.35)
    ref = means[-1]
    for k, lab in enumerate(labels):
        err = np.abs(means[:-1, k] - ref[k]) / abs(ref[k])
        ax.semilogy(orders[:-1], np.maximum(err, 1e-17), "o-", label=lab)
    ax.yaxis.set_major_formatter(FuncFormatter(power_of_ten_label))
    ax.set_xlabel("quadrature order n (n_ρ = n_z = n, n_θ = 4n)")
    ax.set_ylabel(f"relative difference to n = {orders[-1]}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(_esc(title), fontsize=11, y=1.0)
    return _empty_labels_placed(fig)

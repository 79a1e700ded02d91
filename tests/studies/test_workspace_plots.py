"""The maps' figures are written in one draw (spr3pin.studies.workspace_plots.save_png) with the pixels that
matplotlib's savefig (two draws: the constrained layout's, then the real one) gives."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mimage
import numpy as np
import pytest

from spr3pin.spr3.params import paper_params
from spr3pin.studies.workspace import layer_grid
from spr3pin.studies.workspace_plots import convergence_figure, layers_figure, save_png, split_figure


@pytest.mark.parametrize("kind", ["layers", "split", "convergence"])
def test_save_png_is_savefig(tmp_path: Path, kind: str) -> None:
    grid = layer_grid(paper_params().workspace, 5)
    tw = np.random.default_rng(3).normal(size=grid.shape + (6,)) * 1e-5

    def make():
        if kind == "layers":
            return layers_figure(grid, tw, "a title with $t,G", "$t,G")
        if kind == "split":
            return split_figure(grid, [("a", "$t,GP", tw[1]), ("b", "$t,GL", tw[2])], (1, 2), "split")
        return convergence_figure([4, 6, 8], np.array([[1.0, 2.0], [1.1, 2.01], [1.0001, 2.0]]), ["a", "b"], "conv")

    make().savefig(tmp_path / "a.png", dpi=60)
    save_png(make(), tmp_path / "b.png", dpi=60)
    a, b = mimage.imread(tmp_path / "a.png"), mimage.imread(tmp_path / "b.png")
    assert a.shape == b.shape
    np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ the fixed layout keeps every text readable


def _overlap(a, b, tol: float = 0.5) -> bool:
    """Two display boxes share more than a ``tol``-pixel-wide strip."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > tol and min(a.y1, b.y1) - max(a.y0, b.y0) > tol


def layout_faults(fig, dpi: float = 60) -> list[str]:
    """What the layout engine used to guarantee, checked on the drawn figure: every panel and colour bar with
    its tick labels, axis labels, title, offset text, annotations and legend (its tight box) inside the canvas;
    no two of them, nor the figure title, running into each other."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    r = canvas.get_renderer()
    boxes = [(f"axes {k} ({ax.get_title() or ax.get_label() or 'colour bar'})", ax.get_tightbbox(r))
             for k, ax in enumerate(fig.axes) if ax.get_visible()]
    boxes += [(f"figure text {t.get_text()!r}", t.get_window_extent(r)) for t in fig.texts if t.get_text()]  # the title
    faults = [f"{name} leaves the canvas: {bb}" for name, bb in boxes
              if bb.x0 < -0.5 or bb.y0 < -0.5 or bb.x1 > fig.bbox.x1 + 0.5 or bb.y1 > fig.bbox.y1 + 0.5]
    faults += [f"{n1} runs into {n2}" for i, (n1, b1) in enumerate(boxes) for n2, b2 in boxes[i + 1:] if _overlap(b1, b2)]
    return faults


@pytest.fixture(scope="module", params=["paper", "completed"])
def small_report(request):
    from spr3pin.studies.workspace_report import compute

    return compute(paper_params(), 7, index_order=3, orders=(1, 2, 3), symmetry_order=2, model=request.param)


def test_the_maps_figures_keep_their_labels_apart(small_report) -> None:
    """Each of spr3pin map's figures, for both models (three rows in Fig. 11 with the completed one)."""
    from spr3pin.studies.workspace_report import figure_makers

    for name, make in figure_makers(small_report).items():
        assert layout_faults(make()) == [], name


@pytest.mark.parametrize(("scale", "offset"), [(1e-12, 0.0), (3e4, 0.0), (1.0, 1.0), (1e-12, 1.0)])
def test_the_layout_holds_for_any_magnitude(scale: float, offset: float) -> None:
    """Fields of any size, and fields that vary little about a large value (matplotlib then writes an offset or
    a power of ten by the colour bar): the panels' labels still stay apart and on the canvas."""
    grid = layer_grid(paper_params().workspace, 5)
    rng = np.random.default_rng(7)
    tw = (offset + rng.normal(size=grid.shape + (6,)) * (1e-3 if offset else 1.0)) * scale
    tw[..., 1] = -np.abs(tw[..., 1])  # one component of one sign (sequential colour map), the others of both
    for fig in (layers_figure(grid, tw, "t", "$t,G"), split_figure(grid, [("a", "$t,GP", tw[1]), ("b", "$t,GL", tw[2])], (1, 2, 3), "s"),
                convergence_figure([1, 2, 3], np.array([[1.0, 2.0], [1.1, 2.01], [1.0, 2.0]]) * scale + offset * scale, ["a", "b"], "c")):
        assert layout_faults(fig) == []


def test_layout_faults_finds_a_clipped_and_an_overlapping_label() -> None:
    """The check is not blind: a y label pushed off the canvas and two panels on top of each other are caught."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 3))
    ax = fig.add_axes((0.0, 0.2, 0.5, 0.5))
    ax.set_ylabel("y (mm)")
    fig.add_axes((0.3, 0.3, 0.5, 0.5))
    faults = layout_faults(fig)
    assert any("leaves the canvas" in f for f in faults) and any("runs into" in f for f in faults)

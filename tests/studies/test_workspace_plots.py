"""The maps' figures are written in one draw (spr3pin.studies.workspace_plots.save_png) with the pixels that
matplotlib's savefig (two draws: the constrained layout's, then the real one) gives."""

from __future__ import annotations

import functools
from pathlib import Path

import matplotlib.image as mimage
import numpy as np
import pytest

from spr3pin.spr3.params import paper_params
from spr3pin.studies.workspace import layer_grid
from spr3pin.studies.workspace_plots import FrameCache, convergence_figure, layers_figure, power_of_ten_label, save_png, split_figure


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
    assert a.shape == (*b.shape[:2], 4) and b.shape[2] == 3  # save_png leaves out the alpha channel of an opaque figure
    np.testing.assert_array_equal(a[..., 3], 1.0)
    np.testing.assert_array_equal(a[..., :3], b)


def test_save_png_keeps_the_alpha_of_a_transparent_figure(tmp_path: Path) -> None:
    fig = convergence_figure([4, 6, 8], np.array([[1.0, 2.0], [1.1, 2.01], [1.0001, 2.0]]), ["a", "b"], "conv")
    fig.patch.set_alpha(0.0)
    fig.savefig(tmp_path / "a.png", dpi=40)
    save_png(fig, tmp_path / "b.png", dpi=40)
    np.testing.assert_array_equal(mimage.imread(tmp_path / "a.png"), mimage.imread(tmp_path / "b.png"))


def test_power_of_ten_labels_are_the_decades() -> None:
    assert [power_of_ten_label(v) for v in (1e-17, 1e-4, 1.0, 10.0, 1e12)] == ["10⁻¹⁷", "10⁻⁴", "10⁰", "10¹", "10¹²"]
    assert [power_of_ten_label(v) for v in (2e-4, 0.0, -1.0, np.inf)] == ["", "", "", ""]


def _pixels(fig, path: Path) -> np.ndarray:
    save_png(fig, path, dpi=50)
    return mimage.imread(path)


def test_a_refilled_frame_draws_the_pixels_of_a_new_figure(tmp_path: Path) -> None:
    """``spr3pin map`` refills one figure per layout (FrameCache): the second figure drawn into a frame is the
    first's panels and colour bars with new data, titles, colour maps and scales -- and has the pixels of the
    same figure made new. The fields differ in sign (viridis vs the diverging map) and in magnitude (a power
    of ten by the colour bars in one only)."""
    grid = layer_grid(paper_params().workspace, 5)
    rng = np.random.default_rng(11)
    first = np.abs(rng.normal(size=grid.shape + (6,))) * 1e-3
    second = rng.normal(size=grid.shape + (6,)) * 1e-9
    frames = FrameCache()
    layers_figure(grid, first, "first $t,G", "$t,G", frames=frames)
    split_figure(grid, [("a", "$t,GP", first[0]), ("b", "$t,GL", first[1])], (1, 2, 3), "first", frames=frames)
    old = _pixels(layers_figure(grid, first, "first $t,G", "$t,G", frames=frames), tmp_path / "old.png")
    refilled = layers_figure(grid, second, "second $t,E", "$t,E", frames=frames)
    np.testing.assert_array_equal(_pixels(refilled, tmp_path / "a.png"),
                                  _pixels(layers_figure(grid, second, "second $t,E", "$t,E"), tmp_path / "b.png"))
    assert not np.array_equal(old, _pixels(refilled, tmp_path / "a.png"))  # the frame was refilled, not kept
    rows = [("c", "$t,GL'", second[1]), ("d", "$t,GL''", second[2])]
    np.testing.assert_array_equal(_pixels(split_figure(grid, rows, (1, 2, 3), "second", frames=frames), tmp_path / "c.png"),
                                  _pixels(split_figure(grid, rows, (1, 2, 3), "second"), tmp_path / "d.png"))


def test_the_maps_written_with_shared_frames_are_the_figures_made_new(tmp_path: Path) -> None:
    """``workspace_report.write`` (frames shared: Fig. 9's two, Figs. 10 and 11) writes every figure with the
    pixels of ``figure_makers`` without sharing."""
    from spr3pin.studies.workspace_report import figure_makers, write

    report = _report("paper")
    write(report, tmp_path / "out", dpi=50)
    for name, make in figure_makers(report).items():
        np.testing.assert_array_equal(mimage.imread(tmp_path / "out" / name), _pixels(make(), tmp_path / name), name)


def test_figures_drawn_on_two_workers_are_the_serial_files(tmp_path: Path) -> None:
    """``spr3pin map --workers 2`` draws the figure groups in worker processes: the same PNG bytes, the same
    manifest entries."""
    import json

    from spr3pin.studies.parallel import Executor
    from spr3pin.studies.workspace_report import FIGURE_GROUPS, FIGURES, write

    assert sorted(n for g in FIGURE_GROUPS for n in g) == sorted(FIGURES)
    report = _report("paper")
    serial = write(report, tmp_path / "serial", dpi=50)
    spread = write(report, tmp_path / "two", dpi=50, executor=Executor(workers=2))
    assert [p.name for p in serial] == [p.name for p in spread]
    for name in FIGURES:
        assert (tmp_path / "two" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes(), name
    manifest = [json.loads((tmp_path / d / "manifest.json").read_text())["files"] for d in ("serial", "two")]
    assert manifest[0].keys() == manifest[1].keys()
    assert all(manifest[0][name] == manifest[1][name] for name in FIGURES)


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
    for k, ax in enumerate(fig.axes):  # within one axis: its drawn tick labels apart
        for axis in (ax.xaxis, ax.yaxis):
            labels = [(t.label1.get_text(), t.label1.get_window_extent(r)) for t in axis._update_ticks()
                      if t.label1.get_visible() and t.label1.get_text()]
            faults += [f"axes {k}: tick label {a!r} runs into {b!r}" for i, (a, ba) in enumerate(labels)
                       for b, bb in labels[i + 1:] if _overlap(ba, bb)]
    return faults


@functools.cache
def _report(model: str):
    """A small ``spr3pin map`` report (7 radii, low orders) of the paper data by ``model``."""
    from spr3pin.studies.workspace_report import compute

    return compute(paper_params(), 7, index_order=3, orders=(1, 2, 3), symmetry_order=2, model=model)


@pytest.fixture(params=["paper", "completed"])
def small_report(request):
    return _report(request.param)


def test_the_maps_figures_keep_their_labels_apart(small_report) -> None:
    """Each of spr3pin map's figures, for both models (three rows in Fig. 11 with the completed one)."""
    from spr3pin.studies.workspace_report import figure_makers

    for name, make in figure_makers(small_report).items():
        assert layout_faults(make()) == [], name


@pytest.mark.parametrize(("scale", "offset"), [(1e-12, 0.0), (3e4, 0.0), (1.0, 1.0), (1e-12, 1.0), (-1.3e-6, 1.0)])
def test_the_layout_holds_for_any_magnitude(scale: float, offset: float) -> None:
    """Fields of any size, and fields that vary little about a large value (matplotlib then writes an offset or
    a power of ten by the colour bar), and one of one sign whose tick labels are long (-0.00140 ... mm, the
    Stewart platform's sag): the panels' labels still stay apart and on the canvas."""
    grid = layer_grid(paper_params().workspace, 5)
    rng = np.random.default_rng(7)
    spread = 0.08 if scale < 0 else (1e-3 if offset else 1.0)  # last case: -1.40e-6 .. -1.15e-6 m, the Stewart sag's labels
    tw = (offset + rng.normal(size=grid.shape + (6,)) * spread) * scale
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


def test_the_in_view_locator_gives_the_default_ticks_the_axis_draws() -> None:
    """The panels' locator returns the ticks of matplotlib's default that lie in the view, which are the ticks
    an axis with the default locator draws."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from spr3pin.studies.workspace_plots import InViewLocator

    for lo, hi in [(-780.0, 780.0), (-980.0, 580.0), (0.013, 0.0171), (-1.125, 1.125)]:
        fig = Figure(figsize=(3, 3))
        default, ours = fig.add_subplot(121), fig.add_subplot(122)
        for ax in (default, ours):
            ax.set_xlim(lo, hi)
        ours.xaxis.set_major_locator(InViewLocator())
        FigureCanvasAgg(fig).draw()
        drawn = [t.get_loc() for t in default.xaxis._update_ticks()]
        assert len(drawn) < len(default.xaxis.get_majorticklocs())  # the default returns ticks beyond the view
        np.testing.assert_array_equal(ours.xaxis.get_majorticklocs(), drawn)
        assert [t.get_text() for t in ours.get_xticklabels()] == [t.label1.get_text() for t in default.xaxis._update_ticks()]


def test_a_frame_refilled_for_another_workspace_redraws_its_fixed_part(tmp_path: Path) -> None:
    """The panels' axes are drawn once per frame (frame_canvas.FrameCanvas) while their places, limits and labels
    stay: a frame refilled with a grid of another workspace (other limits, ticks and layer labels) draws them
    anew, and so has the pixels of a figure made new for that grid."""
    from dataclasses import replace

    params = paper_params()
    small = replace(params.workspace, R=0.5 * params.workspace.R, H=params.workspace.H + 0.05)
    grids = [layer_grid(params.workspace, 5), layer_grid(small, 5)]
    tw = np.random.default_rng(2).normal(size=grids[0].shape + (6,)) * 1e-5
    frames = FrameCache()
    first = _pixels(layers_figure(grids[0], tw, "t", "$t,G", frames=frames), tmp_path / "first.png")
    np.testing.assert_array_equal(_pixels(layers_figure(grids[1], tw, "t", "$t,G", frames=frames), tmp_path / "a.png"),
                                  _pixels(layers_figure(grids[1], tw, "t", "$t,G"), tmp_path / "b.png"))
    np.testing.assert_array_equal(_pixels(layers_figure(grids[0], tw, "t", "$t,G", frames=frames), tmp_path / "c.png"), first)


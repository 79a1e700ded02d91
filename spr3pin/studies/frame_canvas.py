"""An Agg canvas that draws the fixed part of a refilled figure once (matplotlib's blitting).

A figure of map panels (``workspace_plots.MapFrame``) is refilled for every figure of its layout: new data,
titles and colour bars, in panels whose limits, ticks, tick labels and axis labels stay. Drawing those axes
(tick marks, tick labels, axis labels) is the largest part of a draw (scripts/bench_figures.py, "draw").
:class:`FrameCanvas` draws the fixed part -- the figure's background and, of the *fixed axes*, their
background patch, spines and both axes with their ticks and labels -- once, with everything else left out
(``Artist.set_animated``, as matplotlib's blitting does), keeps those pixels (``copy_from_bbox``), and at
every draw puts them back (``restore_region``) and draws the rest over them, in the order of a full draw.

The pixels are those of a full draw (``Figure.draw``) when nothing drawn in the second pass shares a pixel with
the fixed part drawn before it out of order: the panels' data lie inside their axes box and clear of its edge
(the disc with a 4 % margin), the ticks point out of the box, and titles and colour bars keep clear of the
other panels' labels (the fixed layout's check). tests/studies/test_workspace_plots.py compares the pixels of
first and refilled figures with those of ``savefig``, which draws the whole figure (:meth:`FrameCanvas.draw`
does, when saving).

The fixed part is drawn again whenever ``key()`` changes: the caller says on what it depends (for the map
panels, their place, limits and axis labels).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["FrameCanvas"]


def _fixed_parts(ax: Axes) -> list[Artist]:
    """The parts of ``ax`` drawn with the background (its patch apart): spines, x and y axis."""
    return [*ax.spines.values(), ax.xaxis, ax.yaxis]


@contextmanager
def _animated(artists: Sequence[Artist]) -> Iterator[None]:
    """``artists`` left out of their parent's draw (animated) inside the block."""
    for a in artists:
        a.set_animated(True)
    try:
        yield
    finally:
        for a in artists:
            a.set_animated(False)


class FrameCanvas(FigureCanvasAgg):
    """The Agg canvas of ``figure`` (it becomes ``figure.canvas``) that keeps the pixels of the fixed part of
    ``fixed_axes`` and of the figure's background between draws while ``key()`` (and the canvas size and dpi)
    stay the same; see the module's docstring."""

    def __init__(self, figure: Figure, fixed_axes: Sequence[Axes], key: Callable[[], Hashable]) -> None:
        super().__init__(figure)
        self._fixed_axes = list(fixed_axes)
        self._key_of = key
        self._key: Hashable = None
        self._background: Any = None

    def _changing(self) -> list[Artist]:
        """The figure's children other than its patch, in the order of ``Figure.draw`` (by zorder)."""
        fig = self.figure
        return sorted((a for a in fig.get_children() if a is not fig.patch), key=lambda a: a.get_zorder())

    def draw(self) -> None:
        if self.is_saving():  # savefig: the whole figure in one pass (animated artists are drawn when saving)
            super().draw()
            return
        renderer = self.get_renderer()
        fixed = set(map(id, self._fixed_axes))
        children = self._changing()
        key = (renderer.width, renderer.height, self.figure.dpi, self._key_of())
        if key != self._key or self._background is None:
            left_out = [a for a in children if id(a) not in fixed]
            left_out += [c for ax in self._fixed_axes for c in ax.get_children()
                         if c is not ax.patch and c not in _fixed_parts(ax)]
            with _animated(left_out):
                super().draw()
            self._background = self.copy_from_bbox(self.figure.bbox)
            self._key = key
        else:
            self.restore_region(self._background)
        parts = [p for ax in self._fixed_axes for p in _fixed_parts(ax)]
        with _animated(parts):
            for a in children:
                if id(a) in fixed:
                    assert isinstance(a, Axes)
                    a.patch.set_visible(False)  # drawn with the background; again would cover the spines' edges
                    try:
                        a.draw(renderer)
                    finally:
                        a.patch.set_visible(True)
                else:
                    a.draw(renderer)
        self.figure.stale = False

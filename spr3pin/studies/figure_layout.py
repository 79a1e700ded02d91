"""Fixed figure layouts: every panel and colour bar placed at a position given in inches, with no layout engine.

matplotlib's constrained layout measures every tick label, axis label and title of every panel (twice) before
the figure is drawn, the largest phase of ``spr3pin map``'s figures (scripts/bench_figures.py). The maps' figures have a known
structure (square panels of a disc, tick labels of a few characters in fixed font sizes), so their margins are
fixed here once, in inches; tests/studies/test_workspace_plots.py checks on drawn figures that no text leaves
the canvas and that no panel's labels run into another panel or colour bar, which is what the layout engine
guaranteed.
"""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["axes_at", "suptitle_at_top"]


def axes_at(fig: Figure, left: float, bottom: float, width: float, height: float) -> Axes:
    """A new Axes of ``fig`` whose box is ``width`` x ``height`` inches, its lower-left corner ``left``,
    ``bottom`` inches from the figure's lower-left corner."""
    w, h = fig.get_size_inches()
    return fig.add_axes((left / w, bottom / h, width / w, height / h))


def suptitle_at_top(fig: Figure, title: str, fontsize: float, gap: float = 0.08) -> None:
    """The figure's title, centred, its top ``gap`` inches below the top edge."""
    fig.suptitle(title, fontsize=fontsize, y=1.0 - gap / fig.get_size_inches()[1], va="top")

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

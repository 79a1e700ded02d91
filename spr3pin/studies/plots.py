"""Figures and tables of the studies (compensation map, sweeps): matplotlib (Agg), written atomically."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io import write_text_atomic, write_with_atomic

__all__ = ["csv_text", "plot_compensation_map", "plot_sweep", "write_csv"]


def csv_text(header: Sequence[str], rows: np.ndarray | Sequence[Sequence[Any]]) -> str:
    """CSV text (comma separated, repr-precision floats), through the csv module: a text field holding a comma,
    a quote or a line break is quoted (RFC 4180), so the file reads back with its columns."""
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(header)
    for row in rows:
        wr.writerow([v if isinstance(v, str) else repr(float(v)) for v in row])
    return buf.getvalue()


def write_csv(path: Path, header: Sequence[str], rows) -> Path:
    return write_text_atomic(Path(path), csv_text(header, rows))


def _figure(nrows: int, ncols: int, size: tuple[float, float]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False)
    return plt, fig, axes


def plot_compensation_map(path: Path, xy: np.ndarray, fields: dict[str, np.ndarray], title: str) -> Path:
    """Filled maps of ``fields`` (name -> (M,)) over the points ``xy`` (M, 2) of one workspace slice (mm)."""
    n = len(fields)
    ncols = 3
    nrows = (n + ncols - 1) // ncols
    plt, fig, axes = _figure(nrows, ncols, (4.2 * ncols, 3.6 * nrows))
    for ax, (name, val) in zip(axes.ravel(), fields.items()):
        tc = ax.tricontourf(xy[:, 0] * 1e3, xy[:, 1] * 1e3, val, levels=20, cmap="viridis")
        fig.colorbar(tc, ax=ax)
        ax.set_title(name, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    write_with_atomic(Path(path), lambda p: fig.savefig(p, dpi=110))
    plt.close(fig)
    return Path(path)


def plot_sweep(path: Path, names: Sequence[str], axes_values: Sequence[np.ndarray], series: dict[str, np.ndarray], title: str) -> Path:
    """One parameter: lines of each series against it; two: one filled contour per series."""
    keys = list(series)
    if len(names) == 1:
        plt, fig, axes = _figure(1, len(keys), (4.0 * len(keys), 3.4))
        for ax, k in zip(axes.ravel(), keys):
            ax.plot(axes_values[0], series[k], "o-")
            ax.set_xlabel(names[0])
            ax.set_title(k, fontsize=9)
            ax.grid(True, alpha=0.3)
    else:
        plt, fig, axes = _figure(1, len(keys), (4.4 * len(keys), 3.6))
        X, Y = np.meshgrid(axes_values[0], axes_values[1], indexing="ij")
        for ax, k in zip(axes.ravel(), keys):
            tc = ax.contourf(X, Y, series[k].reshape(X.shape), levels=20, cmap="viridis")
            fig.colorbar(tc, ax=ax)
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
            ax.set_title(k, fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    write_with_atomic(Path(path), lambda p: fig.savefig(p, dpi=110))
    plt.close(fig)
    return Path(path)

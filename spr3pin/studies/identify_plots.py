"""Figure of the identification: prior versus posterior bands of the gravity twist along a line (matplotlib, Agg)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..io import write_with_atomic

FloatArray = npt.NDArray[np.float64]


def plot_gravity_bands(path: Path, x: FloatArray, prior: tuple[FloatArray, FloatArray], posterior: tuple[FloatArray, FloatArray],
                       truths: Mapping[str, FloatArray], components: Sequence[tuple[int, str, float]], title: str,
                       xlabel: str = "x (m)") -> Path:
    """Two-sigma bands (centre, one-sigma) of the prior and the posterior of the gravity twist (M, 6) along
    ``x`` (M,), with reference curves ``truths`` (label -> (M, 6)); one column per (index, label, scale).
    The lower row zooms in: the posterior band and the other curves minus the first of ``truths``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(components), figsize=(5.2 * len(components), 6.4), squeeze=False,
                             gridspec_kw={"height_ratios": (3, 2)}, sharex=True)
    styles = ("k-", "C3--", "C2:")
    ref_name, ref = next(iter(truths.items()))
    for ax, (j, label, sc) in zip(axes[1], components):
        c, s = posterior
        ax.fill_between(x, (c[:, j] - ref[:, j] - 2 * s[:, j]) * sc, (c[:, j] - ref[:, j] + 2 * s[:, j]) * sc, color="C1",
                        alpha=0.55, lw=0, label="posterior ±2σ")
        ax.plot(x, (c[:, j] - ref[:, j]) * sc, color="C1", lw=1)
        for (name, t), st in zip(truths.items(), styles):
            ax.plot(x, (t[:, j] - ref[:, j]) * sc, st, lw=1.2, label=name)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"minus {ref_name}")
        ax.grid(alpha=0.3)
    for ax, (j, label, sc) in zip(axes[0], components):
        for (c, s), name, color, alpha in ((prior, "prior", "C0", 0.18), (posterior, "posterior", "C1", 0.55)):
            ax.fill_between(x, (c[:, j] - 2 * s[:, j]) * sc, (c[:, j] + 2 * s[:, j]) * sc, color=color, alpha=alpha,
                            label=f"{name} ±2σ", lw=0)
            ax.plot(x, c[:, j] * sc, color=color, lw=1)
        for (name, t), st in zip(truths.items(), styles):
            ax.plot(x, t[:, j] * sc, st, lw=1.2, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="best")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    write_with_atomic(Path(path), lambda p: fig.savefig(p, dpi=110))
    plt.close(fig)
    return Path(path)

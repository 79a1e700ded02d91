"""The map panels' colour field (spr3pin.studies.panel_field.PolarMeshField, drawn as one image) against two
independent ones: the linear interpolation of the vertex colours on the mesh's triangles by matplotlib's
LinearTriInterpolator at the pixel centres (the same numbers), and Agg's Gouraud shading of those triangles
(``tripcolor``, which the panels drew before: the same field up to Agg's rasterisation)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.tri import LinearTriInterpolator, Triangulation

from spr3pin.spr3.params import paper_params
from spr3pin.studies.panel_field import PolarMeshField, mesh_triangles
from spr3pin.studies.workspace import layer_grid


def _mesh(n_rho: int, n_theta: int | None, kind: str):
    """The closed mesh (mm) of a layer grid, a field on it (one value at rho = 0, as a map has) and its colours."""
    g = layer_grid(paper_params().workspace, n_rho, n_theta)
    x, y = g.xy
    if kind == "smooth":
        v = np.cos(3 * x / g.ws.R) * np.sin(2 * (y + g.ws.f) / g.ws.R + 0.3)
    else:
        v = np.random.default_rng(n_rho).normal(size=x.shape)
        v[0] = v[0, 0]
    close = lambda a: np.concatenate([a, a[:, :1]], axis=1)  # noqa: E731
    X, Y, V = close(x) * 1e3, close(y) * 1e3, close(v)
    rgba = ScalarMappable(Normalize(V.min(), V.max()), "viridis").to_rgba(V.ravel())
    return g, X, Y, rgba


def _triangulation(X: np.ndarray, Y: np.ndarray) -> Triangulation:
    tri = mesh_triangles(*X.shape)
    x, y = X.ravel()[tri], Y.ravel()[tri]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    return Triangulation(X.ravel(), Y.ravel(), tri[area != 0])


def _unique_triangulation(X: np.ndarray, Y: np.ndarray) -> tuple[Triangulation, np.ndarray]:
    """The mesh's triangles on its distinct vertices (the centre once, the closing angle folded onto the first),
    as the trifinder of LinearTriInterpolator needs; and the mesh vertex of each distinct one."""
    n_r, n_c = X.shape
    i, j = np.divmod(np.arange(n_r * n_c), n_c)
    unique = np.where(i == 0, 0, 1 + (i - 1) * (n_c - 1) + j % (n_c - 1))
    keep = np.array([np.flatnonzero(unique == u)[0] for u in range(unique.max() + 1)])
    tri = unique[mesh_triangles(n_r, n_c)]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    return Triangulation(X.ravel()[keep], Y.ravel()[keep], tri), keep


@pytest.mark.parametrize(("n_rho", "n_theta", "kind"), [(31, None, "smooth"), (7, None, "random"), (5, 9, "random"), (12, 61, "smooth")])
def test_the_field_is_the_linear_interpolation_on_the_triangles(n_rho: int, n_theta: int | None, kind: str) -> None:
    """At every point of a grid over the disc's box, the field's colour is the vertex colours interpolated
    linearly on the mesh triangle the point is in (LinearTriInterpolator, per channel), rounded to 8 bits;
    transparent outside the mesh. The points are random (no pixel grid), away from the triangles' edges
    only by chance."""
    g, X, Y, rgba = _mesh(n_rho, n_theta, kind)
    R, c = g.ws.R * 1e3, -g.ws.f * 1e3
    field = PolarMeshField(X, Y, rgba, (0.0, c), g.rho * 1e3, g.theta)
    rng = np.random.default_rng(5)
    px, py = np.sort(rng.uniform(-1.05 * R, 1.05 * R, 150)), np.sort(c + rng.uniform(-1.05 * R, 1.05 * R, 140))
    got = field._colours(px, py).astype(int)
    tri, keep = _unique_triangulation(X, Y)
    PX, PY = np.meshgrid(px, py)
    ref = np.ma.stack([LinearTriInterpolator(tri, rgba[keep, k])(PX, PY) for k in range(4)], axis=-1)
    outside = np.ma.getmaskarray(ref).any(axis=-1)
    assert 0 < outside.sum() < outside.size
    np.testing.assert_array_equal(got[outside], 0)
    np.testing.assert_allclose(got[~outside], np.ma.getdata(ref)[~outside] * 255, atol=0.5 + 1e-3)


def _panel_pixels(g, X, Y, rgba, field: bool) -> np.ndarray:
    fig = Figure(figsize=(3.0, 3.0), dpi=110)
    ax = fig.add_axes((0.05, 0.05, 0.9, 0.9))
    ax.set_axis_off()
    R, c = g.ws.R * 1e3, -g.ws.f * 1e3
    ax.set_xlim(-1.04 * R, 1.04 * R)
    ax.set_ylim(c - 1.04 * R, c + 1.04 * R)
    ax.set_aspect("equal")
    if field:
        ax.add_artist(PolarMeshField(X, Y, rgba, (0.0, c), g.rho * 1e3, g.theta))
    else:
        from matplotlib.collections import TriMesh

        ax.add_collection(TriMesh(_triangulation(X, Y), facecolors=rgba))  # Gouraud, the vertex colours as given
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].astype(int), ax.transData


@pytest.mark.parametrize(("n_rho", "kind"), [(31, "smooth"), (11, "smooth"), (7, "random")])
def test_the_field_draws_the_pixels_of_agg_gouraud_shading(n_rho: int, kind: str) -> None:
    """Against ``tripcolor(shading="gouraud")``'s drawing of the same triangles: away from the disc's edge
    (which Agg antialiases and the field does not; the panels draw the outline over it) the pixels differ by
    Agg's rasterisation of the triangles -- its 8-bit colour spans and the antialiased, slightly widened
    triangle edges, along which a later triangle's colour spills onto its neighbour's -- by 1.2-1.7 levels of
    255 on average, 3-7 for the 99th percentile, at most 10-13 on the smooth fields and 25 on the random one
    (as measured when this was written; the test bounds the mean by 2 and the 99th percentile by 8); outside
    the mesh neither draws."""
    g, X, Y, rgba = _mesh(n_rho, None, kind)
    old, tr = _panel_pixels(g, X, Y, rgba, field=False)
    new, _ = _panel_pixels(g, X, Y, rgba, field=True)
    h, w = old.shape[:2]
    cx, cy = tr.transform((0.0, -g.ws.f * 1e3))
    r_px = tr.transform((g.ws.R * 1e3, -g.ws.f * 1e3))[0] - cx
    rows, cols = np.mgrid[0:h, 0:w]
    dist = np.hypot(cols + 0.5 - cx, h - rows - 0.5 - cy)
    apothem = r_px * np.cos(np.pi / len(g.theta))
    d = np.abs(old - new).max(axis=-1)
    inner = dist < apothem - 1.5
    np.testing.assert_array_equal(d[dist > r_px + 1.5], 0)
    assert d[inner].mean() < 2.0
    assert np.percentile(d[inner], 99) <= 8


def test_a_mesh_of_the_wrong_shape_is_refused() -> None:
    from spr3pin.errors import InputError

    g, X, Y, rgba = _mesh(5, None, "smooth")
    with pytest.raises(InputError, match="vertices"):
        PolarMeshField(X, Y, rgba[:-1], (0.0, 0.0), g.rho * 1e3, g.theta)
    with pytest.raises(InputError, match="vertices"):
        PolarMeshField(X[:, :-1], Y[:, :-1], rgba, (0.0, 0.0), g.rho * 1e3, g.theta)

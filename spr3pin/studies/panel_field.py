"""A map panel's colour field drawn as one image at the canvas's pixels.

The field is the one ``tripcolor(shading="gouraud")`` draws on the polar grid's mesh (two triangles per grid cell,
split along the diagonal (i, j)-(i + 1, j + 1)): the colours of the vertices (``ScalarMappable.to_rgba`` of the
values) interpolated linearly over each triangle, in RGBA. Agg shades the triangles one by one (a span
generator per triangle, the largest part of drawing a map panel); :class:`PolarMeshField` evaluates the same
interpolation in numpy at the centre of every pixel of its axes box (each pixel's triangle found from its
polar coordinates: the cell by radius and angle, one ring further out where the pixel lies beyond the cell's
straight outer side, then the side of the cell's diagonal; the colour linear in the pixel's offset from the
triangle's first vertex) and draws the result with one ``draw_image``. The pixels are those of the
shaded triangles up to Agg's rasterisation: its 8-bit colour steps, the antialiased edges it draws between
adjacent triangles, and the disc's edge (drawn here without antialiasing, under the outline the panels draw on
it); tests/studies/test_panel_field.py compares the two.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes

from ..errors import InputError

__all__ = ["PolarMeshField", "mesh_triangles"]

#: Pixels evaluated at a time (their temporaries, ~30 arrays of 4-8 bytes a pixel, in the CPU's cache).
_BLOCK = 4096


def mesh_triangles(n_r: int, n_c: int) -> np.ndarray:
    """(2 (n_r - 1)(n_c - 1), 3) vertex indices (C order of an (n_r, n_c) mesh) of the two triangles of each cell,
    split along the diagonal (i, j)-(i + 1, j + 1): first [(i, j), (i + 1, j), (i + 1, j + 1)] for every cell, then
    [(i, j), (i + 1, j + 1), (i, j + 1)]."""
    i, j = np.meshgrid(np.arange(n_r - 1), np.arange(n_c - 1), indexing="ij")
    a = (i * n_c + j).ravel()
    return np.concatenate([np.stack([a, a + n_c, a + n_c + 1], axis=1), np.stack([a, a + n_c + 1, a + 1], axis=1)])


class PolarMeshField(Artist):
    """The Gouraud-shaded field of the closed polar mesh ``X``, ``Y`` (n_rho, n_theta + 1: the first angle
    repeated last) with vertex colours ``rgba`` (n_rho * (n_theta + 1), 4) in [0, 1], drawn as an image (module
    docstring). The vertices are x = x_c + rho cos(theta), y = y_c + rho sin(theta) about ``centre`` (x_c, y_c),
    the radii ``rho`` (n_rho,) increasing from 0, the angles ``theta`` (n_theta,) increasing by less than 2 pi."""

    def __init__(self, X: np.ndarray, Y: np.ndarray, rgba: np.ndarray, centre: tuple[float, float],
                 rho: np.ndarray, theta: np.ndarray, **kwargs: Any) -> None:
        super().__init__()
        n_r, n_c = np.shape(X)
        if (len(rho), len(theta) + 1) != (n_r, n_c) or np.shape(rgba) != (n_r * n_c, 4):
            raise InputError(f"a mesh of {len(rho)} x {len(theta) + 1} vertices needs X, Y of that shape and "
                             f"rgba ({len(rho) * (len(theta) + 1)}, 4); got {np.shape(X)} and {np.shape(rgba)}")
        x = np.asarray(X, float).ravel() - centre[0]
        y = np.asarray(Y, float).ravel() - centre[1]
        tri = mesh_triangles(n_r, n_c)  # cell k's two triangles: k and n_cells + k, both from the vertex a = tri[k, 0]
        n_cells = len(tri) // 2
        a, b, d = tri[:, 0], tri[:, 1], tri[:, 2]
        x1, y1, x2, y2 = x[b] - x[a], y[b] - y[a], x[d] - x[a], y[d] - y[a]
        det = x1 * y2 - x2 * y1
        det[det == 0] = np.inf  # the triangles of no area at rho = 0 (never chosen: see _block)
        col = np.asarray(rgba, float)
        cb, cd = col[b] - col[a], col[d] - col[a]
        # each triangle's colour as rgba_a + g_x (x - x_a) + g_y (y - y_a): (g_x, g_y) one 32-byte item a triangle
        gx = (cb * y2[:, None] - cd * y1[:, None]) / det[:, None]
        gy = (cd * x1[:, None] - cb * x2[:, None]) / det[:, None]
        self._grad = np.ascontiguousarray(np.concatenate([gx, gy], axis=1), np.float32).view("V32").ravel()
        # each cell's vertex a (x_a, y_a), the normal (n_x, n_y) of its diagonal a-c pointing to its first
        # triangle's third vertex b, and rgba_a: one 32-byte item of float64 and one 16-byte item of float32
        ta, tb, tc = a[:n_cells], b[:n_cells], d[:n_cells]
        nx, ny = -(y[tc] - y[ta]), x[tc] - x[ta]
        flip = np.where(nx * (x[tb] - x[ta]) + ny * (y[tb] - y[ta]) >= 0, 1.0, -1.0)
        flip[: n_c - 1] = 0.0  # the cells at rho = 0 have their first triangle only (no side is < 0)
        self._cell = np.ascontiguousarray(np.stack([x[ta], y[ta], nx * flip, ny * flip], axis=1)).view("V32").ravel()
        self._base = np.ascontiguousarray(col[ta], np.float32).view("V16").ravel()
        # each cell's outer chord, between its vertices b = (i + 1, j) and c = (i + 1, j + 1), with its outward
        # normal: a point of the polar ring i beyond it lies in the cell (i + 1, j), or outside the mesh
        self._chord = np.ascontiguousarray(np.stack([x[tb], y[tb], y[tc] - y[tb], x[tb] - x[tc]], axis=1)).view("V32").ravel()
        half = 0.5 * np.max(np.diff(np.append(np.asarray(theta, float), theta[0] + 2 * np.pi)))
        self._cos_half = float(np.cos(half))  # a chord of ring k is nowhere nearer the centre than rho_k cos(half)
        self._n_cells = n_cells
        self._centre = centre
        self._rho = np.asarray(rho, float)
        self._angles = np.append(np.asarray(theta, float) - theta[0], 2 * np.pi)  # the closing angle last
        self._theta0 = float(theta[0])
        self._n_c = n_c
        self.set_zorder(1)  # that of the tripcolor mesh it stands for
        self.update(kwargs)

    def _colours(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """(len(py), len(px), 4) uint8 colours of the field at the data points (px[k], py[l]); 0 outside the disc."""
        dx, dy = px - self._centre[0], py - self._centre[1]
        r2 = dx[None, :] ** 2 + dy[:, None] ** 2
        inside = np.flatnonzero(r2 <= self._rho[-1] ** 2)
        out = np.zeros(r2.size, np.uint32)
        for k in range(0, len(inside), _BLOCK):  # blocks of pixels whose temporaries stay in the CPU's cache
            block = inside[k:k + _BLOCK]
            iy, ix = np.divmod(block, len(px))
            out[block] = self._block(dx[ix], dy[iy], r2.ravel()[block])
        return out.view(np.uint8).reshape(r2.shape + (4,))

    def _block(self, X: np.ndarray, Y: np.ndarray, r2: np.ndarray) -> np.ndarray:
        """The colours (packed RGBA, uint32) at the points (X, Y) from the centre, r2 = X^2 + Y^2: the point's
        polar cell by its radius and angle (``searchsorted``), moved out by a ring where the point lies beyond
        the cell's outer chord (the mesh's cells have straight sides: the chords inside the polar arcs), its
        triangle by the side of the cell's diagonal, the triangle's linear colour at the point."""
        n_c, n_r = self._n_c, len(self._rho)
        i = np.minimum(np.searchsorted(self._rho, np.sqrt(r2), side="right") - 1, n_r - 2)
        t = np.arctan2(Y, X)
        t -= self._theta0
        np.mod(t, 2 * np.pi, out=t)
        j = np.minimum(np.searchsorted(self._angles, t, side="right") - 1, n_c - 2)
        beyond = np.zeros(len(X), bool)  # beyond the mesh's outer chords: transparent
        near = np.flatnonzero(r2 > (self._rho[i + 1] * self._cos_half) ** 2)  # maybe beyond the cell's outer chord
        while len(near):
            xb, yb, ox, oy = np.take(self._chord, i[near] * (n_c - 1) + j[near]).view(np.float64).reshape(-1, 4).T
            near = near[(X[near] - xb) * ox + (Y[near] - yb) * oy > 0]
            last = i[near] == n_r - 2
            beyond[near[last]] = True
            near = near[~last]
            i[near] += 1
        cell = i * (n_c - 1) + j
        xa, ya, nx, ny = np.take(self._cell, cell).view(np.float64).reshape(-1, 4).T
        qx, qy = X - xa, Y - ya
        second = nx * qx + ny * qy < 0
        g = np.take(self._grad, cell + second * self._n_cells).view(np.float32).reshape(-1, 8)
        c = np.take(self._base, cell).view(np.float32).reshape(-1, 4)
        c += g[:, :4] * qx.astype(np.float32)[:, None]
        c += g[:, 4:] * qy.astype(np.float32)[:, None]
        c *= 255.0
        np.rint(c, out=c)
        np.clip(c, 0, 255, out=c)
        c[beyond] = 0.0
        return c.astype(np.uint8).view(np.uint32).ravel()

    def draw(self, renderer) -> None:
        if not self.get_visible():
            return
        ax = self.axes
        assert isinstance(ax, Axes)
        mag = renderer.get_image_magnification()
        box = ax.bbox
        x0, y0 = np.floor(box.x0), np.floor(box.y0)
        nx, ny = int(np.ceil((box.x1 - x0) * mag)), int(np.ceil((box.y1 - y0) * mag))
        if nx <= 0 or ny <= 0:
            return
        inv = ax.transData.inverted()
        if not inv.is_separable:  # pragma: no cover - the map panels' axes are linear
            raise InputError("PolarMeshField needs axes whose x and y map separately to the display")
        cx = x0 + (np.arange(nx) + 0.5) / mag  # pixel centres, display units
        cy = y0 + (np.arange(ny) + 0.5) / mag  # rows from the bottom, as draw_image takes them
        px = inv.transform(np.column_stack([cx, np.full(nx, cy[0])]))[:, 0]
        py = inv.transform(np.column_stack([np.full(ny, cx[0]), cy]))[:, 1]
        image = self._colours(px, py)
        gc = renderer.new_gc()
        gc.set_clip_rectangle(box)
        gc.set_alpha(self.get_alpha() if self.get_alpha() is not None else 1.0)
        renderer.draw_image(gc, x0, y0, image)
        gc.restore()
        self.stale = False

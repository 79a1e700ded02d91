"""Volume means and worst cases over the task workspace cylinder (the second Eq. (33)).

Phi = (1/V) int_W f dV, V = pi R^2 h, in cylinder coordinates about the workspace axis (x, y) = (0, -f):
dV = rho drho dtheta dz. Gauss-Legendre in rho on [0, R] (with the weight rho) and in z on [H, H + h],
the trapezoidal rule in theta (periodic, so spectrally accurate). The deflection is smooth over the
cylinder, so the rule converges fast: :func:`converged_rule` doubles the counts until the means stop
changing.

The rule itself is :func:`spr3pin.studies.workspace.cylinder_quadrature` (streamed over chunks there, for the
maps); here it is materialised as (points, weights) for the studies, with a doubling convergence check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..spr3.kinematics import cylinder_points
from ..spr3.params import Workspace
from .workspace import cylinder_quadrature


@dataclass(frozen=True)
class CylinderRule:
    """Quadrature nodes (M, 3) in {R} and weights (M,) that sum to 1 (so the mean is ``weights @ f``)."""

    points: np.ndarray
    weights: np.ndarray
    sizes: tuple[int, int, int]  # (n_rho, n_theta, n_z)

    def mean(self, values: np.ndarray) -> np.ndarray:
        """Volume mean of ``values`` (M, ...) over the cylinder, Eq. (33)."""
        return np.tensordot(self.weights, values, axes=(0, 0))


def cylinder_rule(ws: Workspace, n_rho: int = 8, n_theta: int = 16, n_z: int = 4) -> CylinderRule:
    """Tensor-product rule for (1/V) int_W f dV (Gauss-Legendre x trapezoid x Gauss-Legendre): the nodes
    and weights of :func:`spr3pin.studies.workspace.cylinder_quadrature`, materialised."""
    quad = cylinder_quadrature(ws, n_rho, n_theta, n_z)
    pts, w = quad.points()
    return CylinderRule(points=pts, weights=w, sizes=(n_rho, n_theta, n_z))


def converged_rule(
    ws: Workspace, f: Callable[[np.ndarray], np.ndarray], rtol: float = 1e-7, start: tuple[int, int, int] = (4, 8, 2), max_doublings: int = 4
) -> tuple[CylinderRule, np.ndarray, float]:
    """Double the node counts until the mean of ``f`` (a function of the (M, 3) nodes returning (M, k))
    changes by less than ``rtol`` relative to its largest component. Returns (rule, mean, last change)."""
    sizes = start
    rule = cylinder_rule(ws, *sizes)
    prev = rule.mean(f(rule.points))
    change = np.inf
    for _ in range(max_doublings):
        sizes = tuple(2 * s for s in sizes)
        nxt_rule = cylinder_rule(ws, *sizes)
        nxt = nxt_rule.mean(f(nxt_rule.points))
        scale = np.abs(nxt).max()
        change = float(np.abs(nxt - prev).max() / scale) if scale > 0 else 0.0
        rule, prev = nxt_rule, nxt
        if change < rtol:
            break
    return rule, prev, change


def cylinder_grid(ws: Workspace, n_rho: int = 7, n_theta: int = 24, n_z: int = 5) -> np.ndarray:
    """(M, 3) grid that includes the boundary (axis, lateral surface, both end discs), for worst cases."""
    rho = np.linspace(0.0, ws.R, n_rho)
    theta = np.linspace(0.0, 2 * np.pi, n_theta, endpoint=False)
    z = np.linspace(ws.H, ws.H + ws.h, n_z)
    R_, T_, Z_ = np.meshgrid(rho[1:], theta, z, indexing="ij")
    ring = cylinder_points(ws, R_.ravel(), T_.ravel(), Z_.ravel())
    axis = cylinder_points(ws, np.zeros_like(z), np.zeros_like(z), z)
    return np.concatenate([axis, ring])

"""Experiment design for the identification: which poses and load cases to measure.

Candidates: every pose of a grid over the task workspace (``spr3pin.studies.quadrature.cylinder_grid``) times every
load case (a wrench at P and an optional added limb mass, :mod:`spr3pin.studies.measurements`). In the
prior-scaled coordinates u = (theta - theta_0) / s of :mod:`spr3pin.studies.identify` the prior information is I and
a candidate i adds A_i^T A_i (A_i its scaled weighted Jacobian rows over the measured components), so after a
set S the Gauss-Newton posterior is F_S^-1, F_S = I + sum_{i in S} A_i^T A_i. Greedy selection (each candidate
at most once) of N candidates that minimise

* ``"variance"`` (default): sum_c g_c^T F^-1 g_c / g_c^T g_c, the posterior variances of the workspace means
  (second Eq. 33) of the gravity dy and dthx relative to their prior variances (g_c = s * dPhi_c/dtheta);
* ``"d-optimal"``: -ln det F (the volume of the posterior ellipsoid).

The design is linearised at the nominal parameters; it needs no measurement.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..registry import DeflectionModel
from ..spr3.params import Params
from .identify import Prior, measurement_jacobian, twist_jacobian
from .measurements import (
    ADDED_MASS_COLUMN,
    DEFAULT_SIGMA,
    TWIST_COLUMNS,
    WRENCH_COLUMNS,
    Measurements,
    default_sd,
)
from .parallel import SERIAL, Executor
from .quadrature import CylinderRule, cylinder_grid, cylinder_rule

__all__ = ["CRITERIA", "DEFAULT_LOADS", "TARGETS", "Design", "FloatArray", "LoadCase", "candidates", "design", "design_from", "parse_load", "target_gradients"]

FloatArray = npt.NDArray[np.float64]
#: The design targets: workspace means of the gravity dy and dthx (indices into the twist).
TARGETS = {"mean gravity dy": 1, "mean gravity dthx": 3}
CRITERIA = ("variance", "d-optimal")


@dataclass(frozen=True)
class LoadCase:
    """A load case of the design: a wrench at P (6,) in {R} (N, N m) and an added mass per limb (kg)."""

    wrench: tuple[float, float, float, float, float, float]
    added_mass: float = 0.0

    @property
    def label(self) -> str:
        parts = [f"{c}={v:g}" for c, v in zip(WRENCH_COLUMNS, self.wrench) if v != 0]
        if self.added_mass:
            parts.append(f"{ADDED_MASS_COLUMN}={self.added_mass:g}")
        return ",".join(parts) or "none"


def parse_load(text: str) -> LoadCase:
    """``fx=1000,mz=50`` or ``dm_L=20``: the keys fx fy fz mx my mz (N, N m) and dm_L (kg); others zero."""
    w = dict.fromkeys(WRENCH_COLUMNS, 0.0)
    dm = 0.0
    seen: set[str] = set()
    for item in text.split(","):
        if "=" not in item:
            raise InputError(f"a load case is KEY=VALUE[,KEY=VALUE...] with keys {', '.join(WRENCH_COLUMNS)}, {ADDED_MASS_COLUMN}; got {text!r}")
        key, val = (s.strip() for s in item.split("=", 1))
        if key in seen:
            raise InputError(f"load case {text!r}: {key} is given twice")
        seen.add(key)
        try:
            v = float(val)
        except ValueError:
            raise InputError(f"load case {text!r}: {key} is not a number: {val!r}") from None
        if not np.isfinite(v) or abs(v) > 1e12:
            raise InputError(f"load case {text!r}: {key} must be finite, of magnitude at most 1e+12 (SI units)")
        if key in w:
            w[key] = v
        elif key == ADDED_MASS_COLUMN:
            if v < 0:
                raise InputError(f"load case {text!r}: an added limb mass must be >= 0 kg")
            dm = v
        else:
            raise InputError(f"load case {text!r}: unknown key {key!r} (known: {', '.join(WRENCH_COLUMNS)}, {ADDED_MASS_COLUMN})")
    case = LoadCase(tuple(w.values()), dm)  # type: ignore[arg-type]
    if not any(case.wrench) and not dm:
        raise InputError(f"load case {text!r} applies no load")
    return case


#: Default load cases: 1 kN along each axis and 100 N m about each axis, at P.
DEFAULT_LOADS: tuple[LoadCase, ...] = tuple(
    LoadCase(cast(tuple[float, float, float, float, float, float], tuple(float(v) for v in np.eye(6)[k] * (1000.0 if k < 3 else 100.0))))
    for k in range(6)
)


def candidates(params: Params, loads: Sequence[LoadCase], poses: npt.ArrayLike | None = None,
               sigma: Sequence[float] = DEFAULT_SIGMA, grid: tuple[int, int, int] = (4, 8, 3)) -> Measurements:
    """Every pose (default: ``cylinder_grid`` over the workspace) times every load case, with empty values."""
    if not loads:
        raise InputError("no load case")
    r = cylinder_grid(params.workspace, *grid) if poses is None else np.asarray(poses, dtype=float).reshape(-1, 3)
    n = len(r) * len(loads)
    W = np.array([c.wrench for c in loads] * len(r), dtype=float)
    dm = np.array([c.added_mass for c in loads] * len(r), dtype=float)
    P = np.repeat(r, len(loads), axis=0)
    return Measurements(P, W, dm, np.full((n, 6), np.nan), np.tile(default_sd(sigma), (n, 1)), tuple(range(2, n + 2)))


def target_gradients(model: DeflectionModel, params: Params, prior: Prior, rule: CylinderRule | None = None,
                     executor: Executor = SERIAL) -> FloatArray:
    """(2, p) d Phi_c / d theta for the targets (:data:`TARGETS`), Phi_c the workspace mean of the gravity twist."""
    rule = rule or cylinder_rule(params.workspace)
    G = twist_jacobian(model, params, prior, prior.theta0, rule.points, None, executor=executor)
    mean = rule.mean(G)  # (6, p)
    return mean[list(TARGETS.values())]


@dataclass(frozen=True)
class Design:
    """The chosen rows ``plan`` (in the order chosen), their indices into the candidates, and the one-sigma
    of the targets before (prior) and after (expected posterior) measuring the plan, in SI units."""

    plan: Measurements
    chosen: tuple[int, ...]
    criterion: str
    prior_sd: FloatArray
    posterior_sd: FloatArray
    prior_parameter_sd: FloatArray
    posterior_parameter_sd: FloatArray
    names: tuple[str, ...] = ()  # the fitted parameters, in the order of the *_parameter_sd
    steps: FloatArray | None = None  # (n, t) the targets' expected one-sigma after each chosen row, in order
    targets: tuple[str, ...] = tuple(TARGETS)  # the targets' names, in the order of prior_sd/posterior_sd


def design(model: DeflectionModel, params: Params, prior: Prior, cands: Measurements, n: int, *,
           measured: Sequence[str] = TWIST_COLUMNS, criterion: str = "variance", rule: CylinderRule | None = None,
           executor: Executor = SERIAL) -> Design:
    """Greedy choice of ``n`` candidates (module docstring); the candidates' finite-difference Jacobian (a
    model without exact derivatives) on ``executor``."""
    H = measurement_jacobian(model, params, prior, prior.theta0, cands, executor=executor)  # (C, 6, p)
    return design_from(H, target_gradients(model, params, prior, rule, executor), prior, cands, n, measured=measured,
                       criterion=criterion)


def design_from(H: FloatArray, gradients: FloatArray, prior: Prior, cands: Measurements, n: int, *,
                measured: Sequence[str] = TWIST_COLUMNS, criterion: str = "variance",
                targets: Sequence[str] = tuple(TARGETS)) -> Design:
    """The greedy choice of the module docstring from the candidates' Jacobian ``H`` (C, 6, p) = d h / d theta and
    the targets' ``gradients`` (t, p) = d Phi_c / d theta (named ``targets``), for any forward model."""
    if len(targets) != len(gradients):
        raise InputError(f"{len(gradients)} target gradients for {len(targets)} target names")
    if criterion not in CRITERIA:
        raise InputError(f"unknown design criterion {criterion!r} (known: {', '.join(CRITERIA)})")
    if not 1 <= n <= cands.size:
        raise InputError(f"the design size must be between 1 and the {cands.size} candidates; got {n}")
    bad = [c for c in measured if c not in TWIST_COLUMNS]
    if bad or not measured:
        raise InputError(f"measured components are among {', '.join(TWIST_COLUMNS)}; got {', '.join(measured) or 'none'}")
    cols = [TWIST_COLUMNS.index(c) for c in measured]
    A = (H / cands.sd[..., None])[:, cols] * prior.sd  # (C, k, p) scaled
    info = np.einsum("cki,ckj->cij", A, A)
    g = gradients * prior.sd  # (t, p) scaled
    gn = np.sum(g * g, axis=1)
    F = np.eye(prior.size)
    chosen: list[int] = []
    steps: list[FloatArray] = []
    free = np.ones(cands.size, dtype=bool)
    for _ in range(n):
        Fc = F[None] + info
        if criterion == "variance":
            X = np.linalg.solve(Fc, np.broadcast_to(g.T, (len(Fc), *g.T.shape)))
            score = np.sum(X * g.T[None], axis=1) @ (1 / gn)
        else:
            score = -np.linalg.slogdet(Fc)[1]
        score = np.where(free, score, np.inf)
        best = int(np.argmin(score))
        chosen.append(best)
        free[best] = False
        F = F + info[best]
        steps.append(np.sqrt(np.einsum("ci,ij,cj->c", g, np.linalg.inv(F), g)))
    Finv = np.linalg.inv(F)
    post = np.sqrt(np.einsum("ci,ij,cj->c", g, Finv, g))
    plan = cands.take(chosen)
    plan = Measurements(plan.poses, plan.wrenches, plan.added_mass, plan.values, plan.sd, tuple(range(2, n + 2)), plan.axes, plan.rpy)
    return Design(plan=plan, chosen=tuple(chosen), criterion=criterion, prior_sd=np.sqrt(gn), posterior_sd=post,
                  prior_parameter_sd=prior.sd.copy(), posterior_parameter_sd=prior.sd * np.sqrt(np.diag(Finv)),
                  names=prior.names, steps=np.array(steps), targets=tuple(targets))

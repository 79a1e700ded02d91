"""Elastostatic identification: fit compliances to measured deflections of P, with a Gaussian prior.

Parameters. Each fitted parameter p_k (a :mod:`spr3pin.spr3.paramspace` name, e.g. ``compliance.c_motor``)
is fitted in its log, theta_k = ln |p_k| (the sign of the nominal value is kept), with the Gaussian prior
theta_k ~ N(ln |p_k,0|, s_k^2): s_k = 0.3 is "30 % one-sigma" (first order). Everything else stays at
the values of the given parameter set.

Measurement model. Row i has the commanded pose r_i, the wrench w_i at P and the added limb mass dm_i
(:mod:`spr3pin.studies.measurements`); its predicted value is

    h_i(theta) = t(p(theta) with m_L + dm_i; r_i, w_i) - t(p(theta); r_i, 0),

the total twist of the deflection model (``spr3pin.registry``: gravity plus wrench) loaded minus unloaded,
so the weight of the machine cancels unless dm_i != 0. With noise sigma_ij the fit minimises

    chi2(theta) + |(theta - theta_0) / s|^2,   chi2 = sum over measured (i, j) of ((y_ij - h_ij) / sigma_ij)^2

(``scipy.optimize.least_squares``, the maximum a posteriori estimate). Jacobian: exact for the closed
forms of the registry (``paper``, ``completed``: ``spr3pin.studies.sensitivity.twist_derivatives``, their linear
structure in the compliances and masses) and batched central differences for any other model (one batched model call per parameter and
side, all rows at once); both are checked against finite differences in the tests.

Posterior (Gauss-Newton with the prior): with A the weighted data Jacobian d((h - y)/sigma)/d theta,
Sigma = (A^T A + diag(1/s^2))^-1. In the prior-scaled Jacobian A_s = A diag(s), with singular values
sv_k, the fit uses p_eff = sum sv_k^2 / (1 + sv_k^2) effective parameters, and chi2 at the estimate has
expectation n - p_eff (n measured values) when the truth is drawn from the prior: dof = n - p_eff.

Predictions: the gravity twist t(p; r, 0) with one-sigma bands sqrt(diag(G Sigma G^T)), G = dt/dtheta
(linearised; the prior band uses diag(s^2) for Sigma).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InputError, Spr3pinError
from ..registry import (
    DecomposedModel,
    DeflectionModel,
    decomposed_names,
    get_decomposed,
    get_model,
)
from ..spr3.params import Params, dumps
from ..spr3.paramspace import get_value, scalar_names, with_values
from .measurements import TWIST_COLUMNS, Measurements
from .parallel import SERIAL, Executor
from .quadrature import cylinder_grid
from .sensitivity import GROUP_OF, twist_derivatives

__all__ = ["DEFAULT_PRIOR_REL", "FD_STEP", "NOT_FITTED_BY_DEFAULT", "Fit", "FloatArray", "Prediction", "Prior", "band", "default_fit_names", "exact_form", "fit", "fitted_params_toml", "has_analytic_derivatives", "loaded_states", "make_prior", "map_fit", "measurement_jacobian", "parse_prior", "posterior_covariance", "predict_gravity", "predict_measurements", "right_singular", "twist_jacobian", "unused_parameters", "worst_residuals"]

FloatArray = npt.NDArray[np.float64]

#: Default one-sigma of the prior on ln p (0.3: "30 %").
DEFAULT_PRIOR_REL = 0.30
#: Compliance parameters that are not fitted by default: material and geometric data of the P joint
#: (L0, EA, lead) and the couplings (signed; name them in ``--fit`` to fit them).
NOT_FITTED_BY_DEFAULT = ("compliance.L0", "compliance.EA", "compliance.lead", "compliance.c_y4z4_lbody_min",
                         "compliance.c_y4z4_lbody_max")
#: Relative central-difference step in theta (= ln |p|) for models without analytic derivatives.
FD_STEP = 1e-5


def default_fit_names(params: Params, model: DeflectionModel | None = None) -> list[str]:
    """Every compliance coefficient of Tables 2-5 with a non-zero value, without the couplings (the S-joint
    off-diagonal entries and c_y4z4,L_body) and without L0, EA and the lead; with ``model``, only those
    the model uses (:func:`unused_parameters`)."""
    out = []
    for name in scalar_names(params, ("compliance",)):
        if name in NOT_FITTED_BY_DEFAULT:
            continue
        if name.startswith("compliance.s_joint.") and name[-2] != name[-1]:
            continue
        if float(get_value(params, name)) != 0.0:
            out.append(name)
    if model is not None:
        unused = set(unused_parameters(model, params, out))
        out = [n for n in out if n not in unused]
    return out


def unused_parameters(model: DeflectionModel, params: Params, names: Sequence[str], rtol: float = 1e-9) -> list[str]:
    """The ``names`` that change neither the gravity twist nor the twist under a generic wrench at P at a few
    workspace poses: |d t / d ln p| <= ``rtol`` times the largest (e.g. the S joint's x4 x4 entry,
    ``compliance.s_joint.3.xx``, which Eq. 25 drops)."""
    prior = Prior(tuple(names), np.array([float(get_value(params, n)) for n in names]), np.ones(len(names)))
    poses = cylinder_grid(params.workspace, 2, 3, 2)
    wrench = np.array([300.0, -200.0, 100.0, 30.0, 20.0, -10.0])
    J = np.concatenate([twist_jacobian(model, params, prior, prior.theta0, poses, w) for w in (None, wrench)])
    col = np.abs(J).reshape(-1, len(names)).max(axis=0)
    return [n for n, c in zip(names, col) if c <= rtol * col.max()]


@dataclass(frozen=True)
class Prior:
    """Fitted parameters ``names`` with nominal values ``nominal`` (p,) and one-sigma ``sd`` (p,) of ln |p|."""

    names: tuple[str, ...]
    nominal: FloatArray
    sd: FloatArray

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def theta0(self) -> FloatArray:
        return np.log(np.abs(self.nominal))

    def values(self, theta: npt.ArrayLike) -> FloatArray:
        """Parameter values p = sign(p_0) exp(theta)."""
        return np.sign(self.nominal) * np.exp(np.asarray(theta, dtype=float))

    def params(self, base: Params, theta: npt.ArrayLike) -> Params:
        """``base`` with the fitted parameters at ``theta`` (validated)."""
        return with_values(base, self.names, [float(v) for v in self.values(theta)], what="parameter point")


def parse_prior(text: str) -> tuple[str, float]:
    """``NAME=REL``: ``compliance.c_motor=10%`` or ``compliance.c_motor=0.1`` (one-sigma of ln p)."""
    if "=" not in text:
        raise InputError(f"a prior is NAME=REL (e.g. compliance.c_motor=10%); got {text!r}")
    name, spec = (s.strip() for s in text.split("=", 1))
    try:
        rel = float(spec[:-1]) / 100 if spec.endswith("%") else float(spec)
    except ValueError:
        raise InputError(f"bad prior width for {name}: {spec!r} (a number or a percentage)") from None
    if not (rel > 0 and np.isfinite(rel)):
        raise InputError(f"the prior width of {name} must be finite and > 0; got {spec!r}")
    return name, rel


def make_prior(params: Params, names: Sequence[str], widths: Mapping[str, float] | None = None,
               default: float = DEFAULT_PRIOR_REL) -> Prior:
    """The prior of the fitted ``names``: nominal values from ``params``, one-sigma ``widths[name]`` or ``default``."""
    widths = dict(widths or {})
    names = list(dict.fromkeys(names))
    if not names:
        raise InputError("no parameter to fit")
    for name in widths:
        if name not in names:
            raise InputError(f"a prior is given for {name}, which is not fitted (add it to --fit)")
    nominal = []
    for name in names:
        v = get_value(params, name)
        if isinstance(v, str):
            raise InputError(f"{name} is a reading (a named option), not a number: it cannot be fitted")
        if float(v) == 0.0:
            raise InputError(f"{name} is 0: a parameter is fitted in ln |p|, so its nominal value must be non-zero")
        nominal.append(float(v))
    return Prior(tuple(names), np.array(nominal), np.array([widths.get(n, default) for n in names], dtype=float))


# ------------------------------------------------------------------------------------ forward model


def loaded_states(params: Params, meas: Measurements) -> list[tuple[npt.NDArray[np.intp], Params]]:
    """(rows, parameter set of the loaded state) per distinct added limb mass."""
    out: list[tuple[npt.NDArray[np.intp], Params]] = []
    for dm in np.unique(meas.added_mass):
        rows = np.flatnonzero(meas.added_mass == dm)
        p = params if dm == 0 else with_values(params, ["mass.m_L"], [params.mass.m_L + float(dm)], what="added limb mass")
        out.append((rows, p))
    return out


def predict_measurements(model: DeflectionModel, params: Params, meas: Measurements) -> FloatArray:
    """(N, 6) predicted loaded-minus-unloaded twists h(p) of the rows of ``meas``."""
    out = -np.asarray(model(params, meas.poses, None), dtype=float)
    for rows, p in loaded_states(params, meas):
        out[rows] += np.asarray(model(p, meas.poses[rows], meas.wrenches[rows]), dtype=float)
    return out


def exact_form(model: DeflectionModel) -> DecomposedModel | None:
    """The registered closed form with the decomposition whose total twist ``model`` is (``paper``,
    ``completed``), for the exact derivatives; None for any other model."""
    for name in decomposed_names():
        if get_model(name) is model:
            return get_decomposed(name)
    return None


def has_analytic_derivatives(model: DeflectionModel, names: Sequence[str]) -> bool:
    """True if the exact derivatives of :mod:`spr3pin.studies.sensitivity` apply (a closed form of the registry,
    compliances and masses)."""
    return exact_form(model) is not None and all(n in GROUP_OF for n in names)


def _model_task(item: tuple[DeflectionModel, Params, FloatArray, FloatArray | None]) -> FloatArray:
    """One side of one finite-difference column: the model's total twist at a shifted parameter set."""
    model, params, poses, wrench = item
    return np.asarray(model(params, poses, wrench), dtype=float)


def twist_jacobian(model: DeflectionModel, params: Params, prior: Prior, theta: FloatArray, poses: FloatArray,
                   wrench: FloatArray | None, *, method: str = "auto", executor: Executor = SERIAL) -> FloatArray:
    """(N, 6, p) d t / d theta of the model's total twist at ``params`` (which already hold ``theta``).
    ``method``: ``"analytic"`` (closed form), ``"fd"`` (batched central differences) or ``"auto"``.
    ``executor``: where the 2p model calls of the differences run (one call per item, in the order of the
    columns, the differences taken here: the same bits whatever the executor); the exact Jacobian is one call."""
    if method == "auto":
        method = "analytic" if has_analytic_derivatives(model, prior.names) else "fd"
    values = prior.values(theta)
    if method == "analytic":
        form = exact_form(model)
        if form is None or not has_analytic_derivatives(model, prior.names):
            raise InputError("analytic derivatives exist for the closed forms' compliances and masses only")
        der = twist_derivatives(params, poses, wrench, d=form(params, poses, wrench))
        return np.stack([der[n] * v for n, v in zip(prior.names, values)], axis=-1)
    if method != "fd":
        raise InputError(f"unknown Jacobian method {method!r}")
    items = []
    for k in range(prior.size):
        for s in (1.0, -1.0):
            th = np.array(theta, dtype=float)
            th[k] += s * FD_STEP
            items.append((model, _with_fitted_shift(params, prior, th, k), poses, wrench))
    side = executor.map(_model_task, items, desc="Jacobian columns")
    return np.stack([(side[2 * k] - side[2 * k + 1]) / (2 * FD_STEP) for k in range(prior.size)], axis=-1)


def _with_fitted_shift(params: Params, prior: Prior, theta: FloatArray, k: int) -> Params:
    return with_values(params, [prior.names[k]], [float(prior.values(theta)[k])], what="finite-difference step")


def measurement_jacobian(model: DeflectionModel, params: Params, prior: Prior, theta: FloatArray, meas: Measurements,
                         *, method: str = "auto", executor: Executor = SERIAL) -> FloatArray:
    """(N, 6, p) d h / d theta of the rows' loaded-minus-unloaded twists (the columns on ``executor``)."""
    out = -twist_jacobian(model, params, prior, theta, meas.poses, None, method=method, executor=executor)
    for rows, p in loaded_states(params, meas):
        out[rows] += twist_jacobian(model, p, prior, theta, meas.poses[rows], meas.wrenches[rows], method=method,
                                    executor=executor)
    return out


# ---------------------------------------------------------------------------------------------- fit


@dataclass(frozen=True)
class Fit:
    """The maximum a posteriori estimate and its Gauss-Newton posterior.

    ``theta`` (p,) ln |p| at the estimate, ``params`` the complete fitted parameter set, ``covariance``
    (p, p) of theta, ``predicted`` (N, 6) h at the estimate, ``normalized`` (N, 6) (y - h) / sigma (NaN
    where not measured), ``scaled_jacobian`` (n, p) A diag(s) over the n measured values,
    ``singular_values`` of it (descending)."""

    prior: Prior
    theta: FloatArray
    params: Any  # the fitted parameter set: Params (the 3-SPR) or a machine from files
    covariance: FloatArray
    predicted: FloatArray
    normalized: FloatArray
    scaled_jacobian: FloatArray
    singular_values: FloatArray
    nfev: int
    symbols: tuple[tuple[str, float], ...] = ()  # named coefficients for the identifiability report

    @property
    def values(self) -> FloatArray:
        return self.prior.values(self.theta)

    @property
    def sd(self) -> FloatArray:
        """(p,) posterior one-sigma of ln |p| (relative one-sigma of p)."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def shift(self) -> FloatArray:
        """(p,) (theta - theta_0) / s: how far the data moved each parameter, in prior sigmas."""
        return (self.theta - self.prior.theta0) / self.prior.sd

    @property
    def n_values(self) -> int:
        return int(np.isfinite(self.normalized).sum())

    @property
    def chi2(self) -> float:
        return float(np.nansum(self.normalized**2))

    @property
    def effective_parameters(self) -> float:
        s2 = self.singular_values**2
        return float(np.sum(s2 / (1 + s2)))

    @property
    def dof(self) -> float:
        return self.n_values - self.effective_parameters


def right_singular(A: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values (descending) and right singular vectors (columns) of a tall ``A`` from the
    eigen-decomposition of A^T A (p x p: fast; singular values below ~1e-8 of the largest are round-off)."""
    w, V = np.linalg.eigh(A.T @ A)
    order = np.argsort(w)[::-1]
    return np.sqrt(np.maximum(w[order], 0.0)), V[:, order]


def posterior_covariance(A: FloatArray, prior_sd: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(A_s, Sigma_theta, sv) of the Gauss-Newton posterior with the prior (module docstring): ``A`` (n, p) the
    Jacobian of the weighted residuals, A_s = A diag(s), sv its singular values and
    Sigma_theta = (A^T A + diag(1/s^2))^-1."""
    As = A * prior_sd
    sv, V = right_singular(As)
    # Sigma = diag(s) (As^T As + I)^-1 diag(s) = diag(s) V diag(1 / (1 + sv^2)) V^T diag(s).
    cov = (prior_sd[:, None] * V) @ np.diag(1 / (1 + sv**2)) @ (V.T * prior_sd[None, :])
    return As, cov, sv


def fit(model: DeflectionModel, base: Params, prior: Prior, meas: Measurements, *, jacobian: str = "auto",
        executor: Executor = SERIAL) -> Fit:
    """Maximum a posteriori fit of ``prior.names`` to ``meas`` (module docstring); the finite-difference
    Jacobian's model calls on ``executor``."""
    cache: dict[bytes, Params] = {}

    def at(theta: FloatArray) -> Params:
        key = np.asarray(theta, dtype=float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = prior.params(base, theta)
        return cache[key]

    return map_fit(prior, meas, lambda th: predict_measurements(model, at(th), meas),
                   lambda th: measurement_jacobian(model, at(th), prior, th, meas, method=jacobian, executor=executor), at,
                   symbols=(("(lead/2π)²", (base.compliance.lead / (2 * np.pi)) ** 2),))  # c_motor's weight in Eq. (32)


def map_fit(prior: Prior, meas: Measurements, predict: Callable[[FloatArray], FloatArray],
            jacobian: Callable[[FloatArray], FloatArray], at: Callable[[FloatArray], Any], *,
            symbols: tuple[tuple[str, float], ...] = ()) -> Fit:
    """The maximum a posteriori fit and its posterior (module docstring) for any forward model: ``predict(theta)``
    (N, 6) the rows' predicted values h, ``jacobian(theta)`` (N, 6, p) d h / d theta, ``at(theta)`` the fitted
    parameter set (a :class:`Params`, a machine, ...) kept in :attr:`Fit.params`; ``symbols`` name coefficients
    for the identifiability report."""
    from scipy.optimize import least_squares  # SciPy only when fitting (the CLI's parser reads this module's defaults)

    mask = meas.measured
    if not mask.any():
        raise InputError("no finite measurement to fit")
    theta0 = prior.theta0

    def fun(theta: FloatArray) -> FloatArray:
        h = predict(theta)
        return np.concatenate([((h - meas.values) / meas.sd)[mask], (theta - theta0) / prior.sd])

    def jac(theta: FloatArray) -> FloatArray:
        H = jacobian(theta)
        return np.concatenate([(H / meas.sd[..., None])[mask], np.diag(1 / prior.sd)])

    try:
        res = least_squares(fun, theta0, jac=jac, method="trf", x_scale=prior.sd, xtol=1e-12, ftol=1e-12, gtol=1e-12,
                            max_nfev=200)
    except Spr3pinError as exc:
        raise InputError(f"the fit left the valid parameter region ({exc}); fit fewer parameters or narrow the priors") from None
    theta = np.asarray(res.x, dtype=float)
    H = jacobian(theta)
    As, cov, sv = posterior_covariance((H / meas.sd[..., None])[mask], prior.sd)
    predicted = predict(theta)
    normalized = np.where(mask, (meas.values - predicted) / meas.sd, np.nan)
    return Fit(prior=prior, theta=theta, params=at(theta), covariance=cov, predicted=predicted, normalized=normalized,
               scaled_jacobian=As, singular_values=sv, nfev=int(res.nfev), symbols=symbols)


def worst_residuals(f: Fit, meas: Measurements, k: int = 5) -> list[dict[str, object]]:
    """The ``k`` largest |normalized residuals|: file line, component, measured, predicted, sigma, z."""
    z = np.where(np.isfinite(f.normalized), np.abs(f.normalized), -1.0)
    order = np.argsort(z, axis=None)[::-1][:k]
    out = []
    for flat in order:
        i, j = np.unravel_index(flat, z.shape)
        if z[i, j] < 0:
            break
        out.append({"line": meas.lines[i], "component": TWIST_COLUMNS[j], "measured": float(meas.values[i, j]),
                    "predicted": float(f.predicted[i, j]), "sd": float(meas.sd[i, j]), "z": float(f.normalized[i, j])})
    return out


# -------------------------------------------------------------------------------------- predictions


@dataclass(frozen=True)
class Prediction:
    """Gravity twists (M, 6) at ``poses`` (M, 3) with the posterior and the prior one-sigma bands (M, 6),
    and the Jacobian (M, 6, p) d t_G / d theta at the estimate."""

    poses: FloatArray
    gravity: FloatArray
    sd: FloatArray
    prior_sd: FloatArray
    jacobian: FloatArray


def band(jacobian: FloatArray, covariance: FloatArray) -> FloatArray:
    """One-sigma of J theta for a Gaussian theta: sqrt(diag(J Sigma J^T)) over the last axis of ``jacobian``."""
    return np.sqrt(np.maximum(np.einsum("...k,kl,...l->...", jacobian, covariance, jacobian), 0.0))


def predict_gravity(model: DeflectionModel, f: Fit, poses: npt.ArrayLike, *, jacobian: str = "auto",
                    executor: Executor = SERIAL) -> Prediction:
    """The gravity twist (the machine's own weight, no external wrench) at ``poses`` with bands."""
    r = np.asarray(poses, dtype=float).reshape(-1, 3)
    g = np.asarray(model(f.params, r, None), dtype=float)
    G = twist_jacobian(model, f.params, f.prior, f.theta, r, None, method=jacobian, executor=executor)
    return Prediction(poses=r, gravity=g, sd=band(G, f.covariance), prior_sd=band(G, np.diag(f.prior.sd**2)), jacobian=G)


def fitted_params_toml(f: Fit, source: str, model_name: str) -> str:
    """The complete fitted parameter set as TOML, with a comment naming where it came from."""
    head = [f"# Fitted by `spr3pin identify` (model {model_name}) from {source}:",
            f"# chi2/dof = {f.chi2:.4g}/{f.dof:.4g}; fitted (posterior one-sigma of ln p; of the scale itself for form.*):"]
    head += [f"#   {n} = {v:.6g} ({s:.3g})" for n, v, s in zip(f.prior.names, f.values, f.sd)]
    return "\n".join(head) + "\n" + dumps(f.params)

"""The gravity band a planned experiment can reach, before it is measured: the Cramér-Rao bound with the prior
(docs/identify.md, "What 20 kg per limb can and cannot calibrate").

For a plan of rows (poses, wrenches, added masses, noise sigma_ij; no values needed), linearised at the prior's
nominal point theta_0, the Gauss-Newton posterior of :func:`spr3pin.studies.identify.map_fit` is

    Sigma_theta = (A^T A + diag(1/s^2))^-1,   A_ij = (d h_ij / d theta) / sigma_ij,

and the one-sigma band of the gravity twist at a pose r is sqrt(diag(G Sigma_theta G^T)), G = d t(r; 0) / d theta
(the model-form scales among theta where named): the smallest band any unbiased estimator with this prior reaches
from these rows (the Bayesian Cramér-Rao bound), reached by the fit when the model is right and the noise Gaussian.
Because the rows' noise enters only through A, the bound tells which experiment can calibrate a component to a
given accuracy: an added mass dm's rows carry the limbs' self-weight paths scaled by dm / m_L, so their information
grows as dm^2 and as the number of rows.

:func:`band_breakdown` says what a component's band rests on: per parameter, the posterior over the prior width
and the band's variance that knowing the parameter exactly would remove (Sigma conditioned on theta_k:
Sigma - Sigma e_k e_k^T Sigma / Sigma_kk; for a group K, :func:`removed_variance`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..spr3.params import Params
from .identify import Prior, band, posterior_covariance
from .measurements import Measurements
from .model_form import FormPoint, form_jacobian, form_measurement_jacobian, form_twist, point_at

__all__ = ["Bound", "ParameterShare", "band_breakdown", "gravity_bound", "removed_variance"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Bound:
    """The nominal gravity twist ``gravity`` (N, 6) at the poses, its expected posterior one-sigma ``sd`` after the
    plan and its prior one-sigma ``prior_sd`` (SI), the expected posterior ``covariance`` of theta and the
    gravity Jacobian ``jacobian`` (N, 6, p)."""

    gravity: FloatArray
    sd: FloatArray
    prior_sd: FloatArray
    covariance: FloatArray
    jacobian: FloatArray

    @property
    def relative(self) -> FloatArray:
        """(N, 6) sd / |gravity|."""
        return self.sd / np.abs(self.gravity)


def gravity_bound(base: Params, prior: Prior, plan: Measurements, poses: npt.ArrayLike) -> Bound:
    """The bound of the module docstring for the completed model with ``prior`` (parameters and ``form.*`` scales,
    :func:`spr3pin.studies.model_form.form_prior`) and the rows of ``plan`` (every component measured, with
    ``plan.sd``), at ``poses`` (N, 3)."""
    r = np.asarray(poses, dtype=float).reshape(-1, 3)
    point: FormPoint = point_at(base, prior, prior.theta0)
    H = form_measurement_jacobian(point, prior, prior.theta0, plan)
    _, cov, _ = posterior_covariance((H / plan.sd[..., None]).reshape(-1, prior.size), prior.sd)
    G = form_jacobian(point, prior, prior.theta0, r, None)
    return Bound(gravity=form_twist(point.params, point.scales, r, None), sd=band(G, cov),
                 prior_sd=band(G, np.diag(prior.sd**2)), covariance=cov, jacobian=G)


@dataclass(frozen=True)
class ParameterShare:
    """One parameter's part in a band: its posterior over prior one-sigma, and the band's relative one-sigma that
    knowing it exactly would remove (sqrt of the variance removed, relative to the twist)."""

    name: str
    posterior_over_prior: float
    removed: float


def removed_variance(covariance: FloatArray, gradient: FloatArray, known: Sequence[int]) -> float:
    """The variance of g^T theta that knowing theta_k (k in ``known``) exactly removes:
    g^T Sigma_{:,K} Sigma_KK^-1 Sigma_{K,:} g."""
    k = list(known)
    c = covariance[:, k].T @ np.asarray(gradient, dtype=float)
    return float(c @ np.linalg.solve(covariance[np.ix_(k, k)], c))


def band_breakdown(covariance: FloatArray, gradient: FloatArray, value: float, prior: Prior) -> list[ParameterShare]:
    """The parameters' shares (module docstring) in the band of one quantity with gradient ``gradient`` (p,) and
    value ``value``, largest first."""
    out = [ParameterShare(name, float(np.sqrt(covariance[k, k]) / prior.sd[k]),
                          float(np.sqrt(max(removed_variance(covariance, gradient, [k]), 0.0)) / abs(value)))
           for k, name in enumerate(prior.names)]
    return sorted(out, key=lambda s: -s.removed)

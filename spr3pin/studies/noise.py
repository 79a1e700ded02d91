"""The noise scale of an identification estimated from its residuals (``identify --sigma auto``).

With the translations' and the rotations' one-sigma sigma_T, sigma_R unknown (a file without ``sd_*`` columns),
the fit starts from the default sigmas and estimates each from its own residuals at the estimate:

    sigma_K^2 = sigma_K,0^2 chi2_K / dof_K,   dof_K = n_K - p_eff n_K / n   (K = T, R)

with chi2_K the sum of the squared normalised residuals of the n_K measured values of kind K and p_eff the
fit's effective parameters (:class:`spr3pin.studies.identify.Fit`; the fit's dof shared in proportion to the
values). The fit depends on the sigmas (the prior weighs against the data), so fit and estimate alternate until
the sigmas change by less than 1e-3 (a few rounds). For Gaussian noise chi2_K / sigma_K^2 is chi-square with
dof_K degrees of freedom, so the estimate's relative one-sigma is 1 / sqrt(2 dof_K). The posterior is then the one
of the estimated sigmas (the covariance is not scaled afterwards).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .identify import Fit
from .measurements import DEFAULT_SIGMA, Measurements, default_sd

__all__ = ["NoiseEstimate", "fit_with_noise", "uses_default_sd"]

_KINDS = (slice(0, 3), slice(3, 6))


@dataclass(frozen=True)
class NoiseEstimate:
    """Estimated one-sigma noise of translations and rotations (m, rad), the relative one-sigma of each
    estimate, the dof of each and the number of rounds."""

    sigma: tuple[float, float]
    rel_sd: tuple[float, float]
    dof: tuple[float, float]
    rounds: int


def uses_default_sd(meas: Measurements, sigma: tuple[float, float] | list[float] = DEFAULT_SIGMA) -> bool:
    """True if every row's noise is the default of ``sigma`` (the file had no ``sd_*`` value)."""
    return bool(np.all(meas.sd == default_sd(sigma)[None, :]))


def fit_with_noise(fit: Callable[[Measurements], Fit], meas: Measurements, *, max_rounds: int = 20,
                   tol: float = 1e-3) -> tuple[Fit, Measurements, NoiseEstimate]:
    """Alternate ``fit(measurements)`` and the estimate of the module docstring, starting from ``meas.sd``;
    returns the last fit, the measurements with the estimated sigmas and the estimate."""
    mask = meas.measured
    n = int(mask.sum())
    m = meas
    rounds = 0
    for _ in range(max_rounds):
        rounds += 1
        f = fit(m)
        z2 = np.where(mask, f.normalized, 0.0) ** 2
        scale, dofs = [], []
        for sl in _KINDS:
            nk = int(mask[:, sl].sum())
            dof = nk - f.effective_parameters * nk / n
            if nk == 0:
                scale.append(1.0)
                dofs.append(0.0)
                continue
            if dof <= 0:
                raise InputError("--sigma auto: too few measured values to estimate the noise (no degree of freedom left)")
            scale.append(float(np.sqrt(z2[:, sl].sum() / dof)))
            dofs.append(dof)
        if min(s for s in scale) <= 0:
            raise InputError("--sigma auto: the residuals are zero (the data fit exactly): the noise cannot be estimated")
        sd = m.sd.copy()
        for sl, s in zip(_KINDS, scale):
            sd[:, sl] *= s
        m = Measurements(m.poses, m.wrenches, m.added_mass, m.values, sd, m.lines, m.axes)
        if max(abs(s - 1.0) for s in scale) < tol:
            break
    f = fit(m)
    sig = tuple(float(m.sd[0, sl][0]) for sl in _KINDS)
    rel = tuple(float(1 / np.sqrt(2 * d)) if d > 0 else float("nan") for d in dofs)
    return f, m, NoiseEstimate(sigma=(sig[0], sig[1]), rel_sd=(rel[0], rel[1]), dof=(dofs[0], dofs[1]), rounds=rounds)

"""What a set of measurements can tell about the fitted parameters: the identifiability report of a fit.

With A_s = A diag(s) the prior-scaled weighted Jacobian of the fit (:mod:`spr3pin.studies.identify`; column k is
d((h - y)/sigma)/d theta_k times the prior one-sigma s_k of theta_k = ln |p_k|) and its SVD
A_s = U diag(sv) V^T:

* a right singular vector v with sv >= 1 is a combination sum_k v_k (theta_k - theta_0k) / s_k that the
  data pin down better than the prior (its posterior one-sigma is 1 / sqrt(1 + sv^2) prior sigmas);
  sv < 1: the prior still dominates; sv ~ 0: the data cannot see the combination at all.
* **tied** parameters have parallel columns of the linear-parameter Jacobian dh/dp (cosine > 1 - 1e-9):
  the data see only the weighted sum sum_k a_k p_k, with a_k from the column ratios, whatever the poses
  and wrenches. Loads at P see the five axial compliances of the P and R joints and the limb body
  (c_bearing + c_nut + (lead / 2 pi)^2 c_motor + c_z4z4,L_body + c_z5z5,R, the constant part of Eq. 32's
  axial sum) only as their sum, and c_y4y4,P with c_y5y5,R only as theirs.
* **unseen** parameters: the data shrink the prior one-sigma by less than ``unseen_ratio`` (5 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .identify import Fit, right_singular

__all__ = ["PARALLEL_TOL", "Combination", "FloatArray", "Identifiability", "TiedGroup", "describe", "identifiability", "short", "tied_groups"]

FloatArray = npt.NDArray[np.float64]
PARALLEL_TOL = 1e-9


def short(name: str) -> str:
    """``compliance.c_motor`` -> ``c_motor`` (the section is implied for compliances)."""
    return name.removeprefix("compliance.")


@dataclass(frozen=True)
class Combination:
    """A right singular vector: ``weights`` over the fitted names (unit norm, in prior sigmas of ln p),
    its singular value, the posterior one-sigma of the combination in prior sigmas, and a description."""

    singular_value: float
    weights: dict[str, float]
    posterior_sd: float
    description: str


@dataclass(frozen=True)
class TiedGroup:
    """Parameters seen only through sum_k coefficients[k] * p_k (coefficients relative to the first);
    ``symbols`` maps a coefficient's text to the value it stands for (e.g. ``(lead/2pi)^2``)."""

    names: tuple[str, ...]
    coefficients: tuple[float, ...]
    symbols: tuple[tuple[str, float], ...] = ()

    def _coefficient(self, c: float) -> str:
        if abs(c - 1) < 1e-6:
            return ""
        for text, v in self.symbols:
            if abs(c / v - 1) < 1e-6:
                return f"{text} "
        return f"{c:.4g} "

    @property
    def description(self) -> str:
        terms = [f"{self._coefficient(c)}{short(n)}" for n, c in zip(self.names, self.coefficients)]
        return " + ".join(terms).replace("+ -", "- ")


@dataclass(frozen=True)
class Identifiability:
    singular_values: FloatArray
    pinned: list[Combination]
    weak: list[Combination]
    tied: list[TiedGroup]
    unseen: list[str]
    sd_ratio: dict[str, float]
    effective_parameters: float


def _symbol(name: str) -> str:
    """``ln c_motor`` for a parameter fitted in its log; a model-form scale (``form.*``) is fitted as itself."""
    return short(name) if name.startswith("form.") else f"ln {short(name)}"


def describe(weights: dict[str, float], tied: list[TiedGroup] = (), cover: float = 0.9, max_terms: int = 4) -> str:  # type: ignore[assignment]
    """Words for a unit combination of ln p's: the fewest terms that carry ``cover`` of its squared weight,
    or "the sum ..." of a tied group when those terms all belong to it."""
    items = sorted(weights.items(), key=lambda kv: -abs(kv[1]))
    if items and items[0][1] < 0:
        items = [(k, -v) for k, v in items]
    acc, terms = 0.0, []
    for k, v in items:
        terms.append((k, v))
        acc += v * v
        if acc >= cover:
            break
    for g in tied:
        if {k for k, _ in terms} <= set(g.names):
            return f"the sum {g.description}"
    if len(terms) > max_terms:
        return f"a spread combination of {len(weights)} parameters (largest: " + ", ".join(short(k) for k, _ in terms[:max_terms]) + ")"
    if len(terms) == 1:
        return f"{_symbol(terms[0][0])} alone"
    body = " ".join(f"{'+' if v >= 0 else '-'} {abs(v):.2f} {_symbol(k)}" for k, v in terms).lstrip("+ ")
    kind = "a product of powers" if all(v > 0 for _, v in terms) else "a ratio"
    return f"{body}: {kind}"


def tied_groups(f: Fit) -> list[TiedGroup]:
    """Groups of fitted parameters whose linear-parameter Jacobian columns are parallel (the data see their sum)."""
    A = f.scaled_jacobian / f.prior.sd / f.values  # d((h - y)/sigma)/dp: theta = ln|p| gives dp = p dtheta
    norms = np.linalg.norm(A, axis=0)
    left = [k for k in range(f.prior.size) if norms[k] > 0]
    symbols = f.symbols
    groups = []
    while left:
        k = left.pop(0)
        members, coefs = [k], [1.0]
        for j in list(left):
            cos = float(A[:, k] @ A[:, j]) / (norms[k] * norms[j])
            if abs(cos) > 1 - PARALLEL_TOL:
                members.append(j)
                coefs.append(float(A[:, k] @ A[:, j]) / norms[k] ** 2)
                left.remove(j)
        if len(members) > 1:
            groups.append(TiedGroup(tuple(f.prior.names[m] for m in members), tuple(coefs), symbols))
    return groups


def identifiability(f: Fit, *, unseen_ratio: float = 0.95, pinned_at: float = 1.0) -> Identifiability:
    """The identifiability report of ``f`` (module docstring)."""
    sv, V = right_singular(f.scaled_jacobian)
    names = f.prior.names
    tied = tied_groups(f)
    pinned: list = []
    weak: list = []
    for s, v in zip(sv, V.T):
        w = {n: float(x) for n, x in zip(names, v)}
        c = Combination(float(s), w, float(1 / np.sqrt(1 + s * s)), describe(w, tied))
        (pinned if s >= pinned_at else weak).append(c)
    ratio = {n: float(r) for n, r in zip(names, f.sd / f.prior.sd)}
    return Identifiability(singular_values=np.asarray(sv, dtype=float), pinned=pinned, weak=weak, tied=tied,
                           unseen=[n for n in names if ratio[n] > unseen_ratio], sd_ratio=ratio,
                           effective_parameters=f.effective_parameters)

"""Model-form parameters of the 3-SPR's completed model: the idealisation choices that loads at P cannot see and
that move the gravity prediction, fitted with the compliances under priors argued from the physics.

The completed model (:mod:`spr3pin.paper.completed`, docs/fe.md) carries the limbs' own weight to the joints
along paths that rest on idealisations, not on data. Each path's twist enters with a scale s_k (nominal 1):

    t(p, s; r, w) = t_completed(p; r, w) + sum_k (s_k - 1) t_k(p; r)

with t_k the twist of path k (all of them proportional to the limb mass and independent of the wrench):

* ``form.sag_r_joint``: J^-1 rho''_R, the R joint's part of Eq. (34)'s lateral sag of B under the limb's weight.
* ``form.sag_limb_body``: J^-1 rho''_Lbody, the limb body's part (the FEA interpolation the paper does not give).
* ``form.s_joint_x4_row``, ``form.axial_self_weight``, ``form.beam_split``: the completed model's three named terms.

A scale is fitted **linearly** (an idealisation can remove a path altogether, s_k = 0, which a log cannot
reach): prior s_k ~ N(1, w_k^2), :class:`FormPrior`. The width w_k is the largest gap between two idealisations
of the path that the project knows, so that each of them lies within about 2 w_k of the nominal; computed where
both are closed forms (the relative change of the workspace mean of the path's gravity dy, :func:`reading_gap`),
stated (:data:`STATED`) where the other idealisation is the FE frame's (``spr3pin.fe.opensees.FEOptions``, whose
equivalent scale ``scripts/identify_coverage.py`` prints); never below :data:`FLOOR`:

* ``sag_limb_body``: the settled beam from A (s = 1) versus the rigid limb with its bending compliance at B
  (``FEOptions.lbody_bending = "at_b"``, the lumped route's layout: no sag of its own, s = 0), and the point
  versus the uniform load: w = 0.6 (s = 0 at 1.7 w).
* ``axial_self_weight``: the tube's axial compliance spread over A-B versus at B (``lbody_axial = "at_b"``,
  s ~ 0.46), the coupling spring at B dropped (``lbody_coupling = False``, s ~ 1.53) and another FE reading of
  the paper, ~35 % off (issue 23): w = 0.5.
* ``s_joint_x4_row``: the S joint's settled body frames versus all three taken as {R4}
  (``readings.s_joint_frames``; Table 5 and Fig. 3 are garbled or missing): computed.
* ``beam_split``: a beam plus a coupled spring at B with b = c_z4z4 / 2 is one split of Table 2's coupled
  compliance; b in [c_z4z4 / 4, 3 c_z4z4 / 4] is as good and moves a = 2 c^2 / b by 2/3 .. 2: w = 1.
* ``sag_r_joint``: no second reading (every idealisation carries the limb's weight moment at the R joint through
  its mass centre l_L of Table 6): 20 % stated.

The derivatives are exact in the scales (d t / d s_k = t_k) and, for the compliances and masses, the completed
model's exact derivatives plus central differences of the small correction sum_k (s_k - 1) t_k.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..paper import completed
from ..registry import DeflectionModel, get_model
from ..spr3.params import Params
from ..spr3.paramspace import get_value, with_values
from .experiment import TARGETS, Design, design_from
from .identify import (
    FD_STEP,
    Fit,
    Prediction,
    Prior,
    band,
    loaded_states,
    make_prior,
    map_fit,
    twist_jacobian,
)
from .measurements import TWIST_COLUMNS, Measurements
from .parallel import SERIAL, Executor
from .quadrature import CylinderRule, cylinder_rule

__all__ = [
    "FLOOR",
    "FORM_NAMES",
    "FORM_SET",
    "WHY",
    "FloatArray",
    "FormPoint",
    "FormPrior",
    "form_design",
    "form_fit",
    "form_jacobian",
    "form_measurement_jacobian",
    "form_measurements",
    "form_names_in",
    "form_predict_gravity",
    "form_prior",
    "form_twist",
    "form_widths",
    "point_at",
    "reading_gap",
    "split_names",
]

FloatArray = npt.NDArray[np.float64]

#: The model-form scales, in the order of the module docstring.
FORM_NAMES: tuple[str, ...] = ("form.sag_r_joint", "form.sag_limb_body") + tuple(f"form.{t}" for t in completed.TERMS)
#: The ``--fit`` token for every model-form scale.
FORM_SET = "form"
#: Smallest prior width of a scale (ln): no idealisation of a self-weight path is known better than 10 %.
FLOOR = 0.10
#: The stated widths (ln) and the reason for each (module docstring).
STATED = {"form.sag_r_joint": 0.20, "form.sag_limb_body": 0.60, "form.axial_self_weight": 0.50, "form.beam_split": 1.0}
WHY = {
    "form.sag_r_joint": "no second reading: every idealisation carries the limb's weight moment at the R joint through l_L (Table 6); stated",
    "form.sag_limb_body": "the beam from A (1) versus the rigid limb with its bending at B (0, FE lbody_bending=at_b); point vs uniform load",
    "form.s_joint_x4_row": "gap between the settled S-joint frames and all three as {R4} (readings.s_joint_frames), computed",
    "form.axial_self_weight": "axial compliance spread over A-B (1) vs at B (~0.46) vs no coupling spring (~1.53); another FE reading ~35 % off",
    "form.beam_split": "the beam/spring split b in [c_z4z4/4, 3 c_z4z4/4] moves a by 2/3..2",
}
_DEFAULT_MODEL = "completed"


def split_names(names: Sequence[str]) -> tuple[list[str], list[str]]:
    """(parameter names, model-form names) of ``names``, each in its order."""
    return [n for n in names if not n.startswith("form.")], [n for n in names if n.startswith("form.")]


def form_names_in(names: Sequence[str]) -> bool:
    return any(n.startswith("form.") for n in names)


def _check_form(names: Sequence[str]) -> None:
    bad = [n for n in names if n not in FORM_NAMES]
    if bad:
        raise InputError(f"unknown model-form parameter {bad[0]!r} (known: {', '.join(FORM_NAMES)})")


def path_twists(params: Params, poses: npt.ArrayLike, wrench: npt.ArrayLike | None = None,
                ) -> tuple[FloatArray, dict[str, FloatArray]]:
    """(N, 6) completed total twist and model-form name -> (N, 6) twist t_k of its path (module docstring)."""
    d = completed.deflect(params, poses, wrench)
    paths = {f"form.{t}": d.parts[t] for t in completed.TERMS}
    zero = np.zeros_like(d.parts["external"])
    for grp, name in (("r_joint", "form.sag_r_joint"), ("limb_body", "form.sag_limb_body")):
        rho = d.rho2_groups.get(grp)
        paths[name] = zero if rho is None else np.einsum("nij,nj->ni", d.Jinv, rho)
    return np.asarray(d.total, dtype=float), paths


@dataclass(frozen=True)
class FormPoint:
    """A parameter set and its model-form scales (name -> s_k; a missing name is 1)."""

    params: Params
    scales: Mapping[str, float]


def form_twist(params: Params, scales: Mapping[str, float], poses: npt.ArrayLike, wrench: npt.ArrayLike | None = None) -> FloatArray:
    """(N, 6) t(p, s; r, w) of the module docstring."""
    _check_form(list(scales))
    total, paths = path_twists(params, poses, wrench)
    return total + sum(((s - 1.0) * paths[n] for n, s in scales.items()), np.zeros_like(total))


def form_measurements(point: FormPoint, meas: Measurements) -> FloatArray:
    """(N, 6) loaded-minus-unloaded twists of the rows (as :func:`spr3pin.studies.identify.predict_measurements`)."""
    out = -form_twist(point.params, point.scales, meas.poses, None)
    for rows, p in loaded_states(point.params, meas):
        out[rows] += form_twist(p, point.scales, meas.poses[rows], meas.wrenches[rows])
    return out


def reading_gap(params: Params, name: str, reading: str, alternative: str) -> float:
    """|b / a - 1|, the relative change of the workspace means of path ``name``'s gravity dy under ``readings.<reading>`` =
    ``alternative`` and under the set's own reading."""
    rule = cylinder_rule(params.workspace, 3, 6, 2)
    alt = with_values(params, [f"readings.{reading}"], [alternative], what="alternative reading")
    a = rule.mean(path_twists(params, rule.points)[1][name])[1]
    b = rule.mean(path_twists(alt, rule.points)[1][name])[1]
    return 1.0 if a == 0.0 else float(abs(b / a - 1.0))


def form_widths(params: Params) -> dict[str, float]:
    """The prior width (one-sigma of s) of each model-form scale (module docstring)."""
    sw = "point" if params.readings.self_weight != "point" else "uniform"
    fr = "r4" if params.readings.s_joint_frames != "r4" else "settled"
    out = dict(STATED)
    if params.readings.self_weight != "none":
        out["form.sag_limb_body"] = max(STATED["form.sag_limb_body"], reading_gap(params, "form.sag_limb_body", "self_weight", sw))
        out["form.axial_self_weight"] = max(STATED["form.axial_self_weight"],
                                            reading_gap(params, "form.axial_self_weight", "self_weight", sw))
    out["form.s_joint_x4_row"] = reading_gap(params, "form.s_joint_x4_row", "s_joint_frames", fr)
    return {n: max(FLOOR, out[n]) for n in FORM_NAMES}


@dataclass(frozen=True)
class FormPrior(Prior):
    """A :class:`Prior` whose model-form scales (``form.*``) are fitted linearly: theta_k = s_k, prior N(1, sd_k^2);
    the other parameters in ln |p| as before."""

    @property
    def linear(self) -> npt.NDArray[np.bool_]:
        return np.array([n.startswith("form.") for n in self.names], dtype=bool)

    @property
    def theta0(self) -> FloatArray:
        return np.where(self.linear, self.nominal, np.log(np.abs(self.nominal)))

    def values(self, theta: npt.ArrayLike) -> FloatArray:
        th = np.asarray(theta, dtype=float)
        return np.where(self.linear, th, np.sign(self.nominal) * np.exp(np.where(self.linear, 0.0, th)))


def form_prior(params: Params, names: Sequence[str], widths: Mapping[str, float] | None = None,
               default: float = 0.30) -> FormPrior:
    """The prior of parameters and model-form scales: the parameters as :func:`make_prior` (``default``), each scale
    nominal 1 with one-sigma ``widths[name]`` or :func:`form_widths`."""
    names = list(dict.fromkeys(names))
    pnames, fnames = split_names(names)
    _check_form(fnames)
    widths = dict(widths or {})
    fw = form_widths(params) if fnames else {}
    base = make_prior(params, pnames, {k: v for k, v in widths.items() if not k.startswith("form.")}, default) if pnames else None
    for k in widths:
        if k.startswith("form.") and k not in fnames:
            raise InputError(f"a prior is given for {k}, which is not fitted (add it to --fit)")
    nominal = {n: float(v) for n, v in zip(base.names, base.nominal)} if base else {}
    sd = {n: float(v) for n, v in zip(base.names, base.sd)} if base else {}
    for n in fnames:
        nominal[n] = 1.0
        sd[n] = widths.get(n, fw[n])
    return FormPrior(tuple(names), np.array([nominal[n] for n in names]), np.array([sd[n] for n in names], dtype=float))


def point_at(base: Params, prior: Prior, theta: npt.ArrayLike) -> FormPoint:
    """The parameter set and model-form scales at ``theta`` of ``prior`` (the scales linear, the rest in ln |p|)."""
    values = prior.values(theta)
    p_names = [n for n in prior.names if not n.startswith("form.")]
    p_vals = [float(v) for n, v in zip(prior.names, values) if not n.startswith("form.")]
    params = with_values(base, p_names, p_vals, what="parameter point") if p_names else base
    return FormPoint(params, {n: float(v) for n, v in zip(prior.names, values) if n.startswith("form.")})


def _sub_prior(prior: Prior, names: Sequence[str]) -> Prior:
    idx = [prior.names.index(n) for n in names]
    return Prior(tuple(names), prior.nominal[idx], prior.sd[idx])


def form_jacobian(point: FormPoint, prior: Prior, theta: FloatArray, poses: npt.ArrayLike,
                  wrench: npt.ArrayLike | None, *, method: str = "auto", executor: Executor = SERIAL) -> FloatArray:
    """(N, 6, p) d t(p, s) / d theta (module docstring: exact in the scales, exact plus central differences of the
    correction for the parameters)."""
    r = np.asarray(poses, dtype=float).reshape(-1, 3)
    w = None if wrench is None else np.asarray(wrench, dtype=float)
    model: DeflectionModel = get_model(_DEFAULT_MODEL)
    _, paths = path_twists(point.params, r, wrench)
    out = np.zeros((len(r), 6, prior.size))
    pnames, _ = split_names(prior.names)
    if pnames:
        sub = _sub_prior(prior, pnames)
        th = np.log(np.abs(np.array([float(get_value(point.params, n)) for n in pnames])))
        J = twist_jacobian(model, point.params, sub, th, r, w, method=method, executor=executor)
        active = {n: s for n, s in point.scales.items() if s != 1.0}
        for j, n in enumerate(pnames):
            if active:
                side = []
                for sgn in (1.0, -1.0):
                    v = float(sub.values(th)[j]) * np.exp(sgn * FD_STEP)
                    p = with_values(point.params, [n], [v], what="finite-difference step")
                    _, pp = path_twists(p, r, wrench)
                    side.append(sum((s - 1.0) * pp[k] for k, s in active.items()))
                J[..., j] += (side[0] - side[1]) / (2 * FD_STEP)
            out[..., prior.names.index(n)] = J[..., j]
    for n in point.scales:
        out[..., prior.names.index(n)] = paths[n]
    return out


def form_measurement_jacobian(point: FormPoint, prior: Prior, theta: FloatArray, meas: Measurements, *,
                              method: str = "auto", executor: Executor = SERIAL) -> FloatArray:
    """(N, 6, p) d h / d theta of the rows' loaded-minus-unloaded twists (``method``: the parameters' columns, as
    :func:`spr3pin.studies.identify.twist_jacobian`)."""
    out = -form_jacobian(point, prior, theta, meas.poses, None, method=method, executor=executor)
    for rows, p in loaded_states(point.params, meas):
        out[rows] += form_jacobian(FormPoint(p, point.scales), prior, theta, meas.poses[rows], meas.wrenches[rows], method=method,
                                   executor=executor)
    return out


def _check_model(model: DeflectionModel) -> None:
    if model is not get_model(_DEFAULT_MODEL):
        raise InputError("the model-form parameters (form.*) scale the completed model's load paths: use --model completed")


def form_fit(model: DeflectionModel, base: Params, prior: Prior, meas: Measurements, *, jacobian: str = "auto",
             executor: Executor = SERIAL) -> Fit:
    """The maximum a posteriori fit of parameters and model-form scales (:func:`spr3pin.studies.identify.map_fit`).
    :attr:`Fit.params` is the fitted parameter set; the scales are among :attr:`Fit.values`."""
    _check_model(model)
    cache: dict[bytes, FormPoint] = {}

    def at(theta: FloatArray) -> FormPoint:
        key = np.asarray(theta, dtype=float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = point_at(base, prior, theta)
        return cache[key]

    f = map_fit(prior, meas, lambda th: form_measurements(at(th), meas),
                lambda th: form_measurement_jacobian(at(th), prior, th, meas, method=jacobian, executor=executor), at,
                symbols=(("(lead/2π)²", (base.compliance.lead / (2 * np.pi)) ** 2),))
    return Fit(prior=f.prior, theta=f.theta, params=f.params.params, covariance=f.covariance, predicted=f.predicted,
               normalized=f.normalized, scaled_jacobian=f.scaled_jacobian, singular_values=f.singular_values, nfev=f.nfev,
               symbols=f.symbols)


def form_predict_gravity(model: DeflectionModel, f: Fit, poses: npt.ArrayLike, *, jacobian: str = "auto",
                         executor: Executor = SERIAL) -> Prediction:
    """The gravity twist t(p, s; r, 0) at ``poses`` with the posterior and prior bands of the fit ``f``."""
    _check_model(model)
    r = np.asarray(poses, dtype=float).reshape(-1, 3)
    point = FormPoint(f.params, {n: float(v) for n, v in zip(f.prior.names, f.values) if n.startswith("form.")})
    g = form_twist(point.params, point.scales, r, None)
    G = form_jacobian(point, f.prior, f.theta, r, None, method=jacobian, executor=executor)
    return Prediction(poses=r, gravity=g, sd=band(G, f.covariance), prior_sd=band(G, np.diag(f.prior.sd**2)), jacobian=G)


def form_design(model: DeflectionModel, base: Params, prior: Prior, cands: Measurements, n: int, *,
                measured: Sequence[str] = TWIST_COLUMNS, criterion: str = "variance", rule: CylinderRule | None = None,
                executor: Executor = SERIAL) -> Design:
    """The greedy design of :mod:`spr3pin.studies.experiment` with the model-form scales among the parameters,
    linearised at the nominal point: a candidate's information on a scale comes only from the change of the
    limbs' weight between its loaded and unloaded states (an added mass, ``dm_L``)."""
    _check_model(model)
    point = point_at(base, prior, prior.theta0)
    H = form_measurement_jacobian(point, prior, prior.theta0, cands, executor=executor)
    rule = rule or cylinder_rule(base.workspace)
    G = rule.mean(form_jacobian(point, prior, prior.theta0, rule.points, None, executor=executor))  # (6, p)
    return design_from(H, G[list(TARGETS.values())], prior, cands, n, measured=measured, criterion=criterion)

"""Coverage of the identification's gravity bands on "real machines" whose idealisation differs from the model's
(issue 23; docs/identify.md, "Model-form uncertainty").

Each machine is the FE frame (``spr3pin.fe.opensees``, OpenSees) with the paper's compliances changed by factors
drawn in [0.8, 1.4] (every default-fitted compliance) and one of the FE idealisations of the limbs' self-weight
paths (:data:`MACHINES`): the project's own (the completed model is this FE to round-off), the tube's axial
compliance at B, its bending at B (a rigid limb), no coupling spring at B, the point self-weight, and a mix.
Measured: 24 poses x 4 loads at P (fx, fy, fz 1 kN, mx 100 N m), loaded minus unloaded, noise 0.5 um / 1 urad;
with added mass: the same plus rows with a known mass added to each limb (dm_L): issue 23's one row of 20 kg per
pose, and the design that the bound (:mod:`spr3pin.studies.gravity_bound`, before any machine is measured) says
can reach 1 % on dthx (:func:`reaching_design`). Truth: the FE gravity twist at 12 other poses.

Fits, all with the completed model: **old** (the default compliances, the default sigma 1 um / 2 urad: what
``identify`` did before) and **new** (the compliances and the model-form scales ``form.*`` with their priors,
``--sigma auto``); for the last case also the new fit on each machine's **twin** (the completed model at the true
compliances and the scales equivalent to the machine, with the same noise), which separates the model form from
the estimator. Reported per case: worst |error| % of dy and dthx over the 12 truths and machines, and how many
truths lie inside the 2-sigma band (per machine, the worst machine and the total); the worst dthx error of the
20 kg case split along the fit's directions (:func:`breakdown`); the bound table (:func:`bound_table`); the scales
equivalent to each FE idealisation and the gap they leave.

    python scripts/identify_coverage.py                          # print the markdown block
    python scripts/identify_coverage.py --write docs/identify.md # replace the block between the markers
    python scripts/identify_coverage.py --check docs/identify.md # exit 1 if that block differs (as numbers)
    python scripts/identify_coverage.py --bound                  # the bound table alone (seconds, no FE)
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import sys
from dataclasses import dataclass

import _docblock
import numpy as np

from spr3pin.fe import opensees as fe
from spr3pin.paper import completed
from spr3pin.registry import get_model
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import Params, paper_params
from spr3pin.spr3.paramspace import get_value, with_values
from spr3pin.studies.experiment import LoadCase, candidates
from spr3pin.studies.gravity_bound import Bound, band_breakdown, gravity_bound, removed_variance
from spr3pin.studies.identify import Fit, default_fit_names, fit, make_prior, predict_gravity, right_singular
from spr3pin.studies.measurements import DEFAULT_SIGMA, Measurements
from spr3pin.studies.model_form import (
    FORM_NAMES,
    WHY,
    FormPoint,
    form_fit,
    form_jacobian,
    form_measurements,
    form_predict_gravity,
    form_prior,
    form_twist,
    path_twists,
    point_at,
)
from spr3pin.studies.noise import fit_with_noise

NOISE = (0.5e-6, 1e-6)
LOADS = (LoadCase((1000.0, 0, 0, 0, 0, 0)), LoadCase((0, 1000.0, 0, 0, 0, 0)), LoadCase((0, 0, 1000.0, 0, 0, 0)),
         LoadCase((0, 0, 0, 100.0, 0, 0)))
N_POSES, N_TRUTH = 24, 12
#: Issue 23's added mass per limb (kg), one row per pose.
ISSUE_DM = 20.0
#: The bound table's added masses per limb (kg): issue 23's, two between, and the limb's own mass m_L (Table 6: the
#: row then carries the limbs' whole self-weight load once more).
BOUND_MASSES = (ISSUE_DM, 50.0, 100.0, paper_params().mass.m_L)
#: The bound table's designs at the :data:`N_POSES` poses: added mass per limb (kg) x added-mass rows per pose (k > 1:
#: the same row measured k times, independent noise).
BOUND_DESIGNS = tuple((dm, k) for dm in BOUND_MASSES for k in (1, 2, 4))
#: The target (issue 23, item 4) and the margin a bound needs: the largest |z| of 12 machines x 12 strongly correlated
#: truth poses (a few dozen independent values) is about 2.5.
TARGET_DTHX, MARGIN = 0.01, 2.5


def reaching_design(bounds: dict[tuple[float, int], float]) -> tuple[float, int]:
    """The design (mass, rows per pose) of ``bounds`` (design -> dthx bound at the worst truth pose of every machine,
    relative) with the least added mass per pose (dm k; then the fewest rows) whose bound times :data:`MARGIN` is
    within :data:`TARGET_DTHX`."""
    ok = sorted((d for d in bounds if MARGIN * bounds[d] <= TARGET_DTHX), key=lambda d: (d[0] * d[1], d[1]))
    if not ok:
        raise RuntimeError("no design of BOUND_DESIGNS reaches the target")
    return ok[0]


@dataclass(frozen=True)
class Machine:
    label: str
    options: fe.FEOptions
    self_weight: str = "uniform"


#: The FE idealisations of the machines (one machine each, compliances drawn per seed).
MACHINES = (
    Machine("FE as the model", fe.FEOptions()),
    Machine("axial compliance at B", fe.FEOptions(lbody_axial="at_b")),
    Machine("bending at B (rigid limb)", fe.FEOptions(lbody_bending="at_b")),
    Machine("no coupling spring", fe.FEOptions(lbody_coupling=False)),
    Machine("point self-weight", fe.FEOptions(), "point"),
    Machine("axial + bending at B, point", fe.FEOptions(lbody_axial="at_b", lbody_bending="at_b"), "point"),
)


def truth_params(p0: Params, seed: int, machine: Machine) -> Params:
    rng = np.random.default_rng(seed)
    names = default_fit_names(p0, get_model("completed"))
    for _ in range(100):
        f = rng.uniform(0.8, 1.4, len(names))
        try:
            p = with_values(p0, names, [float(get_value(p0, n)) * k for n, k in zip(names, f)], what="truth")
            return with_values(p, ["readings.self_weight"], [machine.self_weight], what="truth")
        except Exception:  # noqa: BLE001 - a draw outside the valid region is drawn again
            continue
    raise RuntimeError("no valid draw")


@dataclass(frozen=True)
class Responses:
    """The FE machine's noise-free loaded-minus-unloaded twists at the measured poses: ``loads`` (N, 4, 6) under
    :data:`LOADS`, ``mass`` added mass -> (N, 6); and the gravity twist ``truth`` (M, 6) at the truth poses."""

    loads: np.ndarray
    mass: dict[float, np.ndarray]
    truth: np.ndarray


def responses(truth: Params, machine: Machine, poses: np.ndarray, tposes: np.ndarray, masses: tuple[float, ...]) -> Responses:
    loads: list[list[np.ndarray]] = []
    mass: dict[float, list[np.ndarray]] = {dm: [] for dm in masses if dm > 0}
    for r in poses:
        g0 = fe.fe_deflect(truth, r, options=machine.options).total
        loads.append([fe.fe_deflect(truth, r, np.array(c.wrench), options=machine.options).total - g0 for c in LOADS])
        for dm in mass:
            p = with_values(truth, ["mass.m_L"], [truth.mass.m_L + dm])
            mass[dm].append(fe.fe_deflect(p, r, options=machine.options).total - g0)
    gt = np.array([fe.fe_deflect(truth, r, options=machine.options).gravity for r in tposes])
    return Responses(np.array(loads), {dm: np.array(v) for dm, v in mass.items()}, gt)


def measure(res: Responses, poses: np.ndarray, dm: float, k: int, rng: np.random.Generator) -> Measurements:
    """The rows of one data case (4 loads at P per pose, and ``k`` rows of ``dm`` per limb) with noise."""
    rows_r, rows_w, rows_m, vals = [], [], [], []
    for i, r in enumerate(poses):
        for c, v in zip(LOADS, res.loads[i]):
            rows_r.append(r)
            rows_w.append(c.wrench)
            rows_m.append(0.0)
            vals.append(v)
        for _ in range(k if dm > 0 else 0):
            rows_r.append(r)
            rows_w.append((0.0,) * 6)
            rows_m.append(dm)
            vals.append(res.mass[dm][i])
    v = np.array(vals)
    sd = np.tile(np.array([NOISE[0]] * 3 + [NOISE[1]] * 3), (len(v), 1))
    v = v + sd * rng.standard_normal(v.shape)
    n = len(v)
    return Measurements(np.array(rows_r), np.array(rows_w, dtype=float), np.array(rows_m), v,
                        np.tile(np.array([DEFAULT_SIGMA[0]] * 3 + [DEFAULT_SIGMA[1]] * 3), (n, 1)), tuple(range(2, n + 2)))


def scale_fit(params: Params, poses: np.ndarray, gravity: np.ndarray) -> tuple[dict[str, float], np.ndarray]:
    """The model-form scales that make the completed model at ``params`` match ``gravity`` (M, 6) at ``poses``
    (least squares over dy, dthx relative to the twist; ``form.beam_split`` left out, below 1e-5 of the twist),
    and the completed model's gravity twist (M, 6) with them."""
    names = [n for n in FORM_NAMES if n != "form.beam_split"]
    tot, paths = path_twists(params, poses)
    scale = np.abs(tot[:, [1, 3]]).ravel()
    A = np.stack([paths[n][:, [1, 3]].ravel() / scale for n in names], axis=1)
    x = np.linalg.lstsq(A, ((gravity - tot)[:, [1, 3]]).ravel() / scale, rcond=None)[0]
    scales = {n: 1.0 + float(v) for n, v in zip(names, x)}
    return scales, tot + sum(((s - 1.0) * paths[n] for n, s in scales.items()), np.zeros_like(tot))


def equivalent_scales(p0: Params, poses: np.ndarray) -> dict[str, tuple[dict[str, float], float]]:
    """Per FE idealisation, the model-form scales that make the completed model match its gravity twist at ``poses``
    (the basis of the stated prior widths), and the largest dthx gap left with them (relative)."""
    out = {}
    for m in MACHINES[1:]:
        p = with_values(p0, ["readings.self_weight"], [m.self_weight])
        g = np.array([fe.fe_deflect(p, r, options=m.options).gravity for r in poses])
        scales, fitted = scale_fit(p0, poses, g)
        out[m.label] = (scales, float(np.max(np.abs((fitted - g)[:, 3] / g[:, 3]))))
    return out


@dataclass
class Worst:
    """The new fit with the largest dthx error in the 20 kg case, for the breakdown of its error."""

    err: float = -1.0
    label: str = ""
    lines: tuple[str, ...] = ()


#: The bins of singular values of the fit's prior-scaled Jacobian for :func:`breakdown` (a direction with sv
#: is pinned to 1 / sqrt(1 + sv^2) prior sigmas).
SV_BINS = ((10.0, np.inf), (1.0, 10.0), (0.1, 1.0), (0.0, 0.1))


def breakdown(f: Fit, truth: Params, tposes: np.ndarray, gt: np.ndarray) -> tuple[float, tuple[str, ...]]:
    """The dthx error at the worst truth pose split along the fit's directions in parameter space. With theta* the
    true compliances and the scales equivalent to the machine's idealisation at them (:func:`scale_fit`),
    u = (theta - theta*) / s in prior sigmas and v_k the right singular vectors of the prior-scaled Jacobian (singular
    value sv_k), linearised at the midpoint of theta and theta* (exact to second order):

        err = sum_k (G s . v_k) (v_k . u) + (model at theta* - FE truth) + remainder."""
    j = 3
    star_scales, model_star = scale_fit(truth, tposes, gt)
    star = np.array([star_scales.get(n, 1.0) if n.startswith("form.") else np.log(abs(float(get_value(truth, n))))
                     for n in f.prior.names])
    p0 = paper_params()
    g_hat = form_twist(f.params, {n: float(v) for n, v in zip(f.prior.names, f.values) if n.startswith("form.")}, tposes)
    rel = (g_hat[:, j] - gt[:, j]) / gt[:, j]
    i = int(np.argmax(np.abs(rel)))
    mid = 0.5 * (f.theta + star)
    G = form_jacobian(point_at(p0, f.prior, mid), f.prior, mid, tposes[i:i + 1], None)[0, j]
    sv, V = right_singular(f.scaled_jacobian)
    u = (f.theta - star) / f.prior.sd
    part = (G * f.prior.sd) @ V * (V.T @ u) / gt[i, j]
    form_gap = (model_star[i, j] - gt[i, j]) / gt[i, j]
    lines = []
    for lo, hi in SV_BINS:
        k = np.flatnonzero((sv >= lo) & (sv < hi))
        if len(k) == 0:
            continue
        top = k[np.argmax(np.abs(part[k]))]
        lead = np.argsort(-np.abs(V[:, top]))[:3]
        desc = " ".join(f"{V[m, top]:+.2f} {f.prior.names[m].split('.', 1)[1]}" for m in lead)
        lines.append(f"| sv in [{lo:g}, {hi:g}): {len(k)} directions | {100 * part[k].sum():+.2f} % | "
                     f"sv {sv[top]:.3g}: {desc} ({100 * part[top]:+.2f} %) |")
    lines += [f"| model form left at theta* (completed model at theta* minus FE truth) | {100 * form_gap:+.3f} % | |",
              f"| linearisation remainder | {100 * (rel[i] - part.sum() - form_gap):+.3f} % | |",
              (f"| **total error** (pose {i + 1}; its 2-sigma band {200 * f_band(f, tposes[i:i + 1])[0] / abs(gt[i, j]):.2f} %) "
               f"| **{100 * rel[i]:+.2f} %** | |")]
    return float(abs(rel[i])), tuple(lines)


def f_band(f: Fit, poses: np.ndarray) -> np.ndarray:
    """The fit's posterior one-sigma of the gravity dthx at ``poses``."""
    return form_predict_gravity(get_model("completed"), f, poses).sd[:, 3]


def bound_table(p0: Params, seeds: int, machines: tuple[Machine, ...]) -> tuple[list[str], tuple[float, int]]:
    """The bound (:mod:`spr3pin.studies.gravity_bound`) of dy and dthx for the designs :data:`BOUND_DESIGNS`, at each
    machine's measured and truth poses, at the nominal parameters with the default prior: the worst truth pose of all
    machines and the median of the machines' worst; the design that reaches the target (:func:`reaching_design`); and,
    for issue 23's 20 kg, what the band at its worst pose rests on."""
    model = get_model("completed")
    prior = form_prior(p0, default_fit_names(p0, model) + list(FORM_NAMES))
    sites = [(random_workspace_poses(p0.workspace, N_POSES, seed=1000 * sd + k + 1),
              random_workspace_poses(p0.workspace, N_TRUTH, seed=1000 * sd + k + 2))
             for sd in range(seeds) for k in range(len(machines))]
    out = [("| added-mass rows per pose | rows | dy bound: worst pose, median machine | dthx bound: worst pose, median machine | "
            f"dthx worst x {MARGIN:g} within {100 * TARGET_DTHX:g} % |"), "|---|---|---|---|---|"]

    def bounds(dm: float, k: int) -> list[Bound]:
        cases = (*LOADS, *(LoadCase((0.0,) * 6, dm) for _ in range(k)))
        return [gravity_bound(p0, prior, candidates(p0, cases, pm, sigma=NOISE), pt) for pm, pt in sites]

    worst: dict[tuple[float, int], np.ndarray] = {}
    issue: list[Bound] = []
    for dm, k in [(0.0, 0), *BOUND_DESIGNS]:
        bs = bounds(dm, k)
        worst[(dm, k)] = np.array([b.relative[:, [1, 3]].max(axis=0) for b in bs])  # (machines, 2)
        if (dm, k) == (ISSUE_DM, 1):
            issue = bs
    reach = reaching_design({d: float(w[:, 1].max()) for d, w in worst.items() if d[1] > 0})
    for (dm, k), w in worst.items():
        label = "none (4 loads at P)" if k == 0 else f"{k} x {dm:g} kg per limb"
        ok = "yes" if MARGIN * w[:, 1].max() <= TARGET_DTHX else "no"
        out.append(f"| {label} | {(4 + k) * N_POSES} | {100 * w[:, 0].max():.2f} %, {100 * np.median(w[:, 0]):.2f} % | "
                   f"{100 * w[:, 1].max():.2f} %, {100 * np.median(w[:, 1]):.2f} % | {ok} |")
    m = int(np.argmax(worst[(ISSUE_DM, 1)][:, 1]))
    b = issue[m]
    i = int(np.argmax(b.relative[:, 3]))
    g, v = b.jacobian[i, 3], b.gravity[i, 3]
    tot = float(np.sqrt(g @ b.covariance @ g) / abs(v))
    form = [k for k, n in enumerate(prior.names) if n.startswith("form.")]
    comp = [k for k, n in enumerate(prior.names) if not n.startswith("form.")]
    grp = [(name, float(np.sqrt(removed_variance(b.covariance, g, idx)) / abs(v)))
           for name, idx in ((f"the {len(form)} model-form scales", form), (f"the {len(comp)} compliances", comp))]
    out += ["", (f"What the {ISSUE_DM:g} kg bound of dthx at its worst truth pose ({100 * tot:.2f} %, seed {m // len(machines)}, "
                 f"{machines[m % len(machines)].label}) rests on: the part of the band that knowing a parameter (or a group) "
                 "exactly would remove, and its posterior over prior width:"), "",
            "| parameter | band removed | posterior / prior |", "|---|---|---|"]
    out += [f"| {name} (group) | {100 * r:.2f} % | |" for name, r in grp]
    out += [f"| `{s.name}` | {100 * s.removed:.2f} % | {s.posterior_over_prior:.2f} |"
            for s in band_breakdown(b.covariance, g, v, prior)[:6]]
    return out, reach


def run(seeds: int, cases: tuple[tuple[str, float, int], ...], machines: tuple[Machine, ...] = MACHINES,
        ) -> tuple[dict, dict[str, float], Worst]:
    """The fits of every machine and case; for the last case also the new fit on the machine's **twin**: the
    completed model at the true compliances and the scales equivalent to the machine (:func:`scale_fit`), with the
    same noise (what the estimator does when the model form is exact)."""
    p0 = paper_params()
    model = get_model("completed")
    names = default_fit_names(p0, model)
    old_prior = make_prior(p0, names)
    new_prior = form_prior(p0, names + list(FORM_NAMES))
    res: dict = {}
    noise: list[tuple[float, float]] = []
    worst = Worst()
    for case, _, _ in cases:
        for fitname in ("old", "new") + (("twin",) if case == cases[-1][0] else ()):
            res[(case, fitname)] = {"dy": [], "dthx": [], "in_dy": [], "in_dthx": []}
    for seed in range(seeds):
        for k, mach in enumerate(machines):
            s = 1000 * seed + k
            rng = np.random.default_rng(s)
            truth = truth_params(p0, s, mach)
            poses = random_workspace_poses(p0.workspace, N_POSES, seed=s + 1)
            tposes = random_workspace_poses(p0.workspace, N_TRUTH, seed=s + 2)
            fe_res = responses(truth, mach, poses, tposes, tuple(dm for _, dm, _ in cases))
            gt = fe_res.truth
            for case, dm, nk in cases:
                meas = measure(fe_res, poses, dm, nk, rng)
                f_old = fit(model, p0, old_prior, meas)
                pr_old = predict_gravity(model, f_old, tposes)
                f_new, _, est = fit_with_noise(lambda m: form_fit(model, p0, new_prior, m), meas)
                noise.append(est.sigma)
                pr_new = form_predict_gravity(model, f_new, tposes)
                preds = [("old", pr_old, gt), ("new", pr_new, gt)]
                if case == cases[-1][0]:
                    sc, _ = scale_fit(truth, tposes, gt)
                    clean = np.concatenate([np.concatenate([fe_res.loads[i], np.tile(fe_res.mass[dm][i], (nk, 1))])
                                            for i in range(len(poses))])
                    twin_vals = form_measurements(FormPoint(truth, sc), meas) + (meas.values - clean)
                    twin = Measurements(meas.poses, meas.wrenches, meas.added_mass, twin_vals, meas.sd, meas.lines)
                    f_twin, _, _ = fit_with_noise(lambda m: form_fit(model, p0, new_prior, m), twin)
                    preds.append(("twin", form_predict_gravity(model, f_twin, tposes), form_twist(truth, sc, tposes)))
                for fitname, pr, gref in preds:
                    r = res[(case, fitname)]
                    for c, j in (("dy", 1), ("dthx", 3)):
                        err = pr.gravity[:, j] - gref[:, j]
                        r[c].append(float(np.max(np.abs(err / gref[:, j]))) * 100)
                        r[f"in_{c}"].append(int(np.sum(np.abs(err) <= 2 * pr.sd[:, j])))
                if dm == ISSUE_DM:
                    e, lines = breakdown(f_new, truth, tposes, gt)
                    if e > worst.err:
                        worst = Worst(e, f"seed {seed}, {mach.label}", lines)
            print(f"seed {seed} machine {mach.label}: done", file=sys.stderr)
    nz = np.array(noise)
    return res, {
        "sigma_T_mean": float(nz[:, 0].mean()), "sigma_T_min": float(nz[:, 0].min()), "sigma_T_max": float(nz[:, 0].max()),
        "sigma_R_mean": float(nz[:, 1].mean()), "sigma_R_min": float(nz[:, 1].min()), "sigma_R_max": float(nz[:, 1].max())}, worst


def block(seeds: int, n_machines: int = len(MACHINES)) -> str:
    p0 = paper_params()
    machines = MACHINES[:n_machines]
    bound, (dm, k) = bound_table(p0, seeds, machines)
    cases = (("loads only", 0.0, 0), (f"with 1 x {ISSUE_DM:g} kg per limb", ISSUE_DM, 1), (f"with {k} x {dm:g} kg per limb", dm, k))
    res, nz, worst = run(seeds, cases, machines)
    eq = equivalent_scales(p0, random_workspace_poses(p0.workspace, 8, seed=3))
    prior = form_prior(p0, list(FORM_NAMES))
    n_m = seeds * len(machines)
    out = ["", (f"*Generated by `python scripts/identify_coverage.py --seeds {seeds}` ({n_m} machines: {seeds} seeds x {len(machines)} "
           f"FE idealisations; compliances x U(0.8, 1.4); {N_POSES} poses x {len(LOADS)} loads at P, alone or with k "
           f"rows per pose of a known mass added to each limb, noise {NOISE[0] * 1e6:g} um / {NOISE[1] * 1e6:g} urad; truth: the FE gravity twist at "
           f"{N_TRUTH} other poses).*"), "",
           ("| data | fit | worst \\|err\\| dy | worst \\|err\\| dthx | dy truths in 2 sigma (worst machine, total) "
           "| dthx truths in 2 sigma (worst machine, total) |"), "|---|---|---|---|---|---|"]
    for (case, fitname), r in res.items():
        label = {"old": "old: compliances, default sigma", "new": "new: compliances + form.*, sigma auto",
                 "twin": "new, on the machine's twin (the model at the truth and equivalent scales, same noise)"}[fitname]
        out.append(f"| {case} | {label} | {max(r['dy']):.2f} % | {max(r['dthx']):.2f} % | "
                   f"{min(r['in_dy'])} of {N_TRUTH}, {sum(r['in_dy'])} of {N_TRUTH * n_m} | "
                   f"{min(r['in_dthx'])} of {N_TRUTH}, {sum(r['in_dthx'])} of {N_TRUTH * n_m} |")
    out += ["", (f"Noise estimated by `--sigma auto` (true {NOISE[0] * 1e6:g} um, {NOISE[1] * 1e6:g} urad): translations "
            f"{nz['sigma_T_mean'] * 1e6:.3f} um (range {nz['sigma_T_min'] * 1e6:.3f}-{nz['sigma_T_max'] * 1e6:.3f}), rotations "
            f"{nz['sigma_R_mean'] * 1e6:.3f} urad ({nz['sigma_R_min'] * 1e6:.3f}-{nz['sigma_R_max'] * 1e6:.3f})."), "",
            (f"**The worst dthx error with {ISSUE_DM:g} kg per limb** ({worst.label}) split along the fit's directions in "
             "parameter space, binned by how well the data pin them (the singular values sv of the prior-scaled Jacobian; "
             "a direction is pinned to 1/sqrt(1 + sv^2) prior sigmas), linearised at the midpoint between the estimate and "
             "theta* (the true compliances and the scales equivalent to the machine's idealisation), with the direction of "
             "each bin that carries most of the error and its three largest terms (in ln p, or s for a scale):"), "",
            "| part | dthx error | largest direction |", "|---|---|---|", *worst.lines, "",
            ("**The bound** (`spr3pin.studies.gravity_bound`: the expected posterior one-sigma of the gravity twist at the 12 "
             "truth poses of every machine, relative, with the model as truth, before any data): what each experiment "
             "at the machines' 24 poses x 4 loads at P can reach. "
             f"A worst-pose bound within {100 * TARGET_DTHX:g} % / {MARGIN:g} is needed for the worst error of a dozen machines "
             f"to be within {100 * TARGET_DTHX:g} %."), "", *bound, "",
            ("Model-form scales (linear, prior N(1, w^2)) and the scale each FE idealisation is equivalent to (least squares of "
            "the completed model's gravity dy, dthx at 8 poses; `form.beam_split` is below 1e-5 of the twist and left out), "
            "and the largest dthx gap the equivalent scales leave:"), "",
            "| scale | prior w | why | " + " | ".join(eq) + " |", "|---|---|---|" + "---|" * len(eq)]
    for n, w in zip(prior.names, prior.sd):
        out.append(f"| `{n}` | {w:.2f} | {WHY[n]} | " + " | ".join(f"{e[0][n]:.2f}" if n in e[0] else "-" for e in eq.values()) + " |")
    out.append("| dthx gap left | | | " + " | ".join(f"{100 * e[1]:.3f} %" for e in eq.values()) + " |")
    out += [""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _docblock.add_arguments(ap, "identify-coverage")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--machines", type=int, default=len(MACHINES), help="only the first K idealisations (a quick look)")
    ap.add_argument("--bound", action="store_true", help="print only the bound table (no FE machine, seconds)")
    a = ap.parse_args(argv)
    if a.bound:
        print("\n".join(bound_table(paper_params(), a.seeds, MACHINES[:a.machines])[0]))
        return 0
    return _docblock.finish(a, "identify-coverage", block(a.seeds, a.machines))


if __name__ == "__main__":
    assert completed  # the model the fits use
    raise SystemExit(main())

"""Coverage of the identification's gravity bands on "real machines" whose idealisation differs from the model's
(issue 23; docs/identify.md, "Model-form uncertainty").

Each machine is the FE frame (``spr3pin.fe.opensees``, OpenSees) with the paper's compliances changed by factors
drawn in [0.8, 1.4] (every default-fitted compliance) and one of the FE idealisations of the limbs' self-weight
paths (:data:`MACHINES`): the project's own (the completed model is this FE to round-off), the tube's axial
compliance at B, its bending at B (a rigid limb), no coupling spring at B, the point self-weight, and a mix.
Measured: 24 poses x 4 loads at P (fx, fy, fz 1 kN, mx 100 N m), loaded minus unloaded, noise 0.5 um / 1 urad;
with added mass: the same plus one row per pose with 20 kg added to each limb (dm_L). Truth: the FE gravity twist
at 12 other poses.

Fits, all with the completed model: **old** (the default compliances, the default sigma 1 um / 2 urad: what
``identify`` did before) and **new** (the compliances and the model-form scales ``form.*`` with their priors,
``--sigma auto``). Reported per case: worst |error| % of dy and dthx over the 12 truths and machines, and how many
truths lie inside the 2-sigma band (per machine, the worst machine and the total).

    python scripts/identify_coverage.py                          # print the markdown block
    python scripts/identify_coverage.py --write docs/identify.md # replace the block between the markers
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spr3pin.fe import opensees as fe
from spr3pin.io import write_text_atomic
from spr3pin.paper import completed
from spr3pin.registry import get_model
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import Params, paper_params
from spr3pin.spr3.paramspace import get_value, with_values
from spr3pin.studies.experiment import LoadCase
from spr3pin.studies.identify import default_fit_names, fit, make_prior, predict_gravity
from spr3pin.studies.measurements import DEFAULT_SIGMA, Measurements
from spr3pin.studies.model_form import FORM_NAMES, WHY, form_fit, form_predict_gravity, form_prior, path_twists
from spr3pin.studies.noise import fit_with_noise

BEGIN, END = "<!-- identify-coverage:begin -->", "<!-- identify-coverage:end -->"
NOISE = (0.5e-6, 1e-6)
LOADS = (LoadCase((1000.0, 0, 0, 0, 0, 0)), LoadCase((0, 1000.0, 0, 0, 0, 0)), LoadCase((0, 0, 1000.0, 0, 0, 0)),
         LoadCase((0, 0, 0, 100.0, 0, 0)))
DM = 20.0
N_POSES, N_TRUTH = 24, 12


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


def measure(truth: Params, machine: Machine, poses: np.ndarray, with_mass: bool, rng: np.random.Generator) -> Measurements:
    rows_r, rows_w, rows_m, vals = [], [], [], []
    for r in poses:
        g0 = fe.fe_deflect(truth, r, options=machine.options).total
        cases = [(c.wrench, 0.0) for c in LOADS] + ([((0.0,) * 6, DM)] if with_mass else [])
        for w, dm in cases:
            p = truth if dm == 0 else with_values(truth, ["mass.m_L"], [truth.mass.m_L + dm])
            vals.append(fe.fe_deflect(p, r, np.array(w), options=machine.options).total - g0)
            rows_r.append(r)
            rows_w.append(w)
            rows_m.append(dm)
    v = np.array(vals)
    sd = np.tile(np.array([NOISE[0]] * 3 + [NOISE[1]] * 3), (len(v), 1))
    v = v + sd * rng.standard_normal(v.shape)
    n = len(v)
    return Measurements(np.array(rows_r), np.array(rows_w, dtype=float), np.array(rows_m), v,
                        np.tile(np.array([DEFAULT_SIGMA[0]] * 3 + [DEFAULT_SIGMA[1]] * 3), (n, 1)), tuple(range(2, n + 2)))


def equivalent_scales(p0: Params, poses: np.ndarray) -> dict[str, dict[str, float]]:
    """Per FE idealisation, the model-form scales that make the completed model match its gravity twist at ``poses``
    (least squares over dy and dthx relative to the twist; the basis of the stated prior widths)."""
    out = {}
    tot, paths = path_twists(p0, poses)
    scale = np.abs(tot[:, [1, 3]]).ravel()
    A = np.stack([paths[n][:, [1, 3]].ravel() / scale for n in FORM_NAMES if n != "form.beam_split"], axis=1)
    names = [n for n in FORM_NAMES if n != "form.beam_split"]
    for m in MACHINES[1:]:
        p = with_values(p0, ["readings.self_weight"], [m.self_weight])
        g = np.array([fe.fe_deflect(p, r, options=m.options).gravity for r in poses])
        b = ((g - tot)[:, [1, 3]]).ravel() / scale
        x = np.linalg.lstsq(A, b, rcond=None)[0]
        out[m.label] = {n: 1.0 + float(v) for n, v in zip(names, x)}
    return out


def run(seeds: int) -> tuple[dict, dict[str, dict[str, float]], dict[str, float]]:
    p0 = paper_params()
    model = get_model("completed")
    names = default_fit_names(p0, model)
    old_prior = make_prior(p0, names)
    new_prior = form_prior(p0, names + list(FORM_NAMES))
    res: dict = {}
    noise: list[tuple[float, float]] = []
    for case in ("loads only", "with added mass"):
        for fitname in ("old", "new"):
            res[(case, fitname)] = {"dy": [], "dthx": [], "in_dy": [], "in_dthx": []}
    for seed in range(seeds):
        for k, mach in enumerate(MACHINES):
            s = 1000 * seed + k
            rng = np.random.default_rng(s)
            truth = truth_params(p0, s, mach)
            poses = random_workspace_poses(p0.workspace, N_POSES, seed=s + 1)
            tposes = random_workspace_poses(p0.workspace, N_TRUTH, seed=s + 2)
            gt = np.array([fe.fe_deflect(truth, r, options=mach.options).gravity for r in tposes])
            for case, with_mass in (("loads only", False), ("with added mass", True)):
                meas = measure(truth, mach, poses, with_mass, rng)
                f_old = fit(model, p0, old_prior, meas)
                pr_old = predict_gravity(model, f_old, tposes)
                f_new, _, est = fit_with_noise(lambda m: form_fit(model, p0, new_prior, m), meas)
                noise.append(est.sigma)
                pr_new = form_predict_gravity(model, f_new, tposes)
                for fitname, pr in (("old", pr_old), ("new", pr_new)):
                    r = res[(case, fitname)]
                    for c, j in (("dy", 1), ("dthx", 3)):
                        err = pr.gravity[:, j] - gt[:, j]
                        r[c].append(float(np.max(np.abs(err / gt[:, j]))) * 100)
                        r[f"in_{c}"].append(int(np.sum(np.abs(err) <= 2 * pr.sd[:, j])))
            print(f"seed {seed} machine {mach.label}: done", file=sys.stderr)
    nz = np.array(noise)
    return res, equivalent_scales(p0, random_workspace_poses(p0.workspace, 8, seed=3)), {
        "sigma_T_mean": float(nz[:, 0].mean()), "sigma_T_min": float(nz[:, 0].min()), "sigma_T_max": float(nz[:, 0].max()),
        "sigma_R_mean": float(nz[:, 1].mean()), "sigma_R_min": float(nz[:, 1].min()), "sigma_R_max": float(nz[:, 1].max())}


def block(seeds: int) -> str:
    res, eq, nz = run(seeds)
    p0 = paper_params()
    prior = form_prior(p0, list(FORM_NAMES))
    n_m = seeds * len(MACHINES)
    out = [BEGIN, "", (f"*Generated by `python scripts/identify_coverage.py` ({n_m} machines: {seeds} seeds x {len(MACHINES)} "
           f"FE idealisations; compliances x U(0.8, 1.4); {N_POSES} poses x {len(LOADS)} loads at P, noise "
           f"{NOISE[0] * 1e6:g} um / {NOISE[1] * 1e6:g} urad; truth: the FE gravity twist at {N_TRUTH} other poses).*"), "",
           ("| data | fit | worst \\|err\\| dy | worst \\|err\\| dthx | dy truths in 2 sigma (worst machine, total) "
           "| dthx truths in 2 sigma (worst machine, total) |"), "|---|---|---|---|---|---|"]
    for (case, fitname), r in res.items():
        label = "old: compliances, default sigma" if fitname == "old" else "new: compliances + form.*, sigma auto"
        out.append(f"| {case} | {label} | {max(r['dy']):.2f} % | {max(r['dthx']):.2f} % | "
                   f"{min(r['in_dy'])} of {N_TRUTH}, {sum(r['in_dy'])} of {N_TRUTH * n_m} | "
                   f"{min(r['in_dthx'])} of {N_TRUTH}, {sum(r['in_dthx'])} of {N_TRUTH * n_m} |")
    out += ["", (f"Noise estimated by `--sigma auto` (true {NOISE[0] * 1e6:g} um, {NOISE[1] * 1e6:g} urad): translations "
            f"{nz['sigma_T_mean'] * 1e6:.3f} um (range {nz['sigma_T_min'] * 1e6:.3f}-{nz['sigma_T_max'] * 1e6:.3f}), rotations "
            f"{nz['sigma_R_mean'] * 1e6:.3f} urad ({nz['sigma_R_min'] * 1e6:.3f}-{nz['sigma_R_max'] * 1e6:.3f})."), "",
            ("Model-form scales (linear, prior N(1, w^2)) and the scale each FE idealisation is equivalent to (least squares of "
            "the completed model's gravity dy, dthx at 8 poses; `form.beam_split` is below 1e-5 of the twist and left out):"), "",
            "| scale | prior w | why | " + " | ".join(eq) + " |", "|---|---|---|" + "---|" * len(eq)]
    for n, w in zip(prior.names, prior.sd):
        out.append(f"| `{n}` | {w:.2f} | {WHY[n]} | " + " | ".join(f"{e[n]:.2f}" if n in e else "-" for e in eq.values()) + " |")
    out += ["", END]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", type=Path, help="replace the block between the markers in this file")
    ap.add_argument("--seeds", type=int, default=2)
    a = ap.parse_args(argv)
    text = block(a.seeds)
    if a.write is None:
        print(text)
        return 0
    doc = a.write.read_text()
    if BEGIN not in doc:
        raise SystemExit(f"{a.write}: no {BEGIN} marker")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    write_text_atomic(a.write, head + text + tail)
    return 0


if __name__ == "__main__":
    assert completed  # the model the fits use
    raise SystemExit(main())

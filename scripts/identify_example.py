"""The worked example of docs/identify.md: identify the compliances from synthetic finite-element measurements.

1. Design 60 measurements (`spr3pin identify --design 60`, loads at P) and a second plan with a 20 kg mass
   added to each limb among the load cases.
2. "Measure" them on the OpenSees model (spr3pin.fe) of a machine whose compliances differ from the paper's
   (TRUTH), loaded minus unloaded at each pose, plus Gaussian noise (1 um, 2 urad).
3. Fit (`spr3pin identify --data ... --predict ...`) with the paper's closed form, report, and compare the
   predicted gravity sag with the FE truth over the workspace; the figure of prior versus posterior bands.
4. Calibration: 250 noise draws with the model itself as truth (compliances drawn from the prior), the
   coverage of the one- and two-sigma bands; chi2/dof.
5. Timing of a fit of 100 measurements and 10 parameters on one core.

    python scripts/identify_example.py                         # print the markdown block
    python scripts/identify_example.py --write docs/identify.md  # replace the block between the markers
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core (BLAS threads), for the timing
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import contextlib
import io
import sys
import time
from pathlib import Path

import _docblock
import numpy as np
from tqdm import tqdm

from spr3pin.cli import main
from spr3pin.errors import InputError
from spr3pin.fe import opensees as fe
from spr3pin.io import write_text_atomic
from spr3pin.registry import get_model, model_names
from spr3pin.spr3.kinematics import cylinder_points, random_workspace_poses
from spr3pin.spr3.params import Params, paper_params
from spr3pin.spr3.paramspace import get_value
from spr3pin.studies.experiment import DEFAULT_LOADS, candidates
from spr3pin.studies.identifiability import identifiability, short
from spr3pin.studies.identify import (
    default_fit_names,
    fit,
    make_prior,
    predict_gravity,
    predict_measurements,
)
from spr3pin.studies.identify_plots import plot_gravity_bands
from spr3pin.studies.measurements import (
    Measurements,
    measurements_csv,
    read_measurements,
)
from spr3pin.studies.quadrature import cylinder_rule

#: The model fitted (the command's default): the completed closed form when it is registered, else the paper's.
MODEL = "completed" if "completed" in model_names() else "paper"
#: Every closed form of the registry, for the comparison of the predictions with the FE truth.
CLOSED_FORMS = tuple(m for m in ("completed", "paper") if m in model_names())
OUT = Path("docs/identify_example")
FIG = Path("docs/img/identify_bands.png")
SIGMA = (1e-6, 2e-6)
#: The "real machine": the paper's data with these compliances changed (factors).
TRUTH = {"compliance.c_motor": 1.25, "compliance.c_y4y4_pjoint": 0.8, "compliance.c_bearing": 1.3,
         "compliance.s_joint.1.xx": 1.3, "compliance.c_x5a5_rjoint": 0.75, "compliance.c_y5y5_rjoint": 1.4,
         "compliance.c_y4y4_lbody_max": 1.2, "compliance.c_z5z5_rjoint": 0.7}
#: The ten parameters of the timing run.
TEN = ("compliance.c_motor", "compliance.c_bearing", "compliance.c_nut", "compliance.c_y4y4_pjoint", "compliance.c_y5y5_rjoint",
       "compliance.c_x5a5_rjoint", "compliance.c_y4y4_lbody_max", "compliance.c_z4z4_lbody", "compliance.s_joint.1.xx",
       "compliance.s_joint.3.yy")
SCALE = (1e3,) * 3 + (1e4,) * 3  # mm, 1e-4 rad
#: The fitted set of this example: the compliances alone (the model's form taken as exact; the model-form scales,
#: the command's default with ``completed``, are the subject of scripts/identify_coverage.py).
FIT = ("--fit", "compliances")


def run_cli(argv: list[str]) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(argv)
    if rc:
        raise SystemExit(f"spr3pin {' '.join(argv)} failed ({rc})")
    return buf.getvalue()


def truth_params(p0: Params) -> Params:
    from spr3pin.spr3.paramspace import with_values

    return with_values(p0, list(TRUTH), [float(get_value(p0, n)) * f for n, f in TRUTH.items()], what="truth")


def fe_measure(truth: Params, m: Measurements) -> np.ndarray:
    """(N, 6) FE twists, loaded (wrench, m_L + dm_L) minus unloaded (no wrench, m_L), at each row's pose."""
    from spr3pin.spr3.paramspace import with_values

    out = np.zeros((m.size, 6))
    unloaded: dict[tuple, np.ndarray] = {}
    for i in tqdm(range(m.size), desc="FE measurements", leave=False):
        key = tuple(m.poses[i])
        if key not in unloaded:
            unloaded[key] = fe.fe_deflect(truth, m.poses[i]).total
        p = truth if m.added_mass[i] == 0 else with_values(truth, ["mass.m_L"], [truth.mass.m_L + m.added_mass[i]])
        out[i] = fe.fe_deflect(p, m.poses[i], m.wrenches[i]).total - unloaded[key]
    return out


def fe_gravity(truth: Params, poses: np.ndarray) -> np.ndarray:
    return np.array([fe.fe_deflect(truth, r).gravity for r in tqdm(poses, desc="FE gravity", leave=False)])


def draw_truth(p0: Params, prior, rng: np.random.Generator) -> tuple[np.ndarray, Params]:
    """Compliances drawn from the prior; a draw outside the valid region (c_min > c_max) is drawn again."""
    for _ in range(1000):
        theta = prior.theta0 + prior.sd * rng.standard_normal(prior.size)
        with contextlib.suppress(InputError):
            return theta, prior.params(p0, theta)
    raise RuntimeError("no valid draw in 1000")


def coverage(p0: Params, model, plan: Measurements, draws: int, seed: int, rel: float = 0.3) -> dict[str, float]:
    """Coverage of the 1- and 2-sigma bands over ``draws`` truths drawn from the prior (the model as truth)."""
    prior = make_prior(p0, default_fit_names(p0, model), default=rel)
    targets = random_workspace_poses(p0.workspace, 20, seed=seed + 1)
    rule = cylinder_rule(p0.workspace, 4, 8, 2)
    rng = np.random.default_rng(seed)
    hits: dict[str, list[np.ndarray]] = {k: [] for k in ("dy1", "dy2", "dthx1", "dthx2", "mean1", "mean2", "par1", "par2")}
    chi = []
    for _ in tqdm(range(draws), desc="calibration draws", leave=False):
        theta, truth = draw_truth(p0, prior, rng)
        clean = predict_measurements(model, truth, plan)
        m = Measurements(plan.poses, plan.wrenches, plan.added_mass, clean + plan.sd * rng.standard_normal(clean.shape), plan.sd,
                         plan.lines)
        f = fit(model, p0, prior, m)
        chi.append(f.chi2 / f.dof)
        pr = predict_gravity(model, f, np.concatenate([targets, rule.points]))
        g = model(truth, pr.poses, None)
        n = len(targets)
        err, sd = pr.gravity[:n] - g[:n], pr.sd[:n]
        mean_err = rule.mean(pr.gravity[n:] - g[n:])[[1, 3]]
        Gm = rule.mean(pr.jacobian[n:])[[1, 3]]  # (2, p)
        mean_sd = np.sqrt(np.einsum("ck,kl,cl->c", Gm, f.covariance, Gm))
        zp = (f.theta - theta) / f.sd
        for s in (1, 2):
            hits[f"dy{s}"].append(np.abs(err[:, 1]) <= s * sd[:, 1])
            hits[f"dthx{s}"].append(np.abs(err[:, 3]) <= s * sd[:, 3])
            hits[f"mean{s}"].append(np.abs(mean_err) <= s * mean_sd)
            hits[f"par{s}"].append(np.abs(zp) <= s)
    out = {k: float(np.mean(v)) for k, v in hits.items()}
    # standard error over the draws (the poses of one draw are strongly correlated: the draw is the unit)
    out.update({f"{k}_se": float(np.std([np.mean(x) for x in v], ddof=1) / np.sqrt(len(v))) for k, v in hits.items()})
    out["chi2_dof"] = float(np.mean(chi))
    out["chi2_dof_sd"] = float(np.std(chi, ddof=1))
    out["draws"] = draws
    out["parameters"] = prior.size
    return out


def timing(p0: Params, model, repeats: int = 3) -> dict[str, float]:
    prior = make_prior(p0, TEN)
    plan = candidates(p0, DEFAULT_LOADS, random_workspace_poses(p0.workspace, 17, seed=9)).take(np.arange(100))
    truth = prior.params(p0, prior.theta0 + 0.5 * prior.sd)
    rng = np.random.default_rng(4)
    clean = predict_measurements(model, truth, plan)
    m = Measurements(plan.poses, plan.wrenches, plan.added_mass, clean + plan.sd * rng.standard_normal(clean.shape), plan.sd, plan.lines)
    out = {}
    for jac in ("analytic", "fd"):
        ts = []
        for _ in range(repeats):
            t = time.perf_counter()
            fit(model, p0, prior, m, jacobian=jac)
            ts.append(time.perf_counter() - t)
        out[jac] = float(np.median(ts))
    out["load"] = os.getloadavg()[0]
    return out


def fmt_table(rows: list[list[str]], head: list[str], align: str) -> str:
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---:" if a == "r" else "---" for a in align) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def compute(draws: int) -> str:
    p0 = paper_params()
    model = get_model(MODEL)
    OUT.mkdir(parents=True, exist_ok=True)
    truth = truth_params(p0)
    md: list[str] = []
    # 1. plans
    plan_p, plan_m = OUT / "plan.csv", OUT / "plan_mass.csv"
    design_p = run_cli(["identify", "--design", "60", "--out", str(plan_p), "--model", MODEL, *FIT])
    design_m = run_cli(["identify", "--design", "60", "--out", str(plan_m), "--model", MODEL, *FIT, "--loads", "fx=1000", "fy=-1000",
                        "fz=1000", "mx=100", "my=100", "mz=100", "dm_L=20"])
    # 2. FE measurements
    rng = np.random.default_rng(2026)
    results = {}
    for tag, path in (("loads at P", plan_p), ("with added limb mass", plan_m)):
        plan = read_measurements(path, SIGMA, require_values=False)
        clean = fe_measure(truth, plan)
        noisy = clean + plan.sd * rng.standard_normal(clean.shape)
        meas = Measurements(plan.poses, plan.wrenches, plan.added_mass, noisy, plan.sd, plan.lines)
        data = OUT / ("measurements.csv" if tag == "loads at P" else "measurements_mass.csv")
        write_text_atomic(data, measurements_csv(meas, with_sd=False))
        dm = plan.added_mass > 0
        gap = {}
        for name in CLOSED_FORMS:  # the FE against each closed form at the true compliances, noise-free
            mc = predict_measurements(get_model(name), truth, plan)
            gap[name, "P"] = float(np.abs(clean[~dm] - mc[~dm]).max() / np.abs(clean[~dm]).max())
            if dm.any():
                gap[name, "dm"] = float(np.abs(clean[dm] - mc[dm]).max() / plan.sd[0, 0])
                gap[name, "dm_rel"] = float(np.abs(clean[dm] - mc[dm]).max() / np.abs(clean[dm]).max())
        results[tag] = (plan, meas, data, gap)
    poses = OUT / "poses.csv"
    write_text_atomic(poses, "x,y,z\n0,-0.2,1.42\n0.75,-0.2,1.42\n")
    fitted = OUT / "fitted.toml"
    report = run_cli(["identify", "--data", str(results["loads at P"][2]), "--out", str(fitted), "--predict", str(poses), "--model", MODEL, *FIT])
    report_m = run_cli(["identify", "--data", str(results["with added limb mass"][2]), "--out", str(OUT / "fitted_mass.toml"),
                        "--model", MODEL, *FIT])
    # 3. predictions against the FE truth
    prior = make_prior(p0, default_fit_names(p0, model))  # the fitted model's
    line_x = np.linspace(-p0.workspace.R, p0.workspace.R, 25)
    line = cylinder_points(p0.workspace, np.abs(line_x), np.where(line_x < 0, np.pi, 0.0), np.full_like(line_x, p0.workspace.H + p0.workspace.h / 2))
    rule = cylinder_rule(p0.workspace, 4, 8, 2)
    fe_line, fe_rule = fe_gravity(truth, line), fe_gravity(truth, rule.points)
    rows = []
    fits = {}
    for name in CLOSED_FORMS:
        mod = get_model(name)
        pri = make_prior(p0, default_fit_names(p0, mod))
        for tag, (plan, meas, data, gap) in results.items():
            f = fit(mod, p0, pri, meas)
            if name == MODEL:
                fits[tag] = f
            pr = predict_gravity(mod, f, rule.points)
            mean, G = rule.mean(pr.gravity), rule.mean(pr.jacobian)
            for j, c in ((1, "dy (mm)"), (3, "dthx (1e-4 rad)")):
                sd = float(np.sqrt(G[j] @ f.covariance @ G[j]))
                sd0 = float(np.sqrt(G[j] @ np.diag(pri.sd**2) @ G[j]))
                t_fe = float(rule.mean(fe_rule)[j])
                t_model = float(rule.mean(mod(truth, rule.points, None))[j])
                nominal = float(rule.mean(mod(p0, rule.points, None))[j])
                sc = SCALE[j]
                rows.append([name, tag, f"mean gravity {c}", f"{nominal * sc:.5g} ± {sd0 * sc:.2g}", f"{mean[j] * sc:.5g} ± {sd * sc:.2g}",
                             f"{t_fe * sc:.5g}", f"{(mean[j] - t_fe) / sd:+.1f}", f"{t_model * sc:.5g}", f"{(mean[j] - t_model) / sd:+.1f}"])
    rec = []
    truth_theta = {n: np.log(abs(float(get_value(truth, n)))) for n in prior.names}
    for tag, f in fits.items():
        ident = identifiability(f)
        for g in ident.tied:
            idx = [prior.names.index(n) for n in g.names]
            a = np.array(g.coefficients)
            grad = np.zeros(prior.size)
            grad[idx] = a * f.values[idx]
            sd = float(np.sqrt(grad @ f.covariance @ grad))
            s_true = float(a @ np.exp([truth_theta[n] for n in g.names]))
            s_fit = float(a @ f.values[idx])
            rec.append([tag, g.description, f"{a @ prior.nominal[idx]:.4g}", f"{s_true:.4g}", f"{s_fit:.4g} ± {sd / s_fit:.2%}",
                        f"{(s_fit - s_true) / sd:+.2f}"])
        for k, n in enumerate(prior.names):
            if ident.sd_ratio[n] < 0.9:
                t = np.exp(truth_theta[n])
                rec.append([tag, short(n), f"{prior.nominal[k]:.4g}", f"{t:.4g}", f"{f.values[k]:.4g} ± {f.sd[k]:.2%}",
                            f"{(f.theta[k] - truth_theta[n]) / f.sd[k]:+.2f}"])
    f = fits["loads at P"]
    pr_line = predict_gravity(model, f, line)
    plot_gravity_bands(FIG, line_x, (model(p0, line, None), pr_line.prior_sd), (pr_line.gravity, pr_line.sd),
                       {"FE truth": fe_line, f"{MODEL} model at the true compliances": model(truth, line, None)},
                       [(1, "gravity dy (mm)", 1e3), (3, "gravity dθx (1e-4 rad)", 1e4)],
                       f"gravity sag along y = -f, z = H + h/2: prior vs posterior from 60 FE measurements (loads at P), model {MODEL}",
                       xlabel="x (m)")
    # 4. calibration and 5. timing
    cov = {(tag, rel): coverage(p0, model, results[tag][0], draws, seed=7, rel=rel) for tag in results for rel in (0.3, 0.1)}
    tm = timing(p0, model)
    # ---- markdown
    gp, gm = results["loads at P"][3], results["with added limb mass"][3]
    md.append(f"Regenerate with `python scripts/identify_example.py --write docs/identify.md` (model `{MODEL}`; files in "
              f"`{OUT}/`, figure `{FIG}`).")
    md.append("")
    md.append("**The design** (`spr3pin identify --design 60 --fit compliances --out plan.csv`), loads at P only, then with a 20 kg mass added "
              "to each limb as a seventh load case:")
    md.append("")
    md.append("```\n" + design_p.strip() + "\n```\n\n```\n" + design_m.strip() + "\n```")
    md.append("")
    md.append("**The FE measurements against the closed forms at the true compliances**, noise-free (largest difference, "
              "relative to the largest value; for the added-mass rows also in noise sigmas):")
    md.append("")
    md.append(fmt_table([[name, f"{gp[name, 'P']:.1e}", f"{gm[name, 'P']:.1e}", f"{gm[name, 'dm_rel']:.1e} ({gm[name, 'dm']:.2g} σ)"]
                         for name in CLOSED_FORMS], ["model", "loads at P (plan 1)", "loads at P (plan 2)", "added-mass rows"], "lrrr"))
    md.append("")
    md.append("**The fit** (`spr3pin identify --data measurements.csv --fit compliances --out fitted.toml --predict poses.csv`):")
    md.append("")
    md.append("```\n" + report.strip() + "\n```")
    md.append("")
    md.append("With the added-mass rows (`measurements_mass.csv`), the same fit's summary line and identifiability:")
    md.append("")
    keep = [ln for ln in report_m.splitlines() if ln.startswith(("fit of", "identifiability", "  pinned", "  only", "  unseen"))]
    md.append("```\n" + "\n".join(keep) + "\n```")
    md.append("")
    md.append("**Recovery**: the sums the data see (tied groups) and every parameter whose sigma the data shrink by more "
              "than 10 %, against the truth; z = (fitted − true) / posterior sigma (for a sum: of the sum, propagated):")
    md.append("")
    md.append(fmt_table(rec, ["data", "quantity", "prior", "true", "fitted ± posterior sigma", "z"], "llrrrr"))
    md.append("")
    md.append("**Workspace-mean gravity sag** (second Eq. 33, a 4 x 8 x 2 rule) before and after, against the FE truth and "
              "against the fitted model at the true compliances, for each closed form; z = (posterior − truth) / posterior sigma:")
    md.append("")
    md.append(fmt_table(rows, ["model", "data", "quantity", "prior", "posterior", "FE truth", "z vs FE", "model at truth", "z vs model"],
                        "lllrrrrrr"))
    md.append("")
    md.append(f"![prior vs posterior bands of the gravity dy and dthx]({Path('img') / FIG.name})")
    md.append("")
    c0 = next(iter(cov.values()))
    md.append(f"**Coverage** of the bands over {c0['draws']} noise draws, each with its own truth drawn from the "
              f"prior (the {MODEL} model as truth: this tests the estimator's calibration, not the model), the default "
              f"{c0['parameters']} parameters, the two plans above, priors of 30 % (the default) and 10 %; gravity at 20 random "
              "workspace poses, its two workspace means, and the parameters themselves; ± one standard error over the draws (the "
              "poses of one draw are strongly correlated, so the draw is the unit). Expected: 68.3 % (1σ) and 95.4 % (2σ).")
    md.append("")
    crow = []
    for (tag, rel), c in cov.items():
        crow.append([tag, f"{rel:.0%}"] + [f"{c[k]:.1%} ± {c[k + '_se']:.1%}" for k in ("dy1", "dy2", "dthx1", "dthx2", "mean1", "mean2", "par1", "par2")]
                    + [f"{c['chi2_dof']:.3f} ± {c['chi2_dof_sd']:.3f}"])
    md.append(fmt_table(crow, ["plan", "prior", "dy 1σ", "dy 2σ", "dθx 1σ", "dθx 2σ", "means 1σ", "means 2σ", "params 1σ", "params 2σ",
                               "χ²/dof (mean ± sd)"], "lrrrrrrrrrr"))
    md.append("")
    md.append(f"**Speed** (one core, BLAS threads 1, load average {tm['load']:.2f}): a fit of 100 measurements (600 values) and "
              f"10 parameters takes {tm['analytic']:.2f} s with the exact Jacobian and {tm['fd']:.2f} s with the batched "
              f"finite-difference one (median of 3).")
    return "\n".join(md)


def main_(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", metavar="MD", help="replace the identify block of this markdown file")
    ap.add_argument("--draws", type=int, default=250, help="calibration draws per row of the coverage table (default 250)")
    args = ap.parse_args(argv)
    if not fe.fe_available():
        print("OpenSeesPy is missing (pip install -e '.[fe]')", file=sys.stderr)
        return 1
    block = compute(args.draws)  # its timings change from run to run: no --check
    if args.write:
        _docblock.write(args.write, "identify", block)
    else:
        print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main_())

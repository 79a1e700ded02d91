"""``spr3pin identify``: fit the compliances to measured deflections (``--data``), or plan the measurements (``--design``)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import check_output_dir, check_output_file, write_text_atomic
from ..registry import get_model
from ..spr3.params import Params
from ..studies.experiment import (
    CRITERIA,
    DEFAULT_LOADS,
    TARGETS,
    LoadCase,
    candidates,
    design,
    parse_load,
)
from ..studies.identifiability import identifiability, short
from ..studies.identify import (
    DEFAULT_PRIOR_REL,
    Fit,
    default_fit_names,
    fit,
    fitted_params_toml,
    make_prior,
    parse_prior,
    predict_gravity,
    worst_residuals,
)
from ..studies.measurements import (
    AXIS_COLUMNS,
    DEFAULT_SIGMA,
    KNOWN_COLUMNS,
    RPY_COLUMNS,
    TWIST_COLUMNS,
    measurements_csv,
    read_measurements,
    read_poses,
)
from ..studies.model_form import (
    FORM_NAMES,
    FORM_SET,
    WHY,
    form_design,
    form_fit,
    form_names_in,
    form_predict_gravity,
    form_prior,
)
from ..studies.noise import NoiseEstimate, fit_with_noise, uses_default_sd
from ..studies.pose_file import read_pose_table
from ._common import (
    add_json_arg,
    add_model_arg,
    add_parallel_args,
    add_params_arg,
    bounded_int,
    check_poses,
    executor_from,
    finite_float,
    model_from,
    parallel_given,
    params_from,
    print_json,
)
from .machine_args import add_robot_arg, robot_from

__all__ = ["DEFAULT_MODEL", "DEFAULT_SET", "GRAVITY_LOADS", "ROBOT_DEFAULT_SET", "add_parser", "gravity_loads", "run"]

DEFAULT_SET = "compliances"
#: With --robot: the default fitted set, every spring block's scale.
ROBOT_DEFAULT_SET = "blocks"
#: The model fitted by default: the closed form that matches the FE frame in the limbs' load path too.
DEFAULT_MODEL = "completed"
#: --design --target gravity's extra candidate load cases: 20 kg added to each limb, and the limb's own mass m_L once
#: more (added by :func:`gravity_loads`): an added-mass row carries the limbs' weight path scaled by dm / m_L, so
#: its information grows as dm^2 (docs/identify.md, "What 20 kg per limb can and cannot calibrate").
GRAVITY_LOADS = ("dm_L=20",)


def gravity_loads(params: Params) -> tuple[LoadCase, ...]:
    """--target gravity's added-mass candidates: :data:`GRAVITY_LOADS` and dm_L = m_L (the limbs' own mass)."""
    cases = [parse_load(t) for t in GRAVITY_LOADS]
    own = LoadCase((0.0,) * 6, float(params.mass.m_L))
    return tuple(cases + ([own] if all(c.added_mass != own.added_mass for c in cases) else []))


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "identify", help="fit the compliances to measured deflections of P, or design the measurements",
        description="Elastostatic identification (spr3pin/data/docs/identify.md). With --data: weighted non-linear least squares in ln p "
        "with a Gaussian prior, written as a complete parameter file (--out); the report gives each parameter's prior, fitted "
        "value and posterior one-sigma, chi2/dof, the worst residuals and what the data can and cannot identify. With "
        "--design N: the N poses x load cases of a workspace grid that best pin down the workspace-mean gravity dy and dthx, "
        "written in the input format with empty measurement cells (--out). With --robot DIR: the same for a machine from files "
        "(default fitted set: every spring block's scale; exact Jacobian; the design's targets the workspace-mean gravity sag "
        "along gravity in the machine's axes and its largest mean rotation unless that is zero to round-off; --out a folder with the fitted machine's files, which "
        "every --robot command reads). CSV columns: " + ", ".join(KNOWN_COLUMNS) + " (roll, pitch, yaw: the tool orientation, or ax, ay, az: the tool axis; --robot only, the columns of "
        "deflect --poses).",
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--data", metavar="FILE.csv", help="measurements, one per row (columns: see spr3pin/data/docs/identify.md)")
    what.add_argument("--design", type=bounded_int(1, 10_000), metavar="N", help="plan N measurements instead of fitting")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="output: the fitted parameter file (TOML) with --data (with --robot: a folder for the fitted machine's files), "
                   "the plan (CSV) with --design")
    p.add_argument("--fit", nargs="+", metavar="NAME", default=None,
                   help=f"parameters to fit (section.field, e.g. compliance.c_motor mass.m_L); '{DEFAULT_SET}' stands for "
                   "the default set: every compliance coefficient of Tables 2-5 that the model uses, except the couplings, L0, EA and the lead; "
                   f"'{FORM_SET}' the model-form scales of the completed model's self-weight paths ({', '.join(FORM_NAMES)}); "
                   f"default: '{DEFAULT_SET} {FORM_SET}' with the completed model, '{DEFAULT_SET}' with another; "
                   f"with --robot: names of spr3pin params --robot, '{ROBOT_DEFAULT_SET}' (default) every spring block's scale")
    p.add_argument("--prior", action="append", default=[], metavar="NAME=REL",
                   help="prior one-sigma of ln p for one fitted parameter, e.g. compliance.c_motor=10%% (repeatable)")
    p.add_argument("--prior-default", type=str, default=f"{DEFAULT_PRIOR_REL:.0%}", metavar="REL",
                   help=f"prior one-sigma of ln p for the others (default {DEFAULT_PRIOR_REL * 100:.0f}%%)")
    p.add_argument("--sigma", nargs="+", type=_sigma_item, default=list(DEFAULT_SIGMA), metavar="T R | auto",
                   help=f"noise one-sigma of translations (m) and rotations (rad) where the file has no sd_ column "
                   f"(default {DEFAULT_SIGMA[0]:g} {DEFAULT_SIGMA[1]:g}); 'auto' (with --data, a file without sd_ values): "
                   "estimated from the residuals, reported with its uncertainty")
    p.add_argument("--predict", metavar="POSES.csv",
                   help="with --data: predict the gravity twist at these poses (columns x, y, z) with one-sigma bands")
    p.add_argument("--loads", nargs="+", metavar="LOAD", default=None,
                   help="with --design: candidate load cases, each KEY=VALUE[,KEY=VALUE] with keys fx fy fz mx my mz (N, N m, "
                   "at P) and dm_L (kg added to each limb); default: 1 kN along each axis and 100 N m about each")
    p.add_argument("--measure", nargs="+", metavar="COMP", default=list(TWIST_COLUMNS), choices=TWIST_COLUMNS,
                   help="with --design: the components the instrument measures (default all six; a tracker: dx dy dz)")
    p.add_argument("--criterion", choices=CRITERIA, default="variance",
                   help="with --design: 'variance' (of the workspace-mean gravity dy and dthx; default) or 'd-optimal'")
    p.add_argument("--target", choices=("mean", "gravity"), default="mean",
                   help="with --design: 'mean' (default: the workspace-mean gravity dy and dthx) or 'gravity' (the same "
                   "targets, with added-mass rows dm_L=20 and dm_L=m_L among the candidates and the band after each proposed row)")
    p.add_argument("--jacobian", choices=("auto", "analytic", "fd"), default="auto",
                   help="Jacobian of the fit: exact for the closed form ('analytic'), batched central differences ('fd'); default auto")
    add_robot_arg(p, axis=False)
    add_model_arg(p, default=None, default_text=f"{DEFAULT_MODEL} (the paper's closed form plus the three terms of spr3pin/data/docs/fe.md)")
    add_params_arg(p)
    add_json_arg(p)
    add_parallel_args(p)
    return p


def _sigma_item(text: str) -> float | str:
    """argparse type of --sigma: a finite float, or 'auto'."""
    return "auto" if text.strip().lower() == "auto" else finite_float(text)


def _sigma(args: argparse.Namespace) -> tuple[tuple[float, float], bool]:
    """(sigma, auto) of --sigma: two finite numbers > 0, or the one word 'auto' (start from the default)."""
    v = list(args.sigma)
    if v == ["auto"]:
        return DEFAULT_SIGMA, True
    if len(v) != 2 or any(isinstance(x, str) for x in v):
        raise InputError(f"--sigma takes two numbers T R (m, rad) or the word auto; got {' '.join(str(x) for x in v)}")
    return (float(v[0]), float(v[1])), False


def _prior(args: argparse.Namespace, params, model):
    names: list[str] = []
    default_set = [DEFAULT_SET, FORM_SET] if args.model == DEFAULT_MODEL else [DEFAULT_SET]
    for n in args.fit or default_set:
        names += default_fit_names(params, model) if n == DEFAULT_SET else (list(FORM_NAMES) if n == FORM_SET else [n])
    _, default = parse_prior(f"default={args.prior_default}")
    widths = dict(parse_prior(t) for t in args.prior)
    if form_names_in(names) or form_names_in(list(widths)):
        return form_prior(params, names, widths, default)
    return make_prior(params, names, widths, default)


def run(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return _run_robot(args)
    ex = executor_from(args)
    check_output_file(args.out, "--out")
    with ex.connected() as ex:  # one connection to a --scheduler for the whole run
        return _run(args, ex)


def _run(args: argparse.Namespace, ex) -> int:
    """The built-in 3-SPR's fit or design; the finite-difference Jacobian's model calls on ``ex``."""
    params = params_from(args)
    args.model = model_from(args, args.model or DEFAULT_MODEL)
    model = get_model(args.model)
    sigma, auto = _sigma(args)
    prior = _prior(args, params, model)
    with_form = form_names_in(prior.names)
    if with_form and args.model != DEFAULT_MODEL:
        raise InputError(f"the model-form parameters (form.*) scale the completed model's load paths: use --model {DEFAULT_MODEL}")
    if args.design is not None:
        if auto:
            raise InputError("--sigma auto estimates the noise from the residuals of a fit: it belongs to --data")
        return _run_design(args, params, model, prior, sigma, ex)
    if args.loads is not None or args.measure != list(TWIST_COLUMNS) or args.target != "mean":
        raise InputError("--loads, --measure and --target belong to --design")
    meas = read_measurements(args.data, sigma)
    if meas.axes is not None or meas.rpy is not None:
        cols = AXIS_COLUMNS if meas.axes is not None else RPY_COLUMNS
        raise InputError(f"{args.data}: the orientation columns {', '.join(cols)} need --robot (a machine from files)")
    check_poses(params, meas.poses, f"--data {args.data}", "measurement_rows")
    poses = read_poses(args.predict) if args.predict is not None else None
    if poses is not None:
        check_poses(params, poses, f"--predict {args.predict}", "predict_poses")

    def one(m):
        if with_form:
            return form_fit(model, params, prior, m, jacobian=args.jacobian, executor=ex)
        return fit(model, params, prior, m, jacobian=args.jacobian, executor=ex)

    f, meas, noise = _fit_noise(args, one, meas, sigma, auto)
    pred = None
    if poses is not None:
        pred = (form_predict_gravity(model, f, poses, jacobian=args.jacobian, executor=ex) if with_form
                else predict_gravity(model, f, poses, jacobian=args.jacobian, executor=ex))
    out = write_text_atomic(Path(args.out), fitted_params_toml(f, str(args.data), args.model))
    return _report(args, f, meas, pred, str(out), args.model, noise)


def _fit_noise(args: argparse.Namespace, one, meas, sigma, auto: bool):
    """The fit, with --sigma auto's estimate of the noise (spr3pin.studies.noise) or with the given sigmas."""
    if not auto:
        return one(meas), meas, None
    if not uses_default_sd(meas, sigma):
        raise InputError(f"{args.data}: --sigma auto estimates the noise of a file without sd_ values; this one gives them")
    return fit_with_noise(one, meas)


def _noise_lines(noise: NoiseEstimate | None, args: argparse.Namespace) -> list[str]:
    if noise is None:
        return [(f"noise: as given (the file's sd_ values, else --sigma {' '.join(f'{float(x):g}' for x in args.sigma)}); "
                "not estimated: chi2/dof far from 1 says the sigmas are off (--sigma auto estimates them)")]
    return [(f"noise estimated from the residuals (--sigma auto, {noise.rounds} rounds): translations {noise.sigma[0]:.3g} m "
            f"+- {noise.rel_sd[0]:.1%}, rotations {noise.sigma[1]:.3g} rad +- {noise.rel_sd[1]:.1%} (chi2 with "
            f"{noise.dof[0]:.1f} and {noise.dof[1]:.1f} dof); the posterior and the bands are those of these sigmas")]


def _form_lines(f: Fit) -> list[str]:
    names = [n for n in f.prior.names if n.startswith("form.")]
    if not names:
        return ["model form: none fitted; the bands take the model's idealisation of the limbs' self-weight paths as exact"]
    out = [("model-form scales (linear, prior N(1, w^2); the idealisation of the limbs' self-weight paths, "
           "spr3pin/data/docs/identify.md): loads at P cancel the machine's weight, so only added-mass rows (dm_L) see them")]
    for n in names:
        k = f.prior.names.index(n)
        out.append(f"  {n:<24s} w {f.prior.sd[k]:.2f}  fitted {f.values[k]:.3f} +- {f.sd[k]:.3f}  ({WHY[n]})")
    return out


def _report(args: argparse.Namespace, f: Fit, meas, pred, out: str, model_name: str, noise: NoiseEstimate | None = None, *,
            form_applies: bool = True) -> int:
    """The report of a fit (text or JSON), the same for the 3-SPR and a machine from files."""
    prior = f.prior
    ident = identifiability(f)
    worst = worst_residuals(f, meas)
    rows = _parameter_rows(f, ident.sd_ratio)
    if args.json:
        print_json({
            "model": model_name, "data": str(args.data), "out": out, "rows": meas.size, "values": f.n_values,
            "chi2": f.chi2, "dof": f.dof, "chi2_dof": f.chi2 / f.dof, "effective_parameters": f.effective_parameters,
            "parameters": rows, "worst_residuals": worst,
            "identifiability": {
                "singular_values": ident.singular_values,
                "pinned": [{"singular_value": c.singular_value, "posterior_sd": c.posterior_sd, "weights": c.weights,
                            "description": c.description} for c in ident.pinned],
                "tied": [{"names": g.names, "coefficients": g.coefficients, "description": g.description} for g in ident.tied],
                "unseen": ident.unseen,
            },
            "predictions": [] if pred is None else [
                {"pose": r, "gravity": g, "gravity_sd": s, "gravity_prior_sd": s0}
                for r, g, s, s0 in zip(pred.poses, pred.gravity, pred.sd, pred.prior_sd)],
            "noise": ({"estimated": False} if noise is None else
                      {"estimated": True, "sigma": noise.sigma, "rel_sd": noise.rel_sd, "dof": noise.dof, "rounds": noise.rounds}),
            "model_form": [{"name": n, "prior_sd": float(f.prior.sd[k]), "why": WHY[n]}
                           for k, n in enumerate(f.prior.names) if n.startswith("form.")],
            "units": "SI: m, rad; *_sd_rel and posterior_sd: one-sigma of ln p (form.*: of the scale itself)",
        })
        return 0
    lines = [(f"fit of {prior.size} parameters to {f.n_values} values ({meas.size} rows of {args.data}), model {model_name}: "
              f"chi2/dof = {f.chi2:.4g}/{f.dof:.4g} = {f.chi2 / f.dof:.3f} ({f.effective_parameters:.2f} effective parameters)")]
    lines.append(f"  {'parameter':<28s}{'prior':>12s}{'+-':>7s}{'fitted':>12s}{'+-':>7s}{'shift':>8s}  status (shift in prior sigmas)")
    for r in rows:
        lines.append(f"  {short(str(r['name'])):<28s}{r['prior']:>12.4g}{r['prior_sd_rel']:>7.1%}{r['fitted']:>12.4g}"
                     f"{r['posterior_sd_rel']:>7.1%}{r['shift_prior_sd']:>+7.2f}s  {r['status']}")
    lines += _noise_lines(noise, args)
    lines += _form_lines(f) if form_applies else []
    lines.append("worst residuals (z = (measured - fitted) / sigma):")
    for w in worst:
        lines.append(f"  line {w['line']:>4d} {w['component']:<5s} measured {w['measured']:+.4g}  fitted {w['predicted']:+.4g}  "
                     f"sigma {w['sd']:.3g}  z {w['z']:+.2f}")
    lines.append("identifiability: singular values of the prior-scaled Jacobian: " + " ".join(f"{s:.3g}" for s in ident.singular_values))
    for c in ident.pinned:
        lines.append(f"  pinned (sv {c.singular_value:.3g}, posterior {c.posterior_sd:.2g} prior sigma): {c.description}")
    for g in ident.tied:
        lines.append(f"  only the sum is seen: {g.description}")
    lines.append("  unseen (posterior sigma > 95 % of the prior): " + (", ".join(short(n) for n in ident.unseen) or "none"))
    if pred is not None:
        lines.append("gravity twist at the --predict poses, posterior one-sigma in brackets (mm, 1e-4 rad):")
        for r, g, s in zip(pred.poses, pred.gravity, pred.sd):
            lines.append(f"  ({r[0]:+.3f}, {r[1]:+.3f}, {r[2]:+.3f}) m: " + "  ".join(
                f"{c} {v * sc:+.4g} ({e * sc:.2g})" for c, v, e, sc in zip(TWIST_COLUMNS, g, s, (1e3,) * 3 + (1e4,) * 3)))
    lines.append(f"wrote {out}")
    print("\n".join(lines))
    return 0


def _parameter_rows(f: Fit, ratio: dict[str, float]) -> list[dict[str, object]]:
    rows = []
    for k, n in enumerate(f.prior.names):
        moved = abs(f.theta[k] - f.prior.theta0[k]) > 2 * f.sd[k]
        status = "unseen" if ratio[n] > 0.95 else ("moved" if moved else "seen")
        rows.append({"name": n, "prior": float(f.prior.nominal[k]), "prior_sd_rel": float(f.prior.sd[k]),
                     "fitted": float(f.values[k]), "posterior_sd_rel": float(f.sd[k]), "shift_prior_sd": float(f.shift[k]),
                     "sd_ratio": ratio[n], "status": status})
    return rows


def _run_design(args: argparse.Namespace, params, model, prior, sigma, ex) -> int:
    if args.predict is not None:
        raise InputError("--predict belongs to --data")
    loads = tuple(parse_load(t) for t in args.loads) if args.loads else DEFAULT_LOADS
    if args.target == "gravity" and not args.loads:
        loads = loads + gravity_loads(params)
    cands = candidates(params, loads, sigma=sigma)

    def plan(c):
        if form_names_in(prior.names):
            return form_design(model, params, prior, c, args.design, measured=args.measure, criterion=args.criterion,
                               executor=ex)
        return design(model, params, prior, c, args.design, measured=args.measure, criterion=args.criterion, executor=ex)

    d = plan(cands)
    at_p = None
    if args.target == "gravity":
        rows = np.flatnonzero(cands.added_mass == 0)
        if rows.size and rows.size < cands.size and args.design <= rows.size:
            at_p = plan(cands.take(rows))
    out = write_text_atomic(Path(args.out), measurements_csv(d.plan, with_values=False, with_sd=False))
    return _design_report(args, d, loads, out, args.model, f"spr3pin identify --data {out} --out fitted.toml", at_p)


def _gravity_words(d, at_p) -> list[str]:
    """--target gravity's words: what loads at P cannot calibrate and what does."""
    out = [("loads at P do not calibrate the limbs' self-weight path: a row is measured loaded minus unloaded, so the "
           "machine's weight cancels and what the weight does on its way to the joints (the form.* scales, the limbs' "
           "sag) keeps its prior; a known mass added to the limbs (dm_L) loads that path and calibrates it, the more the "
           "heavier it is (a row carries the path scaled by dm_L / m_L: its information grows as dm_L^2)")]
    if at_p is not None:
        for t, a, b in zip(TARGETS, d.posterior_sd, at_p.posterior_sd):
            sc, unit = (1e3, "mm") if t.endswith("dy") else (1e4, "1e-4 rad")
            out.append(f"  {t}: {a * sc:.3g} {unit} with this plan, {b * sc:.3g} {unit} with the best {at_p.plan.size} rows of loads at P only")
    return out


def _design_report(args: argparse.Namespace, d, loads, out: Path, model_name: str, then: str, at_p=None) -> int:
    gravity = getattr(args, "target", "mean") == "gravity"
    if args.json:
        print_json({"model": model_name, "out": str(out), "criterion": d.criterion, "measured": args.measure,
                    "loads": [c.label for c in loads], "rows": d.plan.size,
                    "targets": {t: {"prior_sd": a, "posterior_sd": b} for t, a, b in zip(d.targets, d.prior_sd, d.posterior_sd)},
                    "parameters": [{"name": n, "prior_sd_rel": a, "posterior_sd_rel": b}
                                   for n, a, b in zip(d.names, d.prior_parameter_sd, d.posterior_parameter_sd)],
                    "steps": [] if not gravity else [
                        {"row": k + 2, "load": loads[i % len(loads)].label, "pose": d.plan.poses[k],
                         "sd_before": (d.prior_sd if k == 0 else d.steps[k - 1]), "sd_after": d.steps[k]}
                        for k, i in enumerate(d.chosen)],
                    "loads_at_p_only": None if at_p is None else dict(zip(TARGETS, at_p.posterior_sd)),
                    "words": _gravity_words(d, at_p) if gravity else [],
                    "units": "SI: m, rad"})
        return 0
    lines = [(f"design of {d.plan.size} measurements ({d.criterion}; measuring {' '.join(args.measure)}; noise "
              f"{args.sigma[0]:g} m, {args.sigma[1]:g} rad) from {len(loads)} load cases x the workspace grid, model {model_name}:")]
    for t, a, b in zip(d.targets, d.prior_sd, d.posterior_sd):
        sc, unit = (1e3, "mm") if t[-2:] in ("dx", "dy", "dz") else (1e4, "1e-4 rad")
        lines.append(f"  {t}: one-sigma {a * sc:.3g} {unit} before, {b * sc:.3g} {unit} expected after ({b / a:.1%})")
    used = np.bincount([i % len(loads) for i in d.chosen], minlength=len(loads))
    lines.append("  load cases used: " + ", ".join(f"{c.label} x{u}" for c, u in zip(loads, used) if u))
    if gravity:
        lines.append("  proposed rows, the targets' one-sigma (dy mm, dthx 1e-4 rad) before -> after each:")
        before = d.prior_sd
        for k, i in enumerate(d.chosen):
            r, after = d.plan.poses[k], d.steps[k]
            lines.append(f"    row {k + 2:>3d} ({r[0]:+.3f}, {r[1]:+.3f}, {r[2]:+.3f}) m, {loads[i % len(loads)].label:<12s} "
                         f"dy {before[0] * 1e3:.3g} -> {after[0] * 1e3:.3g}, dthx {before[1] * 1e4:.3g} -> {after[1] * 1e4:.3g}")
            before = after
        lines += _gravity_words(d, at_p)
    lines.append(f"wrote {out} (fill in the measured columns, then: {then})")
    print("\n".join(lines))
    return 0


def _run_robot(args: argparse.Namespace) -> int:
    """identify --robot: the fit (or the design) of a machine from files (spr3pin.studies.identify_machine)."""
    from ..closedloop.export import check_machine_out, write_machine  # Pinocchio only for a machine
    from ..studies.identify_machine import (
        block_scale_names,
        check_rows,
        fit_machine,
        machine_candidates,
        machine_design,
        machine_prior,
        poses_of,
        predict_machine_gravity,
    )

    if args.model is not None:
        raise InputError("--model names a deflection model of the built-in 3-SPR; --robot uses the machine's own statics")
    if args.jacobian != "auto":
        raise InputError("--jacobian is an option of the built-in 3-SPR: a machine's Jacobian is always exact")
    if parallel_given(args):
        raise InputError("--workers and --scheduler spread identify's finite-difference Jacobian (the built-in 3-SPR); "
                         "identify --robot's Jacobian is exact, in one process")
    if args.design is not None:
        check_output_file(args.out, "--out")
    else:
        check_output_dir(args.out, "--out")
    sigma, sigma_auto = _sigma(args)
    m = robot_from(args, conflicts=("params",))
    if args.design is None:
        check_machine_out(m, Path(args.out))
    names: list[str] = []
    for n in args.fit or [ROBOT_DEFAULT_SET]:
        names += block_scale_names(m) if n == ROBOT_DEFAULT_SET else [n]
    _, default = parse_prior(f"default={args.prior_default}")
    prior = machine_prior(m, names, dict(parse_prior(t) for t in args.prior), default)
    label = f"{m.name} (--robot, exact statics)"
    if args.design is not None:
        if args.predict is not None:
            raise InputError("--predict belongs to --data")
        loads = tuple(parse_load(t) for t in args.loads) if args.loads else DEFAULT_LOADS
        if sigma_auto:
            raise InputError("--sigma auto estimates the noise from the residuals of a fit: it belongs to --data")
        if args.target != "mean":
            raise InputError("--target gravity plans the 3-SPR's self-weight path (the model-form scales); not with --robot")
        d = machine_design(m, prior, machine_candidates(m, loads, sigma), args.design, measured=args.measure,
                           criterion=args.criterion)
        out = write_text_atomic(Path(args.out), measurements_csv(d.plan, with_values=False, with_sd=False))
        return _design_report(args, d, loads, out, label, f"spr3pin identify --robot {args.robot} --data {out} --out FITTED_DIR")
    if args.loads is not None or args.measure != list(TWIST_COLUMNS) or args.target != "mean":
        raise InputError("--loads, --measure and --target belong to --design")
    meas = read_measurements(args.data, sigma)
    check_rows(meas)
    table = read_pose_table(args.predict, ignored=KNOWN_COLUMNS) if args.predict is not None else None
    poses = poses_of(table.positions, table.axes, table.rpy) if table is not None else None
    f, meas, noise = _fit_noise(args, lambda mm: fit_machine(m, prior, mm), meas, sigma, sigma_auto)
    pred = predict_machine_gravity(m, f, poses) if poses is not None else None
    files = write_machine(f.params, args.out)
    return _report(args, f, meas, pred, str(Path(files["springs"]).parent), label, noise, form_applies=False)

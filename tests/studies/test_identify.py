"""Elastostatic identification: CSV input, the fit, its posterior, identifiability, design, the command."""

from __future__ import annotations

import itertools
import json

import hypothesis.extra.numpy as hnp
import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given

from spr3pin.cli import main
from spr3pin.errors import InputError
from spr3pin.fe import opensees as fe
from spr3pin.registry import closed_form, get_model, model_names
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import load, paper_params
from spr3pin.studies.experiment import DEFAULT_LOADS, candidates, design, parse_load
from spr3pin.studies.identifiability import identifiability
from spr3pin.studies.identify import (
    Prior,
    default_fit_names,
    fit,
    make_prior,
    measurement_jacobian,
    parse_prior,
    predict_gravity,
    predict_measurements,
    twist_jacobian,
)
from spr3pin.studies.measurements import (
    Measurements,
    measurements_csv,
    parse_measurements,
)

P0 = paper_params()
SD = np.array([1e-6] * 3 + [2e-6] * 3)
#: Ten parameters for the calibration tests (the lower limb-body end is left out: it must stay below the upper one).
TEN = ("compliance.c_motor", "compliance.c_bearing", "compliance.c_nut", "compliance.c_y4y4_pjoint", "compliance.c_y5y5_rjoint",
       "compliance.c_x5a5_rjoint", "compliance.c_y4y4_lbody_max", "compliance.c_z4z4_lbody", "compliance.s_joint.1.xx",
       "compliance.s_joint.3.yy")


def plan(n_poses: int, seed: int, loads=DEFAULT_LOADS) -> Measurements:
    return candidates(P0, loads, random_workspace_poses(P0.workspace, n_poses, seed=seed))


def with_values_of(m: Measurements, values: np.ndarray) -> Measurements:
    return Measurements(m.poses, m.wrenches, m.added_mass, values, m.sd, m.lines)


def draw_truth(prior: Prior, rng: np.random.Generator) -> tuple[np.ndarray, object]:
    """A truth from the prior (redrawn when it leaves the valid parameter region)."""
    while True:
        theta = prior.theta0 + prior.sd * rng.standard_normal(prior.size)
        try:
            return theta, prior.params(P0, theta)
        except InputError:
            continue


# ------------------------------------------------------------------------------------------ CSV input

GOOD = """x,y,z,fx,fy,fz,mx,my,mz,dx,dy,dz,dthx,dthy,dthz
0,-0.2,1.42,1000,0,0,0,0,0,1e-5,,nan,,,
0.3,-0.1,1.35,0,-1000,0,0,0,0,,2e-5,,,,
"""


def test_parse_good_file():
    m = parse_measurements(GOOD, (2e-6, 3e-6))
    assert m.size == 2 and m.lines == (2, 3)
    assert m.measured.sum() == 2 and m.values[0, 0] == 1e-5 and np.isnan(m.values[0, 2])
    assert np.allclose(m.sd[0], [2e-6] * 3 + [3e-6] * 3)


finite = st.floats(-1e3, 1e3, allow_nan=False, width=64)


@given(st.integers(2, 6).flatmap(lambda n: st.tuples(
    hnp.arrays(np.float64, (n, 9), elements=finite),
    hnp.arrays(np.float64, (n, 6), elements=st.one_of(st.just(np.nan), st.floats(-1e-3, 1e-3, width=64))),
    hnp.arrays(np.float64, (n, 6), elements=st.floats(1e-9, 1e-3, width=64)),
    hnp.arrays(np.float64, (n,), elements=st.floats(0, 50, width=64)))))
def test_csv_round_trip(table):
    """Writing measurements in the input format and reading them back gives the same numbers, NaN included."""
    pw, vals, sd, dm = table
    pw[0, 3] = 1.0  # a load on some row
    vals[0, 0] = 1e-6  # a measured value
    m = Measurements(pw[:, :3], pw[:, 3:], dm, vals, sd, tuple(range(2, len(pw) + 2)))
    back = parse_measurements(measurements_csv(m))
    for a in ("poses", "wrenches", "added_mass", "values", "sd"):
        assert np.array_equal(getattr(back, a), getattr(m, a), equal_nan=True), a


BAD = {
    "missing column": ("x,y,z,fx,fy,fz,mx,my,mz,dx,dy,dz,dthx,dthy\n" + "0,-0.2,1.42,1,0,0,0,0,0,1e-6,,,,\n" * 2, "missing column dthz"),
    "text in a number cell": (GOOD.replace("0.3,-0.1", "0.3,abc"), "line 3, column y: not a number: 'abc'"),
    "no finite measurement": (GOOD.replace("1e-5", "").replace("2e-5", "nan"), "no finite measurement"),
    "duplicate header": (GOOD.replace("dthz", "dx"), "duplicate column 'dx'"),
    "one row": ("\n".join(GOOD.splitlines()[:2]) + "\n", "1 measurement row: at least 2"),
    "zero wrench everywhere": (GOOD.replace("1000", "0"), "no load on any row"),
    "empty file": ("", "no header"),
    "unknown column": (GOOD.replace("dthz", "dthZ2"), "unknown column 'dthz2'"),
    "short row": (GOOD + "0,1\n", "line 4: 2 cells"),
    "bad sigma": ("\n".join(r + ("," + s if r else "") for r, s in zip(GOOD.splitlines(), ("sd_dx", "-1", ""))) + "\n",
                  "sd_dx: a noise sigma must be finite and > 0"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_one_line_exit_2_nothing_written(case, tmp_path, capsys):
    text, msg = BAD[case]
    data = tmp_path / "m.csv"
    data.write_text(text)
    out = tmp_path / "fitted.toml"
    assert main(["identify", "--data", str(data), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spr3pin identify: error: ") and msg in err, err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]


def test_bad_predict_file_writes_nothing(tmp_path, capsys):
    m0 = plan(3, 2)
    data = tmp_path / "m.csv"
    data.write_text(measurements_csv(with_values_of(m0, predict_measurements(closed_form, P0, m0))))
    (tmp_path / "poses.csv").write_text("x,y\n0,0\n")
    out = tmp_path / "fitted.toml"
    assert main(["identify", "--data", str(data), "--out", str(out), "--predict", str(tmp_path / "poses.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing column z" in err and not out.exists()


def test_bad_options_exit_2(tmp_path, capsys):
    m0 = plan(2, 3)
    data = tmp_path / "m.csv"
    data.write_text(measurements_csv(with_values_of(m0, predict_measurements(closed_form, P0, m0))))
    out = tmp_path / "o"
    for extra, msg in ((["--prior", "compliance.c_motor=abc"], "bad prior width"),
                       (["--fit", "compliance.c_nope"], "unknown parameter"),
                       (["--fit", "compliance.c_motor", "--prior", "compliance.c_nut=5%"], "not fitted"),
                       (["--fit", "readings.rho2_sign"], "reading"),
                       (["--loads", "fx=1"], "belong to --design")):
        assert main(["identify", "--data", str(data), "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and msg in err, err
    assert main(["identify", "--design", "3", "--out", str(out), "--loads", "fq=3"]) == 2
    assert "unknown key 'fq'" in capsys.readouterr().err
    assert not out.exists()


def test_default_set_is_what_the_model_uses():
    names = default_fit_names(P0)
    assert len(names) == 19 and "compliance.c_motor" in names and "compliance.s_joint.1.xy" not in names
    assert set(names) - set(default_fit_names(P0, closed_form)) == {"compliance.s_joint.3.xx"}  # the x4 row (Eq. 25)


def test_parse_prior():
    assert parse_prior("compliance.c_motor=10%") == ("compliance.c_motor", pytest.approx(0.1))
    assert parse_prior("a.b=0.2") == ("a.b", 0.2)
    for bad in ("a.b", "a.b=-1%", "a.b=x"):
        with pytest.raises(InputError):
            parse_prior(bad)


# ------------------------------------------------------------------------------------------ Jacobians


def test_jacobian_against_finite_differences():
    """The exact closed-form Jacobian equals batched central differences, loads at P and added limb mass,
    compliances and the limb mass itself."""
    m = plan(4, 4, DEFAULT_LOADS + (parse_load("dm_L=20,fy=-300"),))
    prior = make_prior(P0, default_fit_names(P0, closed_form) + ["mass.m_L", "mass.m_P"])
    rng = np.random.default_rng(5)
    theta = prior.theta0 + 0.3 * rng.standard_normal(prior.size) * prior.sd
    p = prior.params(P0, theta)
    Ha = measurement_jacobian(closed_form, p, prior, theta, m, method="analytic")
    Hf = measurement_jacobian(closed_form, p, prior, theta, m, method="fd")
    scale = np.abs(Ha).max(axis=(0, 1))
    masses = [prior.names.index("mass.m_L"), prior.names.index("mass.m_P")]
    comp = [k for k in range(prior.size) if k not in masses]
    assert np.all(scale[comp] > 0)
    err = np.abs(Ha - Hf).max(axis=(0, 1))
    assert np.all(err[comp] <= 1e-6 * scale[comp] + 1e-10 * scale.max()), (err / scale)[comp].max()
    # loaded minus unloaded data do not depend on the masses (the added mass's response is linear in dm_L alone)
    assert scale[masses].max() < 1e-12 * scale.max() and np.abs(Hf[..., masses]).max() < 1e-8 * scale.max()
    # the added-mass rows see the limb body's bending through its self-weight sag (Eq. 34), the P-loaded rows
    # only through c_y4y4,L_body in the lateral compliance
    k = prior.names.index("compliance.c_y4y4_lbody_max")
    dm = m.added_mass > 0
    assert np.abs(Ha[dm, :, k]).max() > 0
    Ga = twist_jacobian(closed_form, p, prior, theta, m.poses, None, method="analytic")
    Gf = twist_jacobian(closed_form, p, prior, theta, m.poses, None, method="fd")
    assert np.abs(Ga - Gf).max() < 1e-6 * np.abs(Ga).max()


def test_other_models_get_the_batched_jacobian_and_the_same_fit():
    """A model without analytic derivatives (here the closed form behind another name) is fitted with the
    batched finite-difference Jacobian, to the same estimate."""

    def other(params, poses, wrench=None):
        return closed_form(params, poses, wrench)

    m0 = plan(3, 6)
    prior = make_prior(P0, TEN[:4])
    truth = prior.params(P0, prior.theta0 + 0.5 * prior.sd)
    rng = np.random.default_rng(7)
    m = with_values_of(m0, predict_measurements(closed_form, truth, m0) + SD * rng.standard_normal((m0.size, 6)))
    a, b = fit(closed_form, P0, prior, m), fit(other, P0, prior, m)
    assert np.abs(a.theta - b.theta).max() < 1e-6 and np.abs(a.sd - b.sd).max() < 1e-6 * a.sd.max()


# --------------------------------------------------------------------- calibration (the model as truth)


@pytest.fixture(scope="module")
def draws():
    """60 noise draws, each with its own truth drawn from the prior (the model itself as truth)."""
    prior = make_prior(P0, TEN)
    m0 = plan(8, 11)
    targets = random_workspace_poses(P0.workspace, 20, seed=12)
    rng = np.random.default_rng(2026)
    out = []
    for _ in range(60):
        theta, truth = draw_truth(prior, rng)
        clean = predict_measurements(closed_form, truth, m0)
        m = with_values_of(m0, clean + SD * rng.standard_normal(clean.shape))
        f = fit(closed_form, P0, prior, m)
        pr = predict_gravity(closed_form, f, targets)
        g_true = closed_form(truth, targets, None)
        chi2_truth = float(np.sum(((m.values - clean) / m.sd) ** 2))
        out.append((theta, f, pr, g_true, chi2_truth))
    return out


def test_chi2_per_dof_is_one_at_the_truth(draws):
    n = draws[0][1].n_values
    at_truth = np.array([d[4] for d in draws]) / n
    fitted = np.array([d[1].chi2 / d[1].dof for d in draws])
    # chi2 / n at the truth and chi2 / dof at the estimate: mean 1, each draw's sd sqrt(2 / n)
    se = np.sqrt(2 / n / len(draws))
    assert abs(at_truth.mean() - 1) < 4 * se and abs(fitted.mean() - 1) < 4 * se
    assert 0.7 < fitted.min() and fitted.max() < 1.3


def test_two_sigma_prediction_bands_cover_the_truth_90_to_99_percent(draws):
    inside = [np.abs(pr.gravity[:, c] - g[:, c]) <= 2 * pr.sd[:, c] for _, _, pr, g, _ in draws for c in (1, 3)]
    cover = float(np.mean(inside))
    assert 0.90 <= cover <= 0.99, cover


def test_parameters_calibrated_too(draws):
    """The posterior of each parameter covers its drawn truth in 90-99 % of the draws (all ten together)."""
    z = np.array([(f.theta - theta) / f.sd for theta, f, *_ in draws])
    assert 0.90 <= float(np.mean(np.abs(z) <= 2)) <= 0.99


def test_tied_sums_and_unseen_parameters():
    m0 = plan(8, 11)
    prior = make_prior(P0, TEN)
    f = fit(closed_form, P0, prior, with_values_of(m0, predict_measurements(closed_form, P0, m0)))
    ident = identifiability(f)
    tied = [set(g.names) for g in ident.tied]
    assert {"compliance.c_y4y4_pjoint", "compliance.c_y5y5_rjoint", "compliance.s_joint.3.yy"} in tied
    assert {"compliance.c_motor", "compliance.c_bearing", "compliance.c_nut", "compliance.c_z4z4_lbody"} in tied
    axial = next(g for g in ident.tied if "compliance.c_motor" in g.names)
    lead2 = (P0.compliance.lead / (2 * np.pi)) ** 2
    coef = dict(zip(axial.names, axial.coefficients))
    assert coef["compliance.c_motor"] / coef["compliance.c_bearing"] == pytest.approx(lead2, rel=1e-6)
    # an added limb mass separates the P joint's lateral compliance from the R joint's y5 (Eq. 34 sees the latter)
    m1 = plan(8, 11, DEFAULT_LOADS + (parse_load("dm_L=20"),))
    f1 = fit(closed_form, P0, prior, with_values_of(m1, predict_measurements(closed_form, P0, m1)))
    assert not any({"compliance.c_y4y4_pjoint", "compliance.c_y5y5_rjoint"} <= set(g.names) for g in identifiability(f1).tied)
    # which narrows the P joint's lateral compliance; the limb body's bending stays unseen either way
    assert identifiability(f1).sd_ratio["compliance.c_y4y4_pjoint"] < 0.8 * ident.sd_ratio["compliance.c_y4y4_pjoint"]
    assert "compliance.c_y4y4_lbody_max" in ident.unseen


# ------------------------------------------------------------------------- recovery from FE measurements

needs_fe = pytest.mark.skipif(not fe.fe_available(), reason="OpenSeesPy (extra [fe]) or the system BLAS/LAPACK is missing")

FE_TRUTH = {"compliance.c_motor": 1.25, "compliance.c_y4y4_pjoint": 0.8, "compliance.c_bearing": 1.3,
            "compliance.s_joint.1.xx": 1.3, "compliance.c_x5a5_rjoint": 0.75, "compliance.c_y5y5_rjoint": 1.2}


@needs_fe
def test_fe_measurements_recovered_within_two_sigma():
    """Synthetic measurements from the OpenSees model with changed compliances and noise (loads at P):
    every pinned combination (singular value >= 1) lies within two posterior sigmas of the truth, and the
    FE's loaded-minus-unloaded data equal the model's at the truth to round-off (the limb weight cancels)."""
    prior = make_prior(P0, default_fit_names(P0, closed_form))
    truth_values = np.array([v * FE_TRUTH.get(n, 1.0) for n, v in zip(prior.names, prior.nominal)])
    truth = prior.params(P0, np.log(truth_values))
    m0 = plan(10, 21)
    poses = m0.poses[:: len(DEFAULT_LOADS)]
    C = np.stack([fe.fe_compliance(truth, r) for r in poses])  # (10, 6, 6), linear FE
    clean = np.einsum("nij,nj->ni", np.repeat(C, len(DEFAULT_LOADS), axis=0), m0.wrenches)
    model_clean = predict_measurements(closed_form, truth, m0)
    assert np.abs(clean - model_clean).max() < 1e-3 * SD.min()
    rng = np.random.default_rng(31)
    m = with_values_of(m0, clean + SD * rng.standard_normal(clean.shape))
    f = fit(closed_form, P0, prior, m)
    ident = identifiability(f)
    assert len(ident.pinned) >= 3 and len(ident.tied) >= 2
    for g in ident.tied:  # the sums the data see
        idx = [prior.names.index(n) for n in g.names]
        a = np.array(g.coefficients)
        grad = np.zeros(prior.size)
        grad[idx] = a * f.values[idx]  # d sum / d theta
        sd = float(np.sqrt(grad @ f.covariance @ grad))
        assert abs(a @ f.values[idx] - a @ truth_values[idx]) <= 2 * sd, g.description
    z = (f.theta - np.log(truth_values)) / f.sd
    seen = np.array([ident.sd_ratio[n] < 0.9 for n in prior.names])
    assert seen.sum() >= 3 and np.all(np.abs(z[seen]) <= 2), dict(zip(np.array(prior.names)[seen], z[seen]))
    assert 0.8 < f.chi2 / f.dof < 1.2


needs_completed = pytest.mark.skipif("completed" not in model_names(), reason="the completed model is not registered")


@needs_completed
def test_completed_model_exact_jacobian_against_finite_differences():
    """The completed closed form's exact derivatives (its three extra terms under the limbs' weight) in the
    added-mass rows and the gravity predictions, against batched central differences."""
    comp = get_model("completed")
    m = plan(3, 8, DEFAULT_LOADS[:2] + (parse_load("dm_L=20"),))
    prior = make_prior(P0, default_fit_names(P0, comp) + ["compliance.c_y4z4_lbody_max"])
    Ha = measurement_jacobian(comp, P0, prior, prior.theta0, m, method="analytic")
    Hf = measurement_jacobian(comp, P0, prior, prior.theta0, m, method="fd")
    scale = np.abs(Ha).max(axis=(0, 1))
    assert np.all(np.abs(Ha - Hf).max(axis=(0, 1)) <= 1e-6 * scale + 1e-10 * scale.max())
    Ga = twist_jacobian(comp, P0, prior, prior.theta0, m.poses, None, method="analytic")
    Gf = twist_jacobian(comp, P0, prior, prior.theta0, m.poses, None, method="fd")
    assert np.abs(Ga - Gf).max() < 1e-6 * np.abs(Ga).max()


@needs_fe
@needs_completed
def test_fe_added_mass_rows_are_the_completed_model():
    """The limbs' load path: the FE's added-mass response equals the completed model's to round-off and
    differs from the paper's form (by the named terms of docs/fe.md)."""
    from spr3pin.spr3.paramspace import with_values

    m = plan(3, 9, (parse_load("dm_L=20"),))
    heavy = with_values(P0, ["mass.m_L"], [P0.mass.m_L + 20.0])
    h_fe = np.array([fe.fe_deflect(heavy, r).gravity - fe.fe_deflect(P0, r).gravity for r in m.poses])
    h_c = predict_measurements(get_model("completed"), P0, m)
    h_p = predict_measurements(closed_form, P0, m)
    assert np.abs(h_fe - h_c).max() < 1e-8 * np.abs(h_fe).max()
    assert np.abs(h_fe - h_p).max() > 1e-3 * np.abs(h_fe).max()


# ------------------------------------------------------------------------------------ design, command


def test_design_information_only_grows():
    """Each further measurement can only shrink the expected posterior sigmas (the greedy order is kept)."""
    prior = make_prior(P0, TEN)
    cands = candidates(P0, DEFAULT_LOADS, grid=(3, 6, 2))
    sds = [design(closed_form, P0, prior, cands, n) for n in (2, 6, 12)]
    for a, b in itertools.pairwise(sds):
        assert b.chosen[: len(a.chosen)] == a.chosen
        assert np.all(b.posterior_parameter_sd <= a.posterior_parameter_sd * (1 + 1e-12))
        assert np.all(b.posterior_sd <= a.posterior_sd * (1 + 1e-12))


def test_design_beats_random_subsets():
    prior = make_prior(P0, default_fit_names(P0))
    cands = candidates(P0, DEFAULT_LOADS, grid=(3, 6, 2))
    d = design(closed_form, P0, prior, cands, 12)
    assert np.all(d.posterior_sd < d.prior_sd) and len(set(d.chosen)) == 12
    rng = np.random.default_rng(0)
    for _ in range(5):
        pick = rng.choice(cands.size, 12, replace=False)
        r = design(closed_form, P0, prior, cands.take(pick), 12)  # all of a random subset
        assert np.sum((d.posterior_sd / d.prior_sd) ** 2) < np.sum((r.posterior_sd / r.prior_sd) ** 2)


def test_command_fit_predict_and_design(tmp_path, capsys):
    plan_csv, data = tmp_path / "plan.csv", tmp_path / "m.csv"
    assert main(["identify", "--design", "24", "--out", str(plan_csv), "--fit", *TEN, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rows"] == 24 and out["targets"]["mean gravity dy"]["posterior_sd"] < out["targets"]["mean gravity dy"]["prior_sd"]
    m0 = parse_measurements(plan_csv.read_text(), require_values=False)
    assert m0.size == 24 and not m0.measured.any()
    prior = make_prior(P0, TEN)
    truth = prior.params(P0, prior.theta0 + np.log(1.1))
    rng = np.random.default_rng(3)
    vals = predict_measurements(closed_form, truth, m0) + SD * rng.standard_normal((24, 6))
    vals[:, 3:] = np.nan  # a tracker: translations only
    data.write_text(measurements_csv(with_values_of(m0, vals), with_sd=False))
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z\n0,-0.2,1.42\n0.75,-0.2,1.42\n")
    fitted = tmp_path / "fitted.toml"
    assert main(["identify", "--data", str(data), "--out", str(fitted), "--fit", *TEN, "--predict", str(poses), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["values"] == 72 and len(rep["parameters"]) == 10 and len(rep["worst_residuals"]) == 5
    assert [len(p["gravity"]) for p in rep["predictions"]] == [6, 6] and rep["predictions"][0]["gravity_sd"][1] > 0
    assert rep["identifiability"]["tied"] and "unseen" in rep["identifiability"]
    p = load(fitted, partial=False)  # complete
    assert p.compliance.c_motor == pytest.approx(rep["parameters"][0]["fitted"])
    g = get_model(rep["model"])(p, np.array([[0, -0.2, 1.42], [0.75, -0.2, 1.42]]), None)
    assert np.allclose(g, [q["gravity"] for q in rep["predictions"]], rtol=1e-9, atol=0)
    assert main(["deflect", "--pose", "0", "-0.2", "1.42", "--params", str(fitted), "--json"]) == 0  # other commands take it
    capsys.readouterr()
    assert main(["identify", "--data", str(data), "--out", str(fitted), "--fit", *TEN]) == 0
    text = capsys.readouterr().out
    assert "chi2/dof" in text and "only the sum is seen" in text and "wrote" in text

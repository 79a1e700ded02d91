"""Model-form scales of the completed model (spr3pin.studies.model_form) and the noise estimate (spr3pin.studies.noise)."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.errors import InputError
from spr3pin.paper import completed
from spr3pin.registry import get_model
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.paramspace import get_value, with_values
from spr3pin.studies import model_form as mf
from spr3pin.studies.experiment import LoadCase, candidates
from spr3pin.studies.identify import default_fit_names, fit, make_prior, predict_gravity
from spr3pin.studies.measurements import Measurements
from spr3pin.studies.noise import fit_with_noise

P0 = paper_params()
MODEL = get_model("completed")
NAMES = default_fit_names(P0, MODEL)
LOADS = (LoadCase((1000.0, 0, 0, 0, 0, 0)), LoadCase((0, 1000.0, 0, 0, 0, 0)), LoadCase((0, 0, 1000.0, 0, 0, 0)),
         LoadCase((0, 0, 0, 100.0, 0, 0)))


def _truth(seed: int = 5):
    rng = np.random.default_rng(seed)
    return with_values(P0, NAMES, [float(get_value(P0, n)) * f for n, f in zip(NAMES, rng.uniform(0.8, 1.4, len(NAMES)))])


def _measure(truth, scales, cands, noise, rng) -> Measurements:
    v = mf.form_measurements(mf.FormPoint(truth, scales), cands)
    v = v + np.array([noise[0]] * 3 + [noise[1]] * 3) * rng.standard_normal(v.shape)
    return Measurements(cands.poses, cands.wrenches, cands.added_mass, v, cands.sd, cands.lines)


def test_unit_scales_are_the_completed_model_and_each_path_is_its_part():
    r = random_workspace_poses(P0.workspace, 5, seed=1)
    w = np.array([100.0, -50.0, 30.0, 5.0, 2.0, -1.0])
    d = completed.deflect(P0, r, w)
    assert np.array_equal(mf.form_twist(P0, {n: 1.0 for n in mf.FORM_NAMES}, r, w), d.total)
    total, paths = mf.path_twists(P0, r, w)
    # the two sag paths are the paper's distributed part, split over the R joint and the limb body
    np.testing.assert_allclose(paths["form.sag_r_joint"] + paths["form.sag_limb_body"], d.parts["gravity_limbs_distributed"],
                               rtol=1e-12, atol=1e-18)
    # a scale of 0 removes exactly its path
    for t in completed.TERMS:
        np.testing.assert_allclose(mf.form_twist(P0, {f"form.{t}": 0.0}, r, w), total - d.parts[t], rtol=1e-12, atol=1e-18)
    with pytest.raises(InputError, match="unknown model-form"):
        mf.form_twist(P0, {"form.nothing": 1.0}, r)


def test_form_jacobian_matches_central_differences():
    """Every column (scales exact, compliances exact plus the correction's differences) against differences of
    the rows' loaded-minus-unloaded twists, at a point with scales away from 1 and with an added-mass row."""
    names = ["compliance.c_motor", "compliance.c_z5z5_rjoint", "compliance.c_y4y4_lbody_max", *mf.FORM_NAMES]
    prior = mf.form_prior(P0, names)
    theta = prior.theta0 + np.array([0.1, -0.2, 0.15, 0.3, -0.5, 0.2, -0.4, 0.6])
    r = random_workspace_poses(P0.workspace, 3, seed=2)
    cands = candidates(P0, (LOADS[1], LoadCase((0.0,) * 6, 20.0)), r)
    at = mf.FormPoint(with_values(P0, names[:3], [float(v) for v in prior.values(theta)[:3]]),
                      dict(zip(names[3:], (float(v) for v in prior.values(theta)[3:]))))
    H = mf.form_measurement_jacobian(at, prior, theta, cands)
    for k in range(len(names)):
        h = 1e-6 if k < 3 else 0.1  # the twist is linear in a scale: a large step is exact and beats round-off
        side = []
        for s in (1.0, -1.0):
            th = theta.copy()
            th[k] += s * h
            v = prior.values(th)
            p = mf.FormPoint(with_values(P0, names[:3], [float(x) for x in v[:3]]), dict(zip(names[3:], (float(x) for x in v[3:]))))
            side.append(mf.form_measurements(p, cands))
        fd = (side[0] - side[1]) / (2 * h)
        scale = np.abs(fd).max()
        assert scale > 0, names[k]
        np.testing.assert_allclose(H[..., k], fd, rtol=0, atol=1e-6 * scale, err_msg=names[k])


def test_prior_widths_are_the_argued_ones():
    w = mf.form_widths(P0)
    assert set(w) == set(mf.FORM_NAMES) and all(v >= mf.FLOOR for v in w.values())
    assert w["form.s_joint_x4_row"] == max(mf.FLOOR, mf.reading_gap(P0, "form.s_joint_x4_row", "s_joint_frames", "r4"))
    assert w["form.axial_self_weight"] >= 0.35  # at least the other FE reading's gap on the axial path (issue 23)
    prior = mf.form_prior(P0, ["compliance.c_motor", "form.sag_limb_body"], {"form.sag_limb_body": 0.25})
    np.testing.assert_array_equal(prior.sd, [0.30, 0.25])
    np.testing.assert_array_equal(prior.theta0, [np.log(P0.compliance.c_motor), 1.0])  # scales are fitted linearly
    np.testing.assert_allclose(prior.values([np.log(2e-3), 0.0]), [2e-3, 0.0], rtol=1e-15, atol=0)  # a scale can reach 0
    with pytest.raises(InputError, match="not fitted"):
        mf.form_prior(P0, ["compliance.c_motor"], {"form.beam_split": 0.5})
    with pytest.raises(InputError, match="completed"):
        mf.form_fit(get_model("paper"), P0, prior, candidates(P0, LOADS, random_workspace_poses(P0.workspace, 2, seed=1)))


#: A rigid limb (the limb body's sag removed, as the FE frame's ``lbody_bending = "at_b"``) whose R joint carries
#: 20 % less of the weight moment (1 prior sigma).
SCALES = {"form.sag_r_joint": 0.8, "form.sag_limb_body": 0.0}


def test_a_machine_with_another_idealisation_is_covered_by_the_new_bands_not_the_old():
    """The truth: compliances x U(0.8, 1.4) and the limbs' self-weight sag idealised otherwise (:data:`SCALES`), measured with loads at P only. The old bands (the model's form taken
    as exact) miss the gravity truth at most poses; with the model-form scales they hold it at every pose."""
    rng = np.random.default_rng(11)
    truth, scales = _truth(), SCALES
    cands = candidates(P0, LOADS, random_workspace_poses(P0.workspace, 12, seed=1), sigma=(0.5e-6, 1e-6))
    meas = _measure(truth, scales, cands, (0.5e-6, 1e-6), rng)
    tp = random_workspace_poses(P0.workspace, 12, seed=2)
    g = mf.form_twist(truth, scales, tp)
    old = predict_gravity(MODEL, fit(MODEL, P0, make_prior(P0, NAMES), meas), tp)
    new_fit = mf.form_fit(MODEL, P0, mf.form_prior(P0, NAMES + list(mf.FORM_NAMES)), meas)
    new = mf.form_predict_gravity(MODEL, new_fit, tp)
    inside = {k: np.sum(np.abs(p.gravity[:, 3] - g[:, 3]) <= 2 * p.sd[:, 3]) for k, p in (("old", old), ("new", new))}
    assert inside["old"] <= 6 and inside["new"] >= 11
    # loads at P do not see the self-weight paths: the scales stay at their priors
    k = [new_fit.prior.names.index(n) for n in mf.FORM_NAMES]
    np.testing.assert_allclose(new_fit.values[k], 1.0, atol=1e-6)
    np.testing.assert_allclose(new_fit.sd[k], new_fit.prior.sd[k], rtol=1e-3)


def test_added_mass_rows_see_the_self_weight_paths():
    rng = np.random.default_rng(3)
    truth, scales = _truth(), {"form.sag_r_joint": 0.7, "form.sag_limb_body": 0.0}
    cands = candidates(P0, (*LOADS, LoadCase((0.0,) * 6, 20.0)), random_workspace_poses(P0.workspace, 12, seed=1),
                       sigma=(0.5e-6, 1e-6))
    f = mf.form_fit(MODEL, P0, mf.form_prior(P0, NAMES + list(mf.FORM_NAMES)), _measure(truth, scales, cands, (0.5e-6, 1e-6), rng))
    k = f.prior.names.index("form.sag_r_joint")
    assert f.sd[k] < 0.5 * f.prior.sd[k]


def test_sigma_auto_recovers_the_noise_with_its_stated_uncertainty():
    rng = np.random.default_rng(7)
    noise = (0.5e-6, 1e-6)
    cands = candidates(P0, LOADS, random_workspace_poses(P0.workspace, 24, seed=4))  # default sigma 1 um / 2 urad
    meas = _measure(_truth(), {}, cands, noise, rng)
    prior = make_prior(P0, NAMES)
    f, m, est = fit_with_noise(lambda mm: fit(MODEL, P0, prior, mm), meas)
    for k in range(2):
        assert est.dof[k] > 100 and est.rel_sd[k] == pytest.approx(1 / np.sqrt(2 * est.dof[k]))
        assert abs(est.sigma[k] / noise[k] - 1) < 3 * est.rel_sd[k]
    assert f.chi2 / f.dof == pytest.approx(1.0, abs=0.02)  # at the estimate chi2/dof is 1 by construction
    np.testing.assert_allclose(m.sd[:, :3], est.sigma[0])


# ------------------------------------------------------------------------------------------------ the command


def _data(tmp_path, *, with_sd: bool = False, added_mass: bool = True):
    from spr3pin.studies.measurements import measurements_csv

    rng = np.random.default_rng(0)
    loads = (*LOADS, LoadCase((0.0,) * 6, 20.0)) if added_mass else LOADS
    cands = candidates(P0, loads, random_workspace_poses(P0.workspace, 6, seed=1))
    m = _measure(P0, SCALES, cands, (0.5e-6, 1e-6), rng)
    if with_sd:
        m = Measurements(m.poses, m.wrenches, m.added_mass, m.values, 0.5 * m.sd, m.lines)
    path = tmp_path / ("sd.csv" if with_sd else "m.csv")
    path.write_text(measurements_csv(m, with_sd=with_sd))
    return path


def test_cli_fits_the_model_form_and_estimates_the_noise(tmp_path, capsys):
    import json

    from spr3pin.cli import main

    data = _data(tmp_path)
    assert main(["identify", "--data", str(data), "--out", str(tmp_path / "f.toml"), "--sigma", "auto", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["noise"]["estimated"] and 0.3e-6 < rep["noise"]["sigma"][0] < 0.8e-6
    assert rep["noise"]["rel_sd"][0] == pytest.approx(1 / np.sqrt(2 * rep["noise"]["dof"][0]))
    assert [r["name"] for r in rep["model_form"]] == list(mf.FORM_NAMES)  # the default set has them
    assert all(r["why"] for r in rep["model_form"])
    # --sigma T R still overrides: nothing estimated
    assert main(["identify", "--data", str(data), "--out", str(tmp_path / "g.toml"), "--sigma", "1e-6", "2e-6", "--json",
                 "--fit", "compliances"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert not rep["noise"]["estimated"] and rep["model_form"] == []
    for argv, msg in ((["--sigma", "auto", "1"], "two numbers T R"), (["--model", "paper", "--fit", "form"], "--model completed")):
        assert main(["identify", "--data", str(data), "--out", str(tmp_path / "h.toml"), *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and msg in err, err
    sd_data = _data(tmp_path, with_sd=True)
    assert main(["identify", "--data", str(sd_data), "--out", str(tmp_path / "h.toml"), "--sigma", "auto"]) == 2
    assert "without sd_ values" in capsys.readouterr().err and not (tmp_path / "h.toml").exists()


def test_cli_design_for_gravity_proposes_added_mass_rows_with_the_band_after_each(tmp_path, capsys):
    import json

    from spr3pin.cli import main
    from spr3pin.cli.identify import gravity_loads

    out = tmp_path / "plan.csv"
    assert main(["identify", "--design", "6", "--target", "gravity", "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    steps = rep["steps"]
    own = gravity_loads(P0)[-1].label  # the limbs' own mass: the heaviest candidate, the most informative
    assert own == f"dm_L={P0.mass.m_L:g}" and len(steps) == 6 and any(s["load"] == own for s in steps)
    for a, b in zip(steps, steps[1:]):
        assert b["sd_before"] == a["sd_after"]
    assert all(s["sd_after"][c] <= s["sd_before"][c] for s in steps for c in range(2))
    assert steps[-1]["sd_after"] == pytest.approx(list(rep["targets"][t]["posterior_sd"] for t in rep["targets"]))
    # loads at P alone leave a wider gravity band: the words say so, with both numbers
    assert all(rep["loads_at_p_only"][t] > rep["targets"][t]["posterior_sd"] for t in rep["targets"])
    assert "loads at P do not calibrate" in rep["words"][0] and "dm_L" in rep["words"][0]
    assert main(["identify", "--design", "6", "--target", "gravity", "--sigma", "auto", "--out", str(tmp_path / "p2.csv")]) == 2
    assert "belongs to --data" in capsys.readouterr().err and not (tmp_path / "p2.csv").exists()

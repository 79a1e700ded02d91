"""The bound on the gravity band of a planned experiment (spr3pin.studies.gravity_bound) and what it says about
issue 23's 20 kg rows against rows of the limbs' own mass."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.registry import get_model
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.paramspace import get_value, with_values
from spr3pin.studies import model_form as mf
from spr3pin.studies.experiment import LoadCase, candidates
from spr3pin.studies.gravity_bound import band_breakdown, gravity_bound, removed_variance
from spr3pin.studies.identify import default_fit_names
from spr3pin.studies.measurements import Measurements

P0 = paper_params()
MODEL = get_model("completed")
NAMES = default_fit_names(P0, MODEL) + list(mf.FORM_NAMES)
LOADS = (LoadCase((1000.0, 0, 0, 0, 0, 0)), LoadCase((0, 1000.0, 0, 0, 0, 0)), LoadCase((0, 0, 1000.0, 0, 0, 0)),
         LoadCase((0, 0, 0, 100.0, 0, 0)))
NOISE = (0.5e-6, 1e-6)


def _plan(n_poses: int, dm: float) -> Measurements:
    loads = (*LOADS, LoadCase((0.0,) * 6, dm)) if dm > 0 else LOADS
    return candidates(P0, loads, random_workspace_poses(P0.workspace, n_poses, seed=1), sigma=NOISE)


def test_the_bound_is_the_fits_posterior_band_when_the_data_are_the_model_at_its_nominal_point():
    """Noise-free rows of the nominal model: the estimate is the prior's mean, so the fit's linearised posterior is
    the bound's, at every pose and component."""
    prior = mf.form_prior(P0, NAMES)
    plan = _plan(6, 20.0)
    meas = Measurements(plan.poses, plan.wrenches, plan.added_mass, mf.form_measurements(mf.FormPoint(P0, {}), plan),
                        plan.sd, plan.lines)
    tp = random_workspace_poses(P0.workspace, 4, seed=2)
    f = mf.form_fit(MODEL, P0, prior, meas)
    np.testing.assert_allclose(f.theta, prior.theta0, atol=1e-9)
    b = gravity_bound(P0, prior, plan, tp)
    pr = mf.form_predict_gravity(MODEL, f, tp)
    np.testing.assert_allclose(b.sd, pr.sd, rtol=1e-6)
    np.testing.assert_allclose(b.prior_sd, pr.prior_sd, rtol=1e-9)
    np.testing.assert_allclose(b.gravity, pr.gravity, rtol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 4))
def test_removed_variance_is_the_conditional_variance_through_the_precision(seed, k):
    """Knowing theta_K removes g^T Sigma g - g_U^T (P_UU)^-1 g_U, P = Sigma^-1 (an independent route)."""
    rng = np.random.default_rng(seed)
    p = 6
    X = rng.standard_normal((p, p))
    S = X @ X.T + 0.1 * np.eye(p)
    g = rng.standard_normal(p)
    K = list(rng.choice(p, size=k, replace=False))
    U = [i for i in range(p) if i not in K]
    P = np.linalg.inv(S)
    left = g[U] @ np.linalg.solve(P[np.ix_(U, U)], g[U])
    assert np.isclose(removed_variance(S, g, K), g @ S @ g - left, rtol=1e-8, atol=1e-10 * (g @ S @ g))
    assert np.isclose(removed_variance(S, g, range(p)), g @ S @ g, rtol=1e-10)


def test_issue_23s_20_kg_rows_cannot_pin_dthx_to_1_percent_and_the_limbs_own_mass_can():
    """The bound at the worst of 12 truth poses, 24 poses x (4 loads at P + one added-mass row): 20 kg per limb leaves
    dthx at more than 1 % / 2.5 (so a dozen machines' worst error is not within 1 %), m_L per limb brings it within;
    the band of the 20 kg rows rests on the model-form scales and the compliances together (neither group alone)."""
    prior = mf.form_prior(P0, NAMES)
    tp = random_workspace_poses(P0.workspace, 12, seed=2)
    b20 = gravity_bound(P0, prior, _plan(24, 20.0), tp)
    own = gravity_bound(P0, prior, _plan(24, P0.mass.m_L), tp)
    assert 2.5 * b20.relative[:, 3].max() > 0.01 >= 2.5 * own.relative[:, 3].max()
    assert np.all(own.sd < b20.sd) and np.all(b20.sd < b20.prior_sd)
    i = int(np.argmax(b20.relative[:, 3]))
    g, v = b20.jacobian[i, 3], b20.gravity[i, 3]
    total = g @ b20.covariance @ g
    form = [k for k, n in enumerate(prior.names) if n.startswith("form.")]
    comp = [k for k, n in enumerate(prior.names) if not n.startswith("form.")]
    assert removed_variance(b20.covariance, g, form) < 0.5 * total and removed_variance(b20.covariance, g, comp) < 0.5 * total
    shares = band_breakdown(b20.covariance, g, v, prior)
    assert [s.removed for s in shares] == sorted((s.removed for s in shares), reverse=True)
    assert all(0 < s.posterior_over_prior <= 1 + 1e-9 for s in shares)


def test_rows_of_the_limbs_own_mass_calibrate_a_machine_of_another_idealisation_to_1_percent():
    """A rigid limb whose R joint carries 20 % less of the weight moment (test_model_form.SCALES), compliances x
    U(0.8, 1.4), 12 poses x (4 loads + m_L per limb): dy and dthx within 1 % at 12 other poses, the 2-sigma bands
    holding the truth at 10 or more of them (20 kg per limb cannot: the bound test above)."""
    rng = np.random.default_rng(11)
    names = default_fit_names(P0, MODEL)
    truth = with_values(P0, names, [float(get_value(P0, n)) * f for n, f in zip(names, rng.uniform(0.8, 1.4, len(names)))])
    scales = {"form.sag_r_joint": 0.8, "form.sag_limb_body": 0.0}
    plan = _plan(12, P0.mass.m_L)
    v = mf.form_measurements(mf.FormPoint(truth, scales), plan)
    v = v + np.array([NOISE[0]] * 3 + [NOISE[1]] * 3) * rng.standard_normal(v.shape)
    f = mf.form_fit(MODEL, P0, mf.form_prior(P0, NAMES), Measurements(plan.poses, plan.wrenches, plan.added_mass, v, plan.sd,
                                                                       plan.lines))
    tp = random_workspace_poses(P0.workspace, 12, seed=2)
    g = mf.form_twist(truth, scales, tp)
    pr = mf.form_predict_gravity(MODEL, f, tp)
    for j in (1, 3):
        err = pr.gravity[:, j] - g[:, j]
        assert np.max(np.abs(err / g[:, j])) < 0.01
        assert np.sum(np.abs(err) <= 2 * pr.sd[:, j]) >= 10


def test_the_coverage_script_takes_the_lightest_design_that_the_bound_admits():
    from ..scripts import load_script

    cov = load_script("identify_coverage")
    b = {(20.0, 1): 0.02, (100.0, 1): 0.0039, (174.0, 1): 0.0030, (50.0, 4): 0.0038, (20.0, 4): 0.0045}
    assert cov.reaching_design(b) == (100.0, 1)  # 100 kg x 1 per pose is lighter than 50 kg x 4
    b[(100.0, 1)] = 0.0041
    assert cov.reaching_design(b) == (174.0, 1)
    with pytest.raises(RuntimeError):
        cov.reaching_design({(20.0, 1): 0.02})

"""The limbs' self-weight sag from Pinocchio's gravity on cantilever chains (spr3pin.spr3.routes.selfweight)
against the closed form's rho'' (an independent formula: Eq. 34 and the cantilever of paper-notes)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.paper import closedform
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import selfweight


@pytest.mark.parametrize("reading", [{}, {"readings__self_weight": "point"}, {"readings__self_weight": "none"},
                                     {"readings__rho2_sign": "printed"}])
def test_rest_offset_is_the_closed_form_rho2(reading: dict) -> None:
    """Per group (R joint, limb body) the rest offset equals rho''_tc of the closed form to round-off: the
    Gauss-placed hinges make the chain the continuous cantilever exactly (measured ~1e-15)."""
    p = paper_params().replace(**reading)
    kin = inverse_kinematics(p, random_workspace_poses(p.workspace, 20, 5))
    got = selfweight.rest_offset(p, kin)
    ref = closedform.rho2(p, kin)
    assert set(got) == {"r_joint", "limb_body"}
    for g, v in got.items():
        r = ref[g][:, 3:]
        assert np.abs(v - r).max() <= 1e-12 * max(np.abs(r).max(), 1e-30), g
    if reading.get("readings__self_weight") == "none":
        assert np.abs(got["limb_body"]).max() == 0.0


def test_hinges_integrate_cubics_exactly() -> None:
    """The four hinges are two-point Gauss rules on [0, s] and [s, q]: sum w f(x) = int_0^q f for cubics."""
    p = paper_params()
    for q in (0.8, 1.2, 1.5):
        x, w = selfweight.hinges(p, np.array(q))
        for c in np.random.default_rng(1).normal(size=(5, 4)):
            f = np.polynomial.Polynomial(c)
            assert np.sum(w * f(x)) == pytest.approx(f.integ()(q) - f.integ()(0.0), rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(scale=st.floats(0.1, 10.0), g=st.floats(1.0, 20.0))
def test_sag_is_linear_in_the_limb_weight(scale: float, g: float) -> None:
    """The sag scales with m_L g (linear statics): an invariant of the chain, not of the formula."""
    p = paper_params()
    kin = inverse_kinematics(p, np.array([[0.1, -0.3, 1.4]]))
    base = selfweight.sag(p, kin)
    other = selfweight.sag(p.replace(mass__m_L=p.mass.m_L * scale, mass__g=g), kin)
    for k in base:
        np.testing.assert_allclose(other[k], base[k] * scale * g / p.mass.g, rtol=1e-12, atol=0)


@pytest.mark.parametrize("reading", [{}, {"readings__self_weight": "point"}, {"readings__self_weight": "none"},
                                     {"readings__lbody_q_rule": "max"}, {"mass__l_L": 0.5}, {"mass__l_L": 0.3, "readings__self_weight": "point"}])
def test_sag_polynomial_is_the_chains(reading: dict) -> None:
    """The sag from the polynomial fitted once per parameter set equals the Pinocchio chains built pose by pose
    (the oracle, selfweight.chain_sag) to 1e-10 relative (measured ~2e-15), on either side of the load's end."""
    p = paper_params().replace(**reading)
    poly = selfweight.sag_polynomial(p)
    assert poly.exact
    kin = inverse_kinematics(p, random_workspace_poses(p.workspace, 60, 11))
    got = selfweight.sag(p, kin)
    ref = selfweight.chain_sag(p, kin.q, kin.frame4)
    for g, v in ref.items():
        assert np.abs(got[g] - v).max() <= 1e-10 * max(np.abs(v).max(), 1e-300), g


def test_sag_outside_the_polynomial_asks_the_chains(monkeypatch: pytest.MonkeyPatch) -> None:
    """Limb lengths outside the fitted branches (here: branches narrowed to nothing) go through the chains."""
    p = paper_params()
    kin = inverse_kinematics(p, random_workspace_poses(p.workspace, 6, 2))
    poly = selfweight.sag_polynomial(p)
    narrow = selfweight.SagPolynomial(branches=((0.0, 0.0),), coefficients={g: (c[0],) for g, c in poly.coefficients.items()}, exact=True)
    monkeypatch.setattr(selfweight, "sag_polynomial", lambda params: narrow)
    got = selfweight.sag(p, kin)
    ref = selfweight.chain_sag(p, kin.q, kin.frame4)
    for g, v in ref.items():
        np.testing.assert_array_equal(got[g], v)

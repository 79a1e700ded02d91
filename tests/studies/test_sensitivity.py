"""Sensitivities (spr3pin.studies.sensitivity): exact derivatives vs central finite differences, Euler's identity,
group sums vs the paper's contributions, the quadrature's convergence, the CLI."""

import json

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.paper.completed import deflect as completed_deflect
from spr3pin.registry import get_model
from spr3pin.spr3.components import lbody_compliance
from spr3pin.spr3.params import paper_params
from spr3pin.studies.quadrature import converged_rule, cylinder_rule
from spr3pin.studies.sensitivity import (
    GROUP_OF,
    NOT_HOMOGENEOUS,
    fd_mean_derivatives,
    lbody_weights,
    mean_sensitivity,
    twist_derivatives,
)

P = paper_params()
RULE = cylinder_rule(P.workspace, 3, 6, 2)  # small: derivatives commute with any fixed rule


def _check_fd(params, wrench=None, model="paper"):
    s = mean_sensitivity(params, wrench, RULE, model=model)
    assert s.method == "exact"
    fd = fd_mean_derivatives(params, list(s.derivative), wrench, rule=RULE, model=get_model(model))
    for k, exact in s.derivative.items():
        # FD rounding ~ 1e-16 |Phi| / (2 h), h = 1e-4 p -> 1e-12 |Phi| / p: allow 1e-9 |Phi| / p;
        # truncation (only EA, L0, lead are non-linear) ~ h^2 relative: allow 1e-6 relative.
        atol = 1e-9 * np.abs(s.mean).max() / abs(s.value[k])
        np.testing.assert_allclose(exact, fd[k], rtol=1e-6, atol=atol, err_msg=k)


def test_exact_derivatives_match_finite_differences():
    _check_fd(P)


@pytest.mark.parametrize("change", [
    {"readings__rho2_sign": "printed", "readings__self_weight": "point"},
    {"readings__s_joint_frames": "r4", "readings__lbody_q_rule": "max"},
    {"readings__self_weight": "none", "readings__lbody_q_rule": "min"},
])
def test_derivatives_under_other_readings(change):
    _check_fd(P.replace(**change), CUTTING_WRENCH)


def test_pose_derivatives_with_wrench_match_fd():
    poses = np.array([[0.0, -0.2, 1.42], [0.6, 0.1, 1.33]])
    ex = twist_derivatives(P, poses, CUTTING_WRENCH)
    from spr3pin.spr3.paramspace import get_value, with_value

    for k in ("compliance.c_motor", "compliance.s_joint.2.xz", "mass.m_L", "compliance.c_x5a5_rjoint"):
        p0 = get_value(P, k)
        h = 1e-4 * p0
        fd = (deflect(with_value(P, k, p0 + h), poses, CUTTING_WRENCH).total - deflect(with_value(P, k, p0 - h), poses, CUTTING_WRENCH).total) / (2 * h)
        scale = np.abs(deflect(P, poses, CUTTING_WRENCH).total).max() / p0
        np.testing.assert_allclose(ex[k], fd, rtol=1e-6, atol=1e-9 * scale, err_msg=k)


def test_euler_identity_and_group_contributions():
    """$t is homogeneous of degree 1 in the compliances (with 1/EA): sum c d$t/dc - EA d$t/dEA = $t, and the
    per-group sums equal the exact split of spr3pin.paper (Fig. 12)."""
    s = mean_sensitivity(P, None, RULE)
    tot = np.zeros(6)
    groups: dict[str, np.ndarray] = {}
    for k, der in s.derivative.items():
        if not k.startswith("compliance.") or k in NOT_HOMOGENEOUS:
            continue
        term = (-1.0 if k == "compliance.EA" else 1.0) * s.value[k] * der
        tot += term
        groups[GROUP_OF[k]] = groups.get(GROUP_OF[k], 0.0) + term
    np.testing.assert_allclose(tot, s.mean, rtol=1e-12, atol=1e-15 * np.abs(s.mean).max())
    contrib = deflect(P, RULE.points).contributions()
    for g, parts in contrib.items():
        np.testing.assert_allclose(groups[g], RULE.mean(sum(parts.values())), rtol=1e-10, atol=1e-14 * np.abs(s.mean).max(), err_msg=g)
    # masses: $t,G is homogeneous of degree 1 in (m_P, m_L)
    mass = s.value["mass.m_P"] * s.derivative["mass.m_P"] + s.value["mass.m_L"] * s.derivative["mass.m_L"]
    np.testing.assert_allclose(mass, s.mean, rtol=1e-12, atol=1e-15 * np.abs(s.mean).max())


@pytest.mark.parametrize("change", [
    {},
    {"readings__rho2_sign": "printed", "readings__self_weight": "point"},
    {"readings__self_weight": "none", "readings__lbody_q_rule": "min"},
    {"readings__lbody_q_rule": "max", "readings__s_joint_frames": "r4"},
])
def test_completed_model_exact_derivatives_match_finite_differences(change):
    """The completed model's own exact derivatives (spr3pin.sensitivity.term_derivatives) against central
    differences of the completed model."""
    _check_fd(P.replace(**change) if change else P, CUTTING_WRENCH, model="completed")


def test_completed_model_euler_identity_and_group_contributions():
    """The terms are homogeneous of degree 1 in the compliances and belong to the groups of their
    compliances: the group sums of c d$t/dc are the completed model's Fig. 12 split, terms included."""
    s = mean_sensitivity(P, None, RULE, model="completed")
    groups: dict[str, np.ndarray] = {}
    for k, der in s.derivative.items():
        if k.startswith("compliance.") and k not in NOT_HOMOGENEOUS:
            groups[GROUP_OF[k]] = groups.get(GROUP_OF[k], 0.0) + (-1.0 if k == "compliance.EA" else 1.0) * s.value[k] * der
    np.testing.assert_allclose(sum(groups.values()), s.mean, rtol=1e-12, atol=1e-15 * np.abs(s.mean).max())
    for g, parts in completed_deflect(P, RULE.points).contributions().items():
        np.testing.assert_allclose(groups[g], RULE.mean(sum(parts.values())), rtol=1e-10, atol=1e-14 * np.abs(s.mean).max(), err_msg=g)


def test_other_models_get_finite_differences():
    """A model that is not a closed form: central differences of that model (here the lumped Pinocchio route on
    a tiny rule), which has no rho'' and so a different dthx sensitivity to c_y5y5,R than the closed form."""
    rule = cylinder_rule(P.workspace, 1, 4, 1)
    s = mean_sensitivity(P, None, rule, model="pinocchio")
    ex = mean_sensitivity(P, None, rule, model="paper")
    assert s.method == "finite differences" and set(s.derivative) == set(ex.derivative)
    k = "compliance.c_motor"  # acts through the lumped springs alike in both models
    np.testing.assert_allclose(s.derivative[k], ex.derivative[k], rtol=1e-5, atol=1e-9 * np.abs(ex.mean).max() / s.value[k])


@pytest.mark.parametrize("rule", ["linear", "min", "max"])
def test_lbody_weights_reproduce_lbody_compliance(rule):
    p = P.replace(readings__lbody_q_rule=rule)
    q = np.linspace(0.8, 1.5, 7)
    w0, w1 = lbody_weights(p, q)
    c = p.compliance
    cyy, cyz = lbody_compliance(p, q)
    np.testing.assert_allclose(cyy, w0 * c.c_y4y4_lbody_min + w1 * c.c_y4y4_lbody_max, rtol=1e-14)
    np.testing.assert_allclose(cyz, w0 * c.c_y4z4_lbody_min + w1 * c.c_y4z4_lbody_max, rtol=1e-14)


def test_default_quadrature_is_converged():
    rule, mean, change = converged_rule(P.workspace, lambda pts: deflect(P, pts).gravity, rtol=1e-8)
    assert change < 1e-8
    default = cylinder_rule(P.workspace)
    np.testing.assert_allclose(default.mean(deflect(P, default.points).gravity), mean, rtol=0, atol=1e-7 * np.abs(mean).max())


def test_quadrature_integrates_polynomials_exactly():
    """(1/V) int (x^2 + (y + f)^2) dV = R^2 / 2 and (1/V) int z dV = H + h/2."""
    ws = P.workspace
    r = cylinder_rule(ws, 3, 6, 2)
    x, y, z = r.points.T
    assert abs(r.weights.sum() - 1) < 1e-14
    assert abs(r.mean(x**2 + (y + ws.f) ** 2) - ws.R**2 / 2) < 1e-14
    assert abs(r.mean(z) - (ws.H + ws.h / 2)) < 1e-14


def test_cli_sensitivity_json(capsys):
    assert main(["sensitivity", "--json", "--grid", "3", "6", "2", "--top", "5"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert len(rec["rows"]) == 5
    el = [abs(r["elasticity"]["dy"]) for r in rec["rows"]]
    assert el == sorted(el, reverse=True)


def test_cli_sensitivity_table(capsys):
    assert main(["sensitivity", "--grid", "3", "6", "2", "--rank-by", "dthx"]) == 0
    out = capsys.readouterr().out
    assert "compliance.c_motor" in out and "per group" in out


@pytest.mark.parametrize("argv", [["sensitivity", "--grid", "0", "1", "1"], ["sensitivity", "--rank-by", "dq"], ["sensitivity", "--params", "/nonexistent.toml"],
                                  ["sensitivity", "--rank-by", "dthz"]])
def test_cli_bad_input_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(argv))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1

"""The 3-SPR spring specifications on Pinocchio held against the closed form (spr3pin.paper)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spr3pin import compliance as cp
from spr3pin import paper, springs
from spr3pin.kinematics import cylinder_points, inverse_kinematics
from spr3pin.params import paper_params

CONF1 = np.array([0.0, -0.2, 1.42])


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    ws = paper_params().workspace
    rng = np.random.default_rng(seed)
    rho = ws.R * np.sqrt(rng.uniform(size=n))
    return cylinder_points(ws, rho, rng.uniform(-np.pi, np.pi, n), ws.H + ws.h * rng.uniform(size=n))


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to the largest entry of the reference, per pose."""
    scale = np.abs(b).reshape(b.shape[0], -1).max(axis=1)
    return float((np.abs(a - b).reshape(b.shape[0], -1).max(axis=1) / scale).max())


def test_lumped_equals_closed_form_over_200_poses() -> None:
    """The key cross-check: C, $t,E, $t,GP, $t,GL' agree to 1e-8 relative over 200 random poses."""
    p = paper_params()
    poses = random_poses(200)
    kin = inverse_kinematics(p, poses)
    rng = np.random.default_rng(7)
    wE = rng.normal(size=(200, 6)) * np.array([200, 200, 200, 20, 20, 20])
    d = paper.deflect(p, poses, wE, kin=kin)
    e = springs.pinocchio_deflect(p, poses, wE, springs="lumped", kin=kin)
    assert rel(e.compliance, d.compliance) < 1e-8
    for part in ("external", "gravity_platform", "gravity_limbs_lumped"):
        assert rel(e.parts[part], d.parts[part]) < 1e-8, part
    assert rel(e.wrench_limbs, d.wrench["gravity_limbs"]) < 1e-8
    # a rigid limb carries no distributed self-weight effect
    assert np.abs(e.parts["gravity_limbs_distributed"]).max() < 1e-8 * np.abs(e.gravity).max()
    # the group split (unit-load method) equals the closed form's exact split, Fig. 12
    dc = d.contributions()
    for g in paper.GROUPS:
        for part in ("external", "gravity_platform", "gravity_limbs_lumped"):
            ref = dc[g][part]
            assert np.abs(e.group_parts[g][part] - ref).max() <= 1e-8 * np.abs(d.parts[part]).max(), (g, part)


def test_lumped_model_kinematics() -> None:
    """Closures hold at q0 = 0, the closed-loop Jacobian of the six spring joints is the paper's J^-1."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    sm = springs.build(p, kin, 0, "lumped")
    data = sm.model.createData()
    assert np.abs(cp.closure_residual(sm.model, data, sm.q0, sm.constraints)).max() < 1e-12
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P")
    Jcl = ls.Jc[: ls.n_closure_rows]
    Z = cp.null_space(Jcl, sm.model.nv)
    G = Z @ np.linalg.inv(Z[sm.lumped_idx])
    Jp = ls.Jf @ G  # platform twist per [P, y4] rates, limb by limb
    order = [0, 2, 4, 1, 3, 5]  # -> [P1 P2 P3 y1 y2 y3], the paper's rho_t order
    from spr3pin.kinematics import jacobian

    np.testing.assert_allclose(Jp[:, order] @ jacobian(kin)[0], np.eye(6), atol=1e-10)


def test_component_converges_to_closed_form_without_the_unmodelled_coupling() -> None:
    """With c_y4z4,L_body = 0 (the one term a straight beam lacks) the component route's C tends to the
    closed form's as the beam is refined; the error falls like 1/N^2 (midpoint springs)."""
    p = paper_params().replace(compliance__c_y4z4_lbody_min=0.0, compliance__c_y4z4_lbody_max=0.0)
    kin = inverse_kinematics(p, CONF1)
    d = paper.deflect(p, CONF1, None, kin=kin)
    errs = []
    for n in (2, 4, 8):
        e = springs.pinocchio_deflect(p, CONF1, None, springs="component", segments=n, kin=kin)
        errs.append(rel(e.compliance, d.compliance))
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.15)
    assert errs[2] < 2e-3


def test_component_limb_self_weight_matches_cantilever_formula() -> None:
    """The limb-body share of $t,GL'' from Pinocchio's gravity on the beam pieces tends to J^-1 rho''_L
    of the closed form (the settled uniform cantilever model, with the minus sign): same sign, 1/N^2."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    d = paper.deflect(p, CONF1, None, kin=kin)
    ref = d.contributions()["limb_body"]["gravity_limbs_distributed"][0]
    errs = []
    for n in (2, 4, 8):
        e = springs.pinocchio_deflect(p, CONF1, None, springs="component", segments=n, kin=kin)
        got = e.group_parts["limb_body"]["gravity_limbs_distributed"][0]
        assert got[3] * ref[3] > 0  # the sign settled in paper-notes ("minus")
        errs.append(np.abs(got - ref).max() / np.abs(ref).max())
    assert errs[0] > errs[1] > errs[2] and errs[2] < 5e-3


def test_component_parts_add_up() -> None:
    p = paper_params()
    e = springs.pinocchio_deflect(p, CONF1, paper.CUTTING_WRENCH, springs="component", segments=4)
    for part in paper.PARTS:
        tot = sum(e.group_parts[g][part] for g in paper.GROUPS)
        np.testing.assert_allclose(tot, e.parts[part], rtol=0, atol=1e-9 * np.abs(e.parts[part]).max() + 1e-18)
    C = e.compliance[0]
    assert np.abs(C - C.T).max() == 0 and np.linalg.eigvalsh(C).min() > 0


def test_nonlinear_equilibrium_tends_to_linear() -> None:
    """Load stepping with Newton on the full geometry: at gravity x1 the non-linear twist is within a small
    fraction of the linear one, and the gap grows with the load (geometric non-linearity)."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    sm = springs.build(p, kin, 0, "lumped")
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P")
    gaps = []
    for scale in (1.0, 100.0):
        nl = cp.nonlinear_statics(sm.model, sm.q0, sm.constraints, sm.springs, "P", gravity=scale, steps=2)
        assert nl.residual < 1e-6 * scale * 1e3
        lin = ls.respond(None, scale).twist
        gaps.append(np.abs(nl.twist - lin).max() / np.abs(lin).max())
    assert gaps[0] < 1e-3 and gaps[1] > gaps[0]


def test_bad_spring_kind() -> None:
    from spr3pin.errors import InputError

    with pytest.raises(InputError):
        springs.pinocchio_deflect(paper_params(), CONF1, None, springs="nope")


@pytest.mark.parametrize("pose", [[0.0, -0.2, 1.42], [0.5, -0.1, 1.35]])
def test_in_code_model_agrees_with_the_urdf_model(pose: list[float]) -> None:
    """The per-pose model built here against the URDF model of spr3pin.model (assembled by Newton):
    closed-loop platform Jacobian per actuator rate and the gravity actuator forces (f_P = -tau)."""
    from spr3pin import model as pm

    p = paper_params()
    m = pm.build(p)
    q = pm.assemble(m, pose)
    eq = pm.static_equilibrium(m, q)
    sm = springs.build(p, inverse_kinematics(p, np.array(pose)), 0, "lumped")
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P")
    f = np.array([ls.respond(None, True).spring_forces[f"lumped/limb{i}"][0] for i in (1, 2, 3)])
    np.testing.assert_allclose(f, -eq.actuator_forces, rtol=1e-9)
    act, ylock = sm.lumped_idx[0::2], sm.lumped_idx[1::2]
    E = np.zeros((3, sm.model.nv))
    E[range(3), ylock] = 1.0
    Z = cp.null_space(np.vstack([ls.Jc[: ls.n_closure_rows], E]), sm.model.nv)
    np.testing.assert_allclose(ls.Jf @ Z @ np.linalg.inv(Z[act]), pm.platform_jacobian(m, q), rtol=0, atol=1e-10)

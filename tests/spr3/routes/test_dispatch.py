"""The 3-SPR spring specifications on Pinocchio held against the closed form (spr3pin.paper)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop import constraints
from spr3pin.closedloop import statics as cp
from spr3pin.paper import closedform
from spr3pin.spr3 import components, twists
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import dispatch, oracle

CONF1 = np.array([0.0, -0.2, 1.42])


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    return random_workspace_poses(paper_params().workspace, n, seed)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to the largest entry of the reference, per pose."""
    scale = np.abs(b).reshape(b.shape[0], -1).max(axis=1)
    return float((np.abs(a - b).reshape(b.shape[0], -1).max(axis=1) / scale).max())


def test_lumped_equals_closed_form_over_200_poses() -> None:
    """The key cross-check: C and every twist part, the self-weight $t,GL'' included, agree to 1e-8
    relative over 200 random poses."""
    p = paper_params()
    poses = random_poses(200)
    kin = inverse_kinematics(p, poses)
    rng = np.random.default_rng(7)
    wE = rng.normal(size=(200, 6)) * np.array([200, 200, 200, 20, 20, 20])
    d = closedform.deflect(p, poses, wE, kin=kin)
    e = dispatch.pinocchio_deflect(p, poses, wE, springs="lumped", kin=kin)
    assert rel(e.compliance, d.compliance) < 1e-8
    for part in twists.PARTS:
        assert rel(e.parts[part], d.parts[part]) < 1e-8, part
    assert rel(e.total, d.total) < 1e-8 and rel(e.gravity, d.gravity) < 1e-8
    assert rel(e.wrench_limbs, d.wrench["gravity_limbs"]) < 1e-8
    # the group split (unit-load method) equals the closed form's exact split, Fig. 12
    dc = d.contributions()
    for g in components.GROUPS:
        for part in ("external", "gravity_platform", "gravity_limbs_lumped"):
            ref = dc[g][part]
            assert np.abs(e.group_parts[g][part] - ref).max() <= 1e-8 * np.abs(d.parts[part]).max(), (g, part)


def test_lumped_model_kinematics() -> None:
    """Closures hold at q0 = 0, the closed-loop Jacobian of the six spring joints is the paper's J^-1."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    sm = oracle.pose_model(p, kin, 0, "lumped")
    data = sm.model.createData()
    assert np.abs(constraints.closure_residual(sm.model, data, sm.q0, sm.constraints)).max() < 1e-12
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P")
    Jcl = ls.Jc[: ls.n_closure_rows]
    Z = constraints.null_space(Jcl, sm.model.nv)
    G = Z @ np.linalg.inv(Z[sm.lumped_idx])
    Jp = ls.Jf @ G  # platform twist per [P, y4] rates, limb by limb
    order = [0, 2, 4, 1, 3, 5]  # -> [P1 P2 P3 y1 y2 y3], the paper's rho_t order
    from spr3pin.spr3.kinematics import jacobian

    np.testing.assert_allclose(Jp[:, order] @ jacobian(kin)[0], np.eye(6), atol=1e-10)


def test_component_converges_to_closed_form_without_the_unmodelled_coupling() -> None:
    """With c_y4z4,L_body = 0 (the one term a straight beam lacks) the component route's C tends to the
    closed form's as the beam is refined; the error falls like 1/N^2 (midpoint springs)."""
    p = paper_params().replace(compliance__c_y4z4_lbody_min=0.0, compliance__c_y4z4_lbody_max=0.0)
    kin = inverse_kinematics(p, CONF1)
    d = closedform.deflect(p, CONF1, None, kin=kin)
    errs = []
    for n in (2, 4, 8):
        e = dispatch.pinocchio_deflect(p, CONF1, None, springs="component", segments=n, kin=kin)
        errs.append(rel(e.compliance, d.compliance))
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.15)
    assert errs[2] < 2e-3


def test_component_limb_self_weight_converges_with_the_sign_of_the_minus_reading() -> None:
    """The limb-body share of $t,GL'' from Pinocchio's gravity on the beam pieces (bending and the axial sag
    the paper neglects) converges as the beam is refined (midpoint hinges: 1/N^2, against N = 32), and its
    rotation about x has the sign of the closed form's J^-1 rho''_L with the minus reading."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    d = closedform.deflect(p, CONF1, None, kin=kin)
    ref = d.contributions()["limb_body"]["gravity_limbs_distributed"][0]

    def share(n: int) -> np.ndarray:
        e = dispatch.pinocchio_deflect(p, CONF1, None, springs="component", segments=n, kin=kin)
        return e.group_parts["limb_body"]["gravity_limbs_distributed"][0]

    fine = share(32)
    errs = []
    for n in (2, 4, 8):
        got = share(n)
        assert got[3] * ref[3] > 0  # the sign settled in paper-notes ("minus")
        errs.append(np.abs(got - fine).max() / np.abs(fine).max())
    assert errs[0] > errs[1] > errs[2] and errs[1] / errs[2] == pytest.approx(4.0, rel=0.3)


def test_component_parts_add_up() -> None:
    p = paper_params()
    e = dispatch.pinocchio_deflect(p, CONF1, closedform.CUTTING_WRENCH, springs="component", segments=4)
    for part in twists.PARTS:
        tot = sum(e.group_parts[g][part] for g in components.GROUPS)
        np.testing.assert_allclose(tot, e.parts[part], rtol=0, atol=1e-9 * np.abs(e.parts[part]).max() + 1e-18)
    C = e.compliance[0]
    assert np.abs(C - C.T).max() == 0 and np.linalg.eigvalsh(C).min() > 0


def test_nonlinear_equilibrium_tends_to_linear() -> None:
    """Load stepping with Newton on the full geometry: at gravity x1 the non-linear twist is within a small
    fraction of the linear one, and the gap grows with the load (geometric non-linearity)."""
    p = paper_params()
    kin = inverse_kinematics(p, CONF1)
    sm = oracle.pose_model(p, kin, 0, "lumped")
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
        dispatch.pinocchio_deflect(paper_params(), CONF1, None, springs="nope")


@pytest.mark.parametrize("pose", [[0.0, -0.2, 1.42], [0.5, -0.1, 1.35]])
def test_in_code_model_agrees_with_the_urdf_model(pose: list[float]) -> None:
    """The per-pose model built here against the URDF model of spr3pin.spr3.model (assembled by Newton):
    closed-loop platform Jacobian per actuator rate and the gravity actuator forces (f_P = -tau)."""
    from spr3pin.spr3 import model as pm

    p = paper_params()
    m = pm.build(p)
    q = pm.assemble(m, pose)
    eq = pm.static_equilibrium(m, q)
    sm = oracle.pose_model(p, inverse_kinematics(p, np.array(pose)), 0, "lumped")
    ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P")
    f = np.array([ls.respond(None, True).spring_forces[f"lumped/limb{i}"][0] for i in (1, 2, 3)])
    np.testing.assert_allclose(f, -eq.actuator_forces, rtol=1e-9)
    act, ylock = sm.lumped_idx[0::2], sm.lumped_idx[1::2]
    E = np.zeros((3, sm.model.nv))
    E[range(3), ylock] = 1.0
    Z = constraints.null_space(np.vstack([ls.Jc[: ls.n_closure_rows], E]), sm.model.nv)
    np.testing.assert_allclose(ls.Jf @ Z @ np.linalg.inv(Z[act]), pm.platform_jacobian(m, q), rtol=0, atol=1e-10)


# ------------------------------------------------------- non-linear equilibrium on the URDF spring models
def test_nonlinear_lumped_gap_grows_linearly_with_the_load() -> None:
    """Lumped URDF springs, configuration (1), gravity only. The linearisation error of the twist is second
    order in the load, so the relative gap max|t_nl - t_lin| / max|t_lin| is first order: gap(x10) / gap(x1)
    = 10 up to the next order, whose relative size is the gap itself (7e-4 at x10): measured 10.003, so
    [9.9, 10.1] is 30 times that deviation. At x1 the gap is 7.479e-5 (scripts/compare_routes.py,
    docs/compliance_tables.md); Newton stops at a step 1e-10 of the first (force residual ~1e-12 N against
    forces of ~1e3 N) and the load stepping does not move the solution (conservative loads; checked below to
    1e-12), so the computed gap is reproducible to ~1e-6 relative: the 1e-3 band is round-off headroom only."""
    p = paper_params()
    x1 = dispatch.nonlinear_deflect(p, CONF1, None, springs="lumped", gravity_scale=1.0, steps=10)
    x10 = dispatch.nonlinear_deflect(p, CONF1, None, springs="lumped", gravity_scale=10.0, steps=2)
    assert x1.gravity_scale == 1.0 and x1.steps == 10 and len(x1.step_iterations) == 10
    assert x1.iterations == sum(x1.step_iterations) and x1.segments is None
    for r, s in ((x1, 1.0), (x10, 10.0)):
        assert r.residual < 1e-10 * s  # N and N m (measured 5e-13 x s)
        np.testing.assert_allclose(r.difference, r.twist - r.linear)
    assert x1.relative_gap == pytest.approx(7.479e-5, rel=1e-3)
    assert 9.9 < x10.relative_gap / x1.relative_gap < 10.1
    # the linear twist of the same model is the batched lumped route's total (gravity x1)
    e = dispatch.pinocchio_deflect(p, CONF1, None, springs="lumped")
    np.testing.assert_allclose(x1.linear, e.total[0], rtol=0, atol=1e-12 * np.abs(e.total[0]).max())
    np.testing.assert_allclose(x10.linear, 10 * e.total[0], rtol=0, atol=1e-11 * np.abs(e.total[0]).max())


def test_nonlinear_equilibrium_is_balanced_and_independent_of_the_load_steps() -> None:
    """Gravity x1 and 10 x the cutting wrench: the equilibrium does not depend on the number of load steps
    (dead loads and springs are conservative), the closures hold, and the held-joint forces that balance
    gravity and the wrench at the equilibrium configuration (spr3pin.spr3.model.static_equilibrium, another solver
    on the same URDF model) are the spring forces -K (q ⊖ q0 - r) on the actuated and y_4 joints (r: the
    y_4 springs' gravity rest deflection, the limbs' self-weight sag)."""
    from spr3pin.spr3 import model as pm
    from spr3pin.spr3.routes import lumped

    p = paper_params()
    w = 10 * closedform.CUTTING_WRENCH
    one = dispatch.nonlinear_deflect(p, CONF1, w, springs="lumped", steps=1)
    three = dispatch.nonlinear_deflect(p, CONF1, w, springs="lumped", steps=3)
    np.testing.assert_allclose(one.twist, three.twist, rtol=0, atol=1e-10 * np.abs(three.twist).max())
    np.testing.assert_allclose(one.q0, three.q0, rtol=0, atol=0)
    m = lumped.lumped_model(p).robot
    assert np.abs(pm.closure_residual(m, three.q)).max() < 1e-12
    eq = pm.static_equilibrium(m, three.q, w)
    sm = lumped.pose_model(p, inverse_kinematics(p, CONF1))
    K, _ = sm.springs.assemble(m.nv)
    f = K @ (np.array(pin.difference(m.model, three.q0, three.q)) - sm.springs.gravity_rest(m.nv))
    held = np.concatenate([eq.actuator_forces, eq.virtual_forces])
    np.testing.assert_allclose(held, -f[m.held], rtol=0, atol=1e-9 * np.abs(held).max())
    assert three.relative_gap > 0 and np.abs(three.difference).max() < 1e-3 * np.abs(three.linear).max()


@pytest.mark.parametrize("pose", [[0.0, -0.2, 1.42], [0.5, -0.1, 1.35]])
def test_nonlinear_urdf_models_equal_the_in_code_models(pose: list[float]) -> None:
    """The non-linear equilibrium on the URDF models against the same solver on the independent in-code models
    (oracle.build), gravity x10 (+ 10 x the cutting wrench for the lumped springs): the twists agree to 1e-10
    and their non-linear parts t_nl - t_lin to 1e-7 relative. The floor is the URDF's 12 significant digits
    (~1.5e-11 of the twist, measured; the linear routes show it too) over a gap of ~7e-4: ~3e-8."""
    p = paper_params()
    pose = np.array(pose)
    kin = inverse_kinematics(p, pose)
    for kind, nseg, w in (("lumped", 20, 10 * closedform.CUTTING_WRENCH), ("component", 2, None)):
        r = dispatch.nonlinear_deflect(p, pose, w, springs=kind, segments=nseg, gravity_scale=10.0, steps=2, kin=kin)
        sm = oracle.pose_model(p, kin, 0, kind, nseg)
        nl = cp.nonlinear_statics(sm.model, sm.q0, sm.constraints, sm.springs, "P", wrench=w, gravity=10.0, steps=2)
        lin = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, "P").respond(w, 10.0).twist
        assert np.abs(nl.twist - r.twist).max() < 1e-10 * np.abs(r.twist).max()
        assert np.abs((nl.twist - lin) - r.difference).max() < 1e-7 * np.abs(r.difference).max()
        assert r.springs == kind and r.segments == (nseg if kind == "component" else None)


def test_nonlinear_component_gap_is_first_order_too() -> None:
    """Component springs (N = 2), configuration (1), gravity only: gap(x10) / gap(x1) = 10 to the next order
    (measured 9.992), and the linear twist of the same model is the component route's total (to 1e-10: the
    route's model is loaded once and updated in place, the non-linear one is the URDF written for the pose,
    whose 12-digit numbers differ from it by ~1e-12)."""
    p = paper_params()
    x1 = dispatch.nonlinear_deflect(p, CONF1, None, springs="component", segments=2, gravity_scale=1.0, steps=1)
    x10 = dispatch.nonlinear_deflect(p, CONF1, None, springs="component", segments=2, gravity_scale=10.0, steps=2)
    assert 9.9 < x10.relative_gap / x1.relative_gap < 10.1 and x1.residual < 1e-10
    e = dispatch.pinocchio_deflect(p, CONF1, None, springs="component", segments=2)
    np.testing.assert_allclose(x1.linear, e.total[0], rtol=0, atol=1e-10 * np.abs(e.total[0]).max())


@pytest.mark.parametrize("kw, fragment", [
    ({"springs": "nope"}, "springs are one of"),
    ({"steps": 0}, "at least one step"),
    ({"gravity_scale": float("nan")}, "must be finite"),
    ({"springs": "component", "segments": 0}, "at least one segment"),
])
def test_nonlinear_bad_input(kw: dict, fragment: str) -> None:
    from spr3pin.errors import InputError

    with pytest.raises(InputError, match=fragment):
        dispatch.nonlinear_deflect(paper_params(), CONF1, None, **kw)


def test_nonlinear_one_pose_only() -> None:
    from spr3pin.errors import InputError

    with pytest.raises(InputError, match="one pose"):
        dispatch.nonlinear_deflect(paper_params(), np.array([CONF1, CONF1]), None)

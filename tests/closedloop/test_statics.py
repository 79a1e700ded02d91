"""Tests of the generic compliance layer (spr3pin.closedloop.statics) on models that are not the 3-SPR."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from spr3pin.closedloop import constraints
from spr3pin.closedloop import statics as cp
from spr3pin.errors import InputError


def _robots_dir() -> Path:
    for parent in Path(pin.__file__).resolve().parents:
        cand = parent / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if cand.is_dir():
            return cand
    pytest.skip("example-robot-data's robot files are not installed")


@pytest.fixture(scope="module")
def ur5() -> tuple[pin.Model, np.ndarray]:
    model = pin.buildModelFromUrdf(str(_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"))
    q0 = np.array([0.3, -1.1, 1.4, -0.7, 1.2, 0.4])
    return model, q0


def _tool(model: pin.Model) -> str:
    return "tool0" if model.existFrame("tool0") else model.frames[model.nframes - 1].name


# ---------------------------------------------------------------- four-bar toy, built in code
G0 = 9.81
O1, O2 = np.array([0.0, 0.0]), np.array([0.9, 0.1])
A_PT, C_PT = np.array([0.2, 0.5]), np.array([1.1, 0.7])
MASSES = (1.5, 2.0, 1.2)  # crank 1, coupler, crank 2 (COM at link mid-points)
S_P = 0.35  # P on the coupler at A + S_P (C - A)


def _ang(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def _link_inertia(m: float, length: float) -> pin.Inertia:
    return pin.Inertia(m, np.array([length / 2, 0.0, 0.0]), np.diag([1e-3, m * length**2 / 12, m * length**2 / 12]))


def four_bar(anchor: str) -> tuple[pin.Model, np.ndarray, list]:
    """Planar four-bar O1-A-C-O2 (revolutes about z, gravity along -y). Chain 1: j1 at O1, j3 at A
    (coupler, ends at C); chain 2: j2 at O2 (crank 2 ends at C). ``anchor = "point"``: a 3D point anchor
    at C; ``"frame"``: crank 2 carries a further revolute j4 at C and a 6D weld to the coupler (redundant)."""
    l1, lc, l2 = np.linalg.norm(A_PT - O1), np.linalg.norm(C_PT - A_PT), np.linalg.norm(C_PT - O2)
    th1, th3 = _ang(A_PT - O1), _ang(C_PT - A_PT) - _ang(A_PT - O1)
    th2 = _ang(C_PT - O2)
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, -G0, 0.0, 0.0, 0.0, 0.0]))
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.r_[O1, 0.0]), "j1")
    model.appendBodyToJoint(j1, _link_inertia(MASSES[0], l1), pin.SE3.Identity())
    j3 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([l1, 0, 0])), "j3")
    model.appendBodyToJoint(j3, _link_inertia(MASSES[1], lc), pin.SE3.Identity())
    j2 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.r_[O2, 0.0]), "j2")
    model.appendBodyToJoint(j2, _link_inertia(MASSES[2], l2), pin.SE3.Identity())
    model.addFrame(pin.Frame("P", j3, pin.SE3(np.eye(3), np.array([S_P * lc, 0, 0])), pin.FrameType.OP_FRAME))
    q = [th1, th3, th2]
    if anchor == "point":
        cons = [pin.PointAnchorConstraintModel(model, j3, pin.SE3(np.eye(3), np.array([lc, 0, 0])), j2,
                                               pin.SE3(np.eye(3), np.array([l2, 0, 0])))]
    else:
        j4 = model.addJoint(j2, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([l2, 0, 0])), "j4")
        model.appendBodyToJoint(j4, pin.Inertia(1e-3, np.zeros(3), 1e-6 * np.eye(3)), pin.SE3.Identity())
        q.append(th1 + th3 - th2)
        cons = [pin.FrameAnchorConstraintModel(model, j3, pin.SE3(np.eye(3), np.array([lc, 0, 0])), j4, pin.SE3.Identity())]
    return model, np.array(q), cons


def four_bar_hand(k: tuple[float, float, float], force: np.ndarray, gravity: bool, m_c: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Independent planar computation: (twist of P [vx, vy, 0, 0, 0, wz] per load, 6x6 compliance).

    1-DOF: omega1 = 1; v_A = w1 x (A - O1); v_A + w3 x (C - A) = w2 x (C - O2) gives (w2, w3); the
    springs (k1 on j1, k2 on j2, k3 on the relative angle w3 - w1) give K_eff = sum k_i rate_i^2; the
    generalised load is Q = u . F + sum m g . v_com (m_c: a point mass at C); dtheta1 = Q / K_eff.
    """
    def cross(w: float, r: np.ndarray) -> np.ndarray:
        return w * np.array([-r[1], r[0]])

    vA = cross(1.0, A_PT - O1)
    # v_A + w3 perp(C - A) - w2 perp(C - O2) = 0
    M = np.column_stack([cross(1.0, C_PT - A_PT), -cross(1.0, C_PT - O2)])
    w3, w2 = np.linalg.solve(M, -vA)
    P = A_PT + S_P * (C_PT - A_PT)
    vP = vA + cross(w3, P - A_PT)
    u = np.array([vP[0], vP[1], 0.0, 0.0, 0.0, w3])
    keff = k[0] * 1.0 + k[1] * w2**2 + k[2] * (w3 - 1.0) ** 2
    gvec = np.array([0.0, -G0])
    vcom = [cross(1.0, 0.5 * (A_PT - O1)), vA + cross(w3, 0.5 * (C_PT - A_PT)), cross(w2, 0.5 * (C_PT - O2))]
    Q = u[:2] @ force[:2] + u[5] * force[5]
    if gravity:
        Q += sum(m * gvec @ v for m, v in zip(MASSES, vcom)) + m_c * gvec @ cross(w2, C_PT - O2)
    return u * Q / keff, np.outer(u, u) / keff


def four_bar_springs(k: tuple[float, float, float]) -> cp.Springs:
    return cp.Springs((
        cp.SpringBlock((0,), np.array([[k[0]]]), "stiffness", "j1"),
        cp.SpringBlock((1,), np.array([[1.0 / k[2]]]), "compliance", "j3"),
        cp.SpringBlock((2,), np.array([[1.0 / k[1]]]), "compliance", "j2"),
    ))


# ---------------------------------------------------------------- tests
def test_serial_compliance_is_J_Kinv_JT(ur5) -> None:
    model, q0 = ur5
    rng = np.random.default_rng(1)
    A = rng.normal(size=(6, 6))
    K = A @ A.T + 6 * np.eye(6)
    K = K * 1e4
    springs = cp.Springs((cp.SpringBlock(tuple(range(6)), K, "stiffness", "arm"),))
    ls = cp.prepare(model, q0, [], springs, _tool(model))
    data = model.createData()
    J = constraints.frame_jacobian(model, data, q0, model.getFrameId(_tool(model)))
    ref = J @ np.linalg.solve(K, J.T)
    assert np.abs(ls.compliance - ref).max() <= 1e-10 * np.abs(ref).max()


def test_serial_rigid_directions_of_a_singular_compliance(ur5) -> None:
    """Compliance blocks with zero eigenvalues (rigid directions, handled as constraints): C = J Cq J^T."""
    model, q0 = ur5
    rng = np.random.default_rng(2)
    U, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    C4 = U @ np.diag([2e-4, 1e-4, 5e-5, 0.0]) @ U.T  # rank 3
    C2 = np.zeros((2, 2))  # joints 4, 5 rigid
    springs = cp.Springs((cp.SpringBlock((0, 1, 2, 3), C4, name="a"), cp.SpringBlock((4, 5), C2, name="b")))
    ls = cp.prepare(model, q0, [], springs, _tool(model))
    Cq = np.zeros((6, 6))
    Cq[:4, :4] = C4
    ref = ls.Jf @ Cq @ ls.Jf.T
    assert np.abs(ls.compliance - ref).max() <= 1e-10 * np.abs(ref).max()
    # the rigid joints do not move and their reaction is the joint load: f = J^T w restricted
    w = rng.normal(size=6)
    sol = ls.respond(w, gravity=False)
    assert np.abs(sol.dq[4:]).max() <= 1e-14
    np.testing.assert_allclose(sol.spring_forces["b"], (ls.Jf.T @ w)[4:], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(C4 @ sol.spring_forces["a"], sol.dq[:4], rtol=1e-9, atol=1e-16)


def test_free_mobility_is_reported(ur5) -> None:
    model, q0 = ur5
    springs = cp.Springs((cp.SpringBlock((0, 1, 2, 3, 4), np.eye(5), "stiffness", "most"),))  # joint 5 free
    with pytest.raises(cp.MechanismError):
        cp.prepare(model, q0, [], springs, _tool(model))


def test_spring_validation() -> None:
    with pytest.raises(InputError):
        cp.SpringBlock((0, 1), np.array([[1.0, 0.5], [0.4, 1.0]]))
    with pytest.raises(InputError):
        cp.SpringBlock((0, 1), np.array([[1.0, 0.0], [0.0, -1.0]]))
    with pytest.raises(InputError):
        cp.Springs((cp.SpringBlock((0,), np.eye(1), name="a"), cp.SpringBlock((0,), np.eye(1), name="b")))


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_four_bar_against_hand_computation(anchor: str) -> None:
    model, q0, cons = four_bar(anchor)
    data = model.createData()
    assert np.abs(constraints.closure_residual(model, data, q0, cons)).max() < 1e-14
    k = (300.0, 500.0, 200.0)
    ls = cp.prepare(model, q0, cons, four_bar_springs(k), "P")
    F = np.array([3.0, -2.0, 0.0, 0.0, 0.0, 0.7])
    m_c = 1e-3 if anchor == "frame" else 0.0  # the small body of j4
    twist_ref, C_ref = four_bar_hand(k, F, gravity=True, m_c=m_c)
    sol = ls.respond(F, gravity=True)
    np.testing.assert_allclose(ls.compliance, C_ref, rtol=0, atol=1e-12 * np.abs(C_ref).max())
    np.testing.assert_allclose(sol.twist, twist_ref, rtol=0, atol=1e-12 * np.abs(twist_ref).max())
    tw_g, _ = four_bar_hand(k, np.zeros(6), gravity=True, m_c=m_c)
    np.testing.assert_allclose(ls.respond(None, gravity=True).twist, tw_g, rtol=0, atol=1e-12 * np.abs(tw_g).max())


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_kkt_residual_and_spring_forces(anchor: str) -> None:
    """The solution satisfies the KKT system [K Jc^T; Jc 0][dq; lam] = [tau; 0] and f = K dq."""
    model, q0, cons = four_bar(anchor)
    ls = cp.prepare(model, q0, cons, four_bar_springs((300.0, 500.0, 200.0)), "P")
    w = np.array([1.0, 2.0, 0.3, 0.1, -0.2, 0.5])
    tau = ls.gravity_load() + ls.wrench_load(w)
    sol = ls.solve(tau)
    r1 = ls.K @ sol.dq + ls.Jc.T @ sol.lam - tau
    assert np.abs(r1).max() <= 1e-10 * np.abs(tau).max()
    assert np.abs(ls.Jc @ sol.dq).max() <= 1e-14
    assert sol.spring_forces["j1"][0] == pytest.approx(300.0 * sol.dq[0], rel=1e-12)
    assert sol.spring_forces["j3"][0] == pytest.approx(200.0 * sol.dq[1], rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-50, 50, allow_nan=False), min_size=6, max_size=6), st.sampled_from(["point", "frame"]))
def test_energy_equals_half_wCw(w: list[float], anchor: str) -> None:
    """w^T C w = 2 x strain energy (from the spring forces, 1/2 f^T C_b f) for any wrench (gravity off)."""
    model, q0, cons = _four_bar_cached(anchor)
    springs = four_bar_springs((300.0, 500.0, 200.0))
    ls = _prepared(anchor)
    w = np.asarray(w)
    sol = ls.respond(w, gravity=False)
    wCw = w @ ls.compliance @ w
    assert 2.0 * sol.strain_energy(springs) == pytest.approx(wCw, rel=1e-9, abs=1e-15)
    assert wCw == pytest.approx(w @ sol.twist, rel=1e-9, abs=1e-15)


_CACHE: dict = {}


def _four_bar_cached(anchor: str):
    if anchor not in _CACHE:
        _CACHE[anchor] = four_bar(anchor)
    return _CACHE[anchor]


def _prepared(anchor: str) -> cp.LinearStatics:
    key = ("ls", anchor)
    if key not in _CACHE:
        model, q0, cons = _four_bar_cached(anchor)
        _CACHE[key] = cp.prepare(model, q0, cons, four_bar_springs((300.0, 500.0, 200.0)), "P")
    return _CACHE[key]


def test_energy_on_serial_with_coupled_blocks(ur5) -> None:
    model, q0 = ur5
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    springs = cp.Springs((cp.SpringBlock((0, 1, 2), 1e-4 * (A @ A.T + np.eye(3)), name="c"),
                          cp.SpringBlock((3, 4, 5), 1e3 * np.diag([1.0, 2.0, 3.0]), "stiffness", "k")))
    ls = cp.prepare(model, q0, [], springs, _tool(model))
    C = ls.compliance
    assert np.abs(C - C.T).max() == 0.0
    assert np.linalg.eigvalsh(C).min() >= -1e-12 * np.abs(C).max()
    for _ in range(5):
        w = rng.normal(size=6) * 10
        sol = ls.respond(w, gravity=False)
        assert 2 * sol.strain_energy(springs) == pytest.approx(w @ C @ w, rel=1e-10)


def test_linearity_in_the_load() -> None:
    ls = _prepared("frame")
    rng = np.random.default_rng(4)
    w1, w2 = rng.normal(size=6), rng.normal(size=6)
    g = ls.respond(None, True).twist
    t12 = ls.respond(2.5 * w1 - 0.5 * w2, True).twist
    ref = g + 2.5 * ls.respond(w1, False).twist - 0.5 * ls.respond(w2, False).twist
    np.testing.assert_allclose(t12, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    np.testing.assert_allclose(ls.respond(w1, False).twist, ls.compliance @ w1, rtol=0, atol=1e-13)
    C = ls.compliance
    ev = np.linalg.eigvalsh(C)
    assert ev.min() >= -1e-14 * ev.max()
    assert np.sum(ev > 1e-10 * ev.max()) == 1  # a one-DOF mechanism: rank-one compliance


def _fd_frame_jacobian(model: pin.Model, q: np.ndarray, fid: int, h: float = 1e-6) -> np.ndarray:
    data = model.createData()
    out = np.zeros((6, model.nv))
    for j in range(model.nv):
        e = np.zeros(model.nv)
        e[j] = h
        Ms = []
        for s in (1, -1):
            pin.framesForwardKinematics(model, data, pin.integrate(model, q, s * e))
            Ms.append(data.oMf[fid].copy())
        out[:3, j] = (Ms[0].translation - Ms[1].translation) / (2 * h)
        out[3:, j] = pin.log3(Ms[0].rotation @ Ms[1].rotation.T) / (2 * h)
    return out


def test_frame_jacobian_against_finite_differences(ur5) -> None:
    model, q0 = ur5
    fid = model.getFrameId(_tool(model))
    J = constraints.frame_jacobian(model, model.createData(), q0, fid)
    np.testing.assert_allclose(J, _fd_frame_jacobian(model, q0, fid), rtol=0, atol=1e-8)
    m4, q4, _ = four_bar("frame")
    fid4 = m4.getFrameId("P")
    np.testing.assert_allclose(constraints.frame_jacobian(m4, m4.createData(), q4, fid4), _fd_frame_jacobian(m4, q4, fid4), rtol=0, atol=1e-8)


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_closure_jacobian_against_finite_differences(anchor: str) -> None:
    model, q0, cons = four_bar(anchor)
    data = model.createData()
    Jc = constraints.closure_jacobian(model, data, q0, cons)
    h = 1e-6
    fd = np.column_stack([
        (constraints.closure_residual(model, data, pin.integrate(model, q0, h * e), cons)
         - constraints.closure_residual(model, data, pin.integrate(model, q0, -h * e), cons)) / (2 * h)
        for e in np.eye(model.nv)
    ])
    np.testing.assert_allclose(Jc, fd, rtol=0, atol=1e-8)


def test_gravity_load_is_minus_potential_gradient() -> None:
    """tau_g = -g(q0) equals -dV/dq (V the potential energy) by finite differences."""
    model, q0, cons = four_bar("frame")
    data = model.createData()
    h = 1e-6
    dV = np.array([(pin.computePotentialEnergy(model, data, pin.integrate(model, q0, h * e))
                    - pin.computePotentialEnergy(model, data, pin.integrate(model, q0, -h * e))) / (2 * h)
                   for e in np.eye(model.nv)])
    ls = cp.prepare(model, q0, cons, four_bar_springs((1.0, 1.0, 1.0)), "P")
    np.testing.assert_allclose(ls.gravity_load(), -dV, rtol=0, atol=1e-7)


def test_partial_gravity_adds_up() -> None:
    model, q0, _ = four_bar("point")
    g = pin.computeGeneralizedGravity(model, model.createData(), q0)
    parts = sum(cp.partial_gravity(model, q0, [j]) for j in range(1, model.njoints))
    np.testing.assert_allclose(parts, g, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- non-linear equilibrium
def pendulum(m: float = 2.0, length: float = 0.8) -> pin.Model:
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, -G0, 0.0, 0.0, 0.0, 0.0]))
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, pin.Inertia(m, np.array([length, 0, 0]), 1e-6 * np.eye(3)), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", j, pin.SE3(np.eye(3), np.array([length, 0, 0])), pin.FrameType.OP_FRAME))
    return model


def test_nonlinear_pendulum_against_scalar_root() -> None:
    """Torsional spring k at rest at theta0: k (th - th0) = -m g l cos(th) (dead weight), solved by brentq."""
    m, length, k, th0 = 2.0, 0.8, 40.0, 0.3
    model = pendulum(m, length)
    springs = cp.Springs((cp.SpringBlock((0,), np.array([[k]]), "stiffness", "j"),))
    for scale in (1.0, 10.0):
        sol = cp.nonlinear_statics(model, np.array([th0]), [], springs, "tip", gravity=scale, steps=5)
        th = brentq(lambda t: k * (t - th0) + scale * m * G0 * length * math.cos(t), th0 - 3.0, th0)
        assert sol.q[0] == pytest.approx(th, abs=1e-10)
        lin = cp.prepare(model, np.array([th0]), [], springs, "tip").respond(None, scale).dq[0]
        assert lin == pytest.approx(-scale * m * G0 * length * math.cos(th0) / k, rel=1e-12)


def test_nonlinear_tends_to_linear_for_small_loads() -> None:
    model, q0, cons = four_bar("frame")
    springs = four_bar_springs((3e5, 5e5, 2e5))
    ls = cp.prepare(model, q0, cons, springs, "P")
    w = np.array([30.0, -20.0, 0.0, 0.0, 0.0, 7.0])
    errs = []
    for s in (1.0, 0.1):
        nl = cp.nonlinear_statics(model, q0, cons, springs, "P", wrench=s * w, gravity=s, steps=2)
        assert nl.residual < 1e-8
        lin = ls.respond(s * w, s).twist
        errs.append(np.abs(nl.twist - lin).max() / np.abs(lin).max())
    # the linearisation error is second order: relative error shrinks by ~10x per 10x smaller load
    assert errs[0] < 1e-2 and errs[1] < 0.2 * errs[0]


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_contributions_sum_to_the_twist(anchor: str) -> None:
    ls = _prepared(anchor)
    sol = ls.respond(np.array([1.0, -3.0, 0.0, 0.0, 0.0, 0.4]), gravity=True)
    parts = ls.contributions(sol)
    assert set(parts) == {"j1", "j2", "j3"}
    np.testing.assert_allclose(sum(parts.values()), sol.twist, rtol=0, atol=1e-12 * np.abs(sol.twist).max())
    # each share is the twist of that spring's deformation alone: here (1 DOF) all shares are parallel to u
    _, C_ref = four_bar_hand((300.0, 500.0, 200.0), np.zeros(6), gravity=False)
    u = C_ref[:, 0] / np.linalg.norm(C_ref[:, 0])
    for v in parts.values():
        assert np.linalg.norm(v - (v @ u) * u) <= 1e-12 * np.linalg.norm(sol.twist)


def test_contributions_on_serial_are_per_joint_deflections(ur5) -> None:
    """On a serial robot the share of block b is J_b C_b J_b^T w (its own deflection seen at the tool)."""
    model, q0 = ur5
    rng = np.random.default_rng(5)
    A = rng.normal(size=(3, 3))
    Ca = 1e-4 * (A @ A.T + np.eye(3))
    Kb = 1e3 * np.diag([1.0, 2.0, 3.0])
    springs = cp.Springs((cp.SpringBlock((0, 1, 2), Ca, name="a"), cp.SpringBlock((3, 4, 5), Kb, "stiffness", "b")))
    ls = cp.prepare(model, q0, [], springs, _tool(model))
    w = rng.normal(size=6)
    parts = ls.contributions(ls.respond(w, gravity=False))
    J = ls.Jf
    np.testing.assert_allclose(parts["a"], J[:, :3] @ Ca @ J[:, :3].T @ w, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(parts["b"], J[:, 3:] @ np.linalg.solve(Kb, J[:, 3:].T @ w), rtol=1e-9, atol=1e-14)


# ---------------------------------------------------------------- coordinate statics (batched fast path)
def test_coordinate_statics_on_serial_is_J_C_JT(ur5) -> None:
    """No closures: G = I, C_x = J C J^T, also for a compliance with a rigid direction; twists as prepare's."""
    model, q0 = ur5
    rng = np.random.default_rng(4)
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    C = U @ np.diag([3e-4, 2e-4, 1e-4, 5e-5, 2e-5, 0.0]) @ U.T
    data = model.createData()
    J = constraints.frame_jacobian(model, data, q0, model.getFrameId(_tool(model)))
    st = cp.coordinate_statics(np.zeros((1, 0, 6)), J[None], range(6), C[None])
    np.testing.assert_allclose(st.compliance[0], J @ C @ J.T, rtol=0, atol=1e-14 * np.abs(J @ C @ J.T).max())
    ls = cp.prepare(model, q0, [], cp.Springs((cp.SpringBlock(tuple(range(6)), C, name="arm"),)), _tool(model))
    tau = ls.gravity_load() + ls.wrench_load(rng.normal(size=6))
    sol = ls.solve(tau)
    f = st.forces(tau[None])
    np.testing.assert_allclose(st.twist(f)[0], sol.twist, rtol=0, atol=1e-12 * np.abs(sol.twist).max())
    np.testing.assert_allclose(f[0], sol.spring_forces["arm"], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_coordinate_statics_on_the_four_bar(anchor: str) -> None:
    """One spring (on j1) on the 1-DOF four-bar with redundant closure rows (pinv path): as prepare, and the
    equivalent wrench is refused (one coordinate, not six)."""
    model, q0, cons = four_bar(anchor)
    data = model.createData()
    Jc = constraints.closure_jacobian(model, data, q0, cons)
    Jf = constraints.frame_jacobian(model, data, q0, model.getFrameId("P"))
    st = cp.coordinate_statics(Jc[None], Jf[None], [0], np.array([[[1.0 / 300.0]]]))
    ls = cp.prepare(model, q0, cons, cp.Springs((cp.SpringBlock((0,), np.array([[300.0]]), "stiffness", "j1"),)), "P")
    np.testing.assert_allclose(st.compliance[0], ls.compliance, rtol=0, atol=1e-12 * np.abs(ls.compliance).max())
    tau = ls.gravity_load()
    np.testing.assert_allclose(st.twist(st.forces(tau[None]))[0], ls.solve(tau).twist, rtol=0, atol=1e-12 * np.abs(ls.solve(tau).twist).max())
    with pytest.raises(InputError):
        st.equivalent_wrench(tau[None])


def test_coordinate_statics_refuses_dependent_springs() -> None:
    """Springs on all three joints of the four-bar are not independent coordinates of its one DOF."""
    model, q0, cons = four_bar("point")
    data = model.createData()
    Jc = constraints.closure_jacobian(model, data, q0, cons)
    Jf = constraints.frame_jacobian(model, data, q0, model.getFrameId("P"))
    with pytest.raises(cp.MechanismError):
        cp.coordinate_statics(Jc[None], Jf[None], [0, 1, 2], np.eye(3)[None] * 1e-3)
    with pytest.raises(cp.MechanismError):  # no spring: the passive joints are not fixed
        cp.coordinate_statics(Jc[None], Jf[None], [], np.zeros((1, 0, 0)))


# ------------------------------------------------- validation messages and exact results (mutation tests)

def test_spring_block_messages_and_normalised_fields() -> None:
    with pytest.raises(InputError, match=r"^spring 'a': matrix is \(1, 2\), expected \(2, 2\) for indices \(0, 1\)$"):
        cp.SpringBlock((0, 1), np.array([[1.0, 0.0]]), name="a")
    with pytest.raises(InputError, match=r"^spring 'a': matrix must be finite$"):
        cp.SpringBlock((0,), np.array([[np.nan]]), name="a")
    with pytest.raises(InputError, match=r"^spring 'a': matrix is not symmetric$"):
        cp.SpringBlock((0, 1), np.array([[1.0, 1e-10], [0.0, 1.0]]), name="a")  # 1e-10 > 1e-12 relative
    with pytest.raises(InputError, match=r"^spring 'a': matrix is not positive semi-definite$"):
        cp.SpringBlock((0, 1), np.diag([1.0, -1e-10]), name="a")
    with pytest.raises(InputError, match=r"^spring 'a': kind is 'compliance' or 'stiffness', not 'spring'$"):
        cp.SpringBlock((0,), np.eye(1), "spring", name="a")
    b = cp.SpringBlock(np.array([1, 0]), [[2.0, 1.0 + 1e-13], [1.0, 3.0]], name="b")  # round-off asymmetry: kept, symmetrised
    assert b.idx == (1, 0) and all(type(i) is int for i in b.idx)
    np.testing.assert_array_equal(b.matrix, b.matrix.T)
    assert b.matrix.dtype == float and b.matrix[0, 1] == pytest.approx(1.0 + 5e-14, rel=1e-15)
    tiny = cp.SpringBlock((0, 1), np.diag([1e-30, 0.0]), name="tiny")  # scale-relative checks at any magnitude
    assert tiny.matrix[0, 0] == 1e-30


def test_split_keeps_stiffness_and_finds_the_rigid_directions() -> None:
    K, R = cp.SpringBlock((0, 1), np.diag([4.0, 5.0]), "stiffness").split()
    np.testing.assert_array_equal(K, np.diag([4.0, 5.0]))
    assert R.shape == (0, 2)
    K, R = cp.SpringBlock((0, 1), np.diag([0.5, 0.0])).split()  # compliance with one rigid direction
    np.testing.assert_allclose(K, np.diag([2.0, 0.0]))
    np.testing.assert_allclose(np.abs(R), [[0.0, 1.0]])
    K, R = cp.SpringBlock((0, 1), np.diag([1.0, 1e-12])).split()  # c <= 1e-12 max c: rigid, as documented
    assert R.shape == (1, 2)
    K, R = cp.SpringBlock((0, 1), np.diag([1.0, 2e-12])).split()
    assert R.shape == (0, 2) and K[1, 1] == pytest.approx(5e11)
    K, R = cp.SpringBlock((0, 1), np.zeros((2, 2))).split()  # a rigid block: two rigid rows, no stiffness
    assert R.shape == (2, 2) and not K.any()
    K, R = cp.SpringBlock((0,), np.array([[1e-20]])).split()  # a small compliance is a spring, not rigid
    assert R.shape == (0, 1) and K[0, 0] == pytest.approx(1e20)


def test_springs_validate_indices_and_assemble_by_adding() -> None:
    with pytest.raises(InputError, match=r"^spring 'b': velocity indices \(1, 2\) overlap another block$"):
        cp.Springs((cp.SpringBlock((0, 1), np.eye(2), name="a"), cp.SpringBlock((2,), np.eye(1), name="c"),
                    cp.SpringBlock((1, 2), np.eye(2), name="b")))
    s = cp.Springs([cp.SpringBlock((0,), [[2.0]], "stiffness", "a"), cp.SpringBlock((2,), [[0.0]], name="r")])
    assert isinstance(s.blocks, tuple)
    with pytest.raises(InputError, match=r"^spring 'r': velocity indices \(2,\) outside 0\.\.1$"):
        s.check(2)
    s.check(3)
    with pytest.raises(InputError, match=r"outside 0\.\.1$"):
        cp.Springs((cp.SpringBlock((-1,), np.eye(1), name="n"),)).check(2)
    K, R = s.assemble(3)
    np.testing.assert_array_equal(K, np.diag([2.0, 0.0, 0.0]))
    np.testing.assert_array_equal(np.abs(R), [[0.0, 0.0, 1.0]])
    K, R = cp.Springs((cp.SpringBlock((0, 1), [[1.0, 0.5], [0.5, 2.0]], "stiffness"),)).assemble(2)
    np.testing.assert_array_equal(K, [[1.0, 0.5], [0.5, 2.0]]) and R.shape == (0, 2)


def _synthetic(n: int = 2, seed: int = 0):
    """Closure Jacobians of a 3-dof chain with one spring joint (0) and two passive joints fixed by two rows."""
    rng = np.random.default_rng(seed)
    Jc = rng.normal(size=(n, 2, 3))
    Jf = rng.normal(size=(n, 6, 3))
    C = np.abs(rng.normal(size=(n, 1, 1)))
    return Jc, Jf, C


def test_coordinate_statics_velocity_map_exactly() -> None:
    Jc, Jf, C = _synthetic()
    cs = cp.coordinate_statics(Jc.tolist(), Jf, np.array([0]), C)
    assert cs.idx == (0,) and cs.G.shape == (2, 3, 1)
    np.testing.assert_allclose(cs.G[:, 0, 0], 1.0)
    np.testing.assert_allclose(np.einsum("nij,njk->nik", Jc, cs.G), 0.0, atol=1e-12)  # closures respected
    np.testing.assert_allclose(cs.G[:, 1:, 0], -np.linalg.solve(Jc[:, :, 1:], Jc[:, :, :1])[..., 0], rtol=1e-12)
    np.testing.assert_allclose(cs.Jp, Jf @ cs.G, rtol=1e-15)
    tau = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]])
    f = cs.forces(tau)
    np.testing.assert_allclose(f[:, 0], np.einsum("nv,nv->n", cs.G[:, :, 0], tau))
    np.testing.assert_allclose(cs.twist(f), cs.Jp[:, :, 0] * (C[:, 0, 0] * f[:, 0])[:, None])


def test_coordinate_statics_refusals_name_the_problem() -> None:
    Jc, Jf, C = _synthetic()
    with pytest.raises(InputError, match=r"^spring coordinates \(0, 0\) must be distinct velocity indices in 0\.\.2$"):
        cp.coordinate_statics(Jc, Jf, (0, 0), np.ones((2, 2, 2)))
    with pytest.raises(InputError, match=r"^spring coordinates \(3,\) must be distinct velocity indices in 0\.\.2$"):
        cp.coordinate_statics(Jc, Jf, (3,), C)
    with pytest.raises(InputError, match=r"^spring coordinates \(-1,\) must be"):
        cp.coordinate_statics(Jc, Jf, (-1,), C)
    with pytest.raises(InputError, match=r"^C is \(2, 2, 2\); expected \(2, 1, 1\)$"):
        cp.coordinate_statics(Jc, Jf, (0,), np.ones((2, 2, 2)))
    with pytest.raises(InputError, match=r"^Jf is \(2, 5, 3\); expected \(2, 6, 3\)$"):
        cp.coordinate_statics(Jc, Jf[:, :5], (0,), C)
    Js = Jc.copy()
    Js[1, :, 2] = 0.0  # configuration 2: joint 2 not fixed by the closures
    with pytest.raises(cp.MechanismError, match=r"^the closures leave the passive joints free at 1 of 2 configuration\(s\) "
                       r"\(a singular pose, or springs that are not independent coordinates of the mobility\)$"):
        cp.coordinate_statics(Js, Jf, (0,), C)
    with pytest.raises(cp.MechanismError, match="free at 2 of 2"):  # one closure row for two passive joints
        cp.coordinate_statics(Jc[:, :1], Jf, (0,), C)
    # three closure rows on two passive joints: least squares; dependent unless row 3 agrees
    Jo = np.concatenate([Jc, Jc[:, :1] + Jc[:, 1:]], axis=1)
    cp.coordinate_statics(Jo, Jf, (0,), C)  # a consistent third row: accepted
    Jo[0, 2, 0] += 1.0
    with pytest.raises(cp.MechanismError, match=r"^the spring joints \(0,\) are not independent coordinates of the mobility at 1 of 2 "
                       r"configuration\(s\): the closures restrict them \(use compliance\.prepare\)$"):
        cp.coordinate_statics(Jo, Jf, (0,), C)


def test_coordinate_statics_without_passive_joints_and_the_equivalent_wrench() -> None:
    rng = np.random.default_rng(3)
    Jf = rng.normal(size=(2, 6, 6))
    C = np.broadcast_to(np.eye(6), (2, 6, 6)).copy()
    cs = cp.coordinate_statics(np.zeros((2, 0, 6)), Jf, range(6), C)
    np.testing.assert_array_equal(cs.G, np.broadcast_to(np.eye(6), (2, 6, 6)))
    tau = rng.normal(size=(2, 6))
    w = cs.equivalent_wrench(tau)
    np.testing.assert_allclose(np.einsum("nij,ni->nj", Jf, w), tau, rtol=1e-10, atol=1e-12)  # J_p^T w = G^T tau
    np.testing.assert_allclose(cs.wrench_forces(w), cs.forces(tau), rtol=1e-10, atol=1e-12)
    Jc, Jf3, C1 = _synthetic()
    with pytest.raises(InputError, match=r"^an equivalent wrench needs six spring coordinates, not 1$"):
        cp.coordinate_statics(Jc, Jf3, (0,), C1).equivalent_wrench(np.zeros((2, 3)))


def test_nonlinear_statics_bookkeeping_and_newton_convergence() -> None:
    m, length, k, th0 = 2.0, 0.8, 40.0, 0.3
    model = pendulum(m, length)
    springs = cp.Springs((cp.SpringBlock((0,), np.array([[k]]), "stiffness", "j"),))
    sol = cp.nonlinear_statics(model, [th0], [], springs, "tip")  # defaults: gravity 1, 10 load steps
    same = cp.nonlinear_statics(model, np.array([th0]), [], springs, "tip", gravity=1.0, steps=10)
    np.testing.assert_array_equal(sol.q, same.q)
    th = brentq(lambda t: k * (t - th0) + m * G0 * length * math.cos(t), th0 - 3.0, th0)
    assert sol.q[0] == pytest.approx(th, abs=1e-10)
    assert len(sol.step_iterations) == 10 and min(sol.step_iterations) >= 1 and sol.iterations == sum(sol.step_iterations)
    assert max(sol.step_iterations) <= 5  # Newton with the exact (finite-difference) tangent: quadratic convergence
    np.testing.assert_allclose(sol.dq, sol.q - th0, rtol=1e-12)
    assert sol.lam.shape == (0,) and sol.residual < 1e-9
    one = cp.nonlinear_statics(model, [th0], [], springs, "tip", steps=1, wrench=[0.0] * 6)
    assert len(one.step_iterations) == 1 and one.q[0] == pytest.approx(th, abs=1e-10)
    for bad in (0, 1.5, -2):
        with pytest.raises(InputError, match=rf"^non-linear statics needs at least one load step, not {bad}$"):
            cp.nonlinear_statics(model, [th0], [], springs, "tip", steps=bad)
    with pytest.raises(cp.MechanismError, match=r"^non-linear statics: load step 1/5 did not converge in 1 Newton iterations$"):
        cp.nonlinear_statics(model, [th0], [], springs, "tip", steps=5, max_iter=1)


def test_prepare_messages() -> None:
    model = pendulum()
    springs = cp.Springs((cp.SpringBlock((0,), np.array([[40.0]]), "stiffness", "j"),))
    with pytest.raises(InputError, match=r"^q0 has shape \(2,\), the model has nq = 1$"):
        cp.prepare(model, [0.1, 0.2], [], springs, "tip")
    free = cp.Springs((cp.SpringBlock((0,), np.array([[0.0]]), "stiffness", "j"),))
    with pytest.raises(cp.MechanismError, match=r"^the springs and closures leave 1 free mobility direction\(s\): "
                       r"the constrained stiffness is singular$"):
        cp.prepare(model, [0.1], [], free, "tip")
    ls = cp.prepare(model, [0.1], [], springs, "tip")
    assert ls.frame == model.getFrameId("tip") and ls.respond().dq[0] == pytest.approx(ls.respond(None, True).dq[0])
    assert ls.respond(None, False).dq[0] == 0.0 and ls.respond(None, 2.0).dq[0] == pytest.approx(2 * ls.respond().dq[0])


def test_reactions_of_several_rigid_blocks_are_the_loads_they_hold(ur5) -> None:
    """Serial chain, joints 0-2 rigid (three one-dof compliance blocks of zero), 3-5 springs: each rigid joint's
    reaction is the generalised load at that joint (nothing moves there)."""
    model, q0 = ur5
    blocks = [cp.SpringBlock((j,), np.zeros((1, 1)), name=f"rigid{j}") for j in range(3)]
    blocks.append(cp.SpringBlock((3, 4, 5), np.diag([2e-3, 3e-3, 4e-3]), name="wrist"))
    ls = cp.prepare(model, q0, [], cp.Springs(tuple(blocks)), _tool(model))
    w = np.array([10.0, -20.0, 5.0, 1.0, 2.0, -3.0])
    sol = ls.respond(w, True)
    tau = ls.wrench_load(w) + ls.gravity_load(1.0)
    for j in range(3):
        assert sol.dq[j] == 0.0
        np.testing.assert_allclose(sol.spring_forces[f"rigid{j}"], [tau[j]], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(sol.spring_forces["wrist"], tau[3:], rtol=1e-9, atol=1e-9)


def test_no_mobility_left_gives_zero_deflection_and_tiny_stiffness_is_a_spring() -> None:
    model = pendulum()
    rigid = cp.Springs((cp.SpringBlock((0,), np.array([[0.0]]), name="j"),))  # compliance 0: rigid
    sol = cp.prepare(model, [0.2], [], rigid, "tip").respond([1.0, 2.0, 0.0, 0.0, 0.0, 0.0], True)
    assert sol.dq.tolist() == [0.0] and not sol.twist.any()
    soft = cp.Springs((cp.SpringBlock((0,), np.array([[1e-13]]), "stiffness", "j"),))  # small, but a spring
    ls = cp.prepare(model, [0.2], [], soft, "tip")
    assert ls.respond(None, True).dq[0] == pytest.approx(ls.gravity_load(1.0)[0] / 1e-13, rel=1e-9)


@pytest.mark.parametrize("anchor", ["point", "frame"])
def test_coordinate_map_is_the_velocity_map(anchor: str) -> None:
    """coordinate_map without the full G: forces tau[idx] + Go^T tau[other] = G^T tau, Jc G = 0, and J_p = J_f G
    against a finite difference of the frame position along the mobility (q moved along G, closures kept)."""
    model, q0, cons = four_bar(anchor)
    data = model.createData()
    Jc = constraints.closure_jacobian(model, data, q0, cons)
    fid = model.getFrameId("P")
    Jf = constraints.frame_jacobian(model, data, q0, fid)
    cm = cp.coordinate_map(Jc[None], Jf[None], [0])
    G = cm.G[0]
    np.testing.assert_allclose(Jc @ G, 0.0, atol=1e-12)
    tau = np.random.default_rng(2).normal(size=(1, model.nv))
    np.testing.assert_allclose(cm.forces(tau), tau @ cm.G[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cm.Jp[0], Jf @ G, rtol=0, atol=1e-12)
    eps = 1e-6
    pos = [constraints.frame_placement(model, pin.integrate(model, q0, s * eps * G[:, 0]), fid, data).translation
           for s in (1.0, -1.0)]
    np.testing.assert_allclose((pos[0] - pos[1]) / (2 * eps), cm.Jp[0][:3, 0], rtol=0, atol=1e-8)


def test_gravity_rest_is_validated_and_normalised() -> None:
    b = cp.SpringBlock((0, 1), np.diag([1.0, 2.0]), name="g", gravity_rest=[[1e-3], [2e-3]])  # any shape of k numbers
    assert b.gravity_rest.shape == (2,) and b.gravity_rest.dtype == float and b.gravity_rest.tolist() == [1e-3, 2e-3]
    assert cp.SpringBlock((0,), np.eye(1)).gravity_rest is None
    for bad in ([1.0], [1.0, 2.0, 3.0], [1.0, np.nan], [np.inf, 0.0]):
        with pytest.raises(InputError, match=r"^spring 'g': gravity_rest must be 2 finite numbers$"):
            cp.SpringBlock((0, 1), np.eye(2), name="g", gravity_rest=bad)
    with pytest.raises(InputError, match=r"^spring 'g': gravity_rest moves a rigid direction of the block$"):
        cp.SpringBlock((0, 1), np.diag([1.0, 0.0]), name="g", gravity_rest=[0.0, 1e-6])  # the rigid coordinate 1
    ok = cp.SpringBlock((0, 1), np.diag([1.0, 0.0]), name="g", gravity_rest=[1e-6, 0.0])
    assert ok.gravity_rest.tolist() == [1e-6, 0.0]
    st = cp.SpringBlock((0, 1), np.eye(2), "stiffness", name="g", gravity_rest=[0.0, 1e-6])  # a stiffness has no rigid rows
    assert st.gravity_rest[1] == 1e-6


def test_coordinate_map_refusals_and_exact_map() -> None:
    Jc, Jf, _ = _synthetic()
    cm = cp.coordinate_map(Jc.tolist(), Jf.tolist(), np.array([0]))
    assert cm.idx == (0,) and cm.other == (1, 2) and cm.Go.shape == (2, 2, 1)
    np.testing.assert_allclose(cm.Go[..., 0], -np.linalg.solve(Jc[:, :, 1:], Jc[:, :, :1])[..., 0], rtol=1e-12)
    G = cm.G
    np.testing.assert_allclose(np.einsum("nij,njk->nik", Jc, G), 0.0, atol=1e-12)
    np.testing.assert_allclose(cm.Jp, Jf @ G, rtol=1e-12)
    tau = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]])
    np.testing.assert_allclose(cm.forces(tau), np.einsum("nvk,nv->nk", G, tau), rtol=1e-12)
    with pytest.raises(InputError, match=r"^spring coordinates \(1, 1\) must be distinct velocity indices in 0\.\.2$"):
        cp.coordinate_map(Jc, Jf, (1, 1))
    with pytest.raises(InputError, match=r"^spring coordinates \(3,\) must be distinct velocity indices in 0\.\.2$"):
        cp.coordinate_map(Jc, Jf, (3,))
    with pytest.raises(InputError, match=r"^spring coordinates \(-1,\) must be"):
        cp.coordinate_map(Jc, Jf, (-1,))
    with pytest.raises(InputError, match=r"^Jf is \(2, 7, 3\); expected \(2, 6, 3\)$"):
        cp.coordinate_map(Jc, np.zeros((2, 7, 3)), (0,))
    Js = Jc.copy()
    Js[0, :, 1] = Js[0, :, 2]  # configuration 1: the passive columns dependent (rank 1 of 2)
    with pytest.raises(cp.MechanismError, match=r"^the closures leave the passive joints free at 1 of 2 configuration\(s\)"):
        cp.coordinate_map(Js, Jf, (0,))
    with pytest.raises(cp.MechanismError, match="free at 2 of 2"):
        cp.coordinate_map(Jc[:, :1], Jf, (0,))  # fewer closure rows than passive joints
    Jo = np.concatenate([Jc, Jc[:, :1] + Jc[:, 1:]], axis=1)
    over = cp.coordinate_map(Jo, Jf, (0,))  # consistent extra row: least squares gives the same map
    np.testing.assert_allclose(over.Go, cm.Go, rtol=1e-9)
    Jo[1, 2, 0] += 1.0
    with pytest.raises(cp.MechanismError, match=r"^the spring joints \(0,\) are not independent coordinates of the mobility at 1 of 2 "):
        cp.coordinate_map(Jo, Jf, (0,))
    none = cp.coordinate_map(np.zeros((2, 0, 3)), Jf, (0, 1, 2))  # no passive joint
    assert none.Go.shape == (2, 0, 3) and none.other == ()
    np.testing.assert_allclose(none.Jp, Jf)


@pytest.mark.parametrize("kind", ["compliance", "stiffness"])
def test_gravity_rest_shifts_the_deflection_by_the_scaled_rest(kind: str) -> None:
    """One spring on a pendulum: dq = c tau + s r (s the gravity scale, r the rest deflection); the spring's
    force and strain energy see only the elastic part dq - s r; the shares still sum to the twist."""
    model = pendulum()
    c, r = 1 / 40.0, 2e-3
    mat = np.array([[c]]) if kind == "compliance" else np.array([[1 / c]])
    plain = cp.prepare(model, [0.3], [], cp.Springs((cp.SpringBlock((0,), mat, kind, "j"),)), "tip")
    rest = cp.prepare(model, [0.3], [], cp.Springs((cp.SpringBlock((0,), mat, kind, "j", gravity_rest=[r]),)), "tip")
    w = np.array([3.0, -1.0, 0.0, 0.0, 0.0, 0.5])
    for s in (0.0, 1.0, 2.5):
        a, b = plain.respond(w, s), rest.respond(w, s)
        assert b.dq[0] == pytest.approx(a.dq[0] + s * r, rel=1e-12, abs=1e-15)
        assert b.rest_scale == s
        np.testing.assert_allclose(b.spring_forces["j"], a.spring_forces["j"], rtol=1e-12)
        assert b.strain_energy(rest.springs) == pytest.approx(a.strain_energy(plain.springs), rel=1e-12)
        shares = rest.contributions(b)
        np.testing.assert_allclose(sum(shares.values()), b.twist, rtol=1e-10, atol=1e-15)
    assert rest.solve(rest.wrench_load(w)).dq[0] == pytest.approx(plain.solve(plain.wrench_load(w)).dq[0])  # default s = 0

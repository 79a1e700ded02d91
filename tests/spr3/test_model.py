"""spr3pin.spr3.model against the closed form: assembly over the workspace, forward kinematics, Jacobians
(against finite differences and the closed form's J = [Ja; Jc]) and the statics of gravity (Eqs. 9-12)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop import elements
from spr3pin.errors import InputError, ParameterError, ReachError
from spr3pin.paper.closedform import CUTTING_WRENCH, gravity_wrenches, normal_reaction
from spr3pin.spr3 import model as M
from spr3pin.spr3 import robot as robot_mod
from spr3pin.spr3.components import s_joint_frames
from spr3pin.spr3.kinematics import inverse_kinematics, jacobian, random_workspace_poses
from spr3pin.spr3.params import paper_params

ROOT = Path(__file__).resolve().parents[2]


def workspace_poses(n: int, seed: int) -> np.ndarray:
    """n poses uniformly distributed in the task workspace cylinder."""
    return random_workspace_poses(paper_params().workspace, n, seed)


@pytest.fixture(scope="module")
def p():
    return paper_params()


@pytest.fixture(scope="module")
def m(p):
    return M.load(ROOT / "urdf" / robot_mod.URDF_NAME, params=p)


@pytest.fixture(scope="module")
def assembled(p, m):
    """200 random workspace poses, their closed-form kinematics and assembled configurations."""
    poses = workspace_poses(200, seed=3)
    kin = inverse_kinematics(p, poses)
    qs = np.array([M.assemble(m, r) for r in poses])
    return poses, kin, qs


# ------------------------------------------------------------------------------------------ loading


def test_load_equals_build(p, m):
    b = M.build(p)
    assert b.model.nq == m.model.nq == 15
    assert list(b.model.names) == list(m.model.names)
    assert b.actuated == m.actuated == ["limb1_p", "limb2_p", "limb3_p"]
    assert b.virtual == [] and len(m.passive) == 12 and len(m.constraints) == 2
    q = pin.neutral(m.model)
    np.testing.assert_allclose(M.closure_residual(b, q), M.closure_residual(m, q), atol=1e-12)
    np.testing.assert_allclose(m.model.gravity.linear, [0.0, -p.mass.g, 0.0], atol=1e-14)  # in {R} (the URDF's rpy to the double)


def test_load_rejects_other_parameters_and_missing_files(p, tmp_path):
    with pytest.raises(ParameterError, match="other parameters"):
        M.load(ROOT / "urdf" / robot_mod.URDF_NAME, params=p.replace(geometry__b1=0.6))
    with pytest.raises(InputError, match="no such file"):
        M.load(tmp_path / "none.urdf")


def test_reference_configuration_is_configuration_1(p, m):
    q = pin.neutral(m.model)
    kin = inverse_kinematics(p, robot_mod.reference_pose(p))
    P, R = M.tool_placement(m, q)
    assert np.abs(P - kin.r[0]).max() < 1e-9 and np.abs(R - kin.R[0]).max() < 1e-9
    assert np.abs(M.closure_residual(m, q)).max() < 1e-9
    np.testing.assert_allclose(M.limb_lengths(m, q), kin.q[0], atol=1e-11)


# ------------------------------------------------------------------------------------ kinematics


def test_assembly_matches_closed_form_over_the_workspace(m, assembled):
    poses, kin, qs = assembled
    for k, q in enumerate(qs):
        P, R = M.tool_placement(m, q)
        assert np.abs(P - poses[k]).max() < 1e-10
        assert np.abs(R - kin.R[k]).max() < 1e-10  # the orientation is not imposed: Eqs. (5)-(7) vs the tree
        assert np.abs(M.closure_residual(m, q)).max() < 1e-10
        np.testing.assert_allclose(M.limb_lengths(m, q), kin.q[k], rtol=0, atol=1e-10)


def test_geometry_of_assembled_poses(p, m, assembled):
    """At every assembled pose the S-joint frames are the paper's {R_j,i}, B_i stays put and
    |A_i - B_i| equals the actuator's limb length."""
    poses, kin, qs = assembled
    F = s_joint_frames(p, kin)
    model, data = m.model, m.data
    for k in range(0, len(qs), 4):
        pin.forwardKinematics(model, data, qs[k])
        for li, i in enumerate(robot_mod.LIMBS):
            for j, name in enumerate(("s1", "s2", "s3")):
                Mj = data.oMi[model.getJointId(robot_mod.joint_name(i, name))]
                np.testing.assert_allclose(Mj.rotation, F[k, li, j], atol=1e-10)
                np.testing.assert_allclose(Mj.translation, kin.b[li], atol=1e-10)
            A = data.oMi[model.getJointId(robot_mod.joint_name(i, "p"))].translation
            np.testing.assert_allclose(A, kin.A[k, li], atol=1e-10)
            assert np.linalg.norm(A - kin.b[li]) == pytest.approx(M.limb_lengths(m, qs[k])[li], abs=1e-10)


def test_assembly_from_perturbed_seeds(m, assembled):
    """Newton converges to the same configuration from seeds far from the closed form."""
    poses, kin, qs = assembled
    rng = np.random.default_rng(7)
    for k in range(0, 200, 10):
        q0 = qs[k] + rng.normal(0, 0.05, m.nv)
        q = M.assemble(m, poses[k], q0=q0)
        np.testing.assert_allclose(q, qs[k], atol=1e-9)


def test_forward_kinematics_round_trip(p, m):
    poses = workspace_poses(1000, seed=11)
    kin = inverse_kinematics(p, poses)
    worst = 0.0
    for k in range(len(poses)):
        q = M.forward_kinematics(m, kin.q[k])
        worst = max(worst, np.abs(M.tool_placement(m, q)[0] - poses[k]).max())
    assert worst < 1e-9


def test_forward_kinematics_errors(m):
    with pytest.raises(ReachError, match="cannot be assembled"):
        M.forward_kinematics(m, [0.3, 3.0, 3.0])
    with pytest.raises(ReachError, match="> 0"):
        M.forward_kinematics(m, [1.0, -1.0, 1.0])
    with pytest.raises(InputError, match="three finite"):
        M.forward_kinematics(m, [1.0, 1.0])
    with pytest.raises(InputError):
        M.assemble(m, [0.0, 1.0])


def test_closure_jacobian_matches_finite_differences(m, assembled):
    _, _, qs = assembled
    rng = np.random.default_rng(5)
    h = 1e-6
    for q in qs[::20]:
        Jc = M.closure_jacobian(m, q)
        for _ in range(3):
            dv = rng.normal(size=m.nv)
            fd = (M.closure_residual(m, pin.integrate(m.model, q, h * dv)) - M.closure_residual(m, pin.integrate(m.model, q, -h * dv))) / (2 * h)
            np.testing.assert_allclose(Jc @ dv, fd, atol=1e-8 * np.linalg.norm(dv))


def test_platform_jacobian_matches_finite_differences(m, assembled):
    """Closed-loop Jacobian vs central differences of the forward kinematics in the actuator lengths."""
    _, _, qs = assembled
    h = 1e-5
    for q in qs[::25]:
        Jp = M.platform_jacobian(m, q)
        L = M.limb_lengths(m, q)
        for a in range(3):
            dL = np.zeros(3)
            dL[a] = h
            qp, qm = M.forward_kinematics(m, L + dL, q0=q), M.forward_kinematics(m, L - dL, q0=q)
            (Pp, Rp), (Pm, Rm) = M.tool_placement(m, qp), M.tool_placement(m, qm)
            fd = np.concatenate([(Pp - Pm) / (2 * h), pin.log3(Rp @ Rm.T) / (2 * h)])
            np.testing.assert_allclose(Jp[:, a], fd, atol=1e-7 * np.abs(Jp).max())


def test_actuator_rate_map_is_closed_form_Ja(m, assembled):
    """J = [Ja; Jc] of the closed form (Eq. 12) times the Pinocchio closed-loop Jacobian is [I; 0]: the
    actuator rates of a feasible twist are Ja $t and the constraint rows vanish."""
    _, kin, qs = assembled
    J = jacobian(kin)
    target = np.vstack([np.eye(3), np.zeros((3, 3))])
    for k, q in enumerate(qs):
        np.testing.assert_allclose(J[k] @ M.platform_jacobian(m, q), target, atol=1e-9)


def test_velocity_map_closes_the_loops(m, assembled):
    _, _, qs = assembled
    for q in qs[::20]:
        G = M.velocity_map(m, q)
        assert np.abs(M.closure_jacobian(m, q) @ G).max() < 1e-12
        np.testing.assert_allclose(G[m.act], np.eye(3))


# ---------------------------------------------------------------------------------------- statics


def _rho_pinocchio(m: M.Spr3Model, q: np.ndarray, wrench=None) -> tuple[np.ndarray, np.ndarray, M.Equilibrium]:
    """[f_z4; f_y4] (6,) and f_x4 (3,) of the limbs on the base from Pinocchio alone: the reactions of
    :func:`limb_reactions` on the carriage frames' z (= s4) and y (= s5) axes, and x (= n)."""
    eq = M.static_equilibrium(m, q, wrench)
    f = M.limb_reactions(m, eq)
    m_, d_ = m.model, m.data
    pin.forwardKinematics(m_, d_, q)
    axes = np.array([d_.oMi[m_.getJointId(robot_mod.joint_name(i, "s3"))].rotation for i in robot_mod.LIMBS])  # [n, s5, s4]
    fz = np.einsum("ki,ki->k", f[:, :3], axes[:, :, 2])
    fy = np.einsum("ki,ki->k", f[:, :3], axes[:, :, 1])
    fx = np.einsum("ki,ki->k", f[:, :3], axes[:, :, 0])
    return np.concatenate([fz, fy]), fx, eq


@pytest.mark.parametrize("with_wrench", [False, True])
def test_gravity_statics_equal_closed_form(p, m, assembled, with_wrench):
    """rho_w = J^-T ($w,E + $w,GP + $w,GL) (Eq. 12) from Pinocchio's generalized gravity alone; the
    n-components equal Eq. (11); actuator forces are -rho_wa; no moment passes the S joints."""
    poses, kin, qs = assembled
    J = jacobian(kin)
    wGP, wGL = gravity_wrenches(p, kin)
    wE = CUTTING_WRENCH if with_wrench else np.zeros(6)
    fn = normal_reaction(p, kin)
    for k in range(0, len(qs), 2):
        rho_cf = np.linalg.solve(J[k].T, wE + wGP[k] + wGL[k])
        rho, fx, eq = _rho_pinocchio(m, qs[k], wE if with_wrench else None)
        scale = np.abs(rho_cf).max()
        assert np.abs(rho - rho_cf).max() < 1e-9 * scale
        assert np.abs(fx - fn[k]).max() < 1e-9 * scale
        assert np.abs(eq.actuator_forces + rho_cf[:3]).max() < 1e-9 * scale
        assert np.abs(M.limb_reactions(m, eq)[:, 3:]).max() < 1e-9 * scale  # moments about B_i


def test_equilibrium_is_consistent(m, assembled):
    """G^T g gives the actuator forces (virtual work); RNEA with the closure wrenches as external forces
    leaves no torque on the passive joints."""
    _, _, qs = assembled
    for q in qs[::20]:
        eq = M.static_equilibrium(m, q)
        G = M.velocity_map(m, q)
        scale = np.abs(eq.actuator_forces).max()
        np.testing.assert_allclose(G.T @ eq.gravity, eq.actuator_forces, atol=1e-9 * scale)
        tau = pin.rnea(m.model, m.data, q, np.zeros(m.nv), np.zeros(m.nv), M.external_forces(m, eq))
        assert np.abs(tau[m.passive]).max() < 1e-9 * scale
        np.testing.assert_allclose(tau[m.act], eq.actuator_forces, atol=1e-9 * scale)


def test_auxiliary_masses_do_not_perturb_gravity(p, m, assembled):
    """The S-joint links' tiny masses sit at B_i and the tips' are compensated in the platform: the
    statics equal those with the auxiliary masses set to zero."""
    _, _, qs = assembled
    m0 = M.build(p, aux_mass=0.0, aux_inertia=0.0)
    heavy = M.build(p, aux_mass=0.5)
    for q in qs[::10]:
        r0, _, _ = _rho_pinocchio(m0, q)
        r1, _, _ = _rho_pinocchio(m, q)
        r2, _, _ = _rho_pinocchio(heavy, q)
        scale = np.abs(r0).max()
        assert np.abs(r1 - r0).max() < 1e-9 * scale
        assert np.abs(r2 - r0).max() < 1e-9 * scale


def test_virtual_joints_are_held_and_carry_forces(p):
    """With virtual joints inserted, assembly keeps them at zero and the statics of the actuators are
    unchanged; the virtual joints report their loads."""
    X = elements.ExtraJoint
    extra = [(robot_mod.joint_name(i, "s3"), "after", [X(f"v{i}_x", "prismatic", (1, 0, 0)), X(f"v{i}_y", "prismatic", (0, 1, 0))]) for i in robot_mod.LIMBS]
    mv = M.build(p, extra=extra, aux_mass=0.0)  # no carriage weight between the virtual joints and the limb
    m0 = M.build(p, aux_mass=0.0)
    pose = workspace_poses(1, seed=2)[0]
    qv, q0 = M.assemble(mv, pose), M.assemble(m0, pose)
    vidx = [mv.idx_v(n) for n in mv.virtual]
    assert np.abs(qv[vidx]).max() == 0.0
    ev, e0 = M.static_equilibrium(mv, qv), M.static_equilibrium(m0, q0)
    np.testing.assert_allclose(ev.actuator_forces, e0.actuator_forces, rtol=1e-9)
    # the virtual prismatic joints along x4 = n and y4 = s5 at B carry the limb's force components
    rho, fx, _ = _rho_pinocchio(m0, q0)
    np.testing.assert_allclose(ev.virtual_forces.reshape(3, 2), -np.stack([fx, rho[3:]], axis=1), rtol=1e-9, atol=1e-9 * np.abs(rho).max())

"""The 3-SPR's modes (spr3pin.spr3.modes): against the static routes, a clamped limb, finite differences,
the mirror symmetry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings

from spr3pin.closedloop import assembly
from spr3pin.closedloop import modes as cm
from spr3pin.closedloop import statics as cp
from spr3pin.closedloop.constraints import frame_displacement
from spr3pin.spr3 import modes as sm
from spr3pin.spr3 import robot as robot_mod
from spr3pin.spr3.components import GROUPS, lbody_compliance
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import component, lumped
from spr3pin.spr3.routes.dispatch import pinocchio_deflect
from spr3pin.studies.workspace import mirror, mirror_symmetric_params

from ..strategies import WORKSPACE, workspace_pose

PARAMS = paper_params()
POSES = np.vstack([[0.0, -0.2, 1.42], [0.75, -0.2, 1.42], random_workspace_poses(WORKSPACE, 4, 16)])


def test_lumped_modal_expansion_is_the_static_compliance():
    md = sm.machine_modes(PARAMS, POSES, None)
    C = pinocchio_deflect(PARAMS, POSES).compliance
    assert md.modes.omega2.shape == (len(POSES), 6)
    assert np.abs(md.modes.residual_compliance).max() == 0.0
    err = np.abs(md.modes.compliance() - C).max(axis=(1, 2)) / np.abs(C).max(axis=(1, 2))
    assert err.max() < 1e-10


def test_component_modal_expansion_is_the_static_compliance():
    """All modes kept plus the residual flexibility of the massless nodes (springs in series)."""
    md = sm.machine_modes(PARAMS, POSES[:2], None, springs="component", segments=6)
    C = pinocchio_deflect(PARAMS, POSES[:2], springs="component", segments=6).compliance
    err = np.abs(md.modes.compliance() - C).max(axis=(1, 2)) / np.abs(C).max(axis=(1, 2))
    assert err.max() < 1e-10
    assert min(md.modes.massless) > 0


@pytest.mark.parametrize("springs", ["lumped", "component"])
def test_energy_shares_sum_to_one(springs):
    md = sm.machine_modes(PARAMS, POSES[:2], 6, springs=springs, segments=4)
    assert np.allclose(sum(md.modes.energy.values()), 1.0, atol=1e-9)
    assert np.allclose(sum(md.groups[g] for g in GROUPS), 1.0, atol=1e-9)
    assert all(np.all(md.groups[g] >= -1e-12) for g in GROUPS)


def test_lumped_mode_orthonormal_in_the_reduced_mass():
    kin = inverse_kinematics(PARAMS, POSES[:1])
    md = sm.lumped_modes(PARAMS, kin=kin, n=None)
    lm = lumped.lumped_model(PARAMS)
    q = lumped.linearise(lm, kin).q[0]
    M = cm.mass_matrix(lm.robot.model, lm.robot.data, q)
    X = md.modes.shapes[0]
    assert np.allclose(X.T @ M @ X, np.eye(6), atol=1e-10)


def test_limb_clamped_at_a_is_a_cantilever():
    """The component route's beam of limb 1 (hinges and pieces of component.beam_joints), clamped at A
    and free at B (length q, the mass of [0, q] only): its first three bending frequencies against the
    Euler-Bernoulli cantilever's beta_n^2 sqrt(EI / (rho q^4)), to the rigid-piece discretisation error
    (second order in the number of pieces)."""
    kin = inverse_kinematics(PARAMS, POSES[:1])
    q = float(kin.q[0, 0])
    cyy = float(lbody_compliance(PARAMS, kin.q)[0][0, 0])
    EI = q**3 / (3 * cyy)
    rho = PARAMS.mass.m_L / (2 * PARAMS.mass.l_L)
    exact = np.array([1.8751040687, 4.6940911330, 7.8547574382]) ** 2 * np.sqrt(EI / (rho * q**4))
    errs = []
    for n in (20, 40):
        joints = component.beam_joints(PARAMS, 1, q, n)  # B end first: hinge k at xi_k from A, then its piece
        bends = [j for j in joints if j.kind == "revolute"]
        pieces = [j for j in joints if j.kind == "prismatic"]  # the axial joints' links carry the pieces
        xi = np.array([-j.xyz[2] for j in bends])
        model = pin.Model()
        parent, at = 0, 0.0
        for k in range(n - 1, -1, -1):  # from A outwards: the piece beyond hinge k is joint k-1's (or the tip)
            parent = model.addJoint(parent, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0.0, 0.0, xi[k] - at])), f"b{k}")
            at = xi[k]
            if k:
                mass = pieces[k - 1].inertial.mass
                mid = xi[k - 1] - pieces[k - 1].inertial.com[2]
            else:
                mass, mid = rho * (q - xi[0]), 0.5 * (q + xi[0])
            model.appendBodyToJoint(parent, pin.Inertia(mass, np.array([0.0, 0.0, mid - xi[k]]), 1e-12 * np.eye(3)), pin.SE3.Identity())
        model.addFrame(pin.Frame("B", parent, 0, pin.SE3(np.eye(3), np.array([0.0, 0.0, q - xi[0]])), pin.FrameType.OP_FRAME))
        springs = cp.Springs(tuple(cp.SpringBlock((v,), np.array([[q / n / EI]]), "compliance", f"h{v}") for v in range(n)))
        ls = cp.prepare(model, pin.neutral(model), [], springs, "B")
        assert ls.compliance[1, 1] == pytest.approx(cyy, rel=2e-3)  # Table 2's tip compliance at B
        errs.append(cm.modes(ls, 3).omega[0] / exact - 1)
    assert np.all(np.abs(errs[0]) < 2e-2) and abs(errs[0][0]) < 2e-3
    assert np.all(np.abs(errs[1]) < np.abs(errs[0]) / 3.5)


def test_modal_twist_against_finite_differences():
    """Displace the lumped springs along a mode by +-eps, close the loops again (Newton on the passive
    joints) and difference the tool placement: the modal twist J_f G phi."""
    kin = inverse_kinematics(PARAMS, POSES[2:3])
    md = sm.lumped_modes(PARAMS, kin=kin, n=None)
    lm = lumped.lumped_model(PARAMS)
    m = lm.robot
    q0 = lumped.linearise(lm, kin).q[0]
    passive = np.array([j for j in range(m.nv) if j not in lm.spring_idx])
    cds = [c.createData() for c in m.constraints]
    eps = 1e-6 / np.abs(md.modes.shapes[0]).max()
    for k in range(6):
        u = md.modes.shapes[0][:, k]
        ends = []
        for s in (1.0, -1.0):
            dv = np.zeros(m.nv)
            dv[list(lm.spring_idx)] = s * eps * u[list(lm.spring_idx)]
            q, err, _ = assembly.newton(m.model, m.data, pin.integrate(m.model, q0, dv), m.constraints, cds, passive, 1e-14, 30)
            assert err < 1e-12
            ends.append(frame_displacement(m.model, q0, q, m.tool_frame))
        fd = (ends[0] - ends[1]) / (2 * eps)
        t = md.modes.twist[0][:, k]
        assert np.allclose(fd, t, rtol=1e-5, atol=1e-6 * np.abs(t).max())


SYM = mirror_symmetric_params(PARAMS)


@settings(max_examples=6, deadline=None)
@given(workspace_pose())
def test_mirror_symmetry_of_the_modes(pose):
    """Reflection in y-O-z (mirror-symmetric data): the same frequencies and effective masses at p and
    M p, and the modal twists mirrored ([M v; -M w], up to each mode's sign)."""
    p = np.vstack([pose, mirror(pose)])
    md = sm.machine_modes(SYM, p, None)
    w = md.modes.omega2
    assert np.allclose(w[0], w[1], rtol=1e-9)
    gaps = np.diff(w[0]) / w[0, 1:]
    if gaps.min() > 1e-6:  # distinct frequencies: each shape is determined up to its sign
        S = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
        t0, t1 = md.modes.twist[0] * S[:, None], md.modes.twist[1]
        sign = np.sign(np.sum(t0 * t1, axis=0))
        assert np.allclose(t0 * sign, t1, rtol=1e-7, atol=1e-9 * np.abs(t1).max())
        assert np.allclose(md.modes.effective_mass[0], md.modes.effective_mass[1], rtol=1e-7, atol=1e-9 * md.modes.effective_mass.max())


def test_inertia_factors_reach_the_urdf():
    base = robot_mod.build_robot(PARAMS)
    scaled = robot_mod.build_robot(PARAMS.replace(inertia__limb=1.3, inertia__platform=0.7))
    assert np.allclose(scaled.links["limb2_body"].inertial.inertia, 1.3 * base.links["limb2_body"].inertial.inertia)
    assert np.allclose(scaled.links["platform"].inertial.inertia, 0.7 * base.links["platform"].inertial.inertia)
    f0 = sm.machine_modes(PARAMS, POSES[:1]).frequency
    f1 = sm.machine_modes(PARAMS.replace(inertia__limb=1.3), POSES[:1]).frequency
    assert np.all(f1 < f0)  # more inertia, lower frequencies (Rayleigh)


def test_reduced_mass_against_finite_differences_of_the_bodies():
    """M_r = G^T M G (CRBA through the closures) against the kinetic energy of the bodies: displace each
    spring coordinate by +-eps, close the loops, difference every body's centre of mass and orientation
    (velocities V_b, W_b per unit rate) and sum m_b V_b^T V_b + W_b^T I_b W_b."""
    from spr3pin.closedloop.statics import coordinate_statics

    kin = inverse_kinematics(PARAMS, POSES[3:4])
    lm = lumped.lumped_model(PARAMS)
    m = lm.robot
    lin = lumped.linearise(lm, kin)
    q0 = lin.q[0]
    st = coordinate_statics(lin.Jc, lin.Jf, lm.spring_idx, np.tile(np.eye(6), (1, 1, 1)))
    Mr = st.G[0].T @ cm.mass_matrix(m.model, m.data, q0) @ st.G[0]
    passive = np.array([j for j in range(m.nv) if j not in lm.spring_idx])
    cds = [c.createData() for c in m.constraints]
    data = m.model.createData()
    bodies0 = cm.rigid_bodies(m.model, data, q0)
    R0 = [np.array(data.oMi[m.model.getJointId(b[0])].rotation) for b in bodies0]
    eps = 1e-6
    V = np.zeros((len(bodies0), 3, 6))
    W = np.zeros((len(bodies0), 3, 6))
    for i, v in enumerate(lm.spring_idx):
        ends = []
        for s in (1.0, -1.0):
            dv = np.zeros(m.nv)
            dv[v] = s * eps
            q, err, _ = assembly.newton(m.model, m.data, pin.integrate(m.model, q0, dv), m.constraints, cds, passive, 1e-14, 30)
            assert err < 1e-12
            bs = cm.rigid_bodies(m.model, data, q)
            rots = [np.array(data.oMi[m.model.getJointId(b[0])].rotation) for b in bs]
            ends.append(([b[2] for b in bs], [pin.log3(R @ R0[k].T) for k, R in enumerate(rots)]))
        for k in range(len(bodies0)):
            V[k, :, i] = (ends[0][0][k] - ends[1][0][k]) / (2 * eps)
            W[k, :, i] = (ends[0][1][k] - ends[1][1][k]) / (2 * eps)
    Mfd = sum(b[1] * V[k].T @ V[k] + W[k].T @ b[3] @ W[k] for k, b in enumerate(bodies0))
    assert np.allclose(Mfd, Mr, rtol=1e-6, atol=1e-6 * np.abs(Mr).max())


@settings(max_examples=5, deadline=None)
@given(workspace_pose())
def test_modes_on_the_mirror_plane_are_symmetric_or_antisymmetric(pose):
    """At x = 0 (mirror-symmetric data) each mode of distinct frequency is its own mirror image up to sign:
    S t = +-t, S = (-1, 1, 1, 1, -1, -1) on the twist [v; w]."""
    p = pose * np.array([0.0, 1.0, 1.0])
    md = sm.machine_modes(SYM, p, None).modes
    w = md.omega2[0]
    S = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
    t = md.twist[0]
    for k in range(6):
        gaps = np.abs(w - w[k]) / w[k]
        if np.sort(gaps)[1] < 1e-6:
            continue  # a repeated frequency: its shapes are any mix
        even, odd = np.abs(S * t[:, k] - t[:, k]).max(), np.abs(S * t[:, k] + t[:, k]).max()
        assert min(even, odd) < 1e-7 * np.abs(t[:, k]).max()


def test_component_modes_on_the_machine_files_equal_the_per_pose_urdf():
    """The modes on the component machine files (the beams laid out per pose by the loader) against a URDF
    written per pose. The files' beam pieces are point masses (a massless link's URDF inertial has no
    rotational inertia), the per-pose URDF's carry component.PIECE_INERTIA (1e-6 kg m^2, which moves the
    frequencies by ~5e-8): the reference is taken with the pieces' rotational inertia removed."""
    import pinocchio as pin

    kin = inverse_kinematics(PARAMS, POSES[:2])
    md = sm.component_modes(PARAMS, kin=kin, n=12, segments=6)
    for k in range(2):
        p = component.pose_model(PARAMS, kin, k, 6)
        for j in range(1, p.model.njoints):
            if p.model.names[j].endswith(("_p",)) or "_axial" in p.model.names[j]:
                I = p.model.inertias[j]
                p.model.inertias[j] = pin.Inertia(I.mass, I.lever, np.zeros((3, 3)))
        ref = cm.modes(cp.prepare(p.model, p.q0, p.constraints, p.springs, p.frame, data=p.data), 12)
        assert np.allclose(md.modes.omega2[k], ref.omega2[0], rtol=1e-9)
        assert np.allclose(np.abs(md.modes.twist[k]), np.abs(ref.twist[0]), rtol=1e-6, atol=1e-9 * np.abs(ref.twist).max())

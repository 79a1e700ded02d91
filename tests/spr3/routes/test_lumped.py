"""The lumped Pinocchio route (the ``pinocchio`` model: the generic machine path on the 3-SPR's files,
spr3pin.spr3.routes.generic) against the closed form and the in-code route; the URDF model with the y_4 joints
(spr3pin.spr3.routes.lumped, the modes' and the per-pose model)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop import statics as cp
from spr3pin.paper import closedform
from spr3pin.spr3 import components, twists
from spr3pin.spr3.kinematics import inverse_kinematics, jacobian
from spr3pin.spr3.params import paper_params
from spr3pin.closedloop.machine import Pose
from spr3pin.closedloop.machine_path import deflect_path
from spr3pin.spr3.routes import dispatch, generic, lumped, oracle

from .test_dispatch import random_poses, rel

PARTS3 = ("external", "gravity_platform", "gravity_limbs_lumped")


@pytest.fixture(scope="module")
def batch():
    p = paper_params()
    poses = random_poses(20, seed=3)
    kin = inverse_kinematics(p, poses)
    w = np.random.default_rng(5).normal(size=(20, 6)) * np.array([200, 200, 200, 20, 20, 20])
    return p, poses, kin, w


def test_closed_form_over_200_poses_with_the_cutting_wrench() -> None:
    """C, $t,E, $t,GP, $t,GL', $t,GL'' (the limbs' self-weight) and the total to 1e-8 relative over 200 random
    workspace poses (the issue's cross-check), and the per-group split of every part."""
    p = paper_params()
    poses = random_poses(200, seed=11)
    kin = inverse_kinematics(p, poses)
    d = closedform.deflect(p, poses, closedform.CUTTING_WRENCH, kin=kin)
    e = generic.deflect(p, poses, closedform.CUTTING_WRENCH, kin=kin)
    assert rel(e.compliance, d.compliance) < 1e-8
    for part in twists.PARTS:
        assert rel(e.parts[part], d.parts[part]) < 1e-8, part
    assert rel(e.total, d.total) < 1e-8
    dc = d.contributions()
    for g in components.GROUPS:
        for part in twists.PARTS:
            assert np.abs(e.group_parts[g][part] - dc[g][part]).max() < 1e-8 * np.abs(d.parts[part]).max(), (g, part)


def test_agrees_with_the_in_code_route(batch) -> None:
    """The independent oracle: per-pose models built in code (oracle.in_code_deflect), every output."""
    p, poses, kin, w = batch
    e = generic.deflect(p, poses, w, kin=kin)
    o = oracle.in_code_deflect(p, poses, w, springs="lumped", kin=kin)
    assert rel(e.compliance, o.compliance) < 1e-10
    assert rel(e.wrench_limbs, o.wrench_limbs) < 1e-10
    for part in twists.PARTS:
        scale = np.abs(o.parts[part]).max()
        assert rel(e.parts[part], o.parts[part]) < 1e-10, part
        for g in components.GROUPS:
            assert np.abs(e.group_parts[g][part] - o.group_parts[g][part]).max() < 1e-10 * scale, (g, part)
        assert set(e.spring_parts) == set(o.spring_parts)
        for b in o.spring_parts:
            assert np.abs(e.spring_parts[b][part] - o.spring_parts[b][part]).max() < 1e-10 * scale, (b, part)
    # the self-weight term is there in both (the y4 springs' gravity rest deflection), and is said so
    assert np.abs(e.parts["gravity_limbs_distributed"]).max() > 1e-2 * np.abs(e.gravity).max()
    assert "axial_self_weight" in e.left_out


def test_group_shares_sum_to_the_parts(batch) -> None:
    p, poses, kin, w = batch
    e = generic.deflect(p, poses, w, kin=kin)
    for part in PARTS3:
        tot = sum(e.group_parts[g][part] for g in components.GROUPS)
        np.testing.assert_allclose(tot, e.parts[part], rtol=0, atol=1e-12 * np.abs(e.parts[part]).max())
        tot = sum(e.spring_parts[b][part] for b in e.spring_parts)
        np.testing.assert_allclose(tot, e.parts[part], rtol=0, atol=1e-12 * np.abs(e.parts[part]).max())


def test_auxiliary_masses_do_no_work(batch) -> None:
    """The S-joint links' 1e-3 kg at B_i load no joint: full g = platform group + limb group to round-off;
    and on the route (the generic path on the files) their weight's part, ``gravity/other``, is round-off
    (1e-10 of the gravity twist: the route leaves it out)."""
    p, poses, kin, w = batch
    lm = lumped.lumped_model(p)
    lin = lumped.linearise(lm, kin)
    model = lm.robot.model
    data = model.createData()
    for k in range(kin.size):
        g = np.array(pin.computeGeneralizedGravity(model, data, lin.q[k]))
        assert np.abs(g - lin.g_platform[k] - lin.g_limbs[k]).max() < 1e-13 * np.abs(g).max()
    mach = generic.machine(p)
    path = deflect_path(mach, [Pose(r) for r in kin.r], w, starts=generic.seeds(mach, p, kin))
    assert np.abs(path.parts["gravity/other"]).max() < 1e-10 * np.abs(path.parts["gravity"]).max()
    # the platform group weighs m_P, the limb group 3 m_L (Table 6)
    m = p.mass
    assert sum(lm.platform[0].inertias[j].mass for j in range(1, model.njoints)) == pytest.approx(m.m_P, rel=1e-12)
    assert sum(lm.limbs[0].inertias[j].mass for j in range(1, model.njoints)) == pytest.approx(3 * m.m_L, rel=1e-12)


def test_virtual_joints_along_y4_at_B(batch) -> None:
    """At assembled poses: each limb<i>_y4 joint sits at B_i with its axis along s_5 = y_4, held at 0;
    the closed-loop Jacobian of the six spring joints is the inverse of the paper's J (Eq. 13)."""
    p, poses, kin, _ = batch
    lm = lumped.lumped_model(p)
    m = lm.robot
    assert [f"limb{i}_y4" for i in (1, 2, 3)] == m.virtual
    lin = lumped.linearise(lm, kin)
    for k in (0, 7, 13):
        q = lin.q[k]
        assert np.abs(q[m.held[3:]]).max() == 0.0
        pin.forwardKinematics(m.model, m.data, q)
        for i in range(3):
            M = m.data.oMi[m.model.getJointId(f"limb{i + 1}_y4")]
            np.testing.assert_allclose(M.translation, kin.b[i], atol=1e-11)
            np.testing.assert_allclose(M.rotation[:, 1], kin.s5[k, i], atol=1e-11)

    st = cp.coordinate_statics(lin.Jc, lin.Jf, lm.spring_idx, np.broadcast_to(np.eye(6), (kin.size, 6, 6)))
    order = [0, 2, 4, 1, 3, 5]  # [p1 y1 p2 y2 p3 y3] -> the paper's [P1 P2 P3 y1 y2 y3]
    np.testing.assert_allclose(st.Jp[:, :, order] @ jacobian(kin), np.broadcast_to(np.eye(6), (kin.size, 6, 6)), atol=1e-10)


def test_route_is_the_entry_point_and_builds_once() -> None:
    p = paper_params()
    generic._machine.cache_clear()
    dispatch.pinocchio_deflect(p, [0.0, -0.2, 1.42])
    dispatch.pinocchio_deflect(p, [[0.1, -0.2, 1.42], [0.0, -0.1, 1.4]])
    info = generic._machine.cache_info()
    assert info.misses == 1 and info.hits == 1


def test_threads_get_their_own_model() -> None:
    """Threads must not share the cached pin.Data: concurrent runs give the serial numbers."""
    from concurrent.futures import ThreadPoolExecutor

    p = paper_params()
    batches = [random_poses(50, seed=s) for s in range(4)]
    serial = [generic.deflect(p, b, closedform.CUTTING_WRENCH).total for b in batches]
    with ThreadPoolExecutor(4) as ex:
        par = list(ex.map(lambda b: generic.deflect(p, b, closedform.CUTTING_WRENCH).total, batches))
    for a, b in zip(serial, par):
        np.testing.assert_array_equal(a, b)
    assert generic.machine(p) is not ThreadPoolExecutor(1).submit(generic.machine, p).result()
    assert lumped.lumped_model(p) is not ThreadPoolExecutor(1).submit(lumped.lumped_model, p).result()



def test_pose_model_is_the_batched_route() -> None:
    """lumped.pose_model (the URDF model of one pose as compliance.Springs) under the per-pose solver
    compliance.prepare gives the batched route's (the generic path's) compliance and total twist."""

    p = paper_params()
    poses = np.array([[0.0, -0.2, 1.42], [0.5, -0.1, 1.35]])
    kin = inverse_kinematics(p, poses)
    d = generic.deflect(p, poses, closedform.CUTTING_WRENCH, kin=kin)
    for k in range(2):
        sm = lumped.pose_model(p, kin, k)
        ls = cp.prepare(sm.model, sm.q0, sm.constraints, sm.springs, sm.frame)
        np.testing.assert_allclose(ls.compliance, d.compliance[k], rtol=0, atol=1e-12 * np.abs(d.compliance[k]).max())
        t = ls.respond(closedform.CUTTING_WRENCH, 1.0).twist
        np.testing.assert_allclose(t, d.total[k], rtol=0, atol=1e-12 * np.abs(d.total[k]).max())
        assert set(sm.block_groups) == {f"lumped/limb{i}" for i in (1, 2, 3)}

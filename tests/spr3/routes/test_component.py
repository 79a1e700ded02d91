"""The component springs: the per-pose URDF (spr3pin.spr3.routes.component) against the in-code route, and the
``pinocchio-component`` model (the generic path on the component machine files, spr3pin.spr3.routes.generic)
against the per-pose URDF."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.closedloop import constraints
from spr3pin.paper import closedform
from spr3pin.spr3 import components, twists
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.closedloop import machine_path
from spr3pin.spr3.routes import component, generic, oracle

from .test_dispatch import rel

POSES = np.array([[0.0, -0.2, 1.42], [0.5, -0.1, 1.35], [-0.3, -0.4, 1.5]])


def assert_same(e, o, tol: float = 1e-10) -> None:
    """Two PinDeflections equal in every output (C, the equivalent wrench, all parts, group and spring shares)
    to ``tol`` relative."""
    assert rel(e.compliance, o.compliance) < tol
    assert rel(e.wrench_limbs, o.wrench_limbs) < tol
    assert set(e.spring_parts) == set(o.spring_parts)
    for part in twists.PARTS:
        scale = np.abs(o.parts[part]).max()
        assert rel(e.parts[part], o.parts[part]) < tol, part
        for g in components.GROUPS:
            assert np.abs(e.group_parts[g][part] - o.group_parts[g][part]).max() < tol * scale, (g, part)
        for b in o.spring_parts:
            assert np.abs(e.spring_parts[b][part] - o.spring_parts[b][part]).max() < tol * scale, (b, part)


@pytest.mark.parametrize("reading, segments", [("settled", 4), ("r4", 2)])
def test_urdf_component_route_equals_the_in_code_one(reading: str, segments: int) -> None:
    """The per-pose URDF (the oracle) against the per-pose model built in code: every output (C, all parts incl. the self-weight $t,GL'', group and spring shares) to 1e-10 relative;
    the URDF's 12-digit numbers set the level (measured ~2e-11)."""
    p = paper_params().replace(readings__s_joint_frames=reading)
    kin = inverse_kinematics(p, POSES)
    w = closedform.CUTTING_WRENCH
    e = component.oracle_deflect(p, POSES, w, segments=segments, kin=kin)
    o = oracle.in_code_deflect(p, POSES, w, springs="component", segments=segments, kin=kin)
    assert_same(e, o)


def test_model_is_the_urdf_tree_with_massless_spring_links() -> None:
    """The model is assembled at the pose (closures closed), carries exactly m_P + 3 m_L, and every spring
    sits on a virtual joint or the actuator."""

    p = paper_params()
    kin = inverse_kinematics(p, POSES[1])
    sm = component.pose_model(p, kin, 0, segments=3)
    m = sm.model
    assert abs(sum(m.inertias[j].mass for j in range(1, m.njoints)) - (p.mass.m_P + 3 * p.mass.m_L)) < 1e-9
    data = m.createData()
    assert np.abs(constraints.closure_residual(m, data, sm.q0, sm.constraints)).max() < 1e-12
    names = {m.names[j] for j in range(1, m.njoints)}
    assert {"limb2_S3_tz", "limb3_bend3", "limb3_axial3", "limb1_R_rx", "limb1_body_axial", "limb1_body_y",
            "limb2_y4"} <= names
    assert len(sm.springs.blocks) == 3 * (3 + 2 + 1 + 2 * 3 + 3)


@pytest.mark.parametrize("reading, segments", [("settled", 20), ("r4", 3), ("settled", 1)])
def test_component_files_on_the_generic_path_equal_the_per_pose_urdf(reading: str, segments: int,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """The ``pinocchio-component`` model (spr3pin.spr3.machine_files.component_files on the generic path: the limb
    bodies beams along the P joints, laid out per pose by the loader) against the per-pose URDF oracle: every
    output to 1e-10 relative (measured <= 2e-11: the oracle's URDF has 12 digits), over more poses than one
    chunk of the path (its chunk made small). (Before the fast route on the URDF model was retired it equalled
    it to 5e-11, tests of commit "pinocchio-component = the generic path ...".)"""
    p = paper_params().replace(readings__s_joint_frames=reading)
    monkeypatch.setattr(machine_path, "CHUNK", 4)
    poses = random_workspace_poses(p.workspace, 6, 7)
    kin = inverse_kinematics(p, poses)
    w = closedform.CUTTING_WRENCH
    g = generic.component_deflect(p, poses, w, segments=segments, kin=kin)
    assert_same(g, component.oracle_deflect(p, poses, w, segments=segments, kin=kin))
    assert g.left_out == component.left_out(p) and g.springs == "component"


def test_files_model_at_a_pose_is_the_urdf_of_the_pose() -> None:
    """The component files' model laid out at a pose (closedloop.beam_layout.place) has the joint placements and
    the masses and centres of mass of the URDF written for that pose (the per-pose oracle's), to its 12 digits."""
    from spr3pin.closedloop import beam_layout
    from spr3pin.closedloop.machine import Pose

    p = paper_params()
    kin = inverse_kinematics(p, POSES)
    m = generic.machine(p, "component", 5)
    Q = machine_path.assemble_path(m, [Pose(np.array(r)) for r in kin.r], starts=generic.seeds(m, p, kin))
    for k in range(len(POSES)):
        beam_layout.place(m.model, m.layouts, Q[k])
        ref = component.pose_model(p, kin, k, 5).model
        model = m.model
        assert list(model.names) == list(ref.names)
        for j in range(1, model.njoints):
            assert np.abs(model.jointPlacements[j].homogeneous - ref.jointPlacements[j].homogeneous).max() < 1e-11
            a, b = model.inertias[j], ref.inertias[j]
            assert abs(a.mass - b.mass) < 1e-9 and np.abs(a.lever - b.lever).max() < 1e-11


def test_component_lands_on_the_fe_model() -> None:
    """Under gravity the component route (N = 20) equals the FE frame of spr3pin.fe (same components, the
    limb body a continuous beam) on dy and dthx to within the beam's discretisation (measured <= 8e-6
    relative over 200 poses by scripts/compare_routes.py; the issue asks <= 0.5 %); at three poses here."""
    from spr3pin.fe import opensees as fe

    if not fe.fe_available():
        pytest.skip("OpenSeesPy is not installed (pip install -e '.[fe]')")
    p = paper_params()
    e = generic.component_deflect(p, POSES, None, segments=20)
    for k, pose in enumerate(POSES):
        f = fe.fe_deflect(p, pose)
        for c in (1, 3):
            assert abs(e.gravity[k, c] - f.gravity[c]) < 5e-5 * abs(f.gravity[c]), (k, c)
        assert np.abs(e.gravity[k] - f.gravity).max() < 1e-4 * np.abs(f.gravity).max()
        assert rel(e.compliance[k][None], fe.fe_compliance(p, pose)[None]) < 1e-4


def test_platform_gravity_against_finite_differences() -> None:
    """On the component files at a pose: the platform group's generalised gravity (batched, from the joint
    Jacobians) equals the central difference of its potential energy V(q) = -m_P g . c(q) along every velocity
    direction, and the whole machine's equals Pinocchio's computeGeneralizedGravity on the model laid out at q
    (the beams' pieces placed)."""
    import pinocchio as pin

    from spr3pin.closedloop import beam_layout
    from spr3pin.closedloop.machine import Pose

    p = paper_params()
    kin = inverse_kinematics(p, POSES[1])
    m = generic.machine(p, "component", 3)
    q = machine_path.assemble_path(m, [Pose(np.array(kin.r[0]))], starts=generic.seeds(m, p, kin))[0]
    k = machine_path.kinematics(m, q[None])
    model = m.model
    beam_layout.place(model, m.layouts, q)
    data = model.createData()
    platform = model.getJointId("limb1_r")
    inertia = model.inertias[platform]
    gvec = np.array(model.gravity.linear)

    def energy(qq: np.ndarray) -> float:
        pin.forwardKinematics(model, data, qq)
        return float(-inertia.mass * gvec @ data.oMi[platform].act(inertia.lever))

    eps = 1e-6
    fd = np.array([(energy(pin.integrate(model, q, eps * e)) - energy(pin.integrate(model, q, -eps * e))) / (2 * eps)
                   for e in np.eye(model.nv)])
    gp = k.g_groups[0, list(m.load_groups).index("platform")]
    # the central difference's round-off is ~ |V| eps_machine / eps ~ 1e-7 N m here: bound 1e-8 of the largest
    np.testing.assert_allclose(gp, fd, rtol=0, atol=1e-8 * np.abs(fd).max())
    g = np.array(pin.computeGeneralizedGravity(model, data, q))
    np.testing.assert_allclose(k.g[0], g, rtol=0, atol=1e-12 * np.abs(g).max())


def test_left_out_names_the_self_weight_reading_the_beam_ignores() -> None:
    """The beam always carries the uniform load: another readings.self_weight is said, not silently used."""
    p = paper_params()
    assert "self_weight_reading" not in component.left_out(p)
    assert "'point'" in component.left_out(p.replace(readings__self_weight="point"))["self_weight_reading"]


def test_threads_get_their_own_machine() -> None:
    """The component machine's model is laid out in place per pose: threads get their own (cached per thread),
    and concurrent runs give the serial numbers."""
    from concurrent.futures import ThreadPoolExecutor

    p = paper_params()
    batches = [random_workspace_poses(p.workspace, 6, s) for s in range(3)]
    serial = [generic.component_deflect(p, b, closedform.CUTTING_WRENCH, segments=2).total for b in batches]
    with ThreadPoolExecutor(3) as ex:
        par = list(ex.map(lambda b: generic.component_deflect(p, b, closedform.CUTTING_WRENCH, segments=2).total, batches))
    for a, b in zip(serial, par):
        np.testing.assert_array_equal(a, b)
    m = generic.machine(p, "component", 2)
    assert m is not ThreadPoolExecutor(1).submit(generic.machine, p, "component", 2).result()

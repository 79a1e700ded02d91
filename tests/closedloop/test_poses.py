"""Full poses of a machine from files (issue 20 items 1-2): position, position + tool axis, position + (roll,
pitch, yaw); the orientation freedoms a pose leaves open resolved as documented; the damped, rank-revealing
Gauss-Newton assembly on a 3-DOF (the 3-SPR), a 5-DOF (machines/hybrid5) and a 6-DOF machine (the 6R arm of
tests/sixdof.py), with clear errors out of the mobility and near singular configurations."""

from __future__ import annotations

import re
import shutil
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.closedloop import assembly
from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.errors import InputError, ReachError
from spr3pin.io import toml_text
from spr3pin.spr3 import machine_files as spr3_files
from spr3pin.spr3.params import paper_params

from .. import sixdof
from . import one_joint

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

HYBRID = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"
STEWART = Path(__file__).resolve().parents[2] / "machines" / "stewart"
NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?", re.IGNORECASE)


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    return cd.load(sixdof.write(tmp_path_factory.mktemp("arm6")))


@pytest.fixture(scope="module")
def spr3(tmp_path_factory):
    d = tmp_path_factory.mktemp("spr3")
    spr3_files.write(paper_params(), d)
    return cd.load(d)


@pytest.fixture(scope="module")
def hybrid():
    return cd.load(HYBRID)


def placement(m, q):
    return mm.tool_placement(m, q)


def assert_clear(msg: str) -> None:
    """One line, no non-finite and no huge number (the old square solve printed "residual 8e+47")."""
    assert "\n" not in msg and "nan" not in msg.lower() and "inf" not in msg.lower().replace("information", "")
    assert all(abs(float(x)) < 1e3 for x in NUMBER.findall(msg)), msg


# ------------------------------------------------------------------------------------------ the value


def test_as_pose_rpy_is_pinocchio_rpy_and_refuses_axis_with_rpy():
    p = mm.as_pose([0.1, 0.2, 0.3], rpy=[0.1, -0.2, 0.3])
    R = np.array(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3))
    assert np.abs(p.rotation - R).max() == 0.0 and p.axis is None
    Rz, Ry, Rx = (np.array(pin.exp3(a * e)) for a, e in zip((0.3, -0.2, 0.1), np.eye(3)[::-1]))
    assert np.abs(Rz @ Ry @ Rx - R).max() < 1e-15  # R = Rz(yaw) Ry(pitch) Rx(roll), world axes
    assert mm.as_pose([0, 0, 1], [0, 0, 2]).rotation is None  # the old API: position and axis
    for bad in ({"rpy": [np.nan, 0, 0]}, {"rpy": [0, np.inf, 0]}, {"rpy": [0, 0]}, {"axis": [0, 0, 1], "rpy": [0, 0, 0]}):
        with pytest.raises(InputError):
            mm.as_pose([0, 0, 1], **bad)


# ------------------------------------------------------------------------------------------ tasks and solver


@pytest.mark.parametrize("which", ["arm", "hybrid"])
def test_rotation_and_tilt_tasks_jacobians_against_finite_differences(which, arm, hybrid):
    """rotation_task: d log3(R R*^T)/dv = Jlog3(X) X^T J_omega; tilt_task: d(B R a)/dv = -B [R a]x J_omega;
    both by central differences at a configuration away from the target."""
    m = arm if which == "arm" else hybrid
    rng = np.random.default_rng(3)
    q = pin.integrate(m.model, pin.neutral(m.model), 0.2 * rng.normal(size=m.nv))
    R_target = np.array(pin.rpy.rpyToMatrix(0.9, -0.4, 0.7))
    axis = (m.tool_axis, np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0]))

    def tasks(q):
        pin.computeJointJacobians(m.model, m.data, q)
        pin.updateFramePlacements(m.model, m.data)
        return (assembly.rotation_task(m.model, m.data, m.tool_id, R_target),
                assembly.tilt_task(m.model, m.data, m.tool_id, axis))

    (r0, J0), (t0, T0) = tasks(q)
    assert np.linalg.norm(r0) > 0.3 and np.linalg.norm(t0) > 0.1
    h = 1e-6
    Jn, Tn = np.zeros_like(J0), np.zeros_like(T0)
    for i in range(m.nv):
        dv = np.zeros(m.nv)
        dv[i] = h
        (rp, _), (tp, _) = tasks(pin.integrate(m.model, q, dv))
        (rm, _), (tm, _) = tasks(pin.integrate(m.model, q, -dv))
        Jn[:, i], Tn[:, i] = (rp - rm) / (2 * h), (tp - tm) / (2 * h)
    assert np.abs(Jn - J0).max() < 1e-8 * max(1.0, np.abs(J0).max())
    assert np.abs(Tn - T0).max() < 1e-8 * max(1.0, np.abs(T0).max())


def test_tilt_task_basis_is_orthonormal_and_normal_to_the_axis():
    for n in (np.eye(3)[0], np.eye(3)[2], np.array([1.0, 2.0, -3.0]) / np.sqrt(14)):
        B = assembly.normal_plane(n)
        assert np.abs(B @ B.T - np.eye(2)).max() < 1e-15 and np.abs(B @ n).max() < 1e-15


def test_lstsq_keeps_lu_on_regular_square_systems_and_truncates_singular_ones():
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(6, 6)), rng.normal(size=6)
    assert np.array_equal(assembly.lstsq(A, b), np.linalg.solve(A, b))  # the old numbers, bit for bit
    S = A.copy()
    S[:, 5] = S[:, 4]  # exactly rank 5: LU either fails or "solves" it with a rounding-size pivot
    x = assembly.lstsq(S, b)
    ref = np.linalg.lstsq(S, b, rcond=assembly.RCOND)[0]
    assert np.abs(x - ref).max() < 1e-10 and np.abs(x).max() < 1e3


def test_gauss_newton_equals_newton_on_the_3spr_square_system(spr3):
    """On a regular square system (3-SPR closures + tool position) the new step gives Newton's solution."""
    m = spr3
    free = mm.free_joints(m, False)
    target = np.array([0.2, -0.35, 1.36])
    cds = [c.createData() for c in m.constraints]
    q0 = pin.neutral(m.model)
    qa, err_a, _ = assembly.newton(m.model, m.data, q0, m.constraints, cds, free, 1e-13, 30, m.tool_id, target)
    res = assembly.gauss_newton(m.model, m.data, q0, m.constraints, cds, free, 1e-13, 30, m.tool_id, position=target)
    assert err_a < 1e-13 and res.err < 1e-13 and res.status == "converged"
    assert np.abs(pin.difference(m.model, qa, res.q)).max() < 1e-12


def test_hybrid5_assembly_equals_the_old_newton_path(hybrid):
    """hybrid5 with and without an axis: the new assembly lands on the configuration of the old Newton on
    [closures; position; R a - a*] (3 axis rows, least squares) to 1e-12, so its numbers do not move."""
    m = hybrid
    cds = [c.createData() for c in m.constraints]
    for p, axis in (([0.0, -0.2, 1.88], [0.0, 0.0, 1.0]), ([0.1, -0.3, 1.9], None), ([0.1, -0.3, 1.9], [0.1, 0.05, 1.0])):
        pose = mm.as_pose(p, axis)
        ax = None if pose.axis is None else (m.tool_axis, pose.axis)
        q_old, err, _ = assembly.newton(m.model, m.data, pin.neutral(m.model), m.constraints, cds,
                                        mm.free_joints(m, axis is not None), 1e-13, 30, m.tool_id, pose.position, ax)
        assert err < 1e-13
        assert np.abs(pin.difference(m.model, q_old, mm.assemble(m, pose))).max() < 1e-12


# ------------------------------------------------------------------------------------------ the 6-DOF arm


def test_arm_position_only_holds_the_reference_orientation(arm):
    """Issue 20: a 6-DOF machine with a position only is at the reference orientation (no lstsq tilt)."""
    R_ref = mm.reference_rotation(arm)
    p = placement(arm, pin.neutral(arm.model)).translation + [0.08, -0.06, -0.1]
    a = mm.assemble_pose(arm, mm.as_pose(p))
    M = placement(arm, a.q)
    assert np.abs(M.translation - p).max() < 1e-10
    assert np.abs(pin.log3(M.rotation @ R_ref.T)).max() < 1e-10
    assert (a.mobility, a.open) == (3, 3) and "held at the reference orientation" in a.resolved
    rpy = np.array(pin.rpy.matrixToRpy(R_ref))
    assert all(f"{v:.6g}" in a.resolved for v in rpy)


def test_arm_axis_turns_the_reference_orientation_by_the_smallest_rotation(arm):
    R_ref = mm.reference_rotation(arm)
    p = placement(arm, pin.neutral(arm.model)).translation + [0.05, 0.05, -0.05]
    axis = np.array([0.9, 0.2, 0.3]) / np.linalg.norm([0.9, 0.2, 0.3])
    a = mm.assemble_pose(arm, mm.as_pose(p, axis))
    M = placement(arm, a.q)
    assert np.abs(M.rotation @ arm.tool_axis - axis).max() < 1e-10
    assert np.abs(M.translation - p).max() < 1e-10
    turn = pin.log3(M.rotation @ R_ref.T)
    a0 = R_ref @ arm.tool_axis
    assert abs(turn @ a0) < 1e-10 and abs(turn @ axis) < 1e-10  # about a0 x a*: no spin about either axis
    assert np.abs(M.rotation - mm.smallest_turn(a0, axis) @ R_ref).max() < 1e-10
    assert (a.mobility, a.open) == (3, 1) and "smallest rotation" in a.resolved


@settings(max_examples=12, deadline=None)
@given(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3), st.lists(st.floats(-0.06, 0.06), min_size=3, max_size=3))
def test_arm_rpy_round_trip_and_achieved_orientation(arm, d_rpy, d_p):
    """Hypothesis: the orientation asked for is the one assembled (1e-10) and the reported rpy is the
    requested one (1e-10), around the reference pose."""
    M0 = placement(arm, pin.neutral(arm.model))
    assert np.abs(np.array(pin.rpy.matrixToRpy(M0.rotation)) - sixdof.REFERENCE_RPY).max() < 1e-12
    rpy = np.array(sixdof.REFERENCE_RPY) + d_rpy  # |pitch| < 0.5: roll and yaw unique
    p = M0.translation + d_p
    a = mm.assemble_pose(arm, mm.as_pose(p, rpy=rpy))
    M = placement(arm, a.q)
    assert np.abs(M.translation - p).max() < 1e-10
    assert np.abs(pin.log3(M.rotation @ pin.rpy.rpyToMatrix(rpy).T)).max() < 1e-10
    assert np.abs(np.array(pin.rpy.matrixToRpy(M.rotation)) - rpy).max() < 1e-10
    assert a.resolved == "orientation: as given"


def test_arm_beyond_reach_is_a_clear_singular_error(arm):
    """Past the stretched arm the closest configuration is near singular: said in one line, small numbers."""
    for pose in (mm.as_pose([1.4, 0.0, 0.1]), mm.as_pose([0.9, 0.0, 0.3], [1, 0, 0])):
        with pytest.raises(ReachError) as e:
            mm.assemble(arm, pose)
        msg = str(e.value)
        assert "near a singular configuration" in msg and "closest residual" in msg
        assert_clear(msg)


def test_arm_at_the_wrist_singularity_assembles_or_says_so_clearly(arm):
    """A pose whose only configuration is singular (wrist axes j4, j6 aligned: only their sum is fixed):
    the damped, truncated step reaches it with the min-norm split (no 1e+47, no error)."""
    q = pin.neutral(arm.model).copy()
    q[arm.v_index("j2")], q[arm.v_index("j3")], q[arm.v_index("j5")] = 0.2, 0.3, sixdof.WRIST_SINGULAR_J5
    M = placement(arm, q)
    for pose in (mm.as_pose(M.translation, rpy=pin.rpy.matrixToRpy(M.rotation)), mm.as_pose(M.translation, M.rotation @ arm.tool_axis)):
        qa = mm.assemble(arm, pose)
        Ma = placement(arm, qa)
        assert np.abs(Ma.translation - M.translation).max() < 1e-10
        assert np.abs(Ma.rotation @ arm.tool_axis - M.rotation @ arm.tool_axis).max() < 1e-10


def test_arm_deflection_is_the_serial_closed_form(arm):
    """Independent check of the statics at a full pose: a serial arm with joint springs has C = J K^-1 J^T."""
    p = placement(arm, pin.neutral(arm.model)).translation + [0.03, 0.04, -0.05]
    d = mm.deflect(arm, mm.as_pose(p, rpy=[0.1, 1.2, 0.2]))
    pin.computeJointJacobians(arm.model, arm.data, d.q)
    pin.updateFramePlacements(arm.model, arm.data)
    J = pin.getFrameJacobian(arm.model, arm.data, arm.tool_id, pin.LOCAL_WORLD_ALIGNED)
    C = J @ np.diag(1 / np.array(sixdof.STIFFNESS)) @ J.T
    assert np.abs(d.compliance - C).max() < 1e-10 * np.abs(C).max()
    assert d.resolved == "orientation: as given"


# ------------------------------------------------------------------------------------------ 3-SPR and hybrid5


def test_spr3_orientation_follows_the_position(spr3):
    """3 DOF: position only works as before; its own orientation as rpy is accepted, another one is refused
    in one line naming the residual and the mobility; so is an axis it cannot take."""
    p = np.array([0.1, -0.3, 1.4])
    a = mm.assemble_pose(spr3, mm.as_pose(p))
    assert (a.mobility, a.open) == (0, 0) and "set by the position" in a.resolved
    R = placement(spr3, a.q).rotation
    b = mm.assemble(spr3, mm.as_pose(p, rpy=pin.rpy.matrixToRpy(R)))
    assert np.abs(pin.difference(spr3.model, a.q, b)).max() < 1e-9
    for pose in (mm.as_pose(p, rpy=np.array(pin.rpy.matrixToRpy(R)) + [0.05, 0, 0]), mm.as_pose(p, [0.2, 0, 1])):
        with pytest.raises(ReachError) as e:
            mm.assemble(spr3, pose)
        msg = str(e.value)
        assert "out of its mobility" in msg and "about 0 axes" in msg and "orientation" in msg
        assert_clear(msg)


def test_hybrid5_resolutions(hybrid):
    p = np.array([0.05, -0.2, 1.86])
    a = mm.assemble_pose(hybrid, mm.as_pose(p))
    assert "head_c, head_a held at their reference values" in a.resolved and a.open == 0
    b = mm.assemble_pose(hybrid, mm.as_pose(p, [0.1, 0.0, 1.0]))
    assert (b.mobility, b.open) == (2, 0) and "the tool axis as given" in b.resolved
    # a full orientation it can take (its own at a pose) is met; a turn about the tool axis is not
    R = placement(hybrid, b.q).rotation
    c = mm.assemble(hybrid, mm.as_pose(p, rpy=pin.rpy.matrixToRpy(R)))
    assert np.abs(pin.log3(placement(hybrid, c).rotation @ R.T)).max() < 1e-10
    with pytest.raises(ReachError) as e:
        mm.assemble(hybrid, mm.as_pose(p, rpy=np.array(pin.rpy.matrixToRpy(R)) + [0, 0, 0.2]))
    assert "about 2 axes, the pose sets 3" in str(e.value)
    assert_clear(str(e.value))


def test_partial_mobility_takes_the_reference_orientation_as_a_secondary_task(hybrid):
    """hybrid5 without its orientation joints declared: 2 open rotations at a position, not 3. The head is
    then set in the null space of the closures and the tool position, as close as it goes to the reference
    orientation (least squares): the position is exact and the result is a local minimum of the distance."""
    from dataclasses import replace

    m = replace(hybrid, orientation=np.zeros(0, int))
    m.data = m.model.createData()
    p = np.array([0.05, -0.25, 1.87])
    a = mm.assemble_pose(m, mm.as_pose(p))
    assert (a.mobility, a.open) == (2, 2) and "as close as the machine allows" in a.resolved
    M = placement(m, a.q)
    assert np.abs(M.translation - p).max() < 1e-10
    R_ref = mm.reference_rotation(m)
    dist = np.linalg.norm(pin.log3(M.rotation @ R_ref.T))
    held = placement(hybrid, mm.assemble(hybrid, mm.as_pose(p))).rotation  # head at its reference values
    assert dist <= np.linalg.norm(pin.log3(held @ R_ref.T)) + 1e-12
    for axis in (np.array([0.02, 0.0, 1.0]), np.array([0.0, 0.02, 1.0]), np.array([0.015, -0.015, 1.0])):
        for sign in (1, -1):  # neighbouring axes (the head's two freedoms) are no closer to the reference
            axis_s = np.array([sign * axis[0], sign * axis[1], 1.0])
            a_n = mm.assemble_pose(m, mm.as_pose(p, (M.rotation @ m.tool_axis) + 0.01 * (axis_s - [0, 0, 1])))
            Rn = placement(m, a_n.q).rotation
            assert np.linalg.norm(pin.log3(Rn @ R_ref.T)) >= dist - 1e-9


# ------------------------------------------------------------------------------------------ workspace orientation


def test_workspace_tool_rpy_is_the_orientation_of_check_and_map(tmp_path):
    from spr3pin.studies.machine_check import check
    from spr3pin.studies.machine_map import sweep

    d = sixdof.write(tmp_path / "arm")
    f = d / "arm6.springs.toml"
    f.write_text(f.read_text().replace("height = 0.1\n", "height = 0.1\ntool_rpy = [0.25, 0.1, 0.05]\n"))
    m = cd.load(d)
    R = np.array(pin.rpy.rpyToMatrix(0.25, 0.1, 0.05))
    assert np.abs(m.workspace.tool_rotation - R).max() == 0.0
    assert check(m, 3)["assembly"] < 1e-10  # position and orientation on target at every pose
    pts = m.workspace.centre + np.array([[0.05, 0.0, 0.0], [0.0, -0.05, 0.02]])
    tw = sweep(m, pts, None)
    for p, t in zip(pts, tw["total"]):
        ref = mm.deflect(m, mm.as_pose(p, rpy=[0.25, 0.1, 0.05])).parts["total"]
        assert np.abs(t - ref).max() <= 1e-12 * np.abs(ref).max()
    f.write_text(f.read_text().replace("tool_rpy", "tool_axis = [0, 0, 1]\ntool_rpy"))
    with pytest.raises(InputError, match="tool_axis or tool_rpy, not both"):
        cd.load(d)
    f.write_text(f.read_text().replace("tool_axis = [0, 0, 1]\ntool_rpy = [0.25, 0.1, 0.05]", "tool_rpy = [0.25, nan, 0.05]"))
    with pytest.raises(InputError, match=r"workspace\.tool_rpy"):
        cd.load(d)


# ------------------------------------------------------------------------------------------ a 6-UPS platform


@pytest.fixture(scope="module")
def platform():
    """The shipped 6-UPS platform machines/stewart (legs of stiffness geometry.toml's ``leg_axial``)."""
    return cd.load(STEWART)


def test_stewart_position_axis_and_rpy(platform):
    """The closed-loop 6-DOF machine: issue 20's failing --axis case (a square rank-deficient system, residual
    8e+47 before) assembles; position only keeps the reference orientation; rpy is met and reported back."""
    m = platform
    R_ref = mm.reference_rotation(m)
    a = mm.assemble_pose(m, mm.as_pose([0.1, 0.0, 0.8]))
    M = placement(m, a.q)
    assert (a.mobility, a.open) == (3, 3) and np.abs(pin.log3(M.rotation @ R_ref.T)).max() < 1e-10
    for axis in ([0.0, 0.0, 1.0], [0.2, 0.1, 1.0]):
        pose = mm.as_pose([0.1, 0.0, 0.8], axis)
        M = placement(m, mm.assemble(m, pose))
        assert np.abs(M.rotation @ m.tool_axis - pose.axis).max() < 1e-10 and np.abs(M.translation - [0.1, 0, 0.8]).max() < 1e-10
        assert np.abs(M.rotation - mm.smallest_turn(R_ref @ m.tool_axis, pose.axis) @ R_ref).max() < 1e-10
    rpy = np.array([0.1, -0.12, 0.25])
    M = placement(m, mm.assemble(m, mm.as_pose([0.05, 0.02, 0.82], rpy=rpy)))
    assert np.abs(np.array(pin.rpy.matrixToRpy(M.rotation)) - rpy).max() < 1e-10
    assert np.abs(M.translation - [0.05, 0.02, 0.82]).max() < 1e-10


def test_stewart_compliance_is_the_textbook_one_at_a_full_pose(platform):
    """Independent model: legs of stiffness k between U and S, C = (J^T k J)^-1 with the rows of J
    [u_i, r_i x u_i] (u_i the unit leg, r_i its platform anchor from the tool origin, world axes)."""
    m = platform
    d = mm.deflect(m, mm.as_pose([0.04, -0.03, 0.83], rpy=[0.08, 0.05, -0.15]))
    pin.framesForwardKinematics(m.model, m.data, d.q)
    tool = m.data.oMf[m.tool_id].translation
    g = tomllib.loads((STEWART / "geometry.toml").read_text(encoding="utf-8"))
    deg = np.pi / 180  # base anchors b_i: geometry.toml's header, a_i = 120 k -/+ base_half_angle
    a = np.array([120 * k + s * g["geometry"]["base_half_angle_deg"] for k in range(3) for s in (-1, 1)]) * deg
    b = g["geometry"]["base_radius"] * np.stack([np.cos(a), np.sin(a), np.zeros(6)], axis=1)
    rows = []
    for i in range(6):
        top = m.data.oMf[m.model.getFrameId(f"leg{i + 1}_s3_link")].translation  # the S joint's centre
        u = (top - b[i]) / np.linalg.norm(top - b[i])
        rows.append(np.concatenate([u, np.cross(top - tool, u)]))
    J = np.array(rows)
    C = np.linalg.inv(J.T @ (g["stiffness"]["leg_axial"] * J))
    assert np.abs(d.compliance - C).max() < 1e-10 * np.abs(C).max()


def test_stewart_beyond_the_stroke_is_one_clear_line(platform):
    for pose in (mm.as_pose([0.0, 0.0, 1.4]), mm.as_pose([0.0, 0.0, 0.8], rpy=[1.2, 0.0, 0.0])):
        with pytest.raises(ReachError) as e:
            mm.assemble(platform, pose)
        assert_clear(str(e.value))


def test_stewart_check_and_map_with_a_workspace_tool_axis(tmp_path):
    """Issue 20: ``check`` and ``map`` with a workspace ``tool_axis`` on a 6-DOF machine (diverged before)."""
    from spr3pin.studies.machine_check import check
    from spr3pin.studies.machine_map import machine_map

    d = tmp_path / "s"
    shutil.copytree(STEWART, d)
    f = d / "stewart.springs.toml"
    doc = tomllib.loads(f.read_text())
    doc["workspace"] = {"shape": "cylinder", "centre": [0.0, 0.0, 0.95], "radius": 0.1, "height": 0.05, "tool_axis": [0.0, 0.1, 1.0]}
    f.write_text(toml_text(doc))
    m = cd.load(d)
    assert check(m, 3)["assembly"] < 1e-10
    mp = machine_map(m, n_rho=2, n_theta=4, order=1)
    assert all(np.all(np.isfinite(v)) for v in mp.twists.values())


def test_unreachable_pose_of_a_machine_with_no_free_joint(tmp_path):
    """A machine whose every joint is virtual (held by the kinematics) has one pose; any other is out of reach,
    said in one line (no IndexError from the singularity test, which has no free joint to look at)."""
    m = cd.load(one_joint.write(tmp_path, held=True))
    with pytest.raises(ReachError, match=r"cannot be assembled: out of the machine's reach; closest residual") as exc:
        mm.assemble_pose(m, mm.Pose(np.array([0.0, 0.0, 2.0])))
    assert "\n" not in str(exc.value)
    # the one pose it has: a Jacobian of one column stays two-dimensional through the statics
    d = mm.deflect(m, q=mm.assemble_pose(m, mm.Pose(np.array([one_joint.L, 0.0, one_joint.HEIGHT]))).q,
                   wrench=[0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    assert d.compliance.shape == (6, 6) and d.dq["total"].shape == (1,)
    assert all(np.all(np.isfinite(v)) for v in (d.compliance, *d.parts.values()))


def test_one_joint_machine_sags_as_its_closed_form(tmp_path):
    """nv = 1 through assembly and statics: dtheta_y = M g L / K, dz = -L dtheta_y (tests/closedloop/one_joint.py)."""
    m = cd.load(one_joint.write(tmp_path))
    a = mm.assemble_pose(m, mm.Pose(np.array([one_joint.L, 0.0, one_joint.HEIGHT])))
    g = mm.deflect(m, q=a.q).parts["gravity"]
    th = one_joint.M * 9.81 * one_joint.L / one_joint.K
    np.testing.assert_allclose(g, [0.0, 0.0, -one_joint.L * th, 0.0, th, 0.0], atol=1e-12 * th, rtol=1e-9)

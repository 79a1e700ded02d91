"""The shipped descriptions are z-up (REP-103, issue 22 item 1): each tool's own loader with its *default* gravity
gives the package's gravity torques and sag, and the package still reports the 3-SPR in the paper's {R}
(the URDF frame ``paper_R``).

* (a) Pinocchio: ``pin.buildModelFromUrdf`` of every shipped URDF (default gravity, nothing set) gives the
  package's generalized gravity at q0; the same machine read without its ``[report] frame`` (in the URDF's world)
  sags by the package's twist turned from {R} into the world;
* (b) pybullet with ``setGravity(0, 0, -9.81)``: its inverse dynamics at q0 (zero speeds and accelerations) are
  the package's gravity joint torques;
* (c) MuJoCo with its default gravity (``MjModel.from_xml_path``, no option in the files): the springs twin settles
  to the package's rigid-limb sag, read in the world's axes and turned by hand.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import spr3pin
from spr3pin import robots
from spr3pin.closedloop import description as files
from spr3pin.closedloop.frames import WORLD, express_in
from spr3pin.closedloop.machine import Pose, deflect
from spr3pin.errors import InputError
from spr3pin.io import load_yaml
from spr3pin.spr3 import robot as U

#: REP-103 and every tool's default: gravity along -z
DEFAULT_GRAVITY = np.array([0.0, 0.0, -9.81])
#: {R}'s axes in the world: world (x, y, z) = {R} (z, x, y)
R_PAPER = U.PAPER_IN_WORLD[:3, :3]
NAMES = spr3pin.machines()


def _urdf(name: str) -> Path:
    return robots.machine_path(name) / f"{name}.urdf"


def _package_model(name: str) -> pin.Model:
    """The model the package computes with: the 3-SPR's Spr3Model ({R}), a machine's in its [report] frame."""
    if name == "spr3":
        return spr3pin.load("spr3").robot.model
    return files.load(robots.machine_path(name)).model


def _gravity_torques(model: pin.Model, q: np.ndarray) -> np.ndarray:
    return np.array(pin.computeGeneralizedGravity(model, model.createData(), q))


def test_the_shipped_machines_are_listed():
    assert {"spr3", "spr3_lumped", "hybrid5", "stewart"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_closures_gravity_is_pinocchios_default(name):
    """Every closures file gives gravity -9.81 z, which is Pinocchio's default: a raw loader needs nothing set."""
    path = robots.machine_path(name) / f"{name}.closures.yaml"
    spec = load_yaml(path.read_text(encoding="utf-8"), "closures", InputError)
    np.testing.assert_array_equal(spec["gravity"], DEFAULT_GRAVITY)
    np.testing.assert_array_equal(pin.buildModelFromUrdf(str(_urdf(name))).gravity.linear, DEFAULT_GRAVITY)


@pytest.mark.parametrize("name", NAMES)
def test_a_raw_pinocchio_loader_gives_the_packages_gravity_torques(name):
    raw = pin.buildModelFromUrdf(str(_urdf(name)))  # Pinocchio's default gravity, nothing set
    pkg = _package_model(name)
    q0 = pin.neutral(raw)
    tau_raw, tau_pkg = _gravity_torques(raw, q0), _gravity_torques(pkg, q0)
    assert np.abs(tau_pkg).max() > 1.0  # the machine has weight
    np.testing.assert_allclose(tau_raw, tau_pkg, rtol=0, atol=1e-12 * np.abs(tau_pkg).max())
    # spr3pin.load gives that raw model (z up), with its loops closed at q0
    r = spr3pin.load(name)
    np.testing.assert_allclose(r.model.gravity.linear, DEFAULT_GRAVITY, rtol=0, atol=1e-14)  # from {R} and back: round-off
    np.testing.assert_allclose(_gravity_torques(r.model, r.q0), tau_raw, rtol=0, atol=1e-12 * np.abs(tau_raw).max())
    for cm in r.constraint_models:
        cd = cm.createData()
        pin.computeJointJacobians(r.model, r.data, r.q0)
        cm.calc(r.model, r.data, cd)
        assert np.abs(np.asarray(cd.constraint_position_error)).max() < 1e-9


def _without_report(src: Path, dst: Path) -> Path:
    """A copy of a machine's files whose springs file has no [report] table: the machine in the URDF's world."""
    shutil.copytree(src, dst)
    springs = next(dst.glob("*.springs.toml"))
    lines = springs.read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("[report]"))
    assert lines[k + 1].startswith("frame = ")
    springs.write_text("\n".join(lines[:k] + lines[k + 2:]) + "\n", encoding="utf-8")
    return dst


def _turned(R: np.ndarray) -> np.ndarray:
    """The (6, 6) map of a twist [v; w] from the world's axes into {R}'s: diag(R^T, R^T)."""
    B = np.zeros((6, 6))
    B[:3, :3] = B[3:, 3:] = R.T
    return B


@pytest.mark.parametrize("name, pose", [("spr3_lumped", (0.05, -0.25, 1.45)), ("hybrid5", (0.0, -0.2, 1.62))])
def test_the_same_machine_in_the_world_sags_by_the_packages_twist_turned(tmp_path, name, pose):
    """The machine read without [report] frame (its numbers in the URDF's z-up world, pose given there) has the
    deflection, sag and compliance of the package's machine in {R} (paper_R), turned from {R} into the world."""
    m_r = files.load(robots.machine_path(name))
    m_w = files.load(_without_report(robots.machine_path(name), tmp_path / name))
    assert m_r.frame == U.PAPER_FRAME and m_w.frame == WORLD
    np.testing.assert_allclose(m_r.world.rotation, R_PAPER, atol=1e-15)
    np.testing.assert_array_equal(m_w.model.gravity.linear, DEFAULT_GRAVITY)
    np.testing.assert_allclose(m_r.model.gravity.linear, [0.0, -9.81, 0.0], atol=1e-14)  # y up in {R}
    d_r = deflect(m_r, Pose(np.array(pose)))
    d_w = deflect(m_w, Pose(R_PAPER @ np.array(pose)))
    np.testing.assert_allclose(d_w.q, d_r.q, atol=1e-12)  # the same configuration
    B = _turned(R_PAPER)
    assert np.abs(d_r.parts["gravity"]).max() > 1e-6  # a sag of micrometres
    for part, t in d_r.parts.items():
        np.testing.assert_allclose(B @ d_w.parts[part], t, rtol=0, atol=1e-11 * np.abs(d_r.parts["total"]).max(), err_msg=part)
    np.testing.assert_allclose(B @ d_w.compliance @ B.T, d_r.compliance, rtol=0, atol=1e-11 * np.abs(d_r.compliance).max())


# ------------------------------------------------------------------------------------------- pybullet


@pytest.mark.parametrize("name", NAMES)
def test_pybullet_with_gravity_minus_z_gives_the_packages_gravity_torques(name):
    pb = pytest.importorskip("pybullet", reason="pybullet is not installed (pip install pybullet, in the test extra)")
    client = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=client)
        body = pb.loadURDF(str(_urdf(name)), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        movable = [j for j in range(pb.getNumJoints(body, physicsClientId=client))
                   if pb.getJointInfo(body, j, physicsClientId=client)[2] != pb.JOINT_FIXED]
        names = [pb.getJointInfo(body, j, physicsClientId=client)[1].decode() for j in movable]
        zeros = [0.0] * len(movable)
        tau_pb = np.array(pb.calculateInverseDynamics(body, zeros, zeros, zeros, physicsClientId=client))
    finally:
        pb.disconnect(client)
    pkg = _package_model(name)
    tau = _gravity_torques(pkg, pin.neutral(pkg))
    expected = np.array([tau[pkg.idx_vs[pkg.getJointId(n)]] for n in names])
    assert len(names) == pkg.nv
    np.testing.assert_allclose(tau_pb, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


# --------------------------------------------------------------------------------------------- MuJoCo


def test_mujoco_defaults_settle_the_springs_twin_to_the_packages_sag():
    """spr3_lumped.xml sets no gravity (MuJoCo's default -9.81 z); settled 1 s, the tool's displacement read in
    MuJoCo's world is the lumped route's rigid-limb gravity twist at configuration (1) turned from {R} into the
    world by hand (within 1 % on its dominant components, as tests/spr3/test_springtwin.py in {R})."""
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco, in the test extra)")
    from spr3pin.spr3 import springtwin as T
    from spr3pin.spr3.params import paper_params

    path = robots.machine_path("spr3_lumped") / "spr3_lumped.xml"
    mm = mujoco.MjModel.from_xml_path(str(path))
    np.testing.assert_array_equal(mm.opt.gravity, DEFAULT_GRAVITY)
    assert "gravity" not in path.read_text(encoding="utf-8")
    md = mujoco.MjData(mm)
    mujoco.mj_resetDataKeyframe(mm, md, 0)
    mujoco.mj_forward(mm, md)
    p0 = md.site(U.TOOL_FRAME).xpos.copy()
    for _ in range(round(1.0 / mm.opt.timestep)):
        mujoco.mj_step(mm, md)
    assert np.abs(md.qvel).max() < 1e-8
    dp_world = md.site(U.TOOL_FRAME).xpos - p0
    p = paper_params()
    lin = R_PAPER @ T.rigid_limb_gravity(p, U.reference_pose(p))[:3]  # the package's sag, {R} -> world
    k = int(np.argmax(np.abs(lin)))
    assert k == 2  # the sag is along the world's -z: {R}'s -y
    assert lin[2] < 0 and abs(dp_world[2] - lin[2]) < 0.01 * abs(lin[2])
    assert np.abs(dp_world - lin).max() < 0.01 * np.abs(lin).max()


# ---------------------------------------------------------------------------------------------- frames


def test_express_in_keeps_joint_space_and_turns_positions():
    raw = pin.buildModelFromUrdf(str(_urdf("spr3")))
    m, M = express_in(raw, U.PAPER_FRAME)
    np.testing.assert_allclose(M.rotation, R_PAPER, atol=1e-15)
    q = pin.neutral(raw)
    d_raw, d = raw.createData(), m.createData()
    pin.framesForwardKinematics(raw, d_raw, q)
    pin.framesForwardKinematics(m, d, q)
    tool = raw.getFrameId(U.TOOL_FRAME)
    np.testing.assert_allclose(d.oMf[tool].translation, U.reference_pose(spr3pin.spr3.params.paper_params()), atol=1e-9)
    np.testing.assert_allclose(R_PAPER @ d.oMf[tool].translation, d_raw.oMf[tool].translation, atol=1e-14)
    J_raw = pin.computeFrameJacobian(raw, d_raw, q, tool, pin.LOCAL_WORLD_ALIGNED)
    J = pin.computeFrameJacobian(m, d, q, tool, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(_turned(R_PAPER) @ J_raw, J, atol=1e-14)
    np.testing.assert_allclose(m.gravity.linear, R_PAPER.T @ raw.gravity.linear, atol=1e-14)
    assert express_in(raw, WORLD)[1].isIdentity()


def test_express_in_refuses_a_moving_or_missing_frame():
    raw = pin.buildModelFromUrdf(str(_urdf("spr3")))
    with pytest.raises(InputError, match="moves with joint"):
        express_in(raw, U.TOOL_FRAME)
    with pytest.raises(InputError, match="no frame"):
        express_in(raw, "nowhere")


@pytest.mark.parametrize("frame, words", [('"nowhere"', "no frame 'nowhere'"), ('"tool"', "must be fixed in the world"),
                                          ("3", "expected the name of a frame")])
def test_a_bad_report_frame_is_one_line_naming_the_key(tmp_path, frame, words):
    src = robots.machine_path("spr3_lumped")
    dst = tmp_path / "m"
    shutil.copytree(src, dst)
    springs = dst / "spr3_lumped.springs.toml"
    springs.write_text(springs.read_text(encoding="utf-8").replace('frame = "paper_R"', f"frame = {frame}", 1), encoding="utf-8")
    with pytest.raises(InputError) as e:
        files.load(dst)
    msg = str(e.value)
    assert "\n" not in msg and "report.frame" in msg and words in msg and "spr3_lumped.springs.toml" in msg


def test_files_from_before_the_z_up_world_still_read(tmp_path):
    """A 3-SPR written before paper_R (the base link the world, y up, gravity -y in the closures) loads and computes
    the same statics in {R}."""
    from dataclasses import replace

    from spr3pin.closedloop.writers import closures_text, urdf_text
    from spr3pin.spr3 import model as M
    from spr3pin.spr3.params import paper_params

    p = paper_params()
    old = replace(U.build_robot(p), world_frame=None)
    (tmp_path / U.URDF_NAME).write_text(urdf_text(old), encoding="utf-8")
    (tmp_path / U.CLOSURES_NAME).write_text(closures_text(old), encoding="utf-8")
    assert "gravity: [0, -9.81, 0]" in (tmp_path / U.CLOSURES_NAME).read_text(encoding="utf-8")
    m_old = M.load(tmp_path / U.URDF_NAME, params=p)
    m_new = M.load(robots.machine_path("spr3") / U.URDF_NAME, params=p)
    assert m_old.world.isIdentity() and not m_new.world.isIdentity()
    q = M.assemble(m_new, [0.05, -0.25, 1.45])
    np.testing.assert_allclose(M.assemble(m_old, [0.05, -0.25, 1.45]), q, atol=1e-12)
    e_old, e_new = M.static_equilibrium(m_old, q), M.static_equilibrium(m_new, q)
    np.testing.assert_allclose(e_old.actuator_forces, e_new.actuator_forces, rtol=1e-12)
    np.testing.assert_allclose(M.platform_jacobian(m_old, q), M.platform_jacobian(m_new, q), atol=1e-12)


# ---------------------------------------------------------------------------------------------- outputs


@pytest.mark.parametrize("argv, axes", [(["deflect", "--pose", "0", "-0.2", "1.42"], "paper_R"),
                                        (["deflect", "--robot", "spr3_lumped", "--pose", "0", "-0.2", "1.42"], "paper_R"),
                                        (["deflect", "--robot", "stewart", "--pose", "0", "0", "0.95"], "world")])
def test_outputs_say_their_axes(capsys, argv, axes):
    from spr3pin import cli

    from .cli_json import run_json

    assert run_json(capsys, *argv)["axes"] == axes
    assert cli.main(argv) == 0
    assert f"axes {axes}" in capsys.readouterr().out.splitlines()[0]


def test_the_3spr_from_its_files_reports_the_built_in_numbers_in_paper_R(capsys):
    """The built-in 3-SPR and its files (spr3_lumped, [report] frame = paper_R) give the same compliance at P in
    {R}: the frame of the files' numbers is the paper's."""
    from .cli_json import run_json

    built_in = run_json(capsys, "deflect", "--pose", "0.05", "-0.25", "1.45", "--model", "pinocchio")
    files_ = run_json(capsys, "deflect", "--robot", "spr3_lumped", "--pose", "0.05", "-0.25", "1.45")
    C = np.array(built_in["compliance"])
    np.testing.assert_allclose(np.array(files_["compliance"]), C, rtol=0, atol=1e-10 * np.abs(C).max())

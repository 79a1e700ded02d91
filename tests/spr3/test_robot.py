"""spr3pin.spr3.robot: the generated files, their reuse in other tools (urdfdom, yourdfpy, Pinocchio, MuJoCo),
the frames and masses they carry, extra-joint insertion and the ``spr3pin urdf`` command."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.cli import main
from spr3pin.closedloop import elements, writers
from spr3pin.errors import InputError
from spr3pin.spr3 import robot as robot_mod
from spr3pin.spr3.components import s_joint_frames
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.params import paper_params

from ..generated import same_numbers

ROOT = Path(__file__).resolve().parents[2]
URDF_DIR = ROOT / "urdf"
TOL = 1e-9


@pytest.fixture(scope="module")
def p():
    return paper_params()


@pytest.fixture(scope="module")
def ref(p):
    """Closed-form kinematics at configuration (1), the reference pose of the files."""
    return inverse_kinematics(p, robot_mod.reference_pose(p))


@pytest.fixture(scope="module")
def texts(p):
    return robot_mod.files(p)


def _placement_error(R, p, R_ref, p_ref) -> float:
    return max(np.abs(np.asarray(p) - p_ref).max(), np.abs(np.asarray(R) - R_ref).max())


# --------------------------------------------------------------------------------- committed files


def test_reference_pose_is_configuration_1(p):
    from spr3pin.paper.reproduce import configurations

    np.testing.assert_array_equal(robot_mod.reference_pose(p), configurations(p)["1"])


def test_committed_files_equal_generated(texts):
    for name, text in texts.items():
        path = URDF_DIR / name
        assert path.is_file(), f"{path} is missing: run `spr3pin urdf --out urdf`"
        msg = same_numbers(text, path.read_text(encoding="utf-8"), path)  # as numbers: the last digits depend on the CPU
        assert msg is None, msg


def test_generation_is_deterministic(p, texts):
    assert robot_mod.files(p) == texts


# ----------------------------------------------------------------------------------------- urdfdom


def _check_urdf() -> tuple[Path, dict] | None:
    prefix = Path(pin.__file__).resolve()
    for parent in prefix.parents:
        cand = parent / "cmeel.prefix"
        if (cand / "bin" / "check_urdf").is_file():
            env = dict(os.environ)
            env["LD_LIBRARY_PATH"] = str(cand / "lib") + os.pathsep + env.get("LD_LIBRARY_PATH", "")
            return cand / "bin" / "check_urdf", env
    exe = shutil.which("check_urdf")
    return (Path(exe), dict(os.environ)) if exe else None


def test_check_urdf_passes():
    found = _check_urdf()
    if found is None:
        pytest.skip("urdfdom's check_urdf not found (it ships with the cmeel-urdfdom package that pin installs)")
    exe, env = found
    res = subprocess.run([str(exe), str(URDF_DIR / robot_mod.URDF_NAME)], capture_output=True, text=True, env=env, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout
    assert "root Link: base has 3 child(ren)" in res.stdout


_PYBULLET = """
import sys, pybullet as pb
pb.connect(pb.DIRECT)
r = pb.loadURDF(sys.argv[1])
print("joints", pb.getNumJoints(r))
print("mass", sum(pb.getDynamicsInfo(r, j)[0] for j in range(-1, pb.getNumJoints(r))))
"""


@pytest.mark.parametrize("which", ["plain", "lumped"])
def test_pybullet_loads_without_defaulted_inertials(tmp_path, p, which):
    """pybullet finds an inertial on every link (no "No inertial data" warning, no invented 1 kg links):
    its total mass is the URDF's. pybullet prints from C, so it runs in a subprocess."""
    pytest.importorskip("pybullet", reason="pybullet is not installed (pip install pybullet, in the test extra)")
    if which == "plain":
        path = URDF_DIR / robot_mod.URDF_NAME
    else:
        from spr3pin.spr3 import machine_files

        path = tmp_path / f"{machine_files.STEM}.urdf"
        path.write_text(writers.urdf_text(machine_files.lumped_robot(p)), encoding="utf-8")
    res = subprocess.run([sys.executable, "-c", _PYBULLET, str(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    out = res.stdout + res.stderr
    assert "No inertial data" not in out and "warning" not in out.lower()
    mass = float(out.split("mass ")[1].split()[0])
    model = pin.buildModelFromUrdf(str(path))
    assert mass == pytest.approx(pin.computeTotalMass(model) + elements.AUX_MASS, rel=1e-12)  # + the fixed base link's


def test_collision_geometry_is_the_visual_primitives():
    model = pin.buildModelFromUrdf(str(URDF_DIR / robot_mod.URDF_NAME))
    vis = pin.buildGeomFromUrdf(model, str(URDF_DIR / robot_mod.URDF_NAME), pin.GeometryType.VISUAL)
    col = pin.buildGeomFromUrdf(model, str(URDF_DIR / robot_mod.URDF_NAME), pin.GeometryType.COLLISION)
    assert col.ngeoms == vis.ngeoms > 0
    for a, b in zip(vis.geometryObjects, col.geometryObjects):
        assert a.parentJoint == b.parentJoint and a.placement.isApprox(b.placement)
        assert type(a.geometry) is type(b.geometry)


# ---------------------------------------------------------------------------------------- yourdfpy


def test_yourdfpy_loads_validates_and_closes_at_configuration_1(ref):
    yourdfpy = pytest.importorskip("yourdfpy")
    path = URDF_DIR / robot_mod.URDF_NAME
    assert yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False).validate()
    robot = yourdfpy.URDF.load(str(path), load_meshes=False)
    assert sorted(robot.actuated_joint_names) == sorted(robot_mod.joint_name(i, j) for i in robot_mod.LIMBS for j in robot_mod.LIMB_JOINTS)
    T = robot.get_transform(robot_mod.TOOL_FRAME, "base")
    assert _placement_error(T[:3, :3], T[:3, 3], ref.R[0], ref.r[0]) < TOL
    for i in (2, 3):
        a, b = robot_mod.closure_frames(i)
        Ta, Tb = robot.get_transform(a, "base"), robot.get_transform(b, "base")
        assert np.abs(Ta - Tb).max() < TOL
        np.testing.assert_allclose(Ta[:3, 3], ref.A[0, i - 1], atol=TOL)


# --------------------------------------------------------------------------------------- Pinocchio


def _pin_frames_error(model: pin.Model, q: np.ndarray, ref) -> tuple[float, float]:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    T = data.oMf[model.getFrameId(robot_mod.TOOL_FRAME)]
    err_pose = _placement_error(T.rotation, T.translation, ref.R[0], ref.r[0])
    res = 0.0
    for i in (2, 3):
        a, b = (data.oMf[model.getFrameId(f)] for f in robot_mod.closure_frames(i))
        res = max(res, np.abs(pin.log6(a.inverse() * b).vector).max())
    return err_pose, res


def test_pinocchio_loads_urdf_at_configuration_1(ref):
    model = pin.buildModelFromUrdf(str(URDF_DIR / robot_mod.URDF_NAME))
    assert (model.nq, model.nv, model.njoints) == (15, 15, 16)
    err_pose, res = _pin_frames_error(model, pin.neutral(model), ref)
    assert err_pose < TOL and res < TOL


def test_s_joint_frames_at_reference_are_the_papers(p, ref):
    """The joint frames of S1, S2, S3 (and the axes x, y, z in them) are {R1}, {R2}, {R3} = {R4}."""
    model = pin.buildModelFromUrdf(str(URDF_DIR / robot_mod.URDF_NAME))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    F = s_joint_frames(p, ref)[0]
    for k, i in enumerate(robot_mod.LIMBS):
        for j, name in enumerate(("s1", "s2", "s3")):
            jid = model.getJointId(robot_mod.joint_name(i, name))
            M = data.oMi[jid]
            np.testing.assert_allclose(M.rotation, F[k, j], atol=TOL)
            np.testing.assert_allclose(M.translation, ref.b[k], atol=TOL)
            # the joint's own column of its world-aligned Jacobian is its axis in {R}
            col = pin.computeJointJacobian(model, data, pin.neutral(model), jid)[:, model.idx_vs[jid]]
            ax = M.rotation @ col[3:]
            world_axis = (ref.s1, ref.s2, ref.s3)[j][0, k]
            np.testing.assert_allclose(ax, world_axis, atol=TOL)


def test_masses_and_centres_of_mass(p, ref):
    """Table 6: limb bodies m_L at G_i, platform + tips m_P at G0; the S-joint links are the solid parts of
    ``aux_inertials``, centred at B_i."""
    m = p.mass
    model = pin.buildModelFromUrdf(str(URDF_DIR / robot_mod.URDF_NAME))
    data = model.createData()
    q = pin.neutral(model)
    pin.forwardKinematics(model, data, q)
    G = ref.A[0] - m.l_L * ref.s4[0] + m.t * ref.n[0]
    for k, i in enumerate(robot_mod.LIMBS):
        jid = model.getJointId(robot_mod.joint_name(i, "p"))
        I = model.inertias[jid]
        assert I.mass == pytest.approx(m.m_L, rel=1e-12)
        np.testing.assert_allclose(data.oMi[jid].act(I.lever), G[k], atol=1e-10)
    # the platform (on limb 1's R joint) and the two tips together: m_P at G0
    parts = [model.getJointId(robot_mod.joint_name(i, "r")) for i in robot_mod.LIMBS]
    mass = sum(model.inertias[j].mass for j in parts)
    com = sum(model.inertias[j].mass * data.oMi[j].act(model.inertias[j].lever) for j in parts) / mass
    G0 = ref.r[0] + ref.R[0] @ (np.asarray(m.r_G0) - np.array([0.0, -p.geometry.d, p.geometry.e]))
    assert mass == pytest.approx(m.m_P, rel=1e-12)
    np.testing.assert_allclose(com, G0, atol=1e-10)
    aux = robot_mod.aux_inertials(p)
    s_parts = [n for n in aux if not n.endswith("_tip")]
    assert len(s_parts) == 9  # fork, block, carriage per limb
    for k, i in enumerate(robot_mod.LIMBS):
        for part in ("fork", "block", "carriage"):
            jid = model.frames[model.getFrameId(f"limb{i}_{part}")].parentJoint
            np.testing.assert_allclose(data.oMi[jid].act(model.inertias[jid].lever), ref.b[k], atol=1e-12)
    # a steel cube of edge 0.9 t: 7850 (0.9 t)^3 kg
    assert aux["limb1_fork"].mass == pytest.approx(robot_mod.STEEL_DENSITY * (0.9 * m.t) ** 3, rel=1e-12)
    # the tips: a steel cylinder of radius 0.7 t and length 1.27 t along s5 (its axial inertia m r^2 / 2)
    tip = aux["limb2_tip"]
    assert tip.mass == pytest.approx(robot_mod.STEEL_DENSITY * math.pi * (0.7 * m.t) ** 2 * 1.27 * m.t, rel=1e-12)
    s5 = ref.R[0].T @ ref.s5[0, 1]
    assert s5 @ tip.inertia @ s5 == pytest.approx(tip.mass * (0.7 * m.t) ** 2 / 2, rel=1e-12)
    total = pin.computeTotalMass(model)
    assert total == pytest.approx(m.m_P + 3 * m.m_L + sum(aux[n].mass for n in s_parts), rel=1e-12)


# -------------------------------------------------------------------------------------- MJCF twin


def test_mjcf_twin_in_pinocchio(ref):
    model, point_cms, frame_cms = pin.buildModelAndConstraintsFromMJCF(str(URDF_DIR / robot_mod.MJCF_NAME))
    assert len(point_cms) == 0 and len(frame_cms) == 2
    q = pin.neutral(model)
    err_pose, res = _pin_frames_error(model, q, ref)
    assert err_pose < TOL and res < TOL
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    for cm in frame_cms:
        cd = cm.createData()
        cm.calc(model, data, cd)
        assert np.abs(np.asarray(cd.constraint_position_error)).max() < TOL
    # the twin has the URDF's joints, inertias and joint placements
    urdf_model = pin.buildModelFromUrdf(str(URDF_DIR / robot_mod.URDF_NAME))
    assert list(model.names) == list(urdf_model.names)
    for j in range(1, model.njoints):
        a, b = model.inertias[j], urdf_model.inertias[j]
        assert a.mass == pytest.approx(b.mass, rel=1e-10)
        np.testing.assert_allclose(a.lever, b.lever, atol=1e-10)
        np.testing.assert_allclose(a.inertia, b.inertia, atol=1e-9 * max(1.0, np.abs(b.inertia).max()))
        assert (model.jointPlacements[j].inverse() * urdf_model.jointPlacements[j]).isIdentity(1e-10)


def test_mjcf_twin_in_mujoco(p, ref):
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco, in the test extra)")
    mm = mujoco.MjModel.from_xml_path(str(URDF_DIR / robot_mod.MJCF_NAME))
    md = mujoco.MjData(mm)
    mujoco.mj_forward(mm, md)
    assert mm.nq == 15 and mm.neq == 2
    site = md.site(robot_mod.TOOL_FRAME)
    assert _placement_error(site.xmat.reshape(3, 3), site.xpos, ref.R[0], ref.r[0]) < TOL
    eq_rows = md.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert eq_rows.sum() == 12
    assert np.abs(md.efc_pos[eq_rows]).max() < TOL
    np.testing.assert_allclose(mm.opt.gravity, [0.0, -p.mass.g, 0.0])
    m = p.mass
    s_parts = sum(v.mass for n, v in robot_mod.aux_inertials(p).items() if not n.endswith("_tip"))
    assert mm.body_mass.sum() == pytest.approx(m.m_P + 3 * m.m_L + s_parts + elements.AUX_MASS, rel=1e-12)  # + the base's


# ---------------------------------------------------------------------------------- extra joints


EXTRA = [
    ("limb2_s1", "before", [elements.ExtraJoint("v_b2x", "prismatic", (1, 0, 0)), elements.ExtraJoint("v_b2y", "prismatic", (0, 1, 0))]),
    ("limb1_s2", "after", [elements.ExtraJoint("v_s2x", "prismatic", (1, 0, 0))]),
    ("limb3_r", "before", [elements.ExtraJoint("v_seg", "revolute", (1, 0, 0), xyz=(0.0, 0.0, -0.4), rpy=(0.1, 0.2, 0.3))]),
    ("limb1_r", "after", [elements.ExtraJoint("v_r1", "revolute", (1, 0, 0)), elements.ExtraJoint("v_r1z", "prismatic", (0, 0, 1))]),
    ("limb2_p", "after", [elements.ExtraJoint("v_p2", "prismatic", (0, 1, 0))]),
]


def test_extra_joints_keep_every_link_frame(p):
    base = robot_mod.build_robot(p)
    ext = robot_mod.build_robot(p, extra=EXTRA)
    W0, W1 = base.world_frames(), ext.world_frames()
    for name, T in W0.items():
        np.testing.assert_allclose(W1[name], T, atol=1e-14)
    order = [j.name for j in ext.joints if j.virtual]  # tree order: limb 1 first, inserted in sequence
    assert order == ["v_s2x", "v_r1", "v_r1z", "v_b2x", "v_b2y", "v_p2", "v_seg"]
    Wl = W1["v_seg_link"]  # the offset joint sits 0.4 m from A_3 towards B_3
    np.testing.assert_allclose(Wl[:3, 3], W0["limb3_body"][:3, 3] + W0["limb3_body"][:3, :3] @ [0, 0, -0.4], atol=1e-14)
    text = writers.closures_text(ext)
    assert f"name_virtual: [{', '.join(order)}]" in text
    model = pin.buildModelFromXML(writers.urdf_text(ext))
    assert model.nv == 22
    kin = inverse_kinematics(p, robot_mod.reference_pose(p))
    err_pose, res = _pin_frames_error(model, pin.neutral(model), kin)
    assert err_pose < TOL and res < TOL


def test_extra_joints_bad_input(p):
    robot = robot_mod.build_robot(p)
    with pytest.raises(InputError, match="no joint"):
        elements.insert_joints(robot, "nope", "before", [elements.ExtraJoint("v", "prismatic", (1, 0, 0))])
    with pytest.raises(InputError, match="offset"):
        elements.insert_joints(robot, "limb1_p", "after", [elements.ExtraJoint("v", "prismatic", (1, 0, 0), xyz=(0, 0, 1))])
    with pytest.raises(InputError, match="exists"):
        elements.insert_joints(robot, "limb1_p", "before", [elements.ExtraJoint("limb1_s1", "prismatic", (1, 0, 0))])
    with pytest.raises(InputError, match="side"):
        elements.insert_joints(robot, "limb1_p", "above", [])
    with pytest.raises(InputError, match="fixed"):
        elements.insert_joints(robot, "tool_joint", "before", [elements.ExtraJoint("v", "prismatic", (1, 0, 0))])


# ---------------------------------------------------------------------------------- helpers, CLI


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(-math.pi, math.pi), st.floats(-1.5, 1.5), st.floats(-math.pi, math.pi))
def test_rpy_and_quaternion_round_trip(r, pitch, y):
    R = elements.rpy_matrix((r, pitch, y))
    np.testing.assert_allclose(elements.rpy_matrix(elements.matrix_rpy(R)), R, atol=1e-12)
    w, x, yq, z = elements.matrix_quat(R)
    np.testing.assert_allclose(pin.Quaternion(w, x, yq, z).toRotationMatrix(), R, atol=1e-12)


def test_cli_writes_the_three_files(tmp_path, texts, capsys):
    assert main(["urdf", "--out", str(tmp_path / "out")]) == 0
    for name, text in texts.items():
        assert (tmp_path / "out" / name).read_text(encoding="utf-8") == text
    assert str(tmp_path / "out" / robot_mod.URDF_NAME) in capsys.readouterr().out


def test_cli_params_file_changes_the_robot(tmp_path, texts):
    f = tmp_path / "p.toml"
    f.write_text("[mass]\nm_P = 100.0\n", encoding="utf-8")
    assert main(["urdf", "--out", str(tmp_path / "o"), "--params", str(f)]) == 0
    new = (tmp_path / "o" / robot_mod.URDF_NAME).read_text(encoding="utf-8")
    assert new != texts[robot_mod.URDF_NAME]
    tips = sum(v.mass for n, v in robot_mod.aux_inertials(paper_params()).items() if n.endswith("_tip"))
    assert f'<mass value="{100.0 - tips:.12g}" />' in new  # m_P minus the R-joint tips on the platform link


def test_cli_bad_params_is_one_line_exit_2(tmp_path):
    res = subprocess.run([sys.executable, "-m", "spr3pin", "urdf", "--out", str(tmp_path), "--params", str(tmp_path / "no.toml")],
                         capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "cannot read parameter file" in res.stderr
    assert not list(tmp_path.glob("*.urdf"))

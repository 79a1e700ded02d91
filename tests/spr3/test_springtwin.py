"""The MJCF twin under gravity in MuJoCo (welds, servos), the MJCF springs twin against the lumped Pinocchio
route (rigid limbs), and ``spr3pin urdf --with-springs``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.closedloop import writers as W
from spr3pin.paper.reproduce import configurations
from spr3pin.spr3 import robot as U
from spr3pin.spr3 import springtwin as T
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.lumped import spring_blocks

U_DIR = Path(__file__).resolve().parents[2] / "urdf"
mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco, in the test extra)")


@pytest.fixture(scope="module")
def p():
    return paper_params()


@pytest.fixture(scope="module")
def confs(p):
    return configurations(p)


def test_mjcf_twin_holds_together_under_gravity(p):
    """500 mj_step (and 0.5 s) under gravity at configuration (1): the welds stay closed to < 1e-6 m and
    1e-6 rad at every step, the servos hold P within 1 mm and the mechanism comes to rest."""
    mm = mujoco.MjModel.from_xml_string(W.mjcf_text(U.build_robot(p)))
    assert mm.nu == 3
    r = T.gravity_run(W.mjcf_text(U.build_robot(p)), 0.5, 500)
    assert r.steps >= 500 and r.time >= 0.5
    assert r.violation_at[0] < 1e-6 and r.violation_at[1] < 1e-6
    assert r.violation_max[0] < 1e-6 and r.violation_max[1] < 1e-6
    assert np.linalg.norm(r.tool_displacement) < 1e-3
    assert r.speed < 1e-4


def test_the_servos_integral_action_holds_the_tool(p):
    """The PID servos (integral action) hold P within 0.1 mm after 500 steps and at the end (issue 22; the
    proportional servos alone let it sag 0.155 mm, F / kp): measured 0.045 um."""
    r = T.gravity_run(W.mjcf_text(U.build_robot(p)), 0.5, 500)
    assert np.linalg.norm(r.tool_displacement_at) < 1e-4
    assert np.linalg.norm(r.tool_displacement) < 1e-4


def test_committed_mjcf_has_servos_and_stiff_welds():
    mm = mujoco.MjModel.from_xml_path(str(U_DIR / U.MJCF_NAME))
    assert [mm.actuator(k).name for k in range(mm.nu)] == ["limb1_p", "limb2_p", "limb3_p"]
    assert all(mm.actuator_plugin[k] >= 0 for k in range(mm.nu)) and mm.na == 3  # mujoco.pid, one integral each
    np.testing.assert_allclose(mm.eq_solref, [W.WELD_SOLREF] * 2)
    assert mm.opt.timestep == W.MJCF_TIMESTEP


@pytest.mark.parametrize("conf", ["1", "2"])
def test_springs_twin_settles_to_the_lumped_sag(p, confs, conf):
    """MuJoCo's rest position of the springs twin = the lumped route's rigid-limb gravity twist
    $t,GP + $t,GL' (no self-weight term in either) within 1 % on dy and dthx (measured: 0.02-0.3 %, most of
    it the welds' softness, which falls with the time step squared)."""
    pose = confs[conf]
    xml = T.files(p, pose)[f"{T.STEM}.xml"]
    s = T.settle(xml, 1.0)
    lin = T.rigid_limb_gravity(p, pose)
    assert s.speed < 1e-8
    for k in (1, 3):  # dy, dthx
        assert abs(s.twist[k] - lin[k]) < 0.01 * abs(lin[k])
    # the other components are small remainders; they agree to 1 % of the largest translation/rotation
    assert np.abs(s.twist[:3] - lin[:3]).max() < 0.01 * np.abs(lin[:3]).max()
    assert np.abs(s.twist[3:] - lin[3:]).max() < 0.01 * np.abs(lin[3:]).max()


def test_twin_gap_is_the_welds_softness(p, confs):
    """At configuration (1) MuJoCo's rest position tends to the geometrically non-linear equilibrium of the same
    rigid-limb model as the time step (and with it the welds' softness) shrinks: the dthx gap falls by about
    4 per halving (dt^2)."""
    pose = confs["1"]
    xml = T.files(p, pose)[f"{T.STEM}.xml"]
    lin, nl = T.rigid_limb_nonlinear(p, pose)
    np.testing.assert_allclose(lin, T.rigid_limb_gravity(p, pose), rtol=0, atol=1e-9 * np.abs(lin).max())
    gaps = [abs(T.settle(T.with_timestep(xml, W.MJCF_TIMESTEP / f), 1.0).twist[3] - nl[3]) for f in (1, 2)]
    assert gaps[1] < gaps[0] / 3


@pytest.mark.parametrize("conf", ["1", "2"])
def test_twin_springs_are_the_lumped_blocks(p, confs, conf):
    """The principal slide joints of the MJCF twin carry exactly K = C^-1 of the springs file, and their
    rest lengths are the actuator lengths of the pose."""
    pose = confs[conf]
    texts = T.files(p, pose)
    mm = mujoco.MjModel.from_xml_string(texts[f"{T.STEM}.xml"])
    kin = inverse_kinematics(p, pose)
    C = sum(spring_blocks(p, kin).values())[0]  # (3, 2, 2) on (p, y4), Eq. (18)
    for i in U.LIMBS:
        K = np.zeros((2, 2))
        rest = np.zeros(2)
        for n in (1, 2):
            j = mm.joint(f"limb{i}_k{n}")
            ax = mm.jnt_axis[j.id]  # (0, y, z) in the carriage axes; the block is on (z, y)
            v = np.array([ax[2], ax[1]])
            assert ax[0] == 0.0
            K += mm.jnt_stiffness[j.id] * np.outer(v, v)
            rest += mm.qpos_spring[mm.jnt_qposadr[j.id]] * v
        np.testing.assert_allclose(K, np.linalg.inv(C[i - 1]), rtol=1e-10)
        dq = inverse_kinematics(p, pose).q[0, i - 1] - inverse_kinematics(p, U.reference_pose(p)).q[0, i - 1]
        np.testing.assert_allclose(rest, [dq, 0.0], atol=1e-12)
    # the keyframe is the assembled mechanism at the pose
    md = mujoco.MjData(mm)
    mujoco.mj_resetDataKeyframe(mm, md, 0)
    mujoco.mj_forward(mm, md)
    paper = md.body(U.PAPER_FRAME)  # the tool in {R}: relative to the body paper_R of the z-up world
    np.testing.assert_allclose(T.paper_axes(mm, md).T @ (md.site(U.TOOL_FRAME).xpos - paper.xpos), pose, atol=1e-9)
    assert max(T.weld_violation(mm, md)) < 1e-9


def test_cli_with_springs_writes_seven_files_and_the_component_folder(tmp_path, capsys):
    assert main(["urdf", "--out", str(tmp_path), "--with-springs"]) == 0
    names = sorted(x.name for x in tmp_path.iterdir())
    assert names == sorted([U.URDF_NAME, U.CLOSURES_NAME, U.MJCF_NAME, f"{T.STEM}.urdf", f"{T.STEM}.closures.yaml",
                            f"{T.STEM}.springs.toml", f"{T.STEM}.xml", "spr3_component"])
    assert sorted(x.name for x in (tmp_path / "spr3_component").iterdir()) == sorted(
        f"spr3_component{s}" for s in (".urdf", ".closures.yaml", ".springs.toml"))
    assert f"{T.STEM}.springs.toml" in capsys.readouterr().out
    assert "name_virtual: [limb1_y4, limb2_y4, limb3_y4]" in (tmp_path / f"{T.STEM}.closures.yaml").read_text()


def test_cli_pose_without_springs_is_an_error(tmp_path, capsys):
    assert main(["urdf", "--out", str(tmp_path), "--pose", "0", "-0.2", "1.42"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spr3pin urdf: error:") and "--with-springs" in err
    assert not list(tmp_path.iterdir())


def test_cli_unreachable_springs_pose_writes_nothing(tmp_path, capsys):
    assert main(["urdf", "--out", str(tmp_path / "o"), "--with-springs", "--pose", "0", "-0.2", "9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spr3pin urdf: error:")
    assert not (tmp_path / "o").exists()

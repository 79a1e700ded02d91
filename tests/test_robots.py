"""spr3pin.load(name), load_mujoco(name), machines(): every shipped machine in Pinocchio with its defaults (a
RobotWrapper with a persistent data, loops closed at q0), the shipped spr3_lumped files are the generators',
and --robot NAME from any working directory."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import spr3pin
from spr3pin import robots
from spr3pin.closedloop.robot import Robot, closure_residual
from spr3pin.errors import InputError
from spr3pin.spr3.params import paper_params

from .generated import same_numbers
from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
NAMES = ["hybrid5", "spr3", "spr3_lumped", "stewart"]


def test_machines_lists_the_shipped_ones():
    assert spr3pin.machines() == NAMES
    for name in ("load", "load_mujoco", "machines", "Robot"):
        assert name in spr3pin.__all__ and name in dir(spr3pin)


@pytest.mark.parametrize("name", NAMES)
def test_load_by_name_is_a_robot_wrapper_with_its_loops_closed_at_q0(name):
    r = spr3pin.load(name)
    assert isinstance(r, pin.RobotWrapper) and isinstance(r, Robot) and r.name == name
    assert r.data is r.data  # one persistent data
    pin.framesForwardKinematics(r.model, r.data, r.q0)
    tool = "tip" if name == "hybrid5" else "tool"
    assert np.linalg.norm(r.data.oMf[r.model.getFrameId(tool)].translation) > 0.5  # read from the same data
    assert len(r.constraint_models) >= 2
    assert closure_residual(r.model, r.model.createData(), r.constraint_models, r.q0) < 1e-9
    assert r.collision_model.ngeoms > 0 and r.visual_model.ngeoms == r.collision_model.ngeoms
    assert np.linalg.norm(r.model.gravity.linear) == pytest.approx(9.81)
    assert r.q0.shape == (r.model.nq,)
    assert name in repr(r)


def test_tool_positions_are_the_reference_poses():
    """q0 puts the tool where each closures file says the reference configuration has it (in the base link's frame:
    the paper's {R} for hybrid5, the world for the Stewart platform)."""
    import yaml

    for name, tool in (("hybrid5", "tip"), ("stewart", "tool")):
        r = spr3pin.load(name)
        spec = yaml.safe_load((robots.machine_path(name) / f"{name}.closures.yaml").read_text(encoding="utf-8"))
        pin.framesForwardKinematics(r.model, r.data, r.q0)
        base = r.data.oMf[r.model.getFrameId("base")]
        np.testing.assert_allclose(base.actInv(r.data.oMf[r.model.getFrameId(tool)]).translation, spec["reference_pose"], atol=1e-9)


def test_old_keyword_usage_and_wrong_types():
    p = paper_params().replace(mass__m_P=100.0)
    a, b = spr3pin.load(params=p), spr3pin.load(p)
    assert pin.computeTotalMass(a.model) == pytest.approx(pin.computeTotalMass(b.model))
    assert pin.computeTotalMass(a.model) == pytest.approx(pin.computeTotalMass(spr3pin.load().model) - 44.5, rel=1e-12)
    with pytest.raises(InputError, match="params must be"):
        spr3pin.load(params={"mass": 1})
    with pytest.raises(InputError, match="no machine 'ur5'; the shipped machines are hybrid5, spr3, spr3_lumped, stewart"):
        spr3pin.load("ur5")
    with pytest.raises(InputError, match="no machine 3"):
        spr3pin.load(3)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="params are the 3-SPR's"):
        spr3pin.load("hybrid5", params=p)


def test_shipped_spr3_lumped_files_are_the_generators():
    """machines/spr3_lumped/ is what scripts/make_spr3_lumped.py (= `spr3pin urdf --with-springs`) writes, compared
    as numbers (tests/generated.py: the comparison of every generated file)."""
    texts = load_script("make_spr3_lumped").texts()
    assert sorted(texts) == sorted(p.name for p in robots.machine_path("spr3_lumped").glob("spr3_lumped.*")
                                   if p.suffix != ".srdf")
    for name, text in texts.items():
        path = robots.machine_path("spr3_lumped") / name
        msg = same_numbers(text, path.read_text(encoding="utf-8"), path)
        assert msg is None, msg


def test_machines_folder_is_the_package_data():
    assert (ROOT / "spr3pin" / "data" / "machines").resolve() == (ROOT / "machines").resolve()
    for name in NAMES:
        assert robots.machine_path(name).is_dir()


def test_load_mujoco():
    mujoco = pytest.importorskip("mujoco")
    for name in ("spr3", "spr3_lumped"):
        m = spr3pin.load_mujoco(name)
        assert isinstance(m, mujoco.MjModel) and m.neq > 0
    with pytest.raises(InputError, match="no MJCF twin of 'hybrid5'"):
        spr3pin.load_mujoco("hybrid5")


def test_robot_by_name_from_any_directory(tmp_path):
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    res = subprocess.run([sys.executable, "-m", "spr3pin", "deflect", "--robot", "stewart", "--pose", "0", "0", "0.95", "--json"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    assert '"robot": "stewart"' in res.stdout
    res = subprocess.run([sys.executable, "-m", "spr3pin", "deflect", "--robot", "spr3", "--pose", "0", "0", "1"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.startswith("spr3pin deflect: error: --robot spr3: the built-in 3-SPR is the default")


def test_mypy_sees_the_typed_loader(tmp_path):
    """``spr3pin.load`` is typed for a user's type checker (not Any): the lazy names are declared for it."""
    script = tmp_path / "user.py"
    script.write_text("import spr3pin\nreveal_type(spr3pin.load)\nreveal_type(spr3pin.machines())\n", encoding="utf-8")
    mypy = Path(sys.executable).with_name("mypy")
    if not mypy.exists():
        pytest.skip("mypy is not installed (the test extra)")
    res = subprocess.run([str(mypy), "--no-incremental", "--follow-imports=silent", str(script)], cwd=ROOT,
                         capture_output=True, text=True, timeout=600, env={"MYPYPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert "-> spr3pin.closedloop.robot.Robot" in res.stdout, res.stdout
    assert "Revealed type is \"list[str]\"" in res.stdout, res.stdout


def _make_srdf():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import make_srdf
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    return make_srdf


@pytest.mark.parametrize("name", NAMES)
def test_srdf_leaves_no_collision_at_q0(name):
    """load() applies NAME.srdf: every pair but the adjacent and touching-by-design ones is checked, none in
    collision at q0 (hpp-fcl/coal of the pin wheel); without it, addAllCollisionPairs has pairs in collision."""
    from spr3pin.closedloop.collisions import colliding_links

    r = spr3pin.load(name)
    assert robots.srdf_path(name).read_text(encoding="utf-8") == _make_srdf().text(name)
    raw = pin.buildGeomFromUrdf(r.model, str(robots.machine_path(name) / f"{name}.urdf"), pin.GeometryType.COLLISION)
    raw.addAllCollisionPairs()
    assert colliding_links(r.model, raw, r.q0)  # what the SRDF is for
    checked = len(r.collision_model.collisionPairs)
    assert 0.5 * len(raw.collisionPairs) < checked < len(raw.collisionPairs)
    gdata = pin.GeometryData(r.collision_model)
    assert not pin.computeCollisions(r.model, r.data, r.collision_model, gdata, r.q0, False)
    assert sum(res.isCollision() for res in gdata.collisionResults) == 0
    # the same through Pinocchio's own calls, as a user would
    geom = pin.buildGeomFromUrdf(r.model, str(robots.machine_path(name) / f"{name}.urdf"), pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(r.model, geom, str(robots.srdf_path(name)))
    assert len(geom.collisionPairs) == checked
    assert colliding_links(r.model, geom, r.q0) == []


def test_collisions_are_still_seen_off_q0():
    """The checked pairs are live: some single joint of the 3-SPR moved by 1.5 (rad or m) from q0 (loops left open)
    brings a checked pair into collision."""
    from spr3pin.closedloop.collisions import colliding_links

    r = spr3pin.load("spr3")
    hits = []
    for j in range(1, r.model.njoints):
        q = r.q0.copy()
        q[r.model.joints[j].idx_q] += 1.5
        hits.append(bool(colliding_links(r.model, r.collision_model, q)))
    assert any(hits)

"""A machine from files (closedloop.description, closedloop.machine): the 3-SPR from its own files against
the built-in lumped route, a beam against its closed form, the assembly, the file errors."""

from __future__ import annotations

import numpy as np
import pytest

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.errors import InputError
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3 import machine_files as spr3_files
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.dispatch import pinocchio_deflect

from ..strategies import WORKSPACE


def rel(a, b):
    return np.abs(np.asarray(a) - b).max() / np.abs(b).max()


@pytest.fixture(scope="module")
def spr3_machine(tmp_path_factory):
    d = tmp_path_factory.mktemp("spr3")
    spr3_files.write(paper_params(), d)
    return cd.load(d)


def test_spr3_from_files_equals_the_lumped_route(spr3_machine):
    """Issue 15 step 2: the 3-SPR from its files gives the built-in lumped route's results to 1e-10."""
    poses = np.vstack([[0.0, -0.2, 1.42], random_workspace_poses(WORKSPACE, 6, 3)])
    ref = pinocchio_deflect(paper_params(), poses, CUTTING_WRENCH, springs="lumped")
    for k, pose in enumerate(poses):
        d = mm.deflect(spr3_machine, mm.as_pose(pose), CUTTING_WRENCH)
        assert np.abs(d.placement[:3, 3] - pose).max() < 1e-12
        assert rel(d.compliance, ref.compliance[k]) < 1e-10
        assert rel(d.parts["external"], ref.parts["external"][k]) < 1e-10
        assert rel(d.parts["gravity/platform"], ref.parts["gravity_platform"][k]) < 1e-10
        gl = ref.parts["gravity_limbs_lumped"][k] + ref.parts["gravity_limbs_distributed"][k]
        assert rel(d.parts["gravity/limbs"], gl) < 1e-10
        assert rel(d.parts["gravity"], ref.gravity[k]) < 1e-10
        assert np.abs(d.parts["gravity/other"]).max() < 1e-12 * np.abs(ref.gravity[k]).max()
        for g, parts in ref.group_parts.items():
            assert rel(d.group_shares[g]["external"], parts["external"][k]) < 1e-10
            grav = parts["gravity_platform"][k] + parts["gravity_limbs_lumped"][k] + parts["gravity_limbs_distributed"][k]
            assert rel(d.group_shares[g]["gravity"], grav) < 1e-10, g
        shares = sum(s["total"] for s in d.group_shares.values())
        assert rel(shares, d.parts["total"]) < 1e-12


CANTILEVER = """<robot name="beam">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
{links}
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="s{n}"/><child link="tip"/><origin xyz="{half} 0 0"/></joint>
</robot>
"""


def cantilever(tmp_path, n: int, length: float, EI: float, EA: float):
    """A beam along x of n segments clamped at the base: revolute bending joints about y at the segment
    midpoints and axial prismatic joints along x, tool frame at the tip."""
    seg = length / n
    parts = []
    for k in range(1, n + 1):
        parent = "base" if k == 1 else f"s{k - 1}"
        x = seg / 2 if k == 1 else seg
        parts.append(f'  <link name="a{k}"><inertial><mass value="1e-3"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        parts.append(f'  <link name="s{k}"><inertial><mass value="1e-3"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        parts.append(f'  <joint name="b{k}" type="revolute"><parent link="{parent}"/><child link="a{k}"/><origin xyz="{x} 0 0"/>'
                     '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
        parts.append(f'  <joint name="x{k}" type="prismatic"><parent link="a{k}"/><child link="s{k}"/>'
                     '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    (tmp_path / "beam.urdf").write_text(CANTILEVER.format(links="\n".join(parts), n=n, half=seg / 2))
    (tmp_path / "beam.closures.yaml").write_text("closed_loop: []\ntype: []\nname_mot: []\ntool_frame: tip\ngravity: [0, 0, 0]\n")
    names = lambda p: "[" + ", ".join(f'"{p}{k}"' for k in range(1, n + 1)) + "]"
    (tmp_path / "beam.springs.toml").write_text(
        f'[[beam]]\nname = "beam"\nlength = {length}\nbending = {names("b")}\nEI = {EI}\naxial = {names("x")}\nEA = {EA}\n')
    return cd.load(tmp_path)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_beam_as_segment_chain(tmp_path, n):
    """Midpoint springs EI/l, EA/l: tip deflection P L^3 / (3 EI) (1 - 1/(4 N^2)), axial F L / EA exactly."""
    L, EI, EA = 1.2, 3.0e4, 2.0e8
    m = cantilever(tmp_path, n, L, EI, EA)
    d = mm.deflect(m, q=np.zeros(m.model.nq), wrench=[10.0, 0.0, -100.0, 0, 0, 0])
    assert np.isclose(d.parts["external"][2], -100 * L**3 / (3 * EI) * (1 - 1 / (4 * n**2)), rtol=1e-10, atol=0)
    assert np.isclose(d.parts["external"][0], 10 * L / EA, rtol=1e-10, atol=0)
    assert np.isclose(d.compliance[4, 4], L / EI, rtol=1e-10)  # rotation per moment about y: sum of l / EI
    assert set(d.group_shares) == {"beam"}


def test_assembly_continuation_and_axis(spr3_machine):
    m = spr3_machine
    target = np.array([0.7, -0.25, 1.31])
    q = mm.assemble(m, mm.as_pose(target))
    assert np.abs(mm.tool_placement(m, q).translation - target).max() < 1e-12
    a = mm.tool_placement(m, q).rotation @ m.tool_axis
    # the 3-SPR has three freedoms: asking for the axis it already has at that position is consistent
    q2 = mm.assemble(m, mm.as_pose(target, a))
    assert np.abs(q2 - q).max() < 1e-9


@pytest.mark.parametrize("pos, axis", [([0, 0], None), ([0, 0, np.nan], None), ([0, 0, 1], [0, 0, 0])])
def test_bad_poses(pos, axis):
    with pytest.raises(InputError):
        mm.as_pose(pos, axis)


def test_axis_task_jacobian_against_finite_differences(spr3_machine):
    """assembly.axis_task: d(R a)/dv = -[R a]x J_omega, checked by central differences."""
    import pinocchio as pin

    from spr3pin.closedloop.assembly import axis_task

    m = spr3_machine
    rng = np.random.default_rng(1)
    q = pin.integrate(m.model, pin.neutral(m.model), 0.05 * rng.normal(size=m.nv))
    axis = (np.array([0.2, -0.3, 0.9]), np.array([0.0, 0.0, 1.0]))

    def res(qq):
        pin.computeJointJacobians(m.model, m.data, qq)
        pin.updateFramePlacements(m.model, m.data)
        return axis_task(m.model, m.data, m.tool_id, axis)

    _, J = res(q)
    h = 1e-6
    fd = np.stack([(res(pin.integrate(m.model, q, h * e))[0] - res(pin.integrate(m.model, q, -h * e))[0]) / (2 * h)
                   for e in np.eye(m.nv)], axis=1)
    assert np.abs(fd - J).max() < 1e-8


def test_yaml_springs_file_reads_as_the_toml_one(spr3_machine, tmp_path):
    import shutil

    import tomllib
    import yaml

    for k in ("urdf", "closures"):
        shutil.copy(spr3_machine.files[k], tmp_path / spr3_machine.files[k].name)
    doc = tomllib.loads(spr3_machine.files["springs"].read_text())
    (tmp_path / "spr3_lumped.springs.yaml").write_text(yaml.safe_dump(doc))
    m = cd.load(tmp_path)
    pose = mm.as_pose([0.2, -0.5, 1.4])
    a, b = mm.deflect(m, pose, CUTTING_WRENCH), mm.deflect(spr3_machine, pose, CUTTING_WRENCH)
    assert np.array_equal(a.compliance, b.compliance) and np.array_equal(a.parts["total"], b.parts["total"])


def test_map_needs_a_workspace(tmp_path):
    from spr3pin.studies.machine_map import machine_map

    m = cantilever(tmp_path, 2, 1.0, 1e4, 1e8)
    with pytest.raises(InputError, match="workspace: missing"):
        machine_map(m, 3)

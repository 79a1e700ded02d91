"""A machine of one revolute joint j about y at height 0.5 m, an arm of 0.3 m to the tool frame ``tip``, a
point-like mass M at the arm's end and a spring of stiffness K on j: the smallest machine from files
(nv = 1: Pinocchio returns its Jacobians as (6,) arrays), with the closed form of its gravity sag,
dtheta_y = M g L / K about +y for gravity -z (the arm along +x), dz = -L dtheta_y."""

from __future__ import annotations

from pathlib import Path

L, M, K, HEIGHT = 0.3, 2.0, 1.0e5, 0.5


def write(folder: Path, *, held: bool = False) -> Path:
    """The files in ``folder``; ``held``: j in name_virtual (the machine then has no free joint) instead of
    actuated."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "post.urdf").write_text(
        '<robot name="post"><link name="base"/>'
        f'<link name="a"><inertial><origin xyz="{L} 0 0"/><mass value="{M}"/>'
        '<inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/></inertial></link><link name="tip"/>'
        f'<joint name="j" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 {HEIGHT}"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        f'<joint name="t" type="fixed"><parent link="a"/><child link="tip"/><origin xyz="{L} 0 0"/></joint></robot>')
    joints = "name_mot: []\nname_virtual: [j]\n" if held else "name_mot: [j]\n"
    (folder / "post.closures.yaml").write_text(f"closed_loop: []\ntype: []\n{joints}tool_frame: tip\ngravity: [0, 0, -9.81]\n")
    (folder / "post.springs.toml").write_text(f'[[spring]]\nname = "j"\njoints = ["j"]\nkind = "stiffness"\nmatrix = [[{K}]]\n')
    return folder

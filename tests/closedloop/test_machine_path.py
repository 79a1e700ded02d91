"""The batched statics of a machine from files (closedloop.machine_path, issue 20 item 3): every field of every
pose equal to the one-pose statics as they were (tests/closedloop/reference_machine.py) to 1e-10, on hybrid5,
the 3-SPR's files and a beam of stiffness blocks; the one-pose deflect is the batched call with N = 1."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.closedloop.machine_path import CHUNK, MAX_JOINT_STEP, assemble_path, deflect_path
from spr3pin.errors import InputError
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3 import machine_files as spr3_files
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params

from ..strategies import WORKSPACE
from .reference_machine import reference_deflect
from .test_description import cantilever

HYBRID = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"
TOL = 1e-10


@pytest.fixture(scope="module")
def hybrid():
    return cd.load(HYBRID)


@pytest.fixture(scope="module")
def spr3_machine(tmp_path_factory):
    d = tmp_path_factory.mktemp("spr3")
    spr3_files.write(paper_params(), d)
    return cd.load(d)


def hybrid_poses(m, n):
    ws = m.workspace
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = ws.centre + np.stack([0.5 * ws.radius * np.cos(t), 0.5 * ws.radius * np.sin(t), 0.4 * ws.height * np.sin(3 * t)], axis=1)
    return [mm.Pose(p, ws.tool_axis) for p in pts]


def assert_record_equal(d, ref):
    """Every field of a MachineDeflection against the reference dict: same keys, values to TOL relative to the
    record's scale of that quantity (twists and shares: the largest twist of any part; dq: the largest joint
    deflection; spring forces: the largest spring force), so that a part that is zero (gravity/other) is
    compared at the scale of the others, not of its rounding noise."""
    def close(a, b, scale, what):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape, what
        assert np.abs(a - b).max(initial=0.0) <= TOL * max(scale, 1e-300), (what, np.abs(a - b).max(), scale)

    for f in ("q", "placement", "compliance"):
        close(getattr(d, f), ref[f], np.abs(ref[f]).max(), f)
    assert list(d.parts) == list(ref["parts"])
    tw = max(np.abs(t).max() for t in ref["parts"].values())
    dqs = max(np.abs(v).max() for v in ref["dq"].values())
    fs = max(np.abs(v).max() for f in ref["spring_forces"].values() for v in f.values())
    for p, t in ref["parts"].items():
        close(d.parts[p], t, tw, f"parts {p}")
        close(d.dq[p], ref["dq"][p], dqs, f"dq {p}")
        assert list(d.spring_forces[p]) == list(ref["spring_forces"][p])
        for b, v in ref["spring_forces"][p].items():
            close(d.spring_forces[p][b], v, fs, f"spring force {p} {b}")
    for kind in ("block_shares", "group_shares"):
        got, want = getattr(d, kind), ref[kind]
        assert list(got) == list(want), kind
        for name, parts in want.items():
            assert list(got[name]) == list(parts), (kind, name)
            for p, v in parts.items():
                close(got[name][p], v, tw, f"{kind} {name} {p}")


def test_hybrid5_path_equals_the_one_pose_statics(hybrid):
    poses = hybrid_poses(hybrid, 9)
    qs = assemble_path(hybrid, poses)
    path = deflect_path(hybrid, wrench=CUTTING_WRENCH, qs=qs)
    assert len(path) == len(poses)
    for i, q in enumerate(qs):
        assert_record_equal(path[i], reference_deflect(hybrid, q, CUTTING_WRENCH))
        assert np.abs(path.placement[i, :3, 3] - poses[i].position).max() < 1e-11


def one_pose_fields(m, pose, wrench):
    one = mm.deflect(m, pose, wrench)
    return {f: getattr(one, f) for f in ("q", "placement", "compliance", "parts", "block_shares", "group_shares", "dq", "spring_forces")}


@pytest.mark.parametrize("n", [5, 40])
def test_hybrid5_path_from_poses_and_the_one_pose_command(hybrid, n):
    """deflect_path assembles each pose from its neighbour (40 poses on a circle: warm starts; 5: the neighbours
    are far, so each pose is assembled as a single pose). Where the one-pose command (assembled from the
    reference configuration) reaches the same configuration, the records are equal to 1e-10; where not, it is
    the A/C head's other branch for the same tool axis (C + pi, -A), which the path does not jump to."""
    poses = hybrid_poses(hybrid, n)
    path = deflect_path(hybrid, poses, CUTTING_WRENCH)
    ic, ia = (int(hybrid.model.idx_qs[hybrid.model.getJointId(j)]) for j in ("head_c", "head_a"))
    same = 0
    for i, pose in enumerate(poses):
        ref = one_pose_fields(hybrid, pose, CUTTING_WRENCH)
        if np.abs(ref["q"] - path.q[i]).max() < 1e-9:
            assert_record_equal(path[i], ref)
            same += 1
        else:
            assert np.isclose(abs((ref["q"][ic] - path.q[i][ic]) % (2 * np.pi)), np.pi) and np.isclose(ref["q"][ia], -path.q[i][ia])
        assert np.abs(path.placement[i, :3, 3] - pose.position).max() < 1e-11
    assert same > 0  # (17 of the 40, all of the 5: the one-pose command changes branch along the circle)
    if n == 40:  # the path is continuous: no joint jumps between neighbours
        step = np.diff(path.q, axis=0)
        assert np.abs((step + np.pi) % (2 * np.pi) - np.pi).max() < MAX_JOINT_STEP  # angles modulo 2 pi


def test_spr3_files_path_equals_the_one_pose_command(spr3_machine):
    """The 3-SPR's configuration is unique at a position: every record is the one-pose command's."""
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    pts = np.stack([0.3 * np.cos(t), -0.2 + 0.3 * np.sin(t), 1.35 + 0.05 * np.sin(2 * t)], axis=1)
    poses = [mm.as_pose(p) for p in pts]
    path = deflect_path(spr3_machine, poses, CUTTING_WRENCH)
    for i, pose in enumerate(poses):
        assert_record_equal(path[i], one_pose_fields(spr3_machine, pose, CUTTING_WRENCH))


def test_spr3_files_path_equals_the_one_pose_statics(spr3_machine):
    m = spr3_machine
    pts = np.vstack([[0.0, -0.2, 1.42], random_workspace_poses(WORKSPACE, 6, 5)])
    qs = assemble_path(m, [mm.as_pose(p) for p in pts])
    path = deflect_path(m, wrench=CUTTING_WRENCH, qs=qs, gravity=0.7)
    for i, q in enumerate(qs):
        assert_record_equal(path[i], reference_deflect(m, q, CUTTING_WRENCH, gravity=0.7))


def test_beam_stiffness_blocks_equal_the_one_pose_statics(tmp_path):
    m = cantilever(tmp_path, 3, 1.2, 3.0e4, 2.0e8)
    rng = np.random.default_rng(3)
    qs = rng.uniform(-0.05, 0.05, (4, m.model.nq))
    path = deflect_path(m, wrench=[10.0, 2.0, -100.0, 1.0, 0.5, 0.2], qs=qs)
    for i, q in enumerate(qs):
        assert_record_equal(path[i], reference_deflect(m, q, [10.0, 2.0, -100.0, 1.0, 0.5, 0.2]))


def test_one_pose_deflect_is_the_batched_call(hybrid):
    pose = hybrid_poses(hybrid, 3)[1]
    q = mm.assemble(hybrid, pose)
    one, path = mm.deflect(hybrid, q=q, wrench=CUTTING_WRENCH), deflect_path(hybrid, wrench=CUTTING_WRENCH, qs=q[None])
    assert np.array_equal(one.compliance, path.compliance[0])
    assert all(np.array_equal(one.parts[k], path.parts[k][0]) for k in one.parts)


def test_chunks_give_the_same_records(spr3_machine):
    """A path longer than one chunk of the batched statics: the records do not depend on the chunking."""
    m = spr3_machine
    qs = assemble_path(m, [mm.as_pose([0.0, -0.2, 1.42])])
    many = np.repeat(qs, CHUNK + 3, axis=0)
    path = deflect_path(m, wrench=CUTTING_WRENCH, qs=many)
    assert len(path) == CHUNK + 3
    one = deflect_path(m, wrench=CUTTING_WRENCH, qs=qs)
    for i in (0, CHUNK - 1, CHUNK, CHUNK + 2):
        assert np.abs(path.parts["total"][i] - one.parts["total"][0]).max() <= 1e-14 * np.abs(one.parts["total"]).max()


def test_bad_inputs(hybrid):
    with pytest.raises(InputError, match="wrench"):
        deflect_path(hybrid, wrench=[1.0, 2.0], qs=np.zeros((1, hybrid.model.nq)))
    with pytest.raises(InputError, match="configurations"):
        deflect_path(hybrid, qs=np.zeros((2, 3)))
    with pytest.raises(InputError, match="pose or a configuration"):
        deflect_path(hybrid)


def test_a_block_that_turns_indefinite_on_the_path_is_named(tmp_path):
    """A polynomial block checked over the batch (not per pose): the error names the block and the pose."""
    m = cantilever(tmp_path, 1, 1.0, 1.0e4, 1.0e8)
    (tmp_path / "beam.springs.toml").write_text(
        '[[spring]]\nname = "soft"\njoints = ["b1"]\nkind = "stiffness"\n'
        '[[spring.term]]\ngroup = "g"\nvariable = "b1"\ncoefficients = [[[1.0]], [[-10.0]]]\n'
        '[[spring]]\nname = "axial"\njoints = ["x1"]\nkind = "stiffness"\nmatrix = [[1e8]]\n')
    m = cd.load(tmp_path)
    qs = np.array([[0.0, 0.0], [0.5, 0.0]])
    with pytest.raises(InputError, match=r"spring 'soft': matrix is not positive semi-definite at pose 2"):
        deflect_path(m, qs=qs)


def test_rigid_directions_of_compliance_blocks_equal_the_one_pose_statics(tmp_path):
    """Compliance blocks with a zero eigenvalue (a rigid direction, a constraint row with its reaction in the
    spring force) and a gravity rest in the compliant direction, over several configurations."""
    cantilever(tmp_path, 2, 1.0, 1.0e4, 1.0e8)
    c, s = np.cos(0.5), np.sin(0.5)
    C1 = 1e-4 * np.outer([c, s], [c, s])  # rigid along (-s, c)
    (tmp_path / "beam.closures.yaml").write_text("closed_loop: []\ntype: []\nname_mot: []\ntool_frame: tip\ngravity: [0, 0, -9.81]\n")
    (tmp_path / "beam.springs.toml").write_text(
        '[loads.groups]\nfirst = ["b1", "x1"]\n'
        f'[[spring]]\nname = "seg1"\njoints = ["b1", "x1"]\n[[spring.term]]\ngroup = "g1"\nmatrix = {C1.tolist()}\n'
        f'[[spring.term]]\ngroup = "sag"\nload = "first"\nalong = "x1"\ngravity_rest = [[{c * 1e-6}, {s * 1e-6}]]\n'
        '[[spring]]\nname = "seg2"\njoints = ["b2", "x2"]\n[[spring.term]]\ngroup = "g2"\nvariable = "x2"\n'
        'coefficients = [[[2e-4, 1e-9], [1e-9, 1e-8]], [[1e-5, 0.0], [0.0, 0.0]]]\n')
    m = cd.load(tmp_path)
    qs = np.random.default_rng(5).uniform(-0.1, 0.1, (3, m.model.nq))
    W = [3.0, 1.0, -20.0, 0.5, 0.2, 0.1]
    path = deflect_path(m, wrench=W, qs=qs)
    for i, q in enumerate(qs):
        ref = reference_deflect(m, q, W)
        assert_record_equal(path[i], ref)
        assert np.abs(ref["spring_forces"]["total"]["seg1"]).max() > 0


def test_null_spaces_are_the_svd_kernels():
    """statics_batch.null_spaces: orthonormal bases of ker Jc, the subspace of the SVD's, grouped by rank; a
    configuration whose closures lose rank (a repeated row) gets the SVD's larger kernel."""
    from spr3pin.closedloop.statics_batch import null_space_ranks, null_spaces

    rng = np.random.default_rng(7)
    Jc = rng.standard_normal((5, 4, 9))
    Jc[3, 3] = Jc[3, 0]  # rank 3
    groups = null_spaces(Jc)
    seen = np.concatenate([ix for ix, _ in groups])
    assert sorted(seen.tolist()) == list(range(5))
    for ix, Z in groups:
        ranks, Vt = null_space_ranks(Jc[ix])
        for j, i in enumerate(ix):
            z = Z[j]
            assert np.abs(z.T @ z - np.eye(z.shape[1])).max() < 1e-12 and np.abs(Jc[i] @ z).max() < 1e-12
            zs = Vt[j, ranks[j]:].T
            assert z.shape == zs.shape == (9, 9 - (3 if i == 3 else 4))
            assert np.abs(z @ z.T - zs @ zs.T).max() < 1e-12  # the same projector: the same subspace


@pytest.mark.parametrize("orientation", ["rpy", "none"])
def test_stewart_path_equals_the_one_pose_command(orientation):
    """The 6-UPS platform machines/stewart along a path of full poses (position + rpy) and of positions only
    (the orientation held at the reference: resolved the same from any start): every record is the one-pose
    command's to 1e-10, and the statics the reference's."""
    m = cd.load(Path(__file__).resolve().parents[2] / "machines" / "stewart")
    t = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    pts = np.stack([0.05 * np.cos(t), 0.05 * np.sin(t), 0.85 + 0.02 * np.sin(2 * t)], axis=1)
    rpy = np.stack([0.03 * np.sin(t), 0.02 * np.cos(t), 0.05 * np.sin(t)], axis=1)
    poses = [mm.as_pose(p, rpy=r if orientation == "rpy" else None) for p, r in zip(pts, rpy)]
    path = deflect_path(m, poses, CUTTING_WRENCH)
    for i, pose in enumerate(poses):
        assert_record_equal(path[i], one_pose_fields(m, pose, CUTTING_WRENCH))
        assert_record_equal(path[i], reference_deflect(m, path.q[i], CUTTING_WRENCH))
        assert path.resolved[i] == mm.deflect(m, pose).resolved


@pytest.mark.parametrize("kind", ["hybrid5 axis", "stewart rpy", "stewart position", "spr3 position"])
def test_warm_assembly_is_the_gauss_newton_of_assemble_pose(hybrid, spr3_machine, kind):
    """assemble_near (the tool path's warm start) gives assemble_pose's configuration from the same start, to
    rounding (the same iterates; the step by LU with a condition estimate instead of the SVD's check), on a tool
    axis (hybrid5), a full orientation and the orientation held at the reference (the 6-UPS platform machines/stewart), a position
    (the 3-SPR); from a distant start, None (assemble_pose's line search would halve a step) or again its q."""
    if kind.startswith("hybrid5"):
        m, poses = hybrid, hybrid_poses(hybrid, 6)
    elif kind.startswith("spr3"):
        m = spr3_machine
        t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
        poses = [mm.as_pose(p) for p in np.stack([0.3 * np.cos(t), -0.2 + 0.3 * np.sin(t), 1.35 + 0.05 * np.sin(2 * t)], axis=1)]
    else:
        m = cd.load(Path(__file__).resolve().parents[2] / "machines" / "stewart")
        t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
        pts = np.stack([0.05 * np.cos(t), 0.05 * np.sin(t), 0.85 + 0.02 * np.sin(2 * t)], axis=1)
        rpy = np.stack([0.03 * np.sin(t), 0.02 * np.cos(t), 0.05 * np.sin(t)], axis=1)
        poses = [mm.as_pose(p, rpy=r if kind.endswith("rpy") else None) for p, r in zip(pts, rpy)]
    taken = 0
    for a, b in pairwise(poses):
        start = mm.assemble(m, a)
        near = mm.assemble_near(m, b, start)
        ref = mm.assemble_pose(m, b, q0=start)
        if near is not None:
            taken += 1
            assert np.abs(near.q - ref.q).max() < 1e-13 and near.resolved == ref.resolved
    assert taken >= 3
    far = mm.assemble_near(m, poses[0], pin_neutral_far(m))
    assert far is None or np.abs(far.q - mm.assemble_pose(m, poses[0], q0=pin_neutral_far(m)).q).max() < 1e-13


def pin_neutral_far(m):
    """A start far from every pose (each joint 0.4 from zero): Newton from there needs the line search or more."""
    return np.full(m.model.nq, 0.4)


def test_lu_step_is_the_min_norm_step():
    """lu_step = min_norm_step to rounding on a well-conditioned square system; on a singular one it is
    min_norm_step itself (the SVD's minimum-norm step), never an LU solution."""
    from spr3pin.closedloop.assembly import RCOND, lu_step, min_norm_step

    rng = np.random.default_rng(5)
    A, b = rng.standard_normal((12, 12)), rng.standard_normal(12)
    assert np.abs(lu_step(A, b, RCOND) - min_norm_step(A, b, RCOND)).max() < 1e-12 * np.abs(min_norm_step(A, b, RCOND)).max()
    S = A.copy()
    S[:, 3] = S[:, 4] + 1e-14 * S[:, 5]  # numerically singular
    assert np.array_equal(lu_step(S, b, RCOND), min_norm_step(S, b, RCOND))
    R = rng.standard_normal((8, 12))  # not square
    assert np.array_equal(lu_step(R, b[:8], RCOND), min_norm_step(R, b[:8], RCOND))


def machine_and_poses(kind, hybrid, spr3_machine):
    """(machine, poses) of the kinds of test_warm_assembly_is_the_gauss_newton_of_assemble_pose."""
    if kind.startswith("hybrid5"):
        return hybrid, hybrid_poses(hybrid, 6)
    t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    if kind.startswith("spr3"):
        pts = np.stack([0.3 * np.cos(t), -0.2 + 0.3 * np.sin(t), 1.35 + 0.05 * np.sin(2 * t)], axis=1)
        return spr3_machine, [mm.as_pose(p) for p in pts]
    m = cd.load(Path(__file__).resolve().parents[2] / "machines" / "stewart")
    pts = np.stack([0.05 * np.cos(t), 0.05 * np.sin(t), 0.85 + 0.02 * np.sin(2 * t)], axis=1)
    rpy = np.stack([0.03 * np.sin(t), 0.02 * np.cos(t), 0.05 * np.sin(t)], axis=1)
    return m, [mm.as_pose(p, rpy=r if kind.endswith("rpy") else None) for p, r in zip(pts, rpy)]


@pytest.mark.parametrize("kind", ["hybrid5 axis", "stewart rpy", "stewart position", "spr3 position"])
def test_batched_assembly_is_assemble_near(hybrid, spr3_machine, kind):
    """assemble_near_batch gives, for each pose, assemble_near's configuration and resolution from the start
    moved by the previous pose's correction (its configuration minus its start), else from the start itself
    (the same solution: to 1e-10, the Newton's tolerance 1e-12 on the residual), and None where both give None;
    the kinematics it hands over at the converged q are those computed there. Starts: the neighbours'
    configurations, and a start far from its pose (0.4 on every joint)."""
    from spr3pin.closedloop.machine_path import kinematics

    m, poses = machine_and_poses(kind, hybrid, spr3_machine)
    starts = np.array([mm.assemble(m, a) for a in poses[:-1]] + [pin_neutral_far(m)])
    poses = poses[1:] + [poses[0]]
    seen = {}
    batch = mm.assemble_near_batch(m, poses, starts, lambda i, q: seen.setdefault(i, np.array(m.data.J)))
    taken, corr = 0, None
    for i, (pose, start, got) in enumerate(zip(poses, starts, batch)):
        ref = None if corr is None else mm.assemble_near(m, pose, start + corr)
        ref = mm.assemble_near(m, pose, start) if ref is None else ref
        assert (got is None) == (ref is None), i
        if got is not None:
            taken += 1
            assert np.abs(got.q - ref.q).max() < 1e-10 and got.resolved == ref.resolved
            assert np.abs(seen[i] - kinematics(m, got.q[None]).J[0]).max() < 1e-12
            corr = ref.q - start
    assert taken >= 3
    alone = mm.assemble_near_batch(m, poses[-1:], starts[-1:])  # the far start without a predecessor: as assemble_near
    assert (alone[0] is None) == (mm.assemble_near(m, poses[-1], starts[-1]) is None)


@pytest.mark.parametrize("kind", ["hybrid5 axis", "stewart rpy", "spr3 position"])
def test_a_path_from_given_starts_is_the_path(hybrid, spr3_machine, kind):
    """deflect_path(starts=...) (each pose's Newton from a given start, e.g. a closed-form inverse kinematics)
    gives the warm-started path's records to 1e-10, from starts near the poses (their configurations moved by
    1e-4) and from starts that fail (far from them: each pose then assembled as without); a start of the wrong
    shape is an InputError."""
    m, poses = machine_and_poses(kind, hybrid, spr3_machine)
    ref = deflect_path(m, poses, CUTTING_WRENCH)
    near = ref.q + 1e-4 * np.cos(np.arange(m.model.nq))
    for starts in (near, np.tile(pin_neutral_far(m), (len(poses), 1))):
        path = deflect_path(m, poses, CUTTING_WRENCH, starts=starts)
        for i in range(len(poses)):
            assert_record_equal(path[i], {f: getattr(ref[i], f) for f in ("q", "placement", "compliance", "parts", "block_shares",
                                                                        "group_shares", "dq", "spring_forces")})
            assert path.resolved[i] == ref.resolved[i]
        assert np.array_equal(assemble_path(m, poses, starts=starts), path.q)
    with pytest.raises(InputError, match="starts"):
        deflect_path(m, poses, starts=near[:-1])


def test_reduced_load_is_the_wrench_of_the_same_work(spr3_machine):
    """A reduced part (the limbs' weight of the 3-SPR's files reduced to the tool): its wrench w does the work of
    tau on every motion the closures allow (Z^T (J_f^T w - tau) = 0, Z from the SVD), and its part, shares and
    dq are those of the statics under that wrench as an external load (deflect_path(wrench=w))."""
    from spr3pin.closedloop.machine_path import kinematics
    from spr3pin.closedloop.statics_batch import null_space_ranks

    m = spr3_machine
    t = np.linspace(0, 2 * np.pi, 5, endpoint=False)
    poses = [mm.as_pose(p) for p in np.stack([0.3 * np.cos(t), -0.2 + 0.3 * np.sin(t), 1.35 + 0.05 * np.sin(2 * t)], axis=1)]
    k = list(m.load_groups).index("limbs")
    path = deflect_path(m, poses, CUTTING_WRENCH, reduced=lambda kin: {"limbs reduced": -kin.g_groups[:, k]})
    w = path.wrenches["limbs reduced"]
    kin = kinematics(m, path.q)
    ranks, Vt = null_space_ranks(kin.Jc)
    for i in range(len(poses)):
        Z = Vt[i, ranks[i]:].T
        work = Z.T @ (kin.Jf[i].T @ w[i] + kin.g_groups[i, k])
        assert np.abs(work).max() < 1e-12 * np.abs(Z.T @ kin.g_groups[i, k]).max()
    ext = deflect_path(m, wrench=w, qs=path.q, gravity=0.0)
    scale = np.abs(ext.parts["external"]).max()
    assert np.abs(path.parts["limbs reduced"] - ext.parts["external"]).max() < TOL * scale
    for b in ext.block_shares:
        assert np.abs(path.block_shares[b]["limbs reduced"] - ext.block_shares[b]["external"]).max() < TOL * scale
    for g in ext.group_shares:
        assert np.abs(path.group_shares[g]["limbs reduced"] - ext.group_shares[g]["external"]).max() < TOL * scale
    assert np.abs(path.dq["limbs reduced"] - ext.dq["external"]).max() < TOL * np.abs(ext.dq["external"]).max()


@pytest.mark.parametrize("which", ["hybrid5", "spr3"])
def test_frame_rotations_are_pinocchios(hybrid, spr3_machine, which):
    """frame_rotations (the springs' frames by batched forward kinematics over the poses) = Pinocchio's oMf at
    each configuration, to 1e-14; and the joint-limit check of a batch (limits_batch) = within_limits."""
    import pinocchio as pin

    from spr3pin.closedloop.machine_path import frame_rotations

    m = hybrid if which == "hybrid5" else spr3_machine
    rng = np.random.default_rng(3)
    pin.seed(3)
    qs = np.array([pin.randomConfiguration(m.model, -np.ones(m.model.nq), np.ones(m.model.nq)) for _ in range(7)])
    rot = frame_rotations(m, qs)
    assert rot
    for i, q in enumerate(qs):
        pin.framesForwardKinematics(m.model, m.data, q)
        for f, R in rot.items():
            assert np.abs(R[i] - m.data.oMf[f].rotation).max() < 1e-14
    wide = qs + rng.uniform(-8, 8, qs.shape)
    Q, ok = mm.limits_batch(m, wide)
    for q, qb, good in zip(np.concatenate([wide, qs]), np.concatenate([Q, mm.limits_batch(m, qs)[0]]),
                           np.concatenate([ok, mm.limits_batch(m, qs)[1]])):
        try:
            q_ref = mm.within_limits(m, q, mm.as_pose(np.zeros(3)))
        except mm.ReachError:
            q_ref = None
        assert good == (q_ref is not None)
        assert q_ref is None or np.array_equal(q_ref, qb)

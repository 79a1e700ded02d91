"""The closed forms' fast twist parts (spr3pin.paper.fast): the compiled kernel (spr3pin.paper.kernel, numba,
optional) against the numpy reference (spr3pin.paper.closedform.deflect, spr3pin.paper.completed.deflect) to
1e-12, chunked against unchunked, the flagged poses' errors, and the public paths (registry, evaluate) against
the reference. The kernel's tests are skipped without numba; the rest run either way."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin import registry
from spr3pin.errors import InputError, ReachError
from spr3pin.paper import closedform, completed, fast
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.studies.workspace import cylinder_quadrature, evaluate, symmetry

from ..strategies import workspace_pose

needs_numba = pytest.mark.skipif(not fast.kernel_available(), reason="numba is not installed (pip install 'spr3pin[fast]')")
REFERENCE = {"paper": closedform.deflect, "completed": completed.deflect}
READINGS = [{}, {"readings__self_weight": "point"}, {"readings__self_weight": "none"}, {"readings__lbody_q_rule": "min"},
            {"readings__lbody_q_rule": "max"}, {"readings__s_joint_frames": "r4"}, {"readings__rho2_sign": "printed"},
            {"mass__l_L": 0.5}]
#: Round-off of the same equations in another order (the kernel: scalars, LU of J, no trigonometry), relative to
#: the largest part of the twist (measured ~4e-15; the completed model's beam-split term is a difference of two
#: sags, so relative to its own size it carries the reference's cancellation, ~4e-12).
TOL = 1e-12


def close(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert list(a) == list(b)
    scale = max(np.abs(v).max() for v in b.values())
    for k in b:
        assert np.abs(a[k] - b[k]).max() <= TOL * scale, k


@needs_numba
@pytest.mark.parametrize("model", ["paper", "completed"])
@pytest.mark.parametrize("reading", READINGS)
def test_kernel_is_the_reference(model: str, reading: dict) -> None:
    p = paper_params().replace(**reading)
    poses = random_workspace_poses(p.workspace, 500, 7)
    close(fast.parts(p, poses, CUTTING_WRENCH, model=model, kernel="numba"), REFERENCE[model](p, poses, CUTTING_WRENCH).parts)


@needs_numba
@pytest.mark.parametrize("model", ["paper", "completed"])
def test_kernel_wrenches_per_pose_and_none(model: str) -> None:
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 50, 3)
    w = np.random.default_rng(0).normal(size=(50, 6)) * [200, 200, 200, 20, 20, 20]
    close(fast.parts(p, poses, w, model=model, kernel="numba"), REFERENCE[model](p, poses, w).parts)
    close(fast.parts(p, poses, None, model=model, kernel="numba"), REFERENCE[model](p, poses, None).parts)
    one = fast.parts(p, poses[0], CUTTING_WRENCH, model=model, kernel="numba")
    assert one["external"].shape == (1, 6)


@needs_numba
@settings(max_examples=30, deadline=None)
@given(pose=workspace_pose(), scale=st.floats(0.5, 1.6))
def test_kernel_is_the_reference_anywhere(pose: np.ndarray, scale: float) -> None:
    """Poses of the workspace scaled about the origin (inside and well outside the task workspace)."""
    p = paper_params()
    r = pose * [scale, scale, 1.0]
    for model in ("paper", "completed"):
        try:
            ref = REFERENCE[model](p, r, CUTTING_WRENCH).parts
        except ReachError as exc:
            with pytest.raises(ReachError, match=str(exc).split("(")[0]):
                fast.parts(p, r, CUTTING_WRENCH, model=model, kernel="numba")
            continue
        close(fast.parts(p, r, CUTTING_WRENCH, model=model, kernel="numba"), ref)


@pytest.mark.parametrize("kernel", ["numpy", pytest.param("numba", marks=needs_numba)])
def test_chunked_is_unchunked(kernel: str) -> None:
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 301, 1)
    whole = fast.parts(p, poses, CUTTING_WRENCH, model="completed", chunk=10**6, kernel=kernel)
    parts = fast.parts(p, poses, CUTTING_WRENCH, model="completed", chunk=37, kernel=kernel)
    for k in whole:
        np.testing.assert_array_equal(parts[k], whole[k])
    if kernel == "numpy":  # the reference itself, chunked
        ref = completed.deflect(p, poses, CUTTING_WRENCH).parts
        for k in ref:
            np.testing.assert_allclose(whole[k], ref[k], rtol=0, atol=1e-15 * np.abs(ref[k]).max())


@pytest.mark.parametrize("kernel", ["numpy", pytest.param("numba", marks=needs_numba)])
def test_flagged_poses_raise_the_references_errors(kernel: str) -> None:
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 20, 2)
    bad = poses.copy()
    bad[13] = [0.0, 0.0, -1.0]  # behind the base
    with pytest.raises(ReachError) as ref:
        closedform.deflect(p, bad)
    with pytest.raises(ReachError) as got:
        fast.parts(p, bad, kernel=kernel)
    assert str(got.value) == str(ref.value)
    short = p.replace(compliance__L0=1.0)  # limbs shorter than L0 (Eq. 32)
    with pytest.raises(ReachError) as ref:
        closedform.deflect(short, poses)
    with pytest.raises(ReachError) as got:
        fast.parts(short, poses, kernel=kernel)
    assert str(got.value) == str(ref.value)
    with pytest.raises(InputError, match="wrench"):
        fast.parts(p, poses, np.zeros((3, 6)), kernel=kernel)


def test_kernel_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    p = paper_params()
    with pytest.raises(InputError, match="kernel must be"):
        fast.parts(p, [0.0, -0.2, 1.4], kernel="fortran")
    monkeypatch.setenv("SPR3PIN_KERNEL", "cuda")
    with pytest.raises(InputError, match="SPR3PIN_KERNEL"):
        fast.parts(p, [0.0, -0.2, 1.4])
    monkeypatch.setattr(fast, "_kernel_module", lambda: None)
    with pytest.raises(InputError, match=r"spr3pin\[fast\]"):
        fast.parts(p, [0.0, -0.2, 1.4], kernel="numba")
    with pytest.raises(InputError, match="no fast closed form"):
        fast.parts(p, [0.0, -0.2, 1.4], model="fe")


@pytest.mark.parametrize("model", ["paper", "completed"])
def test_public_paths_are_the_reference(model: str) -> None:
    """The registry's total and evaluate's parts (whatever kernel serves them) against the reference."""
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 400, 4)
    d = REFERENCE[model](p, poses, CUTTING_WRENCH)
    tot = registry.get_model(model)(p, poses, CUTTING_WRENCH)
    assert np.abs(tot - d.total).max() <= TOL * np.abs(d.total).max()
    close(evaluate(p, poses, CUTTING_WRENCH, model=model, chunk=64), d.parts)
    close(registry.get_parts(model)(p, poses, CUTTING_WRENCH), d.parts)


def test_symmetry_is_unchanged_by_the_fast_parts(monkeypatch: pytest.MonkeyPatch) -> None:
    p = paper_params()
    quad = cylinder_quadrature(p.workspace, 4)
    got = symmetry(p, quad)
    monkeypatch.setenv("SPR3PIN_KERNEL", "numpy")
    ref = symmetry(p, quad)
    for f in got:
        np.testing.assert_allclose(got[f].rms, ref[f].rms, rtol=1e-12)


@needs_numba
def test_kernel_with_an_asymmetric_s_joint_compliance() -> None:
    """The kernel's shortcut for exactly symmetric C_j is not taken for a matrix symmetric only to the
    parameter check's 1e-9."""
    p = paper_params()
    C = np.array(p.compliance.s_joint)
    C[0, 0, 1] *= 1 + 5e-10
    p = p.replace(compliance__s_joint=tuple(tuple(tuple(float(v) for v in r) for r in m) for m in C))
    assert fast.pack(p, "completed")[5][4] == 0
    poses = random_workspace_poses(p.workspace, 100, 9)
    close(fast.parts(p, poses, CUTTING_WRENCH, model="completed", kernel="numba"), completed.deflect(p, poses, CUTTING_WRENCH).parts)


@pytest.mark.parametrize("kernel", ["numpy", pytest.param("numba", marks=needs_numba)])
@pytest.mark.parametrize("model", ["paper", "completed"])
def test_total_is_the_sum_of_the_parts(kernel: str, model: str) -> None:
    """fast.total (the kernel sums in place) against the reference's total, in the same order: to round-off."""
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 200, 5)
    ref = REFERENCE[model](p, poses, CUTTING_WRENCH).total
    got = fast.total(p, poses, CUTTING_WRENCH, model=model, kernel=kernel)
    assert got.shape == ref.shape
    assert np.abs(got - ref).max() <= TOL * np.abs(ref).max()
    if kernel == "numpy":
        np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize("kernel", ["numpy", pytest.param("numba", marks=needs_numba)])
def test_parts_into_a_block(kernel: str) -> None:
    """``out=``: the parts written into one (N, P, 6) block (what evaluate uses), the same values as without."""
    p = paper_params()
    poses = random_workspace_poses(p.workspace, 30, 8)
    block = np.empty((30, len(fast.part_names("completed")), 6))
    got = fast.parts(p, poses, CUTTING_WRENCH, model="completed", kernel=kernel, out=block)
    ref = fast.parts(p, poses, CUTTING_WRENCH, model="completed", kernel=kernel)
    for j, k in enumerate(fast.part_names("completed")):
        np.testing.assert_array_equal(got[k], ref[k])
        np.testing.assert_array_equal(block[:, j], ref[k])
    with pytest.raises(InputError, match="out must be"):
        fast.parts(p, poses, CUTTING_WRENCH, model="paper", kernel=kernel, out=block)

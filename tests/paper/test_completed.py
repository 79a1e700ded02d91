"""The completed closed form (spr3pin.paper.completed): the paper's Eqs. (9)-(34) plus the three named terms of
docs/fe.md, batched. Held against the FE frame (OpenSees) per load case, against the per-pose oracle of the
terms (spr3pin.fe.opensees.named_differences, which reads the beam's section from the FE frame it builds: no
OpenSees needed for that), and for its own decomposition and batching."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.fe import opensees as fe
from spr3pin.paper import closedform as paper
from spr3pin.paper import completed
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.paper.reproduce import configurations
from spr3pin.spr3.components import GROUPS
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.twists import PARTS

from ..strategies import workspace_pose

needs_fe = pytest.mark.skipif(
    not fe.fe_available(),
    reason="OpenSeesPy is not installed (pip install 'spr3pin[fe]'; on Debian also apt-get install libblas3 liblapack3)",
)

#: The issue's bound: max |completed - FE| / max |FE| per load case (measured: ~2e-10, the FE's round-off).
FE_TOL = 1e-6
#: Round-off of the same arithmetic done two ways (batched here, per pose in spr3pin.fe).
ROUNDOFF = 1e-12


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


def fe_poses(params, n: int = 20) -> np.ndarray:
    conf = configurations(params)
    return np.vstack([conf["1"], conf["2"], random_workspace_poses(params.workspace, n, seed=11)])


@needs_fe
@pytest.mark.parametrize("self_weight", ["uniform", "point"])
def test_completed_equals_the_fe_frame_per_load_case(params, self_weight):
    """Configurations (1), (2) and 20 random workspace poses; the cutting wrench, the platform's weight and
    the limbs' weight separately, each to <= 1e-6 of its largest component (in fact the FE's round-off)."""
    p = params.replace(readings__self_weight=self_weight)
    poses = fe_poses(p)
    d = completed.deflect(p, poses, CUTTING_WRENCH)
    ours = {"external": d.parts["external"], "gravity_platform": d.parts["gravity_platform"],
            "gravity_limbs": d.gravity_limbs}
    worst = {k: 0.0 for k in ours}
    for i, r in enumerate(poses):
        f = fe.fe_deflect(p, r, CUTTING_WRENCH)
        for k in ours:
            worst[k] = max(worst[k], rel(ours[k][i], f.parts[k]))
    assert max(worst.values()) <= FE_TOL, worst
    # and the paper's form alone does not: the limbs' part is off by the terms (docs/fe.md: ~1-2 %)
    f1 = fe.fe_deflect(p, poses[0], CUTTING_WRENCH)
    assert rel(paper.deflect(p, poses[0]).gravity_limbs[0], f1.parts["gravity_limbs"]) > 1e-3


@pytest.mark.parametrize("self_weight", ["uniform", "point"])
@pytest.mark.parametrize("rho2_sign", ["minus", "printed"])
def test_terms_equal_the_per_pose_named_differences(params, self_weight, rho2_sign):
    """The batched terms against spr3pin.fe.named_differences (per pose, the FE model's own beam section)."""
    p = params.replace(readings__self_weight=self_weight, readings__rho2_sign=rho2_sign)
    poses = fe_poses(p, 8)
    d = completed.deflect(p, poses)
    for i, r in enumerate(poses):
        model = fe.build_model(p, r)  # the frame description only: no OpenSees call
        one = paper.deflect(p, r, kin=model.kin)
        named = fe.named_differences(p, fe.FEDeflection(model=model, parts={}, base_forces={}), one)
        for t in completed.TERMS:
            assert np.abs(d.parts[t][i] - named[t]).max() <= ROUNDOFF * np.abs(d.gravity_limbs[i]).max(), (t, r)


def test_beam_section_equals_the_fe_models(params):
    poses = fe_poses(params, 4)
    c_yy, c_zz = completed.beam_compliance(params, paper.deflect(params, poses).kin.q)
    for i, r in enumerate(poses):
        m = fe.build_model(params, r)
        assert np.allclose(c_yy[i], m.c_beam_yy, rtol=1e-14, atol=0)
        assert np.allclose(c_zz[i], m.c_beam_zz, rtol=1e-14, atol=0)


def test_batch_equals_single_pose(params):
    poses = random_workspace_poses(params.workspace, 6, seed=3)
    d = completed.deflect(params, poses, CUTTING_WRENCH)
    for i, r in enumerate(poses):
        one = completed.deflect(params, r, CUTTING_WRENCH)
        for k in completed.COMPLETED_PARTS:
            assert np.abs(one.parts[k][0] - d.parts[k][i]).max() <= ROUNDOFF * np.abs(d.total[i]).max()


def test_decomposition(params):
    """The paper's parts unchanged; the terms by name; total = paper total + terms; the group split of every
    part sums to the part (Fig. 12 with the terms)."""
    poses = random_workspace_poses(params.workspace, 50, seed=5)
    d = completed.deflect(params, poses, CUTTING_WRENCH)
    ref = paper.deflect(params, poses, CUTTING_WRENCH)
    assert set(d.parts) == set(completed.COMPLETED_PARTS)
    for k in PARTS:
        assert np.array_equal(d.parts[k], ref.parts[k])
    terms = sum(d.parts[t] for t in completed.TERMS)
    scale = np.abs(d.total).max()
    assert np.abs(d.total - (ref.total + terms)).max() <= 1e-14 * scale
    assert np.abs(d.gravity_limbs - (ref.gravity_limbs + terms)).max() <= 1e-14 * scale
    assert np.abs(d.paper_total - ref.total).max() <= 1e-14 * scale
    c = d.contributions()
    assert set(c) == set(GROUPS)
    for k in completed.COMPLETED_PARTS:
        assert np.abs(sum(c[g][k] for g in GROUPS) - d.parts[k]).max() <= 1e-13 * scale, k
    assert not np.any(c["p_joint"]["axial_self_weight"]) and np.any(c["r_joint"]["axial_self_weight"])
    # the terms are not negligible: up to a few % of the limbs' part (docs/fe.md)
    assert np.abs(terms[:, 3]).max() > 1e-3 * np.abs(d.gravity_limbs[:, 3]).max()


def test_no_self_weight_leaves_only_the_x4_row(params):
    p = params.replace(readings__self_weight="none")
    d = completed.deflect(p, random_workspace_poses(p.workspace, 5, seed=2))
    assert not np.any(d.parts["axial_self_weight"]) and not np.any(d.parts["beam_split"])
    assert np.any(d.parts["s_joint_x4_row"])


def test_no_coupling_no_beam_split(params):
    p = params.replace(compliance__c_y4z4_lbody_min=0.0, compliance__c_y4z4_lbody_max=0.0)
    d = completed.deflect(p, random_workspace_poses(p.workspace, 5, seed=2))
    assert not np.any(d.parts["beam_split"])


def test_too_large_coupling_is_an_input_error(params):
    """Positive definite (c^2 < c_yy c_zz) but too large for the beam + spring split (c^2 >= c_yy c_zz / 4)."""
    p = params.replace(compliance__c_y4z4_lbody_min=2e-9, compliance__c_y4z4_lbody_max=2e-9)
    with pytest.raises(completed.InputError, match="c_y4z4"):
        completed.deflect(p, configurations(p)["1"])


@settings(max_examples=20)
@given(workspace_pose(), st.floats(0.1, 10.0))
def test_terms_are_linear_in_the_limb_mass_and_blind_to_the_rest(pose, factor):
    """Each term is a response to the limbs' weight: linear in m_L, unchanged by the platform's mass and the
    external wrench (relative to the largest component of the limbs' part)."""
    p = paper_params()
    d = completed.deflect(p, pose)
    heavier = completed.deflect(p.replace(mass__m_L=factor * p.mass.m_L), pose)
    other = completed.deflect(p.replace(mass__m_P=factor * p.mass.m_P), pose, CUTTING_WRENCH)
    scale = np.abs(d.gravity_limbs).max()
    for t in completed.TERMS:
        assert np.abs(heavier.parts[t] - factor * d.parts[t]).max() <= ROUNDOFF * factor * scale
        assert np.abs(other.parts[t] - d.parts[t]).max() == 0.0

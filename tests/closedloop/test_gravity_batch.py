"""closedloop.gravity_batch against Pinocchio: the generalised gravity of the whole tree and of each load group
(pin.computeGeneralizedGravity on the model and on its partial models) at random configurations of the
machines in files, and None for a tree it does not cover."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import gravity_batch as gb
from spr3pin.closedloop import statics as st
from spr3pin.spr3 import machine_files as spr3_files
from spr3pin.spr3.params import paper_params

MACHINES = Path(__file__).resolve().parents[2] / "machines"


def pinocchio_gravities(model: pin.Model, groups: list, qs: np.ndarray) -> np.ndarray:
    models = [model, *(st.partial_model(model, g) for g in groups)]
    datas = [pm.createData() for pm in models]
    return np.array([[pin.computeGeneralizedGravity(pm, pd, q) for pm, pd in zip(models, datas)] for q in qs])


def world_jacobians(model: pin.Model, qs: np.ndarray) -> np.ndarray:
    data = model.createData()
    return np.array([np.array(pin.computeJointJacobians(model, data, q)).reshape(6, model.nv) for q in qs])


@pytest.mark.parametrize("which", ["spr3", "hybrid5", "stewart"])
def test_gravities_equal_pinocchio(which: str, tmp_path: Path) -> None:
    if which == "spr3":
        spr3_files.write(paper_params(), tmp_path)
        m = cd.load(tmp_path)
    else:
        m = cd.load(MACHINES / which)
    model = m.model
    groups = [list(g) for g in m.load_groups.values()]
    t = gb.tree(model, groups)
    assert t is not None
    rng = np.random.default_rng(3)
    qs = np.array([pin.neutral(model) + rng.uniform(-1.0, 1.0, model.nq) for _ in range(20)])
    ref = pinocchio_gravities(model, groups, qs)
    got = gb.gravities(t, qs, world_jacobians(model, qs))
    assert got.shape == ref.shape == (20, 1 + len(groups), model.nv)
    assert np.abs(ref).max() > 1.0
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_unaligned_axes_and_no_tree() -> None:
    """A revolute and a prismatic joint about unaligned axes are covered; a spherical joint is not (None)."""
    model = pin.Model()
    M = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.7), np.array([0.1, 0.2, 0.3]))
    a = np.array([1.0, 2.0, 2.0]) / 3.0
    j1 = model.addJoint(0, pin.JointModelRevoluteUnaligned(a), M, "r")
    model.appendBodyToJoint(j1, pin.Inertia(2.0, np.array([0.3, -0.1, 0.2]), np.eye(3)), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelPrismaticUnaligned(a[::-1]), M, "p")
    model.appendBodyToJoint(j2, pin.Inertia(3.0, np.array([-0.2, 0.1, 0.4]), np.eye(3)), pin.SE3.Identity())
    j3 = model.addJoint(j2, pin.JointModelRY(), M.inverse(), "ry")
    model.appendBodyToJoint(j3, pin.Inertia(1.5, np.array([0.5, 0.0, -0.1]), np.eye(3)), pin.SE3.Identity())
    groups = [[j1, j3], [j2]]
    t = gb.tree(model, groups)
    assert t is not None
    qs = np.random.default_rng(4).uniform(-2.0, 2.0, (10, model.nq))
    ref = pinocchio_gravities(model, groups, qs)
    np.testing.assert_allclose(gb.gravities(t, qs, world_jacobians(model, qs)), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    model.addJoint(j3, pin.JointModelSpherical(), pin.SE3.Identity(), "s")
    assert gb.tree(model, groups) is None

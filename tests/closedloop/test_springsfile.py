"""spr3pin.springsfile: the springs file written and read back, its checks, principal axes of n x n blocks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from spr3pin.errors import InputError
from spr3pin.closedloop.springsfile import SpringSpec, principal_springs, read_springs, springs_text, to_springs

SPECS = [SpringSpec("a", ("j1", "j2"), "compliance", np.array([[2e-8, 1e-10], [1e-10, 9e-8]])),
         SpringSpec("b", ("j3",), "stiffness", np.array([[3.5e6]]))]


def test_round_trip(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(springs_text(SPECS, comments=["hello"], urdf="x.urdf", pose=[0, -0.2, 1.42]), encoding="utf-8")
    back = read_springs(f)
    assert [(s.name, s.joints, s.kind) for s in back] == [(s.name, s.joints, s.kind) for s in SPECS]
    for a, b in zip(back, SPECS):
        np.testing.assert_array_equal(a.matrix, b.matrix)  # repr() of floats: exact
    np.testing.assert_allclose(back[0].stiffness @ SPECS[0].matrix, np.eye(2), atol=1e-12)


BAD = [
    ("format = 2\n[[spring]]\n", "format"),
    ("format = 1\n", "spring"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x"]\nkind = "compliance"\n', "missing key 'matrix'"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x", "y"]\nkind = "compliance"\nmatrix = [[1.0, 2.0], [0.0, 1.0]]\n', "not symmetric"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x", "y"]\nkind = "compliance"\nmatrix = [[1.0, 0.0]]\n', r"expected \(2, 2\)"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x"]\nkind = "compliance"\nmatrix = [[-1.0]]\n', "positive semi-definite"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x"]\nkind = "spring"\nmatrix = [[1.0]]\n', "kind"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x"]\nkind = "compliance"\nmatrix = [["1"]]\n', "matrix"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = "x"\nkind = "compliance"\nmatrix = [[1.0]]\n', "joints"),
    ('format = 1\n[[spring]]\nname = "a"\njoints = ["x"]\nkind = "compliance"\nmatrix = [[1.0]]\n'
     '[[spring]]\nname = "a"\njoints = ["y"]\nkind = "compliance"\nmatrix = [[1.0]]\n', "unique"),
    ("format = = 1\n", "not a TOML"),
]


@pytest.mark.parametrize("text, match", BAD)
def test_bad_files_name_the_file_and_key(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=match) as exc:
        read_springs(f)
    assert str(f) in str(exc.value) and "\n" not in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read springs file"):
        read_springs(tmp_path / "none.toml")


def test_to_springs_maps_joint_names_to_velocity_indices():
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "j1")
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3.Identity(), "j2")
    model.addJoint(j2, pin.JointModelPZ(), pin.SE3.Identity(), "j3")
    s = to_springs(model, SPECS)
    assert [b.idx for b in s.blocks] == [(0, 1), (2,)]
    with pytest.raises(InputError, match="no joint named 'nope'"):
        to_springs(model, [SpringSpec("c", ("nope",), "stiffness", np.eye(1))])


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(1, 4).flatmap(lambda n: arrays(float, (n, n), elements=st.floats(-1.0, 1.0))))
def test_principal_springs_of_n_by_n_blocks(A):
    K = A @ A.T * 1e7
    k, V = principal_springs(K)
    np.testing.assert_allclose(V @ np.diag(k) @ V.T, K, atol=1e-6 * max(1.0, np.abs(K).max()))
    np.testing.assert_allclose(V.T @ V, np.eye(len(k)), atol=1e-12)
    assert np.all(k >= 0)


def test_principal_springs_reject_non_square():
    with pytest.raises(InputError, match="symmetric square"):
        principal_springs(np.ones((2, 3)))

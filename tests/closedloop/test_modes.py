"""Generic modal analysis (spr3pin.closedloop.modes) on chains with known frequencies and on a four-bar."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spr3pin.closedloop import modes as cm
from spr3pin.closedloop import statics as cp
from spr3pin.closedloop.statics import MechanismError


def chain(kind: str, L: float, n: int, rho: float, stiff: float) -> tuple[pin.Model, cp.Springs]:
    """A clamped-free chain along z of n rigid pieces: revolutes about x (bending, EI = stiff) or prismatic
    joints along z (axial, EA = stiff) at (k - 1/2) L / n from the clamp, the uniform mass rho L in pieces
    between the hinges (the first piece, at the clamp, does not move); each joint a spring of stiffness
    stiff / (L / n)."""
    model = pin.Model()
    h = L / n
    xi = (np.arange(n) + 0.5) * h
    parent = 0
    for k in range(n):
        at = xi[k] - (xi[k - 1] if k else 0.0)
        jm = pin.JointModelRX() if kind == "bending" else pin.JointModelPZ()
        parent = model.addJoint(parent, jm, pin.SE3(np.eye(3), np.array([0.0, 0.0, at])), f"j{k}")
        a, b = xi[k], (xi[k + 1] if k + 1 < n else L)
        piece = pin.Inertia(rho * (b - a), np.array([0.0, 0.0, 0.5 * (a + b) - xi[k]]), 1e-12 * np.eye(3))
        model.appendBodyToJoint(parent, piece, pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", parent, 0, pin.SE3(np.eye(3), np.array([0.0, 0.0, L - xi[-1]])), pin.FrameType.OP_FRAME))
    springs = cp.Springs(tuple(cp.SpringBlock((k,), np.array([[stiff / h]]), "stiffness", f"j{k}") for k in range(n)))
    return model, springs


BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382])  # cantilever: cos(bL) cosh(bL) = -1


@pytest.mark.parametrize("kind", ["bending", "axial"])
def test_chain_converges_to_the_continuum(kind):
    L, rho, stiff = 1.2, 93.0, 1.1e8
    errs = {}
    for n in (20, 40):
        model, springs = chain(kind, L, n, rho, stiff)
        md = cm.constrained_modes(model, pin.neutral(model), [], springs, "tip", 3)
        if kind == "bending":
            exact = BETA_L**2 * np.sqrt(stiff / (rho * L**4))
        else:
            exact = (2 * np.arange(1, 4) - 1) * np.pi / 2 * np.sqrt(stiff / (rho * L**2))
        errs[n] = md.omega[0] / exact - 1
    # second-order convergence of the rigid-piece discretisation, and close already at 20 pieces
    assert np.all(np.abs(errs[20]) < 2e-2)
    assert np.abs(errs[20][0]) < 2e-3
    ratio = np.abs(errs[20]) / np.abs(errs[40])
    assert np.all((ratio > 3.5) & (ratio < 4.5)), ratio


def test_modal_expansion_and_orthogonality_on_a_chain():
    model, springs = chain("bending", 1.0, 8, 10.0, 1e4)
    ls = cp.prepare(model, pin.neutral(model), [], springs, "tip")
    md = cm.modes(ls)
    assert md.massless == (0,)
    assert np.abs(md.compliance()[0] - ls.compliance).max() < 1e-10 * np.abs(ls.compliance).max()
    M = cm.mass_matrix(model, model.createData(), pin.neutral(model))
    X = md.shapes[0]
    assert np.allclose(X.T @ M @ X, np.eye(X.shape[1]), atol=1e-10)
    assert np.allclose(X.T @ ls.K @ X, np.diag(md.omega2[0]), rtol=1e-10, atol=1e-8 * md.omega2.max())
    assert np.allclose(sum(md.energy.values()), 1.0, atol=1e-12)


def test_massless_direction_is_condensed_exactly():
    """Two springs in series with a massless node between them: one finite mode sqrt(k_s / m) with
    k_s = k1 k2 / (k1 + k2), and the residual flexibility makes the expansion exact."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "a")
    j2 = model.addJoint(j1, pin.JointModelPX(), pin.SE3.Identity(), "b")
    model.appendBodyToJoint(j2, pin.Inertia(2.0, np.zeros(3), np.eye(3)), pin.SE3.Identity())
    model.addFrame(pin.Frame("m", j2, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    k1, k2 = 300.0, 600.0
    springs = cp.Springs((cp.SpringBlock((0,), np.array([[k1]]), "stiffness", "k1"),
                          cp.SpringBlock((1,), np.array([[k2]]), "stiffness", "k2")))
    ls = cp.prepare(model, pin.neutral(model), [], springs, "m")
    md = cm.modes(ls)
    assert md.massless == (1,)
    assert md.omega2.shape == (1, 1)
    assert md.omega2[0, 0] == pytest.approx(k1 * k2 / (k1 + k2) / 2.0, rel=1e-12)
    assert np.abs(md.compliance()[0] - ls.compliance).max() < 1e-12
    assert md.energy["k1"][0, 0] == pytest.approx(k2 / (k1 + k2), rel=1e-12)  # the softer spring strains more
    assert md.effective_mass[0, 0, 0] == pytest.approx(2.0, rel=1e-12)  # the whole mass moves along x


def test_acceleration_loads_against_finite_differences():
    model, _ = chain("bending", 1.0, 5, 10.0, 1e4)
    data = model.createData()
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.3, 0.3, model.nq)
    T = cm.acceleration_loads(model, data, q)
    h = 1e-6
    for j in range(model.nv):
        e = np.zeros(model.nv)
        e[j] = h
        cp_ = pin.centerOfMass(model, data, pin.integrate(model, q, e)).copy()
        cm_ = pin.centerOfMass(model, data, pin.integrate(model, q, -e)).copy()
        fd = float(data.mass[0]) * (cp_ - cm_) / (2 * h)
        assert np.allclose(T[j], fd, rtol=1e-7, atol=1e-8)


def test_zero_stiffness_is_a_mechanism():
    model, springs = chain("bending", 1.0, 3, 10.0, 1e4)
    free = cp.Springs(springs.blocks[:2])
    with pytest.raises(MechanismError):
        cm.constrained_modes(model, pin.neutral(model), [], free, "tip")
    with pytest.raises(MechanismError):
        cm.reduced_modes(np.eye(2), np.zeros((2, 2)))


# ---------------------------------------------------------------- repeated frequencies: a canonical basis

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def test_clusters_finds_runs_of_equal_frequencies():
    w2 = np.array([1.0, 1.0 + 1e-12, 2.0, 3.0, 3.0 * (1 + 1e-10), 3.0 * (1 - 1e-11), 4.0])
    assert cm.clusters(w2) == [(0, 2), (3, 6)]
    assert cm.clusters(np.array([1.0, 1.0 + 1e-6, 2.0])) == []  # 1e-6 apart: distinct modes
    assert cm.clusters(np.array([5.0])) == [] and cm.clusters(np.zeros(0)) == []


def _pencil_with_a_pair(seed: int):
    """A 5-coordinate pencil (K, M) whose w^2 = (1, 4, 4, 9, 16): K = M^(1/2) Q diag Q^T M^(1/2) for a
    random SPD M and orthogonal Q; the functionals F (2, 5) and T (3, 5) random."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(5, 5))
    M = A @ A.T + 5 * np.eye(5)
    w, V = np.linalg.eigh(M)
    Mh = V @ np.diag(np.sqrt(w)) @ V.T
    Q = np.linalg.qr(rng.normal(size=(5, 5)))[0]
    K = Mh @ Q @ np.diag([1.0, 4.0, 4.0, 9.0, 16.0]) @ Q.T @ Mh
    return K, M, rng.normal(size=(2, 5)), rng.normal(size=(3, 5))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), angle=st.floats(0.0, 2 * np.pi))
def test_orientation_of_a_pair_does_not_depend_on_the_solver_basis(seed, angle):
    """Any rotation of the pair's shapes within their span (what another eigensolver may return) gives the
    same oriented shapes; they stay mass-normalised, the first functional is positive on the first mode of
    the pair and zero on the second, and the distinct modes are untouched."""
    K, M, F, T = _pencil_with_a_pair(seed)
    rm = cm.reduced_modes(K, M)
    assert cm.clusters(rm.omega2) == [(1, 3)]
    X = cm.orient_clusters(rm.omega2, rm.shapes, (F, T))
    c, s = np.cos(angle), np.sin(angle)
    Y = rm.shapes.copy()
    Y[:, 1:3] = Y[:, 1:3] @ np.array([[c, -s], [s, c]]) @ np.diag([1.0, -1.0])  # a rotation and a reflection
    X2 = cm.orient_clusters(rm.omega2, Y, (F, T))
    assert np.abs(X2 - X).max() < 1e-9 * np.abs(X).max()
    assert np.allclose(X.T @ M @ X, np.eye(5), atol=1e-9)
    assert np.allclose(X.T @ K @ X, np.diag(rm.omega2), atol=1e-8 * rm.omega2.max())
    v = F[0] @ X
    assert v[1] > 0 and abs(v[2]) < 1e-9 * abs(v[1])
    assert np.array_equal(X[:, [0, 3, 4]], rm.shapes[:, [0, 3, 4]])


def test_orientation_falls_to_the_next_functional_where_the_first_sees_nothing():
    """A functional that is zero on the pair (round-off) orients nothing: the next one does."""
    K, M, F, T = _pencil_with_a_pair(7)
    rm = cm.reduced_modes(K, M)
    P = rm.shapes[:, 1:3]
    F0 = F[0] - (F[0] @ P) @ np.linalg.pinv(P)  # zero on the pair's span
    X = cm.orient_clusters(rm.omega2, rm.shapes, (F0[None], T))
    t = T[0] @ X
    assert abs(F0 @ X[:, 1]) < 1e-9 and t[1] > 0 and abs(t[2]) < 1e-9 * abs(t[1])

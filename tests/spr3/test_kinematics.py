import numpy as np
import pytest
from hypothesis import given

from spr3pin.errors import InputError, ReachError
from spr3pin.spr3 import kinematics as K
from spr3pin.spr3.kinematics import (
    MAX_JACOBIAN_CONDITION,
    check_condition,
    cross,
    cylinder_points,
    inverse_kinematics,
    jacobian,
    random_workspace_poses,
)
from spr3pin.spr3.params import paper_params

from ..strategies import WORKSPACE, workspace_pose


def _rot_log(Rm: np.ndarray) -> np.ndarray:
    """Rotation vector of a small rotation matrix (first order is enough for FD)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(Rm).as_rotvec()


@given(workspace_pose())
def test_closure_and_constraints(params, pose):
    kin = K.inverse_kinematics(params, pose)
    g = params.geometry
    r = kin.r[0]
    # Eq. (3): r = b_i + q_i s_4,i - c_i
    res = kin.b + kin.q[0][:, None] * kin.s4[0] - kin.c[0] - r
    assert np.abs(res).max() < 1e-12
    u, v, w = kin.R[0].T
    assert abs(v @ r + g.d) < 1e-12  # Eq. (5)
    assert abs(u @ (r - kin.b[0])) < 1e-12  # Eq. (6)
    # orthogonality of Eq. (1): s4 _|_ s5, s1 _|_ s2, s2 _|_ s3; frames orthonormal
    assert np.abs(np.einsum("ki,ki->k", kin.s4[0], kin.s5[0])).max() < 1e-12
    assert np.abs(np.einsum("ki,ki->k", kin.s1[0], kin.s2[0])).max() < 1e-12
    f4 = kin.frame4[0]
    for k in range(3):
        assert np.allclose(f4[k].T @ f4[k], np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(f4[k]), 1.0)
    assert np.allclose(kin.R[0].T @ kin.R[0], np.eye(3), atol=1e-12)


def test_stable_alpha_equals_printed_away_from_y_eq_d(params):
    poses = random_workspace_poses(WORKSPACE, 2000, 1)
    poses = poses[np.abs(poses[:, 1] - params.geometry.d) > 1e-3]
    kin = K.inverse_kinematics(params, poses)
    printed = K.alpha_printed(poses[:, 1], poses[:, 2], params.geometry.d)
    assert np.abs(kin.alpha - printed).max() < 1e-12
    # at y = d the printed special case agrees with the stable form too
    at = np.array([[0.1, params.geometry.d, 1.35]])
    assert np.isclose(K.inverse_kinematics(params, at).alpha[0], K.alpha_printed(at[:, 1], at[:, 2], params.geometry.d)[0], atol=1e-14)


def test_batch_equals_single(params):
    poses = random_workspace_poses(WORKSPACE, 50, 2)
    kb = K.inverse_kinematics(params, poses)
    for i in (0, 17, 49):
        ks = K.inverse_kinematics(params, poses[i])
        for name in ("q", "R", "s1", "s2", "s4", "s5", "n", "c"):
            np.testing.assert_array_equal(getattr(kb, name)[i], getattr(ks, name)[0])


def test_Ja_rows_are_limb_length_derivatives(params):
    """dq_i = Ja_i . $t for any small rigid motion of the platform (feasible or not)."""
    rng = np.random.default_rng(3)
    poses = random_workspace_poses(WORKSPACE, 20, 3)
    kin = K.inverse_kinematics(params, poses)
    J = K.jacobian(kin)
    h = 1e-6
    for n in range(len(poses)):
        tw = rng.normal(size=6)
        tw[:3] *= 1.0
        dr, da = tw[:3], tw[3:]

        def lengths(eps):
            from scipy.spatial.transform import Rotation

            Rd = Rotation.from_rotvec(eps * da).as_matrix()
            # rigid motion of the platform: P -> P + eps dr, rotation about P
            A = kin.r[n] + eps * dr + (Rd @ kin.c[n].T).T
            return np.linalg.norm(A - kin.b, axis=1)

        fd = (lengths(h) - lengths(-h)) / (2 * h)
        np.testing.assert_allclose(J[n, :3] @ tw, fd, rtol=1e-7, atol=1e-9)


def test_mechanism_motion_is_in_the_kernel_of_Jc(params):
    """Along the mechanism's own motion (any dr, orientation from Eqs. 5-7) Jc $t = 0, Ja $t = dq."""
    rng = np.random.default_rng(4)
    poses = random_workspace_poses(WORKSPACE, 20, 4)
    kin = K.inverse_kinematics(params, poses)
    J = K.jacobian(kin)
    h = 1e-6
    for n in range(len(poses)):
        dr = rng.normal(size=3)
        kp = K.inverse_kinematics(params, poses[n] + h * dr)
        km = K.inverse_kinematics(params, poses[n] - h * dr)
        dalpha = (_rot_log(kp.R[0] @ kin.R[n].T) - _rot_log(km.R[0] @ kin.R[n].T)) / (2 * h)
        tw = np.concatenate([dr, dalpha])
        dq = (kp.q[0] - km.q[0]) / (2 * h)
        np.testing.assert_allclose(J[n, 3:] @ tw, 0.0, atol=1e-8)
        np.testing.assert_allclose(J[n, :3] @ tw, dq, rtol=1e-7, atol=1e-9)


def test_unreachable_and_malformed_poses(params):
    with pytest.raises(ReachError, match="cannot be reached"):
        K.inverse_kinematics(params, [0.0, 0.0, 0.01])
    with pytest.raises(ReachError, match="pose 1"):
        K.inverse_kinematics(params, [[0.0, -0.2, 1.4], [0.0, 0.0, -1.0]])
    with pytest.raises(InputError):
        K.inverse_kinematics(params, [1.0, 2.0])
    with pytest.raises(InputError):
        K.inverse_kinematics(params, [np.nan, 0.0, 1.0])


def test_outside_workspace_is_flagged_not_refused(params):
    kin = K.inverse_kinematics(params, [[0.0, -0.2, 1.42], [0.0, -0.2, 2.0], [0.9, -0.2, 1.4]])
    assert kin.in_workspace.tolist() == [True, False, False]


def test_limb_length_range(params):
    qmin, qmax = K.limb_length_range(params)
    poses = random_workspace_poses(WORKSPACE, 20000, 5)
    q = K.inverse_kinematics(params, poses).q
    assert qmin <= q.min() + 1e-12 and q.max() <= qmax + 1e-12
    # brute force over the boundary (discs and lateral surface), independent of the optimiser
    w = params.workspace
    th = np.linspace(-np.pi, np.pi, 2001)
    rr = np.linspace(0, w.R, 101)
    zz = np.linspace(w.H, w.H + w.h, 101)
    T, Rr = np.meshgrid(th, rr)
    pts = [K.cylinder_points(w, Rr.ravel(), T.ravel(), np.full(T.size, z0)) for z0 in (w.H, w.H + w.h)]
    T, Z = np.meshgrid(th, zz)
    pts.append(K.cylinder_points(w, np.full(T.size, w.R), T.ravel(), Z.ravel()))
    qb = K.inverse_kinematics(params, np.concatenate(pts)).q
    assert qmin <= qb.min() + 1e-12 and qb.max() <= qmax + 1e-12
    assert qb.min() - qmin < 1e-5 and qmax - qb.max() < 1e-5
    assert 0.77 < qmin < 0.78 and 1.52 < qmax < 1.54  # paper-notes: about 0.775 and 1.530 m


# ---- speed-ups of the workspace branch (check_condition, cross, projected S joint, contributions) ----

def test_cross_is_bitwise_np_cross() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(50, 3, 3)), rng.normal(size=(50, 3, 3))
    assert np.array_equal(cross(a, b), np.cross(a, b))
    assert np.array_equal(cross(a, np.array([0.0, 1.0, 0.0])), np.cross(a, [0.0, 1.0, 0.0]))


def _matrices_with_condition(conds: np.ndarray, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = []
    for c in conds:
        u, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        v, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        out.append(u @ np.diag(np.geomspace(1.0, 1.0 / c, 6)) @ v.T)
    return np.array(out)


@pytest.mark.parametrize("cond", [10.0, 3e5, 0.9 * MAX_JACOBIAN_CONDITION])
def test_check_condition_accepts_below_limit(cond: float) -> None:
    J = _matrices_with_condition(np.array([2.0, cond, 5.0]))
    assert np.all(np.linalg.cond(J) < MAX_JACOBIAN_CONDITION)
    check_condition(np.zeros((3, 3)), J)  # must not raise, even where the Frobenius bound is inconclusive


@pytest.mark.parametrize("cond", [1.1 * MAX_JACOBIAN_CONDITION, 1e9])
def test_check_condition_names_the_bad_pose(cond: float) -> None:
    J = _matrices_with_condition(np.array([2.0, 5.0, cond]))
    with pytest.raises(ReachError, match="pose 2 "):
        check_condition(np.zeros((3, 3)), J)


def test_check_condition_exactly_singular() -> None:
    J = _matrices_with_condition(np.array([2.0, 5.0]))
    J[1, 3] = 0.0
    J[1, :, 3] = 0.0
    with pytest.raises(ReachError, match="pose 1 .*cond"):
        check_condition(np.zeros((2, 3)), J)


def test_workspace_poses_pass_the_screen_without_svd() -> None:
    p = paper_params()
    ws = p.workspace
    g = np.linspace(-np.pi, np.pi, 9)
    poses = cylinder_points(ws, np.full_like(g, ws.R), g, np.full_like(g, ws.H)).reshape(-1, 3)
    J = jacobian(inverse_kinematics(p, poses))
    Jinv = np.linalg.inv(J)
    bound = np.linalg.norm(J, axis=(1, 2)) * np.linalg.norm(Jinv, axis=(1, 2))
    assert np.all(bound >= np.linalg.cond(J) * (1 - 1e-12))  # it is an upper bound
    assert np.all(bound < MAX_JACOBIAN_CONDITION)


def test_random_workspace_poses_fill_the_cylinder_reproducibly():
    from spr3pin.spr3.params import paper_params

    ws = paper_params().workspace
    r = K.random_workspace_poses(ws, 4000)
    np.testing.assert_array_equal(r, K.random_workspace_poses(ws, 4000, 0))  # the default seed is 0
    assert not np.array_equal(r, K.random_workspace_poses(ws, 4000, 1))
    assert r.shape == (4000, 3) and K.in_workspace(ws, r).all()
    rho2 = (r[:, 0] ** 2 + (r[:, 1] + ws.f) ** 2) / ws.R**2
    theta = np.arctan2(r[:, 1] + ws.f, r[:, 0])
    zeta = (r[:, 2] - ws.H) / ws.h
    for u in (rho2, (theta + np.pi) / (2 * np.pi), zeta):  # uniform in area, angle and height: each U(0, 1)
        assert abs(u.mean() - 0.5) < 0.02 and u.min() < 0.01 and u.max() > 0.99


def test_errors_print_poses_as_tuples():
    from spr3pin.spr3.params import paper_params

    with pytest.raises(ReachError, match=r"^pose 0 \(x, y, z\) = \(0, 0.5, -1\) m cannot be reached"):
        K.inverse_kinematics(paper_params(), [0.0, 0.5, -1.0])


def test_alpha_printed_is_quiet_at_the_0_over_0_point():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = K.alpha_printed(np.array([0.02, 0.02 + 1e-14, 0.1]), np.array([1.4, 1.4, 1.4]), 0.02)
    assert a[0] == pytest.approx(-2 * np.arctan(0.02 / 1.4)) and np.isfinite(a).all()


# -------------------------------------------------------- input conversion, boundaries (mutation tests)

def test_input_conversion_messages_and_types():
    import warnings

    from spr3pin.spr3.params import paper_params

    a = K.as_real_array([1, 2, 3.5], "v")
    assert a.dtype == np.float64 and a.tolist() == [1.0, 2.0, 3.5]
    with pytest.raises(InputError, match="booleans are not numbers"):  # numpy would make [1, 2, True] [1.0, 2.0, 1.0]
        K.as_real_array([1, 2, True], "v")
    with pytest.raises(InputError, match=r"^v must be real numbers, got 'abc' \(entries of type <U3\)$"):
        K.as_real_array("abc", "v")
    long = "x" * 100
    with pytest.raises(InputError, match=rf"^v must be real numbers, got '{'x' * 60}' \("):
        K.as_real_array(long, "v")
    with pytest.raises(InputError, match=r"^params must be a spr3pin.spr3.params.Params \(e.g. paper_params\(\) or "
                       r"params.load\(FILE\)\), got NoneType$"):
        K.as_params(None)
    assert K.as_params(paper_params()) is not None
    r, single = K.as_poses([0, -0.2, 1])
    assert single is True and r.shape == (1, 3) and r.dtype == np.float64
    r, single = K.as_poses([[0, -0.2, 1]])
    assert single is False and r.shape == (1, 3)
    with pytest.raises(InputError, match=r"^a pose must be real numbers, got '\[0j, 1, 2\]'"):
        K.as_poses([0j, 1, 2])
    with pytest.raises(InputError, match=r"^a pose is \(x, y, z\) in metres; got an array of shape \(2,\)$"):
        K.as_poses([1.0, 2.0])
    with pytest.raises(InputError, match=r"^poses must be finite numbers$"):
        K.as_poses([[0, 0, 1], [0, 0, np.inf]])
    with warnings.catch_warnings():  # unreachable poses without the check: no floating-point warnings
        warnings.simplefilter("error")
        kin = K.inverse_kinematics(paper_params(), [[0.0, 0.0, 0.0], [0.0, 0.0, -1.0]], check=False)
        K.check_condition(np.zeros((2, 3)), np.broadcast_to(1e200 * np.eye(6), (2, 6, 6)).copy())
    assert kin.size == 2


def test_workspace_boundaries_are_inclusive():
    from spr3pin.spr3.params import paper_params

    ws = paper_params().workspace
    on = np.array([[ws.R, -ws.f, ws.H], [0.0, -ws.f + ws.R, ws.H + ws.h], [0.0, -ws.f - ws.R, ws.H]])
    assert K.in_workspace(ws, on, tol=0.0).all()
    out = np.array([[ws.R + 0.01, -ws.f, ws.H + 0.1], [0.0, -ws.f + ws.R + 0.01, ws.H + 0.1], [0.0, -ws.f, ws.H - 1e-6],
                    [0.0, -ws.f, ws.H + ws.h + 1e-6]])
    assert not K.in_workspace(ws, out, tol=0.0).any()
    tol = 1e-6
    near = np.array([[ws.R + tol / 2, -ws.f, ws.H], [0.0, -ws.f, ws.H - tol / 2], [0.0, -ws.f, ws.H + ws.h + tol / 2]])
    assert K.in_workspace(ws, near, tol=tol).all()
    np.testing.assert_allclose(K.cylinder_points(ws, ws.R, np.pi / 2, 1.4), [0.0, -ws.f + ws.R, 1.4], atol=1e-15)


def test_reach_boundaries_and_low_poses():
    from spr3pin.spr3.params import paper_params

    p = paper_params()
    for bad in ([0.0, 0.5, 0.0], [0.0, 0.0, p.geometry.d]):  # z = 0; y^2 + z^2 = d^2 exactly
        with pytest.raises(ReachError, match="cannot be reached"):
            K.inverse_kinematics(p, bad)
    low = K.inverse_kinematics(p, [0.0, -0.2, 0.9])  # y^2 + z^2 - d^2 < 1 and z < 1: still reachable
    np.testing.assert_allclose(low.alpha, K.alpha_printed(np.array([-0.2]), np.array([0.9]), p.geometry.d), rtol=1e-12)
    np.testing.assert_allclose(low.R, K.orientation(low.alpha, low.beta))
    np.testing.assert_allclose(low.a, np.einsum("nij,kj->nki", low.R, K.platform_points(p.geometry)))


def test_a_limb_along_its_first_s_axis_is_singular():
    import math

    from spr3pin.spr3.params import paper_params

    p = paper_params().replace(geometry__a1=0.57, geometry__phi=math.pi / 2)  # limb 1 vertical above B1 at y = -d
    with pytest.raises(ReachError, match=r"^pose 1 \(0, -0.02, 1.4\) m: a limb is aligned with its S joint's first axis \(singular\)$"):
        K.inverse_kinematics(p, [[0.0, -0.1, 1.4], [0.0, -0.02, 1.4]], condition=False)


def test_condition_limit_is_strict_and_checked_by_default(monkeypatch):
    from spr3pin.spr3.params import paper_params

    pose = np.array([[0.1, -0.3, 1.4]])
    kin = K.inverse_kinematics(paper_params(), pose)
    cond = float(np.linalg.cond(K.jacobian(kin))[0])
    monkeypatch.setattr(K, "MAX_JACOBIAN_CONDITION", cond)  # cond(J) >= the limit: refused
    with pytest.raises(ReachError, match=r"^pose 0 \(0.1, -0.3, 1.4\) m is \(near\) singular"):
        K.check_condition(pose, K.jacobian(kin))
    with pytest.raises(ReachError, match="singular"):
        K.inverse_kinematics(paper_params(), pose)  # condition=True is the default
    K.inverse_kinematics(paper_params(), pose, condition=False)
    monkeypatch.setattr(K, "MAX_JACOBIAN_CONDITION", cond * (1 + 1e-9))
    K.check_condition(pose, K.jacobian(kin))
    with pytest.raises(ReachError, match=r"^pose 1 \(0, 0, 1\) m is \(near\) singular"):  # an exactly singular J
        K.check_condition(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), np.stack([np.eye(6), np.zeros((6, 6))]))


def test_cross_broadcasts_like_numpy():
    a = np.array([1.0, 2.0, 3.0])
    b = np.arange(6.0).reshape(2, 3)
    np.testing.assert_array_equal(K.cross(a, b), np.cross(a, b))
    np.testing.assert_array_equal(K.cross(b, a), np.cross(b, a))

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from spr3pin.errors import InputError
from spr3pin.paper import closedform
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.spr3 import components, twists
from spr3pin.spr3.components import (
    GROUPS,
    s_joint_compliance_limb,
    s_joint_compliance_r4,
)
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.twists import PARTS
from spr3pin.studies.workspace import mirror_symmetric_params

from ..strategies import WORKSPACE, workspace_pose

CONF1 = np.array([0.0, -0.2, 1.42])
MIRROR_T = np.array([-1.0, 1, 1, 1, -1, -1])  # twist/wrench under x -> -x (moments are pseudo-vectors)


def test_table7_dominant_components_of_the_settled_reading(params):
    """paper-notes.md: dx_E 0.0172 mm, dthy_E 0.1179e-4 rad, dy_G -0.315 mm, dthx_G 1.29e-4 rad."""
    d = closedform.deflect(params, CONF1, closedform.CUTTING_WRENCH)
    e, g = d.parts["external"][0], d.gravity[0]
    assert round(e[0] * 1e3, 4) == 0.0172
    assert round(e[4] * 1e4, 4) == 0.1179
    assert round(g[1] * 1e3, 3) == -0.315
    assert round(g[3] * 1e4, 2) == 1.29
    printed = closedform.deflect(params.replace(readings__rho2_sign="printed"), CONF1)
    assert round(printed.gravity[0, 3] * 1e4, 2) == 0.60  # paper-notes: 0.60e-4 rad with the printed sign


def test_statics_balance_against_a_direct_sum_over_bodies(params):
    """Eqs. (9)-(12): the base reactions balance all loads on the moving bodies, and each limb is in
    moment balance about its R-joint axis (Eq. 10 . s5 = Eq. 11)."""
    rng = np.random.default_rng(0)
    poses = random_workspace_poses(WORKSPACE, 30, 0)
    wE = rng.normal(size=(30, 6)) * [200, 200, 200, 20, 20, 20]
    d = closedform.deflect(params, poses, wE)
    kin, m, g = d.kin, params.mass, params.geometry
    fz, fy = d.rho_w[:, :3], d.rho_w[:, 3:]
    fx = closedform.normal_reaction(params, kin)
    f = fx[..., None] * kin.n + fy[..., None] * kin.s5 + fz[..., None] * kin.s4  # on the base, at B_i
    yv = np.array([0.0, 1.0, 0.0])
    G0 = kin.r + np.einsum("nij,j->ni", kin.R, np.array(m.r_G0) - [0, -g.d, g.e])
    Gi = kin.A - m.l_L * kin.s4 + m.t * kin.n
    WP, WL = -m.m_P * m.g * yv, -m.m_L * m.g * yv
    force = wE[:, :3] + WP + 3 * WL - f.sum(axis=1)
    moment = wE[:, 3:] + np.cross(G0 - kin.r, WP) + np.cross(Gi - kin.r[:, None], WL).sum(axis=1) - np.cross(kin.b - kin.r[:, None], f).sum(axis=1)
    assert np.abs(force).max() < 1e-9 * 3000
    assert np.abs(moment).max() < 1e-9 * 3000
    # each limb: no moment about s5 at A (R joint is free about s5); the force on the limb at B is -f
    m_limb = np.cross(Gi - kin.A, WL) + np.cross(kin.b - kin.A, -f)
    assert np.abs(np.einsum("nki,nki->nk", m_limb, kin.s5)).max() < 1e-9 * 3000


def test_compliance_identities(params):
    poses = random_workspace_poses(WORKSPACE, 40, 1)
    d = closedform.deflect(params, poses)
    C = d.compliance
    np.testing.assert_allclose(C, np.swapaxes(C, 1, 2), rtol=0, atol=1e-12 * np.abs(C).max())
    assert np.linalg.eigvalsh(C).min() > 0
    alt = np.linalg.inv(np.swapaxes(d.J, 1, 2) @ np.linalg.inv(d.cbar) @ d.J)  # (J^T Cbar^-1 J)^-1, Eq. (20)
    np.testing.assert_allclose(alt, C, rtol=1e-9, atol=1e-9 * np.abs(C).max())
    # parts are C $w and J^-1 rho''
    np.testing.assert_allclose(d.parts["gravity_platform"], np.einsum("nij,nj->ni", C, d.wrench["gravity_platform"]), rtol=1e-9, atol=1e-15)


@given(st.lists(st.floats(-500, 500), min_size=6, max_size=6), st.lists(st.floats(-500, 500), min_size=6, max_size=6), st.floats(-3, 3))
def test_twist_is_linear_in_the_wrench(w1, w2, a):
    p = paper_params()
    w1, w2 = np.array(w1), np.array(w2)
    t = lambda w: closedform.deflect(p, CONF1, w).parts["external"][0]
    np.testing.assert_allclose(t(w1 + a * w2), t(w1) + a * t(w2), rtol=1e-9, atol=1e-15)


def test_batch_equals_single(params):
    poses = random_workspace_poses(WORKSPACE, 25, 2)
    d = closedform.deflect(params, poses, closedform.CUTTING_WRENCH)
    for i in (0, 11, 24):
        s = closedform.deflect(params, poses[i], closedform.CUTTING_WRENCH)
        np.testing.assert_allclose(s.total[0], d.total[i], rtol=1e-13, atol=1e-18)
        np.testing.assert_allclose(s.compliance[0], d.compliance[i], rtol=1e-13, atol=1e-20)


def test_contributions_sum_to_the_parts(params):
    poses = random_workspace_poses(WORKSPACE, 20, 3)
    d = closedform.deflect(params, poses, closedform.CUTTING_WRENCH)
    c = d.contributions()
    assert set(c) == set(components.GROUPS)
    for part in twists.PARTS:
        np.testing.assert_allclose(sum(c[g][part] for g in components.GROUPS), d.parts[part], rtol=1e-10, atol=1e-16)


@given(workspace_pose(), st.lists(st.floats(-300, 300), min_size=6, max_size=6))
def test_mirror_symmetry_about_yOz(pose, w):
    # the symmetry-breaking data removed (see workspace.mirror_symmetric_params for why these)
    p = mirror_symmetric_params(paper_params())
    mp = pose * [-1, 1, 1]
    w = np.array(w)
    d, dm = closedform.deflect(p, pose, w), closedform.deflect(p, mp, w * MIRROR_T)
    for part in twists.PARTS:
        np.testing.assert_allclose(dm.parts[part][0], d.parts[part][0] * MIRROR_T, rtol=1e-9, atol=1e-16)
    np.testing.assert_allclose(dm.kin.q[0], d.kin.q[0][[0, 2, 1]], rtol=1e-13)


def test_default_data_breaks_the_mirror_symmetry_a_little(params):
    pose = np.array([0.4, -0.1, 1.4])
    g, gm = closedform.deflect(params, pose).gravity[0], closedform.deflect(params, pose * [-1, 1, 1]).gravity[0]
    asym = np.abs(gm - g * MIRROR_T) / np.abs(g).max(initial=0)
    assert 0 < asym.max()


def test_self_weight_sag_against_direct_integration(params):
    """Uniform load: the closed form of limb_self_weight_sag equals the integral of the point-load
    influence function of a cantilever (an independent route)."""
    q = np.array([0.8, 1.0, 1.3, 1.52])
    load = np.full_like(q, -1000.0)
    c = np.full_like(q, 6e-9)
    sag = closedform.limb_self_weight_sag(params, q, load, c)
    L = 2 * params.mass.l_L
    a = (np.arange(20000) + 0.5) / 20000 * L  # midpoint rule
    for k in range(q.size):
        EI = q[k] ** 3 / (3 * c[k])
        x = q[k]
        G = np.where(x <= a, x**2 * (3 * a - x), a**2 * (3 * x - a)) / (6 * EI)
        assert np.isclose(sag[k], (load[k] / L * G).sum() * (L / 20000), rtol=1e-6)
    # point model, load at l_L, evaluated at the tip: P q^2 (3a - q) / (6 EI) for q < a; tip compliance check
    pp = params.replace(readings__self_weight="point", mass__l_L=2.0)
    np.testing.assert_allclose(closedform.limb_self_weight_sag(pp, q, load, c), load * q**2 * (3 * 2.0 - q) / (6 * q**3 / (3 * c)))
    pp = params.replace(readings__self_weight="point", mass__l_L=0.5)  # load inside the span at the tip
    np.testing.assert_allclose(closedform.limb_self_weight_sag(pp, np.array([1.0]), np.array([1.0]), np.array([2e-9])),
                               [0.5**2 * (3 - 0.5) / 6 * 3 * 2e-9])


def test_readings_options_change_what_they_should(params):
    base = closedform.deflect(params, CONF1)
    flip = closedform.deflect(params.replace(readings__rho2_sign="printed"), CONF1)
    np.testing.assert_allclose(flip.parts["gravity_limbs_distributed"], -base.parts["gravity_limbs_distributed"])
    np.testing.assert_allclose(flip.parts["gravity_platform"], base.parts["gravity_platform"])
    none = closedform.deflect(params.replace(readings__self_weight="none"), CONF1)
    assert np.all(np.abs(none.rho2_groups["limb_body"]) == 0)
    r4 = closedform.deflect(params.replace(readings__s_joint_frames="r4"), CONF1)
    assert not np.allclose(r4.cbar_groups["s_joint"], base.cbar_groups["s_joint"], rtol=1e-6, atol=0)
    np.testing.assert_allclose(r4.cbar_groups["p_joint"], base.cbar_groups["p_joint"])


def test_s_joint_compliance_is_a_rotation_of_the_table_matrices(params):
    kin = inverse_kinematics(params, random_workspace_poses(WORKSPACE, 10, 4))
    CS = components.s_joint_compliance_r4(params, kin)
    tr = np.trace(np.asarray(params.compliance.s_joint), axis1=1, axis2=2).sum()
    np.testing.assert_allclose(np.trace(CS, axis1=-2, axis2=-1), tr, rtol=1e-12)  # trace is invariant
    frames = components.s_joint_frames(params, kin)
    for j in range(3):
        np.testing.assert_allclose(np.einsum("nkab,nkac->nkbc", frames[:, :, j], frames[:, :, j]), np.broadcast_to(np.eye(3), (10, 3, 3, 3)), atol=1e-12)
    # frame 1: x1 = s1, y1 = s2 ; frame 2: y2 = s2, z2 = s3 ; frame 3 = {R4}
    np.testing.assert_allclose(frames[:, :, 0, :, 0], kin.s1)
    np.testing.assert_allclose(frames[:, :, 1, :, 2], kin.s3)
    np.testing.assert_allclose(frames[:, :, 2], kin.frame4)


def test_bad_wrench(params):
    with pytest.raises(InputError):
        closedform.deflect(params, CONF1, [1, 2, 3])
    with pytest.raises(InputError):
        closedform.deflect(params, CONF1, [np.inf, 0, 0, 0, 0, 0])


def test_no_python_loop_per_pose_on_1e5_poses(params):
    poses = random_workspace_poses(WORKSPACE, 100_000, 5)
    d = closedform.deflect(params, poses, closedform.CUTTING_WRENCH)
    assert d.total.shape == (100_000, 6) and np.all(np.isfinite(d.total))


@given(workspace_pose(), st.floats(0.2, 5.0), st.floats(0.2, 5.0))
def test_compliance_is_spd_for_scaled_components(pose, s_sj, s_motor):
    """C is symmetric positive definite for any pose and any positive scaling of the component data."""
    p = paper_params()
    sj = tuple(tuple(tuple(s_sj * v for v in row) for row in m) for m in p.compliance.s_joint)
    p = p.replace(compliance__s_joint=sj, compliance__c_motor=p.compliance.c_motor * s_motor)
    C = closedform.deflect(p, pose).compliance[0]
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-12 * np.abs(C).max())
    assert np.linalg.eigvalsh(C).min() > 0


# ---- speed-ups of the workspace branch (check_condition, cross, projected S joint, contributions) ----

def _poses(n: int = 64) -> np.ndarray:
    return random_workspace_poses(WORKSPACE, n, 5)


@pytest.mark.parametrize("frames", ["settled", "r4"])
def test_s_joint_projection_equals_full_matrix(frames: str) -> None:
    p = paper_params().replace(readings__s_joint_frames=frames)
    kin = inverse_kinematics(p, _poses())
    full = s_joint_compliance_r4(p, kin)
    lc = s_joint_compliance_limb(p, kin)
    scale = np.abs(full).max()
    np.testing.assert_allclose(lc.caa, full[..., 2, 2], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(lc.ccc, full[..., 1, 1], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(lc.cac, full[..., 1, 2], rtol=0, atol=1e-13 * scale)


def test_contributions_sum_to_parts_and_match_the_matrix_form() -> None:
    d = deflect(paper_params(), _poses(), CUTTING_WRENCH)
    con = d.contributions()
    jt = np.swapaxes(d.Jinv, -1, -2)
    for part in PARTS:
        total = sum(con[g][part] for g in GROUPS)
        np.testing.assert_allclose(total, d.parts[part], rtol=0, atol=1e-12 * np.abs(d.parts[part]).max())
    for g in GROUPS:  # J^-1 Cbar_k J^-T $w, formed as a matrix
        ck = d.Jinv @ d.cbar_groups[g] @ jt
        ref = np.einsum("nij,nj->ni", ck, d.wrench["gravity_platform"])
        np.testing.assert_allclose(con[g]["gravity_platform"], ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_configuration_1_values() -> None:
    """The foundation's quoted numbers at configuration (1) survive the speed-ups."""
    d = deflect(paper_params(), np.array([0.0, -0.2, 1.42]), CUTTING_WRENCH)
    assert d.parts["external"][0, 0] * 1e3 == pytest.approx(0.01723, abs=5e-6)
    assert d.parts["external"][0, 4] * 1e4 == pytest.approx(0.1179, abs=5e-5)
    assert d.gravity[0, 1] * 1e3 == pytest.approx(-0.3153, abs=5e-5)
    assert d.gravity[0, 3] * 1e4 == pytest.approx(1.2895, abs=5e-5)


# ------------------------------------------------------------------- beyond the load, singular poses

@pytest.mark.parametrize("model", ["uniform", "point"])
def test_self_weight_sag_is_a_straight_line_beyond_the_load(model):
    """Past the loaded length (2 l_L uniform, l_L point) a cantilever carries no load: its deflection is
    the deflection at the load end plus the end slope times the distance (C1 continuity, then linear)."""
    p = paper_params().replace(readings__self_weight=model)
    end = 2 * p.mass.l_L if model == "uniform" else p.mass.l_L
    h = 1e-4
    x = np.array([end - h, end, end + h, end + 0.3, end + 0.6])
    c = np.full_like(x, 5e-9)
    load = np.full_like(x, -p.mass.m_L * p.mass.g)
    s = closedform.limb_self_weight_sag(p, x, load, c)
    # EI = q^3 / (3 c) depends on q (Table 2's compliance is at the tip): scale c so that EI is the same for every x
    s_fixed = closedform.limb_self_weight_sag(p, x, load, c * x**3 / x[1] ** 3)
    slope = (s_fixed[1] - s_fixed[0]) / h
    np.testing.assert_allclose(s_fixed[2:], s_fixed[1] + slope * (x[2:] - end), rtol=1e-3)
    assert np.all(np.isfinite(s)) and np.all(s < 0)
    none = closedform.limb_self_weight_sag(p.replace(readings__self_weight="none"), x, load, c)
    assert none.shape == x.shape and not none.any()


def test_deflect_names_a_near_singular_pose(monkeypatch):
    from spr3pin.errors import ReachError
    from spr3pin.spr3 import kinematics

    poses = random_workspace_poses(WORKSPACE, 3, 0)
    cond = kinematics.condition_number(inverse_kinematics(paper_params(), poses))
    monkeypatch.setattr(kinematics, "MAX_JACOBIAN_CONDITION", float(np.sort(cond)[1]))  # two poses at or above it
    i = int(np.flatnonzero(cond >= np.sort(cond)[1])[0])
    with pytest.raises(ReachError, match=rf"^pose {i} \(.*\) m is \(near\) singular: cond\(J\) = "):
        deflect(paper_params(), poses, CUTTING_WRENCH)

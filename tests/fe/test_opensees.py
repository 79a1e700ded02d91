"""The FE frame model (spr3pin.fe): its engine layer against hand formulas, then the 3-SPR frame against the
closed form. Where the two routes model the same thing (external wrench, platform weight) they agree to
round-off; under the limbs' own weight they differ by three named terms (spr3pin.fe.DIFFERENCES), and the
FE twist equals the closed form plus those terms to round-off."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from spr3pin.fe import opensees as fe
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect, normal_reaction
from spr3pin.paper.reproduce import configurations

from ..strategies import workspace_pose

needs_fe = pytest.mark.skipif(
    not fe.fe_available(),
    reason="OpenSeesPy is not installed (pip install 'spr3pin[fe]'; on Debian also apt-get install libblas3 liblapack3)",
)

#: Round-off bound of the FE solution relative to the largest twist component. Measured: 4e-11 to 1e-10
#: with rigid_factor = 1e3 (the error grows like rigid_factor * 4e-14: conditioning of the dense LU).
ROUNDOFF = 1e-8

POSES = [
    (0.0, -0.2, 1.42),  # configuration (1)
    (0.75, -0.2, 1.42),  # configuration (2)
    (-0.75, -0.2, 1.30),
    (0.0, 0.55, 1.30),
    (0.0, -0.95, 1.54),
    (0.5, -0.7, 1.30),
    (-0.3, 0.3, 1.50),
]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


# ------------------------------------------------------------------ principal axes (engine-independent)


@st.composite
def psd3(draw, rank: int = 3):
    a = draw(arrays(np.float64, (3, 3), elements=st.floats(-1.0, 1.0)))
    k = np.array(draw(st.lists(st.floats(1e-3, 1e3), min_size=3, max_size=3)))
    k[rank:] = 0.0
    q, _ = np.linalg.qr(a + 3.0 * np.eye(3))
    K = q @ np.diag(k) @ q.T
    return 0.5 * (K + K.T)


@given(psd3())
def test_principal_springs_reproduce_a_coupled_stiffness(K):
    k, V = fe.principal_springs(K)
    assert np.allclose(V.T @ V, np.eye(3), atol=1e-12)
    assert np.abs((V * k) @ V.T - K).max() <= 1e-12 * np.abs(K).max()


@given(psd3(rank=2))
def test_principal_springs_leave_a_zero_eigenvalue_free(K):
    k, V = fe.principal_springs(K)
    assert (k == 0.0).sum() == 1
    assert np.abs((V * k) @ V.T - K).max() <= 1e-11 * np.abs(K).max()


def test_principal_springs_reject_indefinite():
    with pytest.raises(fe.InputError):
        fe.principal_springs(np.diag([1.0, -1.0, 2.0]))


def test_missing_engine_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "openseespy.opensees", None)
    monkeypatch.setitem(sys.modules, "openseespy", None)
    with pytest.raises(fe.FEUnavailableError, match=r"spr3pin\[fe\]"):
        fe._ops()


# ------------------------------------------------------------------------ engine layer: a hand-solved case


def _cantilever_by_hand(x, Cs, Cr, beam, F, M, w):
    """Tip twist of: fixed node 0 -> coupled spring (Cs, Cr) -> node 1 -> beam (EA, EI, GJ) along e, length l,
    with a uniform load w -> node 2 -> rigid offset -> node 3, loaded by (F, M) at node 3."""
    x1, x2, x3 = x[1], x[2], x[3]
    l = np.linalg.norm(x2 - x1)
    e = (x2 - x1) / l
    EA, EI, GJ = beam
    Wt = w * l  # resultant of the distributed load, at the middle of the beam
    # the spring carries everything: force and moment about node 1
    f1 = F + Wt
    m1 = M + np.cross(x3 - x1, F) + np.cross(0.5 * l * e, Wt)
    u1, th1 = Cs @ f1, Cr @ m1
    # cantilever clamped at node 1: tip force F, tip moment M2, uniform load w
    M2 = M + np.cross(x3 - x2, F)

    def perp(v):
        return v - (v @ e) * e

    Fp, Mp, wp = perp(F), perp(M2), perp(w)
    u2 = (F @ e) * l / EA * e + (w @ e) * l**2 / (2 * EA) * e
    u2 = u2 + l**3 / (3 * EI) * Fp + l**2 / (2 * EI) * np.cross(Mp, e) + l**4 / (8 * EI) * wp
    th2 = (M2 @ e) * l / GJ * e + l / EI * Mp + l**2 / (2 * EI) * np.cross(e, Fp) + l**3 / (6 * EI) * np.cross(e, wp)
    # rigid-body propagation to the tip
    th_tip = th1 + th2
    u_tip = u1 + np.cross(th1, x3 - x1) + u2 + np.cross(th2, x3 - x2)
    return np.concatenate([u_tip, th_tip])


@needs_fe
def test_cantilever_with_coupled_spring_and_rigid_offset_matches_hand_formula():
    rng = np.random.default_rng(7)

    def spd(scale):
        a = rng.normal(size=(3, 3))
        return scale * (a @ a.T + 0.5 * np.eye(3))

    Cs, Cr = spd(1e-8), spd(1e-7)  # coupled translational and rotational compliances (m/N, rad/(N m))
    x = np.array([[0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.9, -0.1, 0.6], [1.0, 0.2, 0.1]])
    beam = (3e8, 2e5, 1.5e5)
    fr = fe.Frame(
        nodes=x, fixed={0: (1, 1, 1, 1, 1, 1)},
        springs=(fe.Spring(0, 1, lin=np.linalg.inv(Cs), ang=np.linalg.inv(Cr)),),
        beams=(fe.Beam(1, 2, *beam, vecxz=np.array([0.0, 0.0, 1.0])),),
        rigid=((2, 3),),
    )
    F, M, w = np.array([120.0, -80.0, 45.0]), np.array([7.0, -3.0, 11.0]), np.array([-30.0, 55.0, 20.0])
    sol = fe.solve_frame(fr, {
        "tip": fe.LoadCase(nodal=((3, np.concatenate([F, M])),)),
        "uniform": fe.LoadCase(beam_uniform=((0, w),)),
    })
    zero = np.zeros(3)
    assert rel(sol["tip"].disp[3], _cantilever_by_hand(x, Cs, Cr, beam, F, M, zero)) < 1e-9
    assert rel(sol["uniform"].disp[3], _cantilever_by_hand(x, Cs, Cr, beam, zero, zero, w)) < 1e-9
    # the reaction at the support is minus the applied resultant
    assert np.allclose(sol["tip"].reaction[0, :3], -F, rtol=1e-9)


# -------------------------------------------------------------------------------- the 3-SPR frame model


@needs_fe
@pytest.mark.parametrize("pose", POSES)
def test_fe_compliance_equals_eq20_to_roundoff(params, pose):
    """External wrench: the FE springs are the paper's lumped components, so C_FE = J^-1 Cbar J^-T (Eq. 20).
    The S joint's x4 row, the P joint's x4 spring, the R joint's x5/z5-angular penalties and the tube's
    torsion carry no load or are taken up by the limb's rotation about s5 (Eq. 25's infinity)."""
    C_fe = fe.fe_compliance(params, pose)
    C_cf = deflect(params, pose).compliance[0]
    assert rel(C_fe, C_cf) < ROUNDOFF
    assert rel(C_fe, C_fe.T) < ROUNDOFF


@needs_fe
@settings(max_examples=8)
@given(workspace_pose())
def test_fe_external_twist_over_the_workspace(pose):
    from spr3pin.spr3.params import paper_params

    p = paper_params()
    f = fe.fe_deflect(p, pose, CUTTING_WRENCH)
    assert rel(f.parts["external"], deflect(p, pose, CUTTING_WRENCH).parts["external"][0]) < ROUNDOFF


@needs_fe
def test_dropping_the_limb_body_coupling_is_the_closed_form_without_it(params):
    """Without the coupling spring the FE beam has no axial-bending coupling: the difference is exactly
    Table 2's c_y4z4,L_body (the closed form with it set to zero agrees to round-off)."""
    pose = POSES[5]
    C_fe = fe.fe_compliance(params, pose, fe.FEOptions(lbody_coupling=False))
    no_cpl = params.replace(compliance__c_y4z4_lbody_min=0.0, compliance__c_y4z4_lbody_max=0.0)
    assert rel(C_fe, deflect(no_cpl, pose).compliance[0]) < ROUNDOFF
    assert rel(C_fe, deflect(params, pose).compliance[0]) > 1e-5  # the coupling itself is not round-off


@needs_fe
def test_mesh_and_penalty_do_not_change_the_answer(params):
    pose = POSES[6]
    ref = fe.fe_deflect(params, pose, CUTTING_WRENCH)
    for opts in (fe.FEOptions(n_span=1, n_overhang=1), fe.FEOptions(n_span=7, n_overhang=3),
                 fe.FEOptions(rigid_factor=1e2), fe.FEOptions(rigid_factor=1e4)):
        other = fe.fe_deflect(params, pose, CUTTING_WRENCH, opts)
        for part in fe.FE_PARTS:
            assert rel(other.parts[part], ref.parts[part]) < ROUNDOFF, (opts, part)


@needs_fe
@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("self_weight", ["uniform", "point"])
def test_gravity_is_the_closed_form_plus_the_named_differences(params, pose, self_weight):
    """Platform weight: a wrench at P, the same model: round-off. Limbs' weight: FE = closed form (with
    the minus sign of rho'') + the S joint's x4 row + rho''_ta + the beam split, to round-off; the FE beam
    gives the distributed load's effect without the rho'' formula."""
    p = params.replace(readings__self_weight=self_weight)
    f = fe.fe_deflect(p, pose)
    d = deflect(p, pose)
    assert rel(f.parts["gravity_platform"], d.parts["gravity_platform"][0]) < ROUNDOFF
    named = fe.named_differences(p, f, d)
    assert set(named) == set(fe.DIFFERENCES)
    assert rel(f.gravity_limbs, d.gravity_limbs[0] + sum(named.values())) < ROUNDOFF
    # the named terms are real modelling differences, well above round-off: S-joint row and rho''_ta
    # each move the limbs' part by more than 0.1 % (measured 0.5 % to 10 % on dthx over these poses)
    for k in ("s_joint_x4_row", "axial_self_weight"):
        assert np.abs(named[k]).max() > 1e-3 * np.abs(f.gravity_limbs).max(), k


@needs_fe
def test_fe_settles_the_minus_sign_of_rho2(params):
    """The FE limb carries its own weight with no rho'' formula: it agrees with the minus reading (after the
    named terms) to round-off, and is tens of percent off the printed sign of Eq. (34) (the sizes are in
    docs/fe.md, made by scripts/table8.py)."""
    for pose in POSES[:3]:
        for sign, close in (("minus", True), ("printed", False)):
            p = params.replace(readings__rho2_sign=sign)
            f = fe.fe_deflect(p, pose)
            d = deflect(p, pose)
            err = rel(f.gravity_limbs, d.gravity_limbs[0] + sum(fe.named_differences(p, f, d).values()))
            assert (err < ROUNDOFF) if close else (err > 0.2), (pose, sign, err)


@needs_fe
@pytest.mark.parametrize("pose", POSES[:3])
def test_fe_base_forces_are_the_closed_form_statics(params, pose):
    """The structure is statically determinate: the forces of the limbs on the base from the FE solution are
    rho_w = J^-T $w (Eq. 12) along z4, y4 and f_x4 of Eq. (11) along x4, whatever the compliances."""
    f = fe.fe_deflect(params, pose, CUTTING_WRENCH)
    d = deflect(params, pose, CUTTING_WRENCH)
    total = sum(f.base_forces_r4(k) for k in fe.FE_PARTS)  # (limb, [x4, y4, z4])
    scale = np.abs(total).max()
    assert np.abs(total[:, 2] - d.rho_w[0, :3]).max() < ROUNDOFF * scale
    assert np.abs(total[:, 1] - d.rho_w[0, 3:]).max() < ROUNDOFF * scale
    assert np.abs(total[:, 0] - normal_reaction(params, d.kin)[0]).max() < ROUNDOFF * scale


@needs_fe
def test_self_weight_none_has_no_fe_counterpart(params):
    with pytest.raises(fe.InputError, match="no FE counterpart"):
        fe.build_model(params.replace(readings__self_weight="none"), POSES[0])


# ------------------------------------------------------------------------------------------------- CLI


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "spr3pin", *args], capture_output=True, text=True, timeout=300)


@needs_fe
def test_cli_fe_json_and_text(params):
    pose = configurations(params)["1"]
    r = _run("fe", "--pose", *map(str, pose), "--wrench", *map(str, CUTTING_WRENCH), "--json")
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)
    d = deflect(params, pose, CUTTING_WRENCH)
    assert rel(rec["fe"]["external"], d.parts["external"][0]) < ROUNDOFF
    assert rel(rec["closed_form"]["gravity"], d.gravity[0]) < 1e-12
    assert np.abs(rec["residual_after_named"]["total"]).max() < ROUNDOFF * np.abs(rec["fe"]["total"]).max()
    t = _run("fe", "--pose", *map(str, pose))
    assert t.returncode == 0 and "s_joint_x4_row" in t.stdout and "$t,GL" in t.stdout


def test_cli_fe_bad_input_is_one_line_exit_2():
    r = _run("fe", "--pose", "0", "-0.2", "0.01")
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "Process 0 Terminating" not in ln]
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in r.stderr


@needs_fe
def test_docs_table8_is_what_the_script_prints():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    r = subprocess.run([sys.executable, str(root / "scripts" / "table8.py"), "--check", str(root / "docs" / "fe.md")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr

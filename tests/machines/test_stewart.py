"""The 6-UPS Gough-Stewart platform (machines/stewart) through the generic path alone, against the
textbook statics written here from machines/stewart/geometry.toml (not from the package's model).

Textbook statics (rigid legs but for one axial spring k_i each, U and S joints ideal). At a pose with the
tool frame at p and the platform rotated by R from the reference, the platform joint centres are
B_i = O' + R (B_i0 - O), O' = p - R (0, 0, tool_offset), and leg i has the unit vector u_i = (B_i - A_i) / L_i.
A twist t = [v; omega] of the tool frame (world axes, v of its origin) changes leg i's length by

    dL_i = u_i . (v + omega x (B_i - p)) = (J t)_i,   J's row i = [u_i^T, ((B_i - p) x u_i)^T],

so with the actuators locked the springs deflect by J t, their forces are f = diag(k) J t, and the
stiffness at the tool frame is K = J^T diag(k) J, the compliance C = K^-1: t = C w under a wrench
w = [F; M about p]. The platform's weight is the wrench [m g; (c - p) x m g], c its centre of mass.

The legs' weight. Leg i is two bodies on its axis: the cylinder (m_1, centre d_1 from A_i, turning about
the U joint with the leg) and the rod (m_2, centre d_2 from B_i, i.e. L_i - d_2 from A_i, sliding along
the leg). For the platform twist t (B_i moves by v_B = v + omega x (B_i - p)), the leg turns about A_i
with the normal part of v_B over L_i, and the rod slides with u_i . v_B too, so the centres move by

    cylinder: (d_1 / L_i) v_B_perp,    rod: ((L_i - d_2) / L_i) v_B_perp + (u_i . v_B) u_i,

(v_perp = v - (u . v) u). The virtual work of their weights W_1, W_2 is v_B . F_i with

    F_i = (d_1 W_1_perp + (L_i - d_2) W_2_perp) / L_i + (W_2 . u_i) u_i,

the force the leg's weight puts on the platform at B_i through the S joint: of the normal components the
S joint takes the lever-rule shares d_1 / L_i and (L_i - d_2) / L_i, the U joint at the base the rest
((L_i - d_1) / L_i and d_2 / L_i), and of the axial components the cylinder's goes straight into the U
joint while the rod's (W_2 . u_i) rides on the leg spring and so reaches the platform at B_i. The U joint
also takes the torsion about the leg (none here: the centres are on the axis). The legs' weight is the
wrench sum_i [F_i; (B_i - p) x F_i]; the spring forces it causes are diag(k) J C of it.

Tolerances: the package's model is the URDF, whose numbers are written to 12 significant digits: its
geometry is the geometry file's to delta = 5e-13 relative. J's entries are products of two such numbers
(2 delta), K = J^T k J of two J's (4 delta), and the solve for C amplifies a relative error of K by at most
its condition number kappa (~1e2 here): the tolerance is 4 delta kappa relative to the largest entry
(~2e-10; measured 4e-12 to 1e-11, scripts/stewart_study.py). The twists are C times wrenches the test computes in double precision
(the same bound). The generated files' numbers are compared to 1e-11 relative (their 12 digits).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.errors import InputError
from spr3pin.studies.machine_compensate import compensate

from ..generated import same_numbers
from ..scripts import load_script

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
DIR = ROOT / "machines" / "stewart"
DATA = tomllib.loads((DIR / "geometry.toml").read_text(encoding="utf-8"))
G, MS = DATA["geometry"], DATA["mass"]
K_LEG = DATA["stiffness"]["leg_axial"]
GRAV = np.array(DATA["gravity"]["vector"], float)
DELTA = 5e-13  # the URDF's 12 significant digits
HOME = np.array([0.0, 0.0, G["home_height"] + G["tool_offset"]])


def script():
    return load_script("make_stewart")


@pytest.fixture(scope="module")
def stewart():
    return cd.load(DIR)


# ------------------------------------------------------------------ the textbook, from geometry.toml alone


def reference_points() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_i, B_i0, O): the joint centres of geometry.toml's header, written out again."""
    deg = np.pi / 180
    a = np.array([120 * k + s * G["base_half_angle_deg"] for k in range(3) for s in (-1, 1)]) * deg
    b = np.array([120 * k + s * (60 - G["platform_half_angle_deg"]) for k in range(3) for s in (-1, 1)]) * deg
    o_ref = np.array([0.0, 0.0, G["home_height"]])
    A = np.array([[G["base_radius"] * np.cos(x), G["base_radius"] * np.sin(x), 0.0] for x in a])
    B = np.array([o_ref + [G["platform_radius"] * np.cos(x), G["platform_radius"] * np.sin(x), 0.0] for x in b])
    return A, B, o_ref


def textbook(p: np.ndarray, R: np.ndarray) -> dict[str, np.ndarray]:
    """The module docstring's J, C, the platform's and the legs' weight wrenches at the tool pose (p, R)."""
    A, B0, o_ref = reference_points()
    Op = p - R @ np.array([0.0, 0.0, G["tool_offset"]])
    B = Op + (B0 - o_ref) @ R.T
    L = np.linalg.norm(B - A, axis=1)
    u = (B - A) / L[:, None]
    J = np.hstack([u, np.cross(B - p, u)])
    K = J.T @ (K_LEG * np.eye(6)) @ J
    C = np.linalg.inv(K)
    W = MS["platform"] * GRAV
    c = Op + R @ np.array(MS["platform_com"], float)
    w_platform = np.concatenate([W, np.cross(c - p, W)])
    W1, W2, d1, d2 = MS["leg_lower"] * GRAV, MS["leg_upper"] * GRAV, MS["leg_lower_com"], MS["leg_upper_com"]
    w_legs = np.zeros(6)
    for i in range(6):
        perp = np.eye(3) - np.outer(u[i], u[i])
        F = (d1 * perp @ W1 + (L[i] - d2) * perp @ W2) / L[i] + (W2 @ u[i]) * u[i]
        w_legs += np.concatenate([F, np.cross(B[i] - p, F)])
    return {"J": J, "C": C, "w_platform": w_platform, "w_legs": w_legs, "lengths": L, "rtol": 4 * DELTA * np.linalg.cond(K)}


def close(a: np.ndarray, b: np.ndarray, rtol: float) -> bool:
    return bool(np.abs(np.asarray(a) - np.asarray(b)).max() <= rtol * np.abs(b).max())


# ------------------------------------------------------------------ the generated files


def test_files_are_those_the_script_writes():
    """Compared as numbers (tests/generated.py, spr3pin.numtext): the files' 12 significant digits may differ
    in the last across platforms."""
    texts = script().files(DATA)
    assert texts
    for name, text in texts.items():
        msg = same_numbers(text, (DIR / name).read_text(encoding="utf-8"), DIR / name)
        assert msg is None, msg


def test_closure_frames_coincide_at_zero_joint_values(stewart):
    """The rule of docs/machines.md: each closure's frame pair is one frame at q = 0 (to the URDF's 12
    significant digits: angles of ~1 rad to 1e-12, times the legs' ~1 m)."""
    q = np.zeros(stewart.model.nq)
    pin.framesForwardKinematics(stewart.model, stewart.data, q)
    for i in range(2, 7):
        a = stewart.data.oMf[stewart.model.getFrameId(f"closure{i}_A")]
        b = stewart.data.oMf[stewart.model.getFrameId(f"closure{i}_B")]
        assert np.abs(a.homogeneous - b.homogeneous).max() < 1e-11
    assert np.abs(stewart.data.oMf[stewart.tool_id].translation - HOME).max() < 1e-12


# ------------------------------------------------------------------ statics against the textbook


POSES = [(HOME, None), (HOME + [0.05, -0.03, 0.04], None), (HOME + [-0.04, 0.05, 0.02], (0.06, -0.04, 0.12))]
WRENCH = np.array([120.0, -80.0, 300.0, 15.0, -20.0, 10.0])


@pytest.mark.parametrize(("position", "rpy"), POSES)
def test_compliance_and_twists_against_the_textbook(stewart, position, rpy):
    """C, the twist under a wrench and under the platform's weight, the spring forces: the textbook's to 1e-12
    at the pose the package assembled (its placement read back; the orientation is the reference one when
    no rpy is given, the platform level here)."""
    d = mm.deflect(stewart, mm.as_pose(position, rpy=rpy), WRENCH)
    p, R = d.placement[:3, 3], d.placement[:3, :3]
    assert np.abs(p - position).max() < 1e-12
    assert np.abs(R - (np.eye(3) if rpy is None else pin.rpy.rpyToMatrix(*rpy))).max() < 1e-12  # reference orientation if not given
    tb = textbook(p, R)
    strokes = np.array([d.q[stewart.model.idx_qs[stewart.model.getJointId(f"leg{i}_p")]] for i in range(1, 7)])
    A, B0, _ = reference_points()
    assert close(np.linalg.norm(B0 - A, axis=1) + strokes, tb["lengths"], 4 * DELTA)  # the actuators' lengths
    assert close(d.compliance, tb["C"], tb["rtol"])
    assert close(d.parts["external"], tb["C"] @ WRENCH, tb["rtol"])
    assert close(d.parts["gravity/platform"], tb["C"] @ tb["w_platform"], tb["rtol"])
    f = K_LEG * tb["J"] @ tb["C"] @ WRENCH
    assert close(np.array([d.spring_forces["external"][f"leg{i}/axial"][0] for i in range(1, 7)]), f, tb["rtol"])


@pytest.mark.parametrize(("position", "rpy"), POSES)
def test_the_legs_weight_against_the_hand_computation(stewart, position, rpy):
    """The legs' weight (the module docstring's F_i at B_i): the twist and each leg spring's force; the whole
    weight is the platform's plus the legs' (the U and S links are massless: 'other' is zero)."""
    d = mm.deflect(stewart, mm.as_pose(position, rpy=rpy))
    tb = textbook(d.placement[:3, 3], d.placement[:3, :3])
    assert close(d.parts["gravity/legs"], tb["C"] @ tb["w_legs"], tb["rtol"])
    f = K_LEG * tb["J"] @ tb["C"] @ tb["w_legs"]
    assert close(np.array([d.spring_forces["gravity/legs"][f"leg{i}/axial"][0] for i in range(1, 7)]), f, tb["rtol"])
    assert close(d.parts["gravity"], tb["C"] @ (tb["w_platform"] + tb["w_legs"]), tb["rtol"])
    assert np.abs(d.parts["gravity/other"]).max() <= DELTA * np.abs(d.parts["gravity"]).max()
    f_all = np.array([d.spring_forces["gravity"][f"leg{i}/axial"][0] for i in range(1, 7)])
    assert close(f_all, K_LEG * tb["J"] @ tb["C"] @ (tb["w_platform"] + tb["w_legs"]), tb["rtol"])
    assert (f_all < 0).all()  # every leg in compression (f = k dL)


def test_the_legs_weight_wrench_is_the_gradient_of_their_potential():
    """The hand derivation of F_i against finite differences: the legs' weight wrench is minus the derivative
    of their potential energy sum m g.c (centres c at A_i + d_1 u_i and B_i - d_2 u_i) along each platform
    twist (B_i -> p + e v + exp(e [omega]) (B_i - p)); central differences, step 1e-6, error O(e^2) ~ 1e-12
    relative, round-off ~ 1e-16 * 1e3 N m / 1e-6 ~ 1e-7 N against forces of ~1e2 N: 1e-8 relative."""
    A, B0, o_ref = reference_points()
    p, R = HOME + [0.03, 0.02, -0.04], pin.rpy.rpyToMatrix(0.05, -0.03, 0.1)
    Op = p - R @ np.array([0.0, 0.0, G["tool_offset"]])
    B = Op + (B0 - o_ref) @ R.T

    def potential(t: np.ndarray) -> float:
        Bt = p + t[:3] + (B - p) @ pin.exp3(t[3:]).T
        u = (Bt - A) / np.linalg.norm(Bt - A, axis=1)[:, None]
        c1, c2 = A + MS["leg_lower_com"] * u, Bt - MS["leg_upper_com"] * u
        return float(-(MS["leg_lower"] * c1 @ GRAV).sum() - (MS["leg_upper"] * c2 @ GRAV).sum())

    e = 1e-6
    grad = np.array([(potential(e * n) - potential(-e * n)) / (2 * e) for n in np.eye(6)])
    w = textbook(p, R)["w_legs"]
    assert close(-grad, w, 1e-8)


# ------------------------------------------------------------------ 6-axis compensation


@pytest.mark.parametrize("rpy", [None, (0.05, -0.08, 0.1)])
def test_six_axis_compensation_puts_the_loaded_tool_pose_on_target(stewart, rpy):
    """Six legs correct position and orientation: at the corrected command the loaded tool frame (its
    placement moved by the twist there, computed again here) is the target pose to the assembly's tolerance
    (1e-12), from a deflection of ~1e-5 m and ~1e-6 rad; without an rpy the target orientation is the
    reference one the pose assembles to."""
    target = mm.as_pose(HOME + [0.03, 0.02, 0.02], rpy=rpy)
    c = compensate(stewart, target, WRENCH)
    assert c.corrected_axes == 6
    R_star = np.eye(3) if rpy is None else pin.rpy.rpyToMatrix(*rpy)
    d = mm.deflect(stewart, q=c.q_command, wrench=WRENCH)
    p, R = d.placement[:3, 3] + d.parts["total"][:3], pin.exp3(d.parts["total"][3:]) @ d.placement[:3, :3]
    before = mm.deflect(stewart, target, WRENCH).parts["total"]
    assert np.abs(before[:3]).max() > 1e-6 and np.abs(before[3:]).max() > 1e-7
    assert np.abs(p - target.position).max() < 1e-12
    assert np.abs(pin.log3(R @ R_star.T)).max() < 1e-12
    assert np.abs(c.residual_translation).max() < 1e-12 and np.abs(c.residual_rotation).max() < 1e-12
    with_axis = compensate(stewart, mm.as_pose(target.position, [0.0, 0.0, 1.0]), WRENCH)  # five axes: the spin is left
    assert with_axis.corrected_axes == 5 and with_axis.residual_off_axis < 1e-12
    assert abs(with_axis.residual_about_axis) > 0.1 * np.linalg.norm(with_axis.rotation_uncompensated)


def test_a_full_orientation_is_refused_on_a_five_axis_machine():
    with pytest.raises(InputError, match="six actuators"):
        compensate(cd.load(ROOT / "machines" / "hybrid5"), mm.as_pose([0.0, -0.2226, 1.8786], rpy=[0.0, 0.0, 0.0]))


# ------------------------------------------------------------------ invariants (hypothesis)


MIRROR = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # y -> -y: velocities (1, -1, 1), rotations (-1, 1, -1)


@settings(max_examples=15, deadline=None)
@given(x=st.floats(-0.08, 0.08), z=st.floats(-0.05, 0.05), pitch=st.floats(-0.15, 0.15))
def test_compliance_is_mirror_symmetric_and_positive_definite(x, z, pitch):
    """The machine is its own mirror image in the xz-plane (legs 1<->2, 3<->6, 4<->5): at a pose in that plane
    with a mirror-symmetric orientation the compliance is T C T, T = diag(1, -1, 1, -1, 1, -1) (rotations are
    pseudovectors); C is symmetric positive definite at every pose. Tolerance: the file's mirror symmetry holds
    to its 12 digits, so as the textbook comparison: 4 delta cond(K), cond(K) = cond(C)."""
    m = cd.load(DIR)
    d = mm.deflect(m, mm.as_pose(HOME + [x, 0.0, z], rpy=[0.0, pitch, 0.0]))
    R = d.placement[:3, :3]
    M3 = np.diag([1.0, -1.0, 1.0])
    assert np.abs(M3 @ R @ M3 - R).max() < 1e-12  # the pose is in the mirror plane
    C = d.compliance
    assert close(C, C.T, 1e-13)
    assert close(MIRROR @ C @ MIRROR, C, 4 * DELTA * np.linalg.cond(C))
    assert np.linalg.eigvalsh(0.5 * (C + C.T)).min() > 0

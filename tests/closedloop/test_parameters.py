"""The named parameters of a machine from files (closedloop.parameters) and the machine written back
(closedloop.export): listing, setting, round trips, what each parameter scales, bad values."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.closedloop import parameters as cp
from spr3pin.closedloop.derivatives import derivatives as cd_derivatives
from spr3pin.closedloop.export import write_machine
from spr3pin.errors import InputError

from .test_description import cantilever

HYBRID5 = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"


@pytest.fixture(scope="module")
def h5():
    return cd.load(HYBRID5)


@pytest.fixture(scope="module")
def pose(h5):
    return mm.as_pose(h5.workspace.centre + [0.1, 0.05, 0.0])


@pytest.fixture(scope="module")
def q0(h5, pose):
    return mm.assemble(h5, pose)


def test_names_units_and_values(h5):
    ps = {p.name: p for p in cp.parameters(h5)}
    assert ps["spring.head/C_drive"].value == 1.0 and ps["spring.head/C_drive"].unit == "1"
    # a block with terms in several groups lists them; a one-group block does not
    assert "spring.lumped/limb1.s_joint" in ps and "spring.head/C_drive.C_drive" not in ps
    assert ps["mass.head_spindle"].value == 65.0 and ps["mass.head_spindle"].unit == "kg"
    assert "mass.tip" not in ps  # massless frame links are not bodies
    assert ps["gravity"].value == pytest.approx(9.81, abs=0) and ps["gravity"].unit == "m/s^2"
    assert all(p.value == p.file_value for p in ps.values())


def test_with_values_round_trips_and_leaves_the_original(h5):
    before = cp.values(h5)
    blocks = h5.blocks
    new = {"spring.lumped/limb2": 1.37, "spring.lumped/limb3.p_joint": 0.8, "mass.platform": 150.0, "gravity": 9.5}
    m2 = cp.with_values(h5, new)
    after = cp.values(m2)
    assert {k: after[k] for k in new} == new
    assert all(after[k] == v for k, v in before.items() if k not in new)
    assert cp.values(h5) == before and h5.blocks is blocks and not h5.settings
    assert float(np.linalg.norm(h5.model.gravity.linear)) == pytest.approx(9.81, abs=0)
    # setting again starts from the files, not from the changed machine
    m3 = cp.with_values(m2, {"spring.lumped/limb2": 1.0})
    assert cp.values(m3)["spring.lumped/limb2"] == 1.0
    for a, b in zip(m3.blocks, h5.blocks):
        if a.name == "lumped/limb2":
            assert all(np.array_equal(x, y) for ta, tb in zip(a.terms, b.terms) for x, y in zip(ta.coefficients, tb.coefficients))


@pytest.mark.parametrize("s", [0.8, 1.4])
def test_compliance_block_scale_is_exact(h5, q0, s):
    """spring.NAME multiplies the block's compliance (every term, the gravity rest too) by exactly s."""
    name = "lumped/limb1"
    m2 = cp.with_values(h5, {f"spring.{name}": s})
    sp0, _ = mm.springs_at(h5, q0)
    sp1, _ = mm.springs_at(m2, q0)
    for b0, b1 in zip(sp0.blocks, sp1.blocks):
        f = s if b0.name == name else 1.0
        assert np.array_equal(b1.matrix, b0.matrix * f) or np.abs(b1.matrix - f * b0.matrix).max() <= 1e-15 * np.abs(b0.matrix).max()
        if b0.gravity_rest is not None:
            assert np.allclose(b1.gravity_rest, f * b0.gravity_rest, rtol=1e-15, atol=0)


def test_group_scale_scales_only_its_terms(h5, q0):
    m2 = cp.with_values(h5, {"spring.lumped/limb1.s_joint": 2.0})
    _, t0 = mm.springs_at(h5, q0)
    _, t1 = mm.springs_at(m2, q0)
    for a, b in zip(t0["lumped/limb1"], t1["lumped/limb1"]):
        assert np.array_equal(b.matrix, a.matrix * (2.0 if a.group == "s_joint" else 1.0))


def test_gravity_scales_everything_gravity_does(h5, q0):
    d0 = mm.deflect(h5, q=q0)
    d1 = mm.deflect(cp.with_values(h5, {"gravity": 2 * 9.81}), q=q0)
    for part in ("gravity", "gravity/limbs", "gravity/head"):
        assert np.allclose(d1.parts[part], 2 * d0.parts[part], rtol=1e-12, atol=0)
    assert np.array_equal(d1.compliance, d0.compliance)


def _link_com_world(m, urdf: str, link: str) -> np.ndarray:
    el = next(lk for lk in ET.fromstring(urdf).iter("link") if lk.get("name") == link)
    origin = el.find("inertial/origin")
    xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()]) if origin is not None else np.zeros(3)
    return m.data.oMf[m.model.getFrameId(link)].act(xyz)


def test_mass_moves_the_centre_of_mass_and_the_gravity_twist_linearly(h5, q0):
    """mass.LINK: the total mass and first moment change by dm at the link's own centre of mass (its URDF
    inertial, placed by the frame of the link); the gravity twist is linear in the mass."""
    link, dm = "head_spindle", 20.0
    ms = [cp.with_values(h5, {f"mass.{link}": 65.0 + k * dm}) for k in (0, 1, 2)]
    M0 = pin.computeTotalMass(h5.model)
    c0 = pin.centerOfMass(h5.model, h5.data, q0)
    c1 = pin.centerOfMass(ms[1].model, ms[1].data, q0)
    pin.framesForwardKinematics(h5.model, h5.data, q0)
    cL = _link_com_world(h5, h5.source.urdf, link)
    assert pin.computeTotalMass(ms[1].model) == pytest.approx(M0 + dm, rel=1e-14)
    assert np.allclose((M0 + dm) * c1, M0 * c0 + dm * cL, rtol=0, atol=1e-10 * M0)
    t = [mm.deflect(m, q=q0).parts["gravity"] for m in ms]
    assert np.abs(t[2] - 2 * t[1] + t[0]).max() < 1e-9 * np.abs(t[1] - t[0]).max()
    assert np.abs(t[1] - t[0]).max() > 1e-3 * np.abs(t[0]).max()


def test_mass_scales_the_link_inertia_about_its_centre(h5):
    """A joint whose only body is the link: its Pinocchio inertia keeps the lever, mass and rotational
    inertia scale by the same factor."""
    j = h5.model.getJointId("head_a")
    m2 = cp.with_values(h5, {"mass.head_spindle": 65.0 * 1.5})
    a, b = h5.model.inertias[j], m2.model.inertias[j]
    assert b.mass == pytest.approx(1.5 * a.mass, rel=1e-14)
    assert np.allclose(b.lever, a.lever, rtol=0, atol=1e-14)
    assert np.allclose(b.inertia, 1.5 * a.inertia, rtol=1e-13, atol=0)


@pytest.fixture
def beam_with_spring(tmp_path):
    """A 2-segment cantilever: bending as a [[beam]], the axial joints as one stiffness [[spring]] block."""
    m = cantilever(tmp_path, 2, 1.0, 3.0e4, 2.0e8)
    (tmp_path / "beam.springs.toml").write_text(
        '[[beam]]\nname = "beam"\nlength = 1.0\nbending = ["b1", "b2"]\nEI = 3.0e4\n\n'
        '[[spring]]\nname = "axial"\njoints = ["x1", "x2"]\nkind = "stiffness"\ngroup = "axial"\nmatrix = [[4e8, 0], [0, 4e8]]\n')
    assert m is not None
    return cd.load(tmp_path)


def test_stiffness_block_and_beam(beam_with_spring):
    """spring.NAME of a stiffness block multiplies its stiffness by s (the axial twist by 1/s); beam.NAME.EI
    sets EI (the bending tip twist by EI0 / EI)."""
    m = beam_with_spring
    ps = {p.name: p for p in cp.parameters(m)}
    assert ps["beam.beam.EI"].value == 3.0e4 and ps["beam.beam.EI"].unit == "N m^2"
    assert "spring.beam/b1" not in ps and "spring.axial" in ps
    q = np.zeros(m.model.nq)
    w = [10.0, 0.0, -100.0, 0, 0, 0]
    d0 = mm.deflect(m, q=q, wrench=w)
    d1 = mm.deflect(cp.with_values(m, {"spring.axial": 2.5, "beam.beam.EI": 6.0e4}), q=q, wrench=w)
    assert d1.parts["external"][0] == pytest.approx(d0.parts["external"][0] / 2.5, rel=1e-12)
    assert d1.parts["external"][2] == pytest.approx(d0.parts["external"][2] / 2.0, rel=1e-12)


def test_written_machine_reads_back_as_the_same(h5, q0, tmp_path):
    new = {"spring.lumped/limb2": 1.37, "spring.head/A_bearing": 0.6, "spring.lumped/limb3.r_joint": 1.2,
           "mass.platform": 150.0, "gravity": 9.5}
    m2 = cp.with_values(h5, new)
    files = write_machine(m2, tmp_path / "out")
    m3 = cd.load(tmp_path / "out")
    assert set(files) == {"urdf", "closures", "springs"}
    assert all(p.value == p.file_value for p in cp.parameters(m3))
    v3 = cp.values(m3)
    assert v3["mass.platform"] == 150.0 and v3["gravity"] == pytest.approx(9.5, rel=1e-15)
    w = [300.0, -200.0, 100.0, 30.0, 20.0, -10.0]
    d2, d3 = mm.deflect(m2, q=q0, wrench=w), mm.deflect(m3, q=q0, wrench=w)
    for part in ("external", "gravity", "gravity/limbs", "total"):
        assert np.allclose(d3.parts[part], d2.parts[part], rtol=1e-12, atol=1e-18), part
    assert "spring.lumped/limb2 = 1.37" in files["springs"].read_text()


def test_written_beam_machine(beam_with_spring, tmp_path):
    m2 = cp.with_values(beam_with_spring, {"beam.beam.EI": 5.0e4, "spring.axial": 0.5})
    write_machine(m2, tmp_path / "w")
    m3 = cd.load(tmp_path / "w")
    assert cp.values(m3)["beam.beam.EI"] == 5.0e4
    q, w = np.zeros(m2.model.nq), [10.0, 0.0, -100.0, 0, 0, 0]
    assert np.allclose(mm.deflect(m3, q=q, wrench=w).compliance, mm.deflect(m2, q=q, wrench=w).compliance, rtol=1e-14, atol=0)


def test_write_refuses_the_machines_own_folder_and_a_foreign_one(h5, tmp_path):
    with pytest.raises(InputError, match="own files"):
        write_machine(h5, HYBRID5)
    (tmp_path / "other.urdf").write_text("<robot/>")
    with pytest.raises(InputError, match="other machine files"):
        write_machine(h5, tmp_path)


@pytest.mark.parametrize("name, value, match", [
    ("spring.lumped/limb", 1.0, "closest: spring.lumped/limb"),
    ("mass.platfrom", 1.0, "closest: mass.platform"),
    ("spring.head/C_drive", float("nan"), "finite"),
    ("spring.head/C_drive", float("inf"), "finite"),
    ("spring.head/C_drive", 0.0, "> 0"),
    ("spring.head/C_drive", -1.0, "> 0"),
    ("mass.platform", -1.0, ">= 0"),
    ("gravity", -9.81, ">= 0"),
    ("gravity", "fast", "a number"),
    ("gravity", True, "a number"),
])
def test_bad_values(h5, name, value, match):
    with pytest.raises(InputError, match=match):
        cp.with_values(h5, {name: value})


# ------------------------------------------------------------------------------------------ derivatives


def _central(m, q, name, rel_step=1e-4, wrench=None):
    v = cp.values(m)[name]
    h = rel_step * v
    d = [mm.deflect(cp.with_values(m, {name: v + s * h}), q=q, wrench=wrench) for s in (1.0, -1.0)]
    return (d[0].compliance - d[1].compliance) / (2 * h), (d[0].parts["gravity"] - d[1].parts["gravity"]) / (2 * h)


def _close(exact, fd, tol):
    scale = np.abs(exact).max()
    return np.abs(exact - fd).max() <= tol * scale if scale > 0 else np.abs(fd).max() == 0


H5_NAMES = ["spring.lumped/limb1", "spring.head/A_bearing", "spring.lumped/limb2.s_joint", "spring.lumped/limb3.r_joint",
            "gravity", "mass.platform", "mass.head_spindle", "mass.limb1_body"]


def test_derivatives_against_central_differences(h5, q0):
    """closedloop.derivatives (unit-load shares, exact) against central differences of the whole statics,
    at a machine whose scales are away from 1 (the derivative is share / p, not the share)."""
    m = cp.with_values(h5, {"spring.lumped/limb1": 1.2, "spring.head/A_bearing": 0.7, "spring.lumped/limb3.r_joint": 1.5})
    d = cd_derivatives(m, q0, H5_NAMES)
    ref = mm.deflect(m, q=q0)  # the same statics, possibly on another code path: round-off of the largest entry
    assert np.abs(d.compliance - ref.compliance).max() <= 1e-12 * np.abs(ref.compliance).max()
    assert np.abs(d.gravity - ref.parts["gravity"]).max() <= 1e-12 * np.abs(ref.parts["gravity"]).max()
    for n in H5_NAMES:
        fdC, fdg = _central(m, q0, n)
        assert _close(d.d_compliance[n], fdC, 1e-6), n
        assert _close(d.d_gravity[n], fdg, 1e-6), n


def test_derivatives_of_stiffness_blocks_and_beams(beam_with_spring):
    m = cp.with_values(beam_with_spring, {"spring.axial": 1.3, "beam.beam.EI": 4.0e4})
    q = np.zeros(m.model.nq)
    d = cd_derivatives(m, q, ["spring.axial", "beam.beam.EI"])
    for n in ("spring.axial", "beam.beam.EI"):
        fdC, _ = _central(m, q, n)
        assert _close(d.d_compliance[n], fdC, 1e-6), n
    # axial compliance 1 / (p k) per joint: d C_xx / d p = -C_xx / p exactly
    assert d.d_compliance["spring.axial"][0, 0] == pytest.approx(-d.compliance[0, 0] / 1.3, rel=1e-12)


def test_derivatives_refuse_unknown_names(h5, q0):
    with pytest.raises(InputError, match="closest"):
        cd_derivatives(h5, q0, ["spring.lumped/limb9"])


_SCALES = ["spring.head/C_bearing", "spring.lumped/limb1", "spring.lumped/limb1.s_joint", "spring.lumped/limb2.r_joint", "gravity"]


@settings(max_examples=25, deadline=None)
@given(a=st.dictionaries(st.sampled_from(_SCALES), st.floats(0.25, 4.0)), b=st.dictionaries(st.sampled_from(_SCALES), st.floats(0.25, 4.0)))
def test_settings_compose_from_the_files(h5, q0, a, b):
    """Setting a then b is setting {a, b} at once (every value starts from the files): the same values and the
    same springs at a configuration, bit for bit."""
    m1 = cp.with_values(cp.with_values(h5, a), b)
    m2 = cp.with_values(h5, {**a, **b})
    assert cp.values(m1) == cp.values(m2)
    s1, _ = mm.springs_at(m1, q0)
    s2, _ = mm.springs_at(m2, q0)
    for x, y in zip(s1.blocks, s2.blocks):
        assert np.array_equal(x.matrix, y.matrix)
        assert (x.gravity_rest is None and y.gravity_rest is None) or np.array_equal(x.gravity_rest, y.gravity_rest)


def test_derivatives_on_the_stewart_platform():
    """Stiffness blocks (the legs' axial springs) and link masses of the Stewart platform: exact derivatives
    against central differences at a tilted pose."""
    m0 = cd.load(HYBRID5.parent / "stewart")
    m = cp.with_values(m0, {"spring.leg2/axial": 1.3, "spring.leg5/axial": 0.8})
    ws = m.workspace
    q = mm.assemble(m, mm.as_pose(ws.centre + [0.02, -0.01, 0.0], rpy=[0.03, -0.02, 0.05]))
    names = ["spring.leg1/axial", "spring.leg2/axial", "spring.leg5/axial", "mass.leg1_upper", "mass.leg3_lower", "gravity"]
    d = cd_derivatives(m, q, names)
    for n in names:
        fdC, fdg = _central(m, q, n)
        assert _close(d.d_compliance[n], fdC, 1e-6), n
        assert _close(d.d_gravity[n], fdg, 1e-6), n

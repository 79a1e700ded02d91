"""Modes of a machine from files (spr3pin.closedloop.machine_modes): a Gough-Stewart platform with massless
legs against its rigid-body model written here, and the 5-axis hybrid robot's physical checks."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import Pose, as_pose, assemble, deflect, rpy_matrix
from spr3pin.closedloop.machine_modes import machine_modes
from spr3pin.closedloop.parameters import parameters, with_values
from spr3pin.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from . import stewart_files as sf

HYBRID5 = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"


@pytest.fixture(scope="module")
def stewart(tmp_path_factory):
    return load(sf.write(tmp_path_factory.mktemp("stewart")))


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.03, -0.02, 0.04), (-0.025, 0.015, -0.03)])
def test_stewart_matches_the_rigid_platform_on_leg_springs(stewart, offset):
    """Independent model: the platform a rigid body (mass, inertia about its centre, at the tool point) on six
    axial leg springs: K = J^T diag(k) J (J the leg-length Jacobian of the tool twist), M the 6x6 rigid
    mass matrix; w^2 the eigenvalues of M^-1 K. Modal twists, effective masses and leg energies too."""
    m = stewart
    q = assemble(m, Pose(sf.HOME + sf.TOOL + np.asarray(offset)))
    mm = machine_modes(m, q=q)
    md = mm.modes
    # the geometry of the assembled pose: the platform's placement (Pinocchio's forward kinematics)
    pin.framesForwardKinematics(m.model, m.data, q)
    P = m.data.oMf[m.model.getFrameId("platform")]
    R, p = np.array(P.rotation), np.array(P.translation)
    tool, com = p + R @ sf.TOOL, p + R @ sf.COM
    J = sf.leg_jacobian(p, R, tool)
    Kx = J.T @ np.diag(sf.K) @ J
    Mx = sf.rigid_mass(R, com, tool)
    w2, phi = scipy.linalg.eigh(Kx, Mx)  # phi^T Mx phi = I: the tool twists at unit modal mass
    assert md.massless == (0,) and md.omega2.shape == (1, 6)
    assert np.abs(md.omega2[0] / w2 - 1).max() < 1e-9
    assert np.all(np.diff(w2) > 1e-3 * w2[0])  # distinct: the shapes are defined up to sign
    twist = md.twist[0]
    for k in range(6):
        s = np.sign(twist[:, k] @ phi[:, k])
        assert np.abs(s * twist[:, k] - phi[:, k]).max() < 1e-7 * np.abs(phi[:, k]).max()
        gamma = phi[:, k] @ Mx @ np.vstack([np.eye(3), np.zeros((3, 3))])  # uniform translation of the tool point
        assert np.allclose(md.effective_mass[0, :, k], gamma**2, rtol=1e-7, atol=1e-9 * sf.MASS)
        leg = 0.5 * sf.K * (J @ phi[:, k]) ** 2 / (0.5 * w2[k])
        assert np.allclose([md.energy[f"leg{i + 1}"][0, k] for i in range(6)], leg, atol=1e-9)
        assert mm.groups["legs_a"][0, k] == pytest.approx(leg[:3].sum(), abs=1e-9)
        assert mm.groups["legs_b"][0, k] == pytest.approx(leg[3:].sum(), abs=1e-9)
    # every mode's effective mass sums to the platform's mass along each axis
    assert np.allclose(md.effective_mass[0].sum(axis=1), sf.MASS, rtol=1e-9)


def test_hybrid5_physical_checks():
    """The 5-axis hybrid robot: positive ascending frequencies, energy shares (blocks and groups) summing to 1,
    the modal expansion with all modes (and the massless residual) equal to the statics' compliance, and an
    effective mass per axis at most the moving mass."""
    m = load(HYBRID5)
    q = assemble(m, Pose(np.array([0.1, -0.3, 1.9]), np.array([0.0, 0.0, 1.0])))
    mm = machine_modes(m, q=q)
    md = mm.modes
    f = md.frequency[0]
    assert np.all(f > 0) and np.all(np.diff(f) >= 0)
    assert np.allclose(sum(md.energy.values())[0], 1.0, atol=1e-9)
    assert np.allclose(sum(mm.groups.values())[0], 1.0, atol=1e-9)
    assert all(np.all(v >= -1e-12) for v in mm.groups.values())
    C = deflect(m, q=q).compliance
    assert np.abs(md.compliance()[0] - C).max() < 1e-8 * np.abs(C).max()
    moving = sum(Y.mass for Y in m.model.inertias[1:])
    assert np.all(md.effective_mass[0].sum(axis=1) <= moving * (1 + 1e-9))
    few = machine_modes(m, q=q, n=3)
    assert np.allclose(few.frequency[0], f[:3], rtol=1e-12)


def test_needs_a_pose(stewart):
    with pytest.raises(InputError, match="pose or a configuration"):
        machine_modes(stewart)


def test_shipped_stewart_with_massless_legs_matches_its_geometry_file():
    """machines/stewart with every leg mass at 0 (closedloop.parameters.with_values) against the rigid platform
    of scripts/robot_studies.py, written from geometry.toml alone (the number docs/modes.md prints)."""
    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("robot_studies", root / "scripts" / "robot_studies.py")
    rs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rs)
    data = tomllib.loads((root / "machines" / "stewart" / "geometry.toml").read_text(encoding="utf-8"))
    st = load(root / "machines" / "stewart")
    m = with_values(st, {p.name: 0.0 for p in parameters(st) if p.name.startswith("mass.leg")})
    pos = np.array([0.02, 0.03, data["geometry"]["home_height"] + data["geometry"]["tool_offset"] - 0.02])
    rpy = (-0.03, 0.06, -0.08)
    f = machine_modes(m, q=assemble(m, as_pose(pos, rpy=rpy))).frequency[0]
    w2 = rs.stewart_rigid(data, pos, rpy_matrix(rpy))
    assert np.abs(f / (np.sqrt(w2) / (2 * np.pi)) - 1).max() < 1e-9

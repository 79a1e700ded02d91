"""spr3pin.fe.serial: a chain of rigid bodies on bushings on an FE frame; the hybrid robot's gravity sag at
the tool tip on component springs (machines/hybrid5/component_conf1, the generic path) against the FE
3-SPR with the head attached (rigid head bodies, bushings for the two axes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import tomllib

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import machine as mm
from spr3pin.fe import opensees as fe
from spr3pin.fe.serial import SerialBody, attach, weight_case
from spr3pin.spr3.params import paper_params

from ..scripts import load_script

ROOT = Path(__file__).resolve().parents[2]
needs_fe = pytest.mark.skipif(not fe.fe_available(), reason="openseespy (extra [fe]) or the system BLAS is missing")


def script():
    return load_script("make_hybrid5")


@needs_fe
def test_one_body_on_a_bushing():
    """A rigid body on a bushing at a fixed node: the tip twist is the bushing's 6x6 compliance transported."""
    frame = fe.Frame(nodes=np.zeros((1, 3)), fixed={0: (1, 1, 1, 1, 1, 1)}, springs=(), beams=())
    K = np.diag([1e6, 2e6, 3e6]) + 1e5
    G = np.diag([4e4, 5e4, 6e4])
    tip = np.array([0.3, -0.1, 0.5])
    body = SerialBody("b", np.zeros(3), K, G, 2.0, np.array([0.0, 0.0, 0.2]), {"tip": tip})
    f, labels, coms = attach(frame, 0, [body])
    w = np.array([10.0, -20.0, 5.0, 1.0, 2.0, -3.0])
    sol = fe.solve_frame(f, {"w": fe.LoadCase(nodal=((labels["tip"], w),)),
                             "g": weight_case([body], coms, np.array([0.0, -9.81, 0.0]))})
    T = np.block([[np.eye(3), -pin.skew(tip)], [np.zeros((3, 3)), np.eye(3)]])  # twist at O -> at the tip
    C0 = np.block([[np.linalg.inv(K), np.zeros((3, 3))], [np.zeros((3, 3)), np.linalg.inv(G)]])
    assert np.allclose(sol["w"].disp[labels["tip"]], T @ C0 @ T.T @ w, rtol=1e-9, atol=0)
    F = np.array([0.0, -2.0 * 9.81, 0.0])
    wg = np.concatenate([F, np.cross(body.com, F)])
    assert np.allclose(sol["g"].disp[labels["b_bushing"]], C0 @ wg, rtol=1e-9, atol=0)


def dominant(t: np.ndarray) -> np.ndarray:
    """Components at least 10 % of the largest translation (rotation) of the twist."""
    out = np.zeros(6, bool)
    for s in (slice(0, 3), slice(3, 6)):
        out[s] = np.abs(t[s]) >= 0.1 * np.abs(t[s]).max()
    return out


@needs_fe
@pytest.mark.parametrize("angles", [(0.0, 0.0), (0.0, -0.112), (0.4, 0.3)])
def test_hybrid_gravity_sag_at_the_tip_against_fe(angles):
    """Issue 15 step 3: the hybrid's gravity sag at the tip on component springs vs the FE with the head,
    <= 0.5 % on the dominant components (configuration (1) of the 3-SPR, head angles (c, a))."""
    mod = script()
    head = tomllib.loads((ROOT / "machines" / "hybrid5" / "head.toml").read_text())
    params = paper_params()
    m = cd.load(ROOT / "machines" / "hybrid5" / "component_conf1")
    q = pin.neutral(m.model)
    q[m.v_index("head_c")], q[m.v_index("head_a")] = angles
    d = mm.deflect(m, q=q)
    h = mod.head_geometry(params, head, mod.reference_pose(params), *angles)
    assert np.abs(d.placement[:3, 3] - h["tip"]).max() < 1e-9
    t_fe = mod.fe_gravity_at_tip(params, head, *angles)
    t = d.parts["gravity"]
    dom = dominant(t_fe)
    assert dom[1] and dom[3]  # dy and dthx at least
    gap = np.abs(t - t_fe)[dom] / np.abs(t_fe)[dom]
    assert gap.max() <= 5e-3, gap

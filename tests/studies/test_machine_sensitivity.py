"""Sensitivities of a machine from files (studies.machine_sensitivity, studies.machine_nodes): every exact
derivative against central finite differences of the whole study, Euler's identity, and the nodes' twist
against the statics' total."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import deflect
from spr3pin.closedloop.parameters import parameters, with_values
from spr3pin.errors import InputError
from spr3pin.studies.machine_nodes import nodes, twists
from spr3pin.studies.machine_sensitivity import machine_sensitivity

MACHINES = Path(__file__).resolve().parents[2] / "machines"
WRENCH = np.array([120.0, -80.0, 300.0, 6.0, -4.0, 3.0])


@pytest.fixture(scope="module", params=["hybrid5", "stewart"])
def machine(request):
    m = load(MACHINES / request.param)
    return m, nodes(m, (2, 4, 1))


def test_every_derivative_matches_central_differences(machine):
    m, nd = machine
    s = machine_sensitivity(m, wrench=WRENCH, nd=nd)
    assert set(s.derivative) == {p.name for p in parameters(m)}
    assert np.allclose(s.mean, nd.mean(twists(m, nd, WRENCH)), rtol=1e-12, atol=1e-18)
    D = np.abs(np.array([v * max(abs(s.value[k]), 1.0) for k, v in s.derivative.items()]))
    floor = 1e-8 * np.repeat([D[:, :3].max(), D[:, 3:].max()], 3)  # differences' round-off: eps |t| / h, absolute
    for name, d in s.derivative.items():
        p = s.value[name]
        h = 1e-4 * abs(p) if p else 1e-4
        up = nd.mean(twists(with_values(m, {name: p + h}), nd, WRENCH))
        dn = nd.mean(twists(with_values(m, {name: p - h}), nd, WRENCH))
        fd = (up - dn) / (2 * h)
        # central differences: O(h^2) truncation; the derivative is exact
        assert np.all(np.abs(fd - d) <= 1e-6 * np.abs(d) + floor / max(abs(p), 1.0)), (name, d, fd)


def test_euler_identity_of_the_spring_scales(machine):
    """The twist is homogeneous of degree one in the compliances (rests with them) and of degree minus one in
    the stiffnesses: sum over the blocks' scales of +-p d Phi / d p = Phi minus the part that no spring carries
    (none here: every mobility is a spring), exact."""
    m, nd = machine
    s = machine_sensitivity(m, wrench=WRENCH, nd=nd)
    kinds = {b.name: b.kind for b in m.blocks}
    total = np.zeros(6)
    for name, d in s.derivative.items():
        if name.startswith("spring.") and name[len("spring."):] in kinds:
            total += (1.0 if kinds[name[len("spring."):]] == "compliance" else -1.0) * s.value[name] * d
        elif name.startswith("beam."):
            total -= s.value[name] * d
    assert np.allclose(total, s.mean, rtol=1e-9, atol=1e-12 * np.abs(s.mean).max())


def test_node_twists_are_the_statics_total(machine):
    m, nd = machine
    t = twists(m, nd, WRENCH)
    for k in (0, len(nd.q) - 1):
        # two summation orders of the same statics (the nodes' batch, the one-pose path): round-off of the
        # twist's largest component, not of each component on its own (a 1e-8 component beside 8e-4 ones)
        ref = deflect(m, q=nd.q[k], wrench=WRENCH).parts["total"]
        assert np.allclose(t[k], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_elasticities_of_zero_components_are_not_defined():
    m = load(MACHINES / "stewart")
    s = machine_sensitivity(m, ["gravity", "mass.platform"], sizes=(2, 4, 1))  # gravity only: a symmetric sag along z
    e = s.elasticity["gravity"]
    assert e[2] == pytest.approx(1.0, rel=1e-12)  # t_g is linear in |g|
    assert np.isnan(e[[0, 1]]).all() and not s.significant[0] and s.significant[2]


def test_unknown_name_is_an_input_error():
    m = load(MACHINES / "stewart")
    with pytest.raises(InputError, match=r"no parameter 'spring\.leg9/axial'"):
        machine_sensitivity(m, ["spring.leg9/axial"], sizes=(1, 4, 1))

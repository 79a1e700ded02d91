"""Uncertainty and sweeps of a machine from files (studies.uncertainty.machine_uncertainty,
studies.sweep.machine_sweep) on hybrid5 and the Stewart platform: the bands and tables against the statics
of the parameter sets themselves, the exact interval (linear in a mass), the sweep's linearity in |g|."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin.closedloop.description import load
from spr3pin.closedloop.machine import as_pose
from spr3pin.closedloop.parameters import with_values
from spr3pin.errors import InputError
from spr3pin.studies.machine_nodes import nodes, twists
from spr3pin.studies.machine_sensitivity import machine_sensitivity
from spr3pin.studies.sweep import Axis, machine_sweep, parse_axis, summary_of
from spr3pin.studies.uncertainty import Range, machine_uncertainty, machine_value, parse_tolerance

MACHINES = Path(__file__).resolve().parents[2] / "machines"
SMALL = (2, 4, 1)


@pytest.fixture(scope="module")
def hybrid5():
    return load(MACHINES / "hybrid5")


@pytest.fixture(scope="module")
def stewart():
    return load(MACHINES / "stewart")


def test_interval_band_in_masses_is_exact_and_linear(hybrid5):
    m = hybrid5
    ws = m.workspace
    pose = as_pose(ws.centre, ws.tool_axis)
    rng = (parse_tolerance("mass.platform=10%", machine_value(m)), parse_tolerance("gravity=9.7:9.9", machine_value(m)))
    b = machine_uncertainty(m, rng, pose=pose, sizes=SMALL)
    assert b.exact and b.method == "interval" and len(b.scenarios) == 4
    nd = nodes(m, SMALL, pose=pose)
    for v, row in zip(b.scenarios, b.samples):
        tw = twists(with_values(m, dict(zip(["mass.platform", "gravity"], v))), nd)
        assert np.allclose(row, np.concatenate([tw[0], nd.mean(tw)]), rtol=1e-12, atol=1e-18)
    # linear in the platform's mass: the band's width is the exact derivative times the range
    s = machine_sensitivity(m, ["mass.platform"], nd=nodes(m, SMALL))
    lo, hi, g = rng[0].lo, rng[0].hi, rng[1].hi
    up, dn = (b.samples[b.scenarios.index((x, g)), 6:] for x in (hi, lo))
    # d t_g / d m is proportional to |g| (t_g = |g| (sum m_l a_l + b)): the derivative at 9.81 scaled to g
    assert np.allclose(up - dn, (hi - lo) * s.derivative["mass.platform"] * g / 9.81, rtol=1e-9)
    # Monte Carlo inside the exact band
    mc = machine_uncertainty(m, rng, method="montecarlo", n=6, seed=3, sizes=SMALL)
    assert not mc.exact and np.all(mc.lo >= b.lo[6:] - 1e-15) and np.all(mc.hi <= b.hi[6:] + 1e-15)


def test_a_spring_scale_band_is_a_vertex_band(stewart):
    b = machine_uncertainty(stewart, (Range("spring.leg1/axial", 0.8, 1.2),), sizes=SMALL)
    assert not b.exact and len(b.scenarios) == 2
    assert b.keys[0] == "mean_dx" and np.all(b.lo <= b.nominal + 1e-18) and np.all(b.nominal <= b.hi + 1e-18)


def test_sweep_rows_are_the_summary_of_each_point(stewart):
    m = stewart
    axes = (parse_axis("spring.leg2/axial=0.5:1.5:3", machine_value(m)), Axis("mass.platform", (40.0, 60.0)))
    res = machine_sweep(m, axes, [0.0, 0.0, -500.0, 0.0, 0.0, 0.0], rule_sizes=SMALL, grid_sizes=(2, 4, 2))
    assert res.table.shape == (6, 10) and res.points[1] == (0.5, 60.0)
    nd = nodes(m, SMALL, grid=(2, 4, 2))
    tw = twists(with_values(m, {"spring.leg2/axial": 0.5, "mass.platform": 60.0}), nd, np.array([0.0, 0, -500, 0, 0, 0]))
    assert np.allclose(res.table[1], summary_of(nd.mean(tw), tw), rtol=1e-12, atol=1e-18)


def test_sweep_over_gravity_is_linear(hybrid5):
    res = machine_sweep(hybrid5, (Axis("gravity", (4.905, 9.81, 19.62)),), rule_sizes=SMALL, grid_sizes=(2, 4, 2))
    means = res.table[:, :6]
    assert np.allclose(means[0] * 2, means[1], rtol=1e-10) and np.allclose(means[2], 2 * means[1], rtol=1e-10)


@pytest.mark.parametrize("call, text", [
    (lambda m: machine_uncertainty(m, (), sizes=SMALL), "at least one range"),
    (lambda m: machine_uncertainty(m, (Range("gravity", 9, 10), Range("gravity", 9, 10)), sizes=SMALL), "two ranges"),
    (lambda m: machine_uncertainty(m, (Range("spring.leg1/axial", -1.0, 1.0),), sizes=SMALL), "must be > 0"),
    (lambda m: parse_tolerance("spring.leg7/axial=5%", machine_value(m)), "no parameter 'spring.leg7/axial'"),
    (lambda m: machine_sweep(m, (Axis("mass.platform", (-1.0, 1.0)),), rule_sizes=SMALL), "must be >= 0"),
    (lambda m: machine_sweep(m, (Axis("gravity", (1.0,)), Axis("gravity", (2.0,))), rule_sizes=SMALL), "given twice"),
    (lambda m: parse_axis("nosuch=1:2:3", machine_value(m)), "no parameter 'nosuch'"),
])
def test_bad_input(stewart, call, text):
    with pytest.raises(InputError) as exc:
        call(stewart)
    assert text in str(exc.value)

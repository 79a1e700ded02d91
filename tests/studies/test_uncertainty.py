"""Uncertainty bands (spr3pin.studies.uncertainty): vertex bands contain random scenarios (exactness for
compliances and masses), the nominal lies inside, Monte Carlo is reproducible by seed, CLI and bad input."""

import json

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.errors import InputError
from spr3pin.spr3.params import paper_params
from spr3pin.studies.uncertainty import (
    READING_RANGES,
    Range,
    is_exact,
    parse_tolerance,
    uncertainty,
)

P = paper_params()
POSE = np.array([0.3, -0.4, 1.35])
SIZES = (3, 6, 2)


def test_interval_band_contains_random_scenarios():
    """The outputs are multi-affine in compliances and masses, so the vertex band bounds any interior point."""
    ranges = (Range("compliance.c_motor", 2.3e-3, 2.7e-3), Range("mass.m_L", 150.0, 190.0), Range("compliance.s_joint.1.xx", 2.5e-9, 3.5e-9),
              Range("compliance.EA", 1.4e8, 1.8e8), Range("readings.self_weight", options=("none", "uniform")))
    assert is_exact(ranges)
    box = uncertainty(P, ranges, pose=POSE, method="interval", rule_sizes=SIZES)
    assert len(box.scenarios) == 2**4 * 2 and box.exact
    mc = uncertainty(P, ranges, pose=POSE, method="montecarlo", n=40, seed=3, rule_sizes=SIZES)
    span = box.hi - box.lo
    assert np.all(mc.samples >= box.lo - 1e-12 * span) and np.all(mc.samples <= box.hi + 1e-12 * span)
    assert np.all(box.nominal >= box.lo) and np.all(box.nominal <= box.hi)


def test_readings_band_and_seed():
    b = uncertainty(P, READING_RANGES, pose=POSE, rule_sizes=SIZES)
    assert len(b.scenarios) == 2 * 3 * 2 * 2
    assert b.keys[:6] == ("pose_dx", "pose_dy", "pose_dz", "pose_dthx", "pose_dthy", "pose_dthz")
    m1 = uncertainty(P, READING_RANGES, method="montecarlo", n=10, seed=7, rule_sizes=SIZES)
    m2 = uncertainty(P, READING_RANGES, method="montecarlo", n=10, seed=7, rule_sizes=SIZES)
    np.testing.assert_array_equal(m1.samples, m2.samples)
    assert not is_exact((Range("geometry.e", 0.47, 0.48),))


def test_parse_tolerance():
    r = parse_tolerance("mass.m_P=10%", P)
    assert (r.lo, r.hi) == pytest.approx((0.9 * 144.5, 1.1 * 144.5))
    assert (parse_tolerance("compliance.c_nut=+-0.1e-9", P).lo) == pytest.approx(0.6e-9)
    assert parse_tolerance("compliance.c_nut=0.5e-9:0.9e-9", P).hi == 0.9e-9
    assert parse_tolerance("readings.rho2_sign=minus,printed", P).options == ("minus", "printed")
    for bad in ("mass.m_P", "mass.m_P=2:1", "mass.m_P=abc"):
        with pytest.raises(InputError):
            parse_tolerance(bad, P)


def test_cli_uncertainty_json(capsys):
    assert main(["uncertainty", "--pose", "0", "-0.2", "1.42", "--no-readings", "--tol", "mass.m_P=5%", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["exact"] and rec["scenarios"] == 2
    o = rec["outputs"]["pose_dy"]
    assert o["lo"] <= o["nominal"] <= o["hi"]


@pytest.mark.parametrize("argv", [
    ["uncertainty", "--tol", "mass.m_P=-200:1"],
    ["uncertainty", "--tol", "nope.x=1:2"],
    ["uncertainty", "--method", "montecarlo", "--samples", "0"],
    ["uncertainty", "--pose", "0", "0", "-1"],
])
def test_cli_bad_input_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(argv))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip()

"""The deflection-model registry (spr3pin.registry): the Pinocchio routes plugged into the studies."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from spr3pin.errors import InputError
from spr3pin.paper import closedform
from spr3pin.registry import get_model, model_names
from spr3pin.spr3.params import paper_params
from spr3pin.studies.compensate import compensate
from spr3pin.studies.sweep import Axis, run_sweep

P = paper_params()
SMALL = dict(rule_sizes=(2, 4, 2), grid_sizes=(2, 4, 2))


def closed_form_total(params, poses, wrench=None):
    """The closed form's total twist: what the lumped Pinocchio route models (its self-weight term included)."""
    return closedform.deflect(params, poses, wrench).total


def test_registered_names() -> None:
    assert {"paper", "pinocchio", "pinocchio-component"} <= set(model_names())
    with pytest.raises(InputError):
        get_model("nope")


def test_pinocchio_model_is_the_closed_form() -> None:
    poses = np.array([[0.0, -0.2, 1.42], [0.3, -0.1, 1.35], [-0.2, -0.35, 1.5]])
    got = get_model("pinocchio")(P, poses, closedform.CUTTING_WRENCH)
    ref = closed_form_total(P, poses, closedform.CUTTING_WRENCH)
    assert np.abs(got - ref).max() < 1e-8 * np.abs(ref).max()


def test_sweep_runs_with_the_pinocchio_model() -> None:
    """A study on a tiny grid: the sweep of m_P with --model pinocchio equals the closed form's."""
    axes = (Axis("mass.m_P", (100.0, 150.0)),)
    res = run_sweep(P, axes, model=get_model("pinocchio"), **SMALL)
    ref = run_sweep(P, axes, model=closed_form_total, **SMALL)
    assert np.all(np.isfinite(res.table))
    np.testing.assert_allclose(res.table, ref.table, rtol=1e-8, atol=0)


def test_compensate_cli_with_the_pinocchio_model() -> None:
    r = subprocess.run([sys.executable, "-m", "spr3pin", "compensate", "--pose", "0", "-0.2", "1.42", "--model", "pinocchio", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)
    c = compensate(P, np.array([0.0, -0.2, 1.42]), model=closed_form_total)
    np.testing.assert_allclose(rec["command"], c.command[0], rtol=0, atol=1e-12)
    assert np.abs(rec["residual_translation"]).max() < 1e-12

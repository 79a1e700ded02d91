"""The check command and the extended deflect command (both routes, same JSON schema)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from spr3pin.paper.crosscheck import (
    CHECKED,
    LUMPED_TOL,
    compare_routes,
    relative_difference,
)
from spr3pin.spr3.kinematics import random_workspace_poses
from spr3pin.spr3.params import paper_params


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "spr3pin", *args], capture_output=True, text=True, timeout=300)


def test_check_passes_and_reports_json() -> None:
    r = _cli("check", "--poses", "5", "--springs", "lumped", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["passed"] and all(out["max_relative_difference"]["lumped"][q] <= LUMPED_TOL for q in CHECKED)
    # the self-weight term and the total are checked too, and what stays out is said in words
    assert {"gravity_limbs_distributed", "gravity", "total"} <= set(out["checked"])
    assert "axial_self_weight" in out["left_out"]["lumped"] and "Section 3.5" in out["left_out"]["lumped"]["axial_self_weight"]


def test_check_fails_when_the_self_weight_term_differs(monkeypatch) -> None:
    """A closed form with the other sign of rho'' differs only in $t,GL'' (and the sums): check sees it."""
    from spr3pin.paper import crosscheck

    p = paper_params()
    poses = random_workspace_poses(p.workspace, 3, 1)
    real = crosscheck.deflect
    monkeypatch.setattr(crosscheck, "deflect", lambda params, *a, **k: real(params.replace(readings__rho2_sign="printed"), *a, **k))
    res = compare_routes(p, poses, "lumped")
    assert res["compliance"] < LUMPED_TOL and res["gravity_limbs_distributed"] > 1.0 and res["total"] > 1e-2


def test_check_fails_on_a_broken_route(monkeypatch) -> None:
    """compare_routes must see a difference when the routes disagree (the closed form with other springs)."""
    from spr3pin.paper import crosscheck

    p = paper_params()
    poses = random_workspace_poses(p.workspace, 3, 1)
    real = crosscheck.deflect
    monkeypatch.setattr(crosscheck, "deflect", lambda params, *a, **k: real(params.replace(compliance__c_motor=3e-3), *a, **k))
    res = compare_routes(p, poses, "lumped")
    assert res["compliance"] > 1e-2


def test_relative_difference() -> None:
    a, b = np.array([[1.0, 2.0], [0.0, 0.0]]), np.array([[1.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(relative_difference(a, b), [0.5, 0.0])


@pytest.mark.parametrize("extra", [[], ["--route", "pinocchio"], ["--route", "pinocchio", "--springs", "component", "--segments", "4"]])
def test_deflect_routes_share_the_schema(extra: list[str]) -> None:
    r = _cli("deflect", "--pose", "0", "-0.2", "1.42", "--wrench", "215", "-10", "-25", "1", "21.5", "0", "--json", *extra)
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)
    assert {"route", "pose", "wrench", "limb_lengths", "compliance", "twist", "units"} <= set(rec)
    assert set(rec["twist"]) == {"external", "gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed", "total"}
    assert np.array(rec["compliance"]).shape == (6, 6)
    assert rec["twist"]["external"][0] == pytest.approx(1.723e-5, rel=2e-3)  # dx = 0.01723 mm in all routes
    if extra:  # a Pinocchio route says what it leaves out by design, in words (JSON and text)
        assert rec["left_out"] and all(isinstance(v, str) and v for v in rec["left_out"].values())
        text = _cli("deflect", "--pose", "0", "-0.2", "1.42", *extra).stdout
        assert "left out by design: " + next(iter(rec["left_out"])) in text


def test_bad_input_exits_2() -> None:
    r = _cli("check", "--poses", "0")
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.strip()
    r = _cli("deflect", "--pose", "0", "-0.2", "1.42", "--route", "pinocchio", "--springs", "component", "--segments", "0")
    assert r.returncode == 2 and "Traceback" not in r.stderr

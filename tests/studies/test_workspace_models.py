"""``spr3pin map`` by the models without a batched closed form (studies.workspace_report.compute with
``model="pinocchio"``, ``"pinocchio-component"``, ``"fe"``): the maps against each model's own total twist
(spr3pin.registry.get_model), the means against an independent model (the lumped route against the paper's
closed form, the FE frame against the completed one), the group shares summing to the parts, and what is left
out for the FE frame (no $t,GL'/$t,GL'' split, no group shares: no Fig. 11, no Fig. 12)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from spr3pin import cli, registry
from spr3pin.fe import opensees as fe
from spr3pin.fe.opensees import COMPLETED_TOL
from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.spr3.components import GROUPS
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.twists import PARTS
from spr3pin.studies.workspace_report import FIGURES, compute, format_tables, left_out_figures

P = paper_params()
needs_fe = pytest.mark.skipif(not fe.fe_available(), reason="OpenSeesPy is not installed (pip install 'spr3pin[fe]')")
SMALL = {"index_order": 1, "orders": (1,), "symmetry_order": 1, "chunk": 8}


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.fixture(scope="module")
def reports():
    return {m: compute(P, 2, None, CUTTING_WRENCH, model=m, **SMALL) for m in ("paper", "completed", "pinocchio", "pinocchio-component")}


@pytest.mark.parametrize("model", ["pinocchio", "pinocchio-component"])
def test_the_maps_of_a_pinocchio_route_are_its_total_twist_split_into_the_four_parts(model, reports):
    r = reports[model]
    assert r.parts == PARTS and r.split_limbs and r.grouped and left_out_figures(r) == {}
    total = registry.get_model(model)(P, r.grid.poses, CUTTING_WRENCH)
    mapped = (r.maps["external"] + r.maps["gravity"]).reshape(-1, 6)
    np.testing.assert_allclose(mapped, total, rtol=0, atol=1e-15 * np.abs(total).max())
    np.testing.assert_allclose(r.maps["gravity_limbs"], r.maps["gravity_limbs_lumped"] + r.maps["gravity_limbs_distributed"],
                               rtol=0, atol=0)
    idx = r.indices
    assert tuple(idx.contributions) == GROUPS
    for k in PARTS:  # the groups' shares add up to each part (the exact split of Fig. 12)
        by_groups = sum(idx.contributions[g][k] for g in GROUPS)
        assert _rel(by_groups, idx.parts[k]) < 1e-12, k
    assert set(r.symmetry["paper data"]) == {"gravity", "gravity_platform", "gravity_limbs_lumped", "gravity_limbs_distributed"}


def test_the_lumped_route_maps_what_the_closed_form_maps(reports):
    # The lumped route on the URDF equals the paper's closed form to round-off (spr3pin.registry): every map
    # field, every mean, every group's share and the symmetry numbers.
    a, b = reports["pinocchio"], reports["paper"]
    for k in b.fields:
        assert _rel(a.maps[k], b.maps[k]) < 1e-10, k
    for k in PARTS:
        assert _rel(a.indices.parts[k], b.indices.parts[k]) < 1e-10, k
    for g in GROUPS:
        assert _rel(a.indices.group_gravity(g), b.indices.group_gravity(g)) < 1e-9, g
    np.testing.assert_allclose(a.symmetry["paper data"]["gravity"].rms_fraction, b.symmetry["paper data"]["gravity"].rms_fraction,
                               rtol=1e-6)


@needs_fe
def test_the_fe_map_has_no_limb_split_and_no_group_shares_and_equals_the_completed_model():
    r = compute(P, 2, None, CUTTING_WRENCH, model="fe", **SMALL)
    ref = compute(P, 2, None, CUTTING_WRENCH, model="completed", **SMALL)
    assert r.parts == ("external", "gravity_platform") and r.fields == ("external", "gravity_platform", "gravity_limbs", "gravity")
    assert not r.split_limbs and not r.grouped and r.indices.contributions == {}
    assert set(left_out_figures(r)) == {"fig11_limbs_lumped_distributed.png", "fig12_contributions_gravity.png",
                                        "fig12_contributions_external.png"}
    assert set(r.symmetry["paper data"]) == {"gravity", "gravity_platform"}
    total = registry.get_model("fe")(P, r.grid.poses, CUTTING_WRENCH)
    np.testing.assert_allclose((r.maps["external"] + r.maps["gravity"]).reshape(-1, 6), total, rtol=0,
                               atol=1e-15 * np.abs(total).max())
    for k in r.fields:  # the completed closed form equals the FE frame (spr3pin.fe.opensees.COMPLETED_TOL)
        assert _rel(r.maps[k], ref.maps[k]) < COMPLETED_TOL, k
    assert _rel(r.indices.gravity, ref.indices.gravity) < COMPLETED_TOL
    text = format_tables(r)
    assert "Phi_t,GL (limbs, not split by this model)" in text and "from s_joint" not in text


@needs_fe
def test_cli_map_model_fe_writes_the_panels_it_has_and_names_the_others(tmp_path, capsys):
    out = tmp_path / "m"
    assert cli.main(["map", "--model", "fe", "--grid", "2", "--order", "1", "--orders", "1", "--symmetry-order", "1",
                     "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for name in ("fig11_limbs_lumped_distributed.png", "fig12_contributions_gravity.png", "fig12_contributions_external.png"):
        assert f"not drawn: {name}" in text and not (out / name).exists()
    drawn = {f for f in FIGURES if (out / f).exists()}
    assert drawn == {"fig9_gravity.png", "fig9_external.png", "fig10_platform_limbs.png", "quadrature_convergence.png"}
    listed = set(json.loads((out / "manifest.json").read_text())["files"])
    assert drawn <= listed and not listed & {"fig11_limbs_lumped_distributed.png", "fig12_contributions_gravity.png"}
    rec = json.loads((out / "indices.json").read_text())
    assert rec["model"] == "fe" and rec["global_indices"]["contributions"] == {}
    assert set(rec["global_indices"]["parts"]) == {"external", "gravity_platform", "gravity_limbs"}

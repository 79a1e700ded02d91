"""Sweeps (spr3pin.studies.sweep, spr3pin.studies.parallel): serial == local processes == Dask LocalCluster, linearity in
m_P, parameter addressing, CLI outputs and bad input."""

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.errors import InputError, ParameterError
from spr3pin.registry import closed_form
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.paramspace import get_value, scalar_names, with_value
from spr3pin.studies.quadrature import cylinder_grid, cylinder_rule
from spr3pin.studies.sweep import (
    SUMMARY_KEYS,
    Axis,
    parse_axis,
    run_sweep,
    workspace_summary,
)

P = paper_params()
SMALL = dict(rule_sizes=(3, 6, 2), grid_sizes=(3, 6, 2))
AXES = (Axis("mass.m_P", (100.0, 150.0)), Axis("compliance.c_y4y4_lbody_max", (7.0e-9, 9.0e-9)))


def test_summary_is_mean_and_max_of_the_model():
    s = workspace_summary(P, None, closed_form, **SMALL)
    rule = cylinder_rule(P.workspace, 3, 6, 2)
    tw = closed_form(P, rule.points)
    np.testing.assert_allclose(s[:6], rule.mean(tw), rtol=1e-14)
    allpts = np.concatenate([rule.points, cylinder_grid(P.workspace, 3, 6, 2)])
    tw_all = closed_form(P, allpts)
    assert s[SUMMARY_KEYS.index("max_dp")] == np.linalg.norm(tw_all[:, :3], axis=1).max()


def test_sweep_is_linear_in_platform_mass():
    """$t,GP is linear in m_P, so the means are affine in it (an independent check of the sweep plumbing)."""
    res = run_sweep(P, (Axis("mass.m_P", (50.0, 100.0, 150.0)),), **SMALL)
    m = res.table[:, :6]
    np.testing.assert_allclose(m[2] - m[1], m[1] - m[0], rtol=1e-9, atol=1e-18)


def test_process_pool_sweep_equals_serial():
    serial = run_sweep(P, AXES, workers=1, **SMALL)
    par = run_sweep(P, AXES, workers=2, **SMALL)
    assert par.points == serial.points
    np.testing.assert_array_equal(par.table, serial.table)


def test_dask_sweep_equals_serial():
    distributed = pytest.importorskip("distributed", reason="dask.distributed not installed (pip install 'spr3pin[dask]')")
    serial = run_sweep(P, AXES, workers=1, **SMALL)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0", protocol="tcp", host="127.0.0.1") as cluster:
        with distributed.Client(cluster) as client:
            by_client = run_sweep(P, AXES, scheduler=client, **SMALL)
            by_address = run_sweep(P, AXES, scheduler=cluster.scheduler_address, **SMALL)
    np.testing.assert_array_equal(by_client.table, serial.table)
    np.testing.assert_array_equal(by_address.table, serial.table)


def test_parameter_addressing():
    p = with_value(P, "compliance.s_joint.2.xz", 0.03e-9)
    assert p.compliance.s_joint[1][0][2] == p.compliance.s_joint[1][2][0] == 0.03e-9
    assert with_value(P, "mass.r_G0.z", 0.2).mass.r_G0 == (P.mass.r_G0[0], P.mass.r_G0[1], 0.2)
    assert with_value(P, "readings.self_weight", "point").readings.self_weight == "point"
    names = scalar_names(P)
    assert "mass.m_P" in names and "compliance.s_joint.3.yz" in names
    for n in names:
        get_value(P, n)
    for bad in ("mass", "mass.nope", "compliance.s_joint.4.xx", "mass.r_G0", "nope.m_P"):
        with pytest.raises(ParameterError):
            get_value(P, bad)
    with pytest.raises(ParameterError):
        with_value(P, "mass.m_P", -1.0)


def test_parse_axis():
    a = parse_axis("mass.m_P=50:250:3", P)
    assert a.values == (50.0, 150.0, 250.0)
    assert parse_axis("readings.self_weight=none,uniform", P).values == ("none", "uniform")
    for bad in ("mass.m_P", "mass.m_P=1:2", "mass.m_P=a,b", "mass.m_P=1:2:0"):
        with pytest.raises(InputError):
            parse_axis(bad, P)


def test_cli_sweep_writes_table_and_plot(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--param", "mass.m_P=100:150:2", "--param", "readings.self_weight=none,uniform", "--workers", "1", "--out", str(out)]) == 0
    lines = (tmp_path / "s.csv").read_text().splitlines()
    assert lines[0].split(",")[:3] == ["mass.m_P", "readings.self_weight", "mean_dx"]
    assert len(lines) == 5
    assert (tmp_path / "s.png").stat().st_size > 1000


@pytest.mark.parametrize("argv", [
    ["sweep", "--param", "mass.m_P=-5:100:2", "--workers", "1"],
    ["sweep", "--param", "mass.nope=1:2:2"],
    ["sweep", "--param", "mass.m_P=1:2:2", "--param", "mass.m_L=1:2:2", "--param", "mass.g=1:2:2"],
    ["sweep", "--param", "mass.m_P=1:2:2", "--workers", "0"],
    ["sweep", "--param", "compliance.c_y4y4_lbody_max=1e-9,2e-9", "--workers", "1"],
    ["sweep"],
])
def test_cli_bad_input_exit_2(argv, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(argv + ["--out", str(tmp_path / "x")]))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip()

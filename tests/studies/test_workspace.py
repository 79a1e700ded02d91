"""Tests of spr3pin.studies.workspace, spr3pin.studies.workspace_report and ``spr3pin map``."""

from __future__ import annotations

import csv
import io
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.special import i1

from spr3pin import __version__
from spr3pin.cli import main
from spr3pin.io import write_with_atomic
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.spr3.components import GROUPS
from spr3pin.spr3.kinematics import inverse_kinematics, random_workspace_poses
from spr3pin.spr3.params import loads, paper_params
from spr3pin.spr3.twists import PARTS
from spr3pin.studies.workspace import (
    MIRROR_SIGNS,
    cylinder_quadrature,
    evaluate,
    global_indices,
    layer_grid,
    mirror,
    mirror_symmetric_params,
    parse_grid,
    symmetry,
)
from spr3pin.studies.workspace_report import DATA, FIGURES, compute, write

P = paper_params()
WS = P.workspace


def _random_poses(n: int, seed: int = 0) -> np.ndarray:
    return random_workspace_poses(WS, n, seed)


def _mean(fun, n: int, n_theta: int | None = None) -> float:
    pts, w = cylinder_quadrature(WS, n, n_theta).points()
    return float(w @ fun(pts[:, 0], pts[:, 1] + WS.f, pts[:, 2]))


# ------------------------------------------------------------------------------------ quadrature

def test_weights_sum_to_one_and_nodes_inside() -> None:
    pts, w = cylinder_quadrature(WS, 5, 13, 4).points()
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.all(w > 0)
    assert np.all(inverse_kinematics(P, pts).in_workspace)


@pytest.mark.parametrize(
    "fun, exact",
    [
        (lambda x, y, z: np.ones_like(x), 1.0),
        (lambda x, y, z: x**2, WS.R**2 / 4),
        (lambda x, y, z: y**2, WS.R**2 / 4),
        (lambda x, y, z: x**4, WS.R**4 / 8),
        (lambda x, y, z: x**2 * y**2, WS.R**4 / 24),
        (lambda x, y, z: z, WS.H + WS.h / 2),
        (lambda x, y, z: z**3, ((WS.H + WS.h) ** 4 - WS.H**4) / (4 * WS.h)),
        (lambda x, y, z: x * y + x + y, 0.0),
    ],
)
def test_polynomial_means_are_exact(fun, exact: float) -> None:
    """Gauss-Legendre (rho with its weight rho, z) and the trapezoid rule in theta are exact at order 3
    for these low-degree polynomials (means over the disc, worked by hand)."""
    assert _mean(fun, 3) == pytest.approx(exact, rel=1e-13, abs=1e-15)


def test_smooth_mean_converges_exponentially() -> None:
    """Mean of exp(a x) over the disc = 2 I1(a R) / (a R) (Bessel function); the error falls fast."""
    a = 4.0
    exact = 2 * i1(a * WS.R) / (a * WS.R)
    errs = [abs(_mean(lambda x, y, z: np.exp(a * x), n) - exact) / exact for n in (2, 4, 8)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-12


def test_model_means_converge_and_match_monte_carlo() -> None:
    idx = {n: global_indices(P, cylinder_quadrature(WS, n), CUTTING_WRENCH) for n in (3, 6, 12)}
    ref = idx[12].gravity
    d3 = np.abs(idx[3].gravity - ref).max() / np.abs(ref).max()
    d6 = np.abs(idx[6].gravity - ref).max() / np.abs(ref).max()
    assert d6 < d3 and d6 < 1e-8
    # an independent estimate: Monte Carlo over uniform points in the cylinder, 5 standard errors
    pts = _random_poses(20000, seed=11)
    g = deflect(P, pts).gravity
    mc, se = g.mean(axis=0), g.std(axis=0) / np.sqrt(len(g))
    assert np.all(np.abs(mc - ref) < 5 * se + 1e-15)


def test_contributions_sum_to_the_means() -> None:
    idx = global_indices(P, cylinder_quadrature(WS, 4), CUTTING_WRENCH)
    for part in PARTS:
        total = sum(idx.contributions[g][part] for g in GROUPS)
        np.testing.assert_allclose(total, idx.parts[part], rtol=1e-12, atol=1e-12 * np.abs(idx.parts[part]).max())
    np.testing.assert_allclose(sum(idx.group_gravity(g) for g in GROUPS), idx.gravity, rtol=1e-12, atol=1e-20)


# -------------------------------------------------------------------------------------- symmetry

def test_mirror_pose_swaps_limbs_2_and_3() -> None:
    pts = _random_poses(50, seed=2)
    q, qm = inverse_kinematics(P, pts).q, inverse_kinematics(P, mirror(pts)).q
    np.testing.assert_allclose(qm, q[:, [0, 2, 1]], rtol=1e-13)


def test_mirror_symmetry_is_exact_without_the_symmetry_breaking_data() -> None:
    """Reflection M = diag(-1, 1, 1) maps limb 2 onto limb 3; a twist [v; w] maps to [M v; -M w]. With
    r_G0,x = 0, the S-joint couplings c_xy = c_yz = 0 (the mirror reverses y_j of limb 2's S-joint frames
    onto limb 3's, flipping those couplings, while all limbs share one matrix) and c_y4z4,L_body = 0
    (y_4 = s_5 reversed likewise), every part of $t,G at M p equals S times its value at p."""
    ps = mirror_symmetric_params(P)
    pts = _random_poses(300, seed=3)
    a, b = deflect(ps, pts).parts, deflect(ps, mirror(pts)).parts
    for k in PARTS[1:]:
        scale = np.abs(a[k]).max(axis=0)
        assert np.all(np.abs(b[k] * MIRROR_SIGNS - a[k]).max(axis=0) <= 1e-12 * scale), k


def test_the_paper_data_break_the_symmetry_measurably() -> None:
    quad = cylinder_quadrature(WS, 4)
    paper = symmetry(P, quad)["gravity"]
    clean = symmetry(mirror_symmetric_params(P), quad)["gravity"]
    assert np.all(clean.rms_fraction < 1e-12)
    assert np.all(paper.rms_fraction > 1e-6)  # each of the three data breaks it; measured 2e-5 .. 0.14
    for one in (P.replace(mass__r_G0=(0.0,) + P.mass.r_G0[1:]),
                P.replace(compliance__c_y4z4_lbody_min=0.0, compliance__c_y4z4_lbody_max=0.0)):
        assert symmetry(one, quad)["gravity"].rms_fraction.max() > 1e-4  # removing one is not enough


# -------------------------------------------------------------------------------------- chunking

def test_chunked_equals_unchunked() -> None:
    pts = _random_poses(257, seed=4)
    whole = deflect(P, pts, CUTTING_WRENCH).parts
    for chunk in (1, 10, 64, 1000):
        parts = evaluate(P, pts, CUTTING_WRENCH, chunk=chunk)
        for k in PARTS:
            np.testing.assert_allclose(parts[k], whole[k], rtol=1e-13, atol=1e-13 * np.abs(whole[k]).max())
    quad = cylinder_quadrature(WS, 3, 10, 3)
    a = global_indices(P, quad, CUTTING_WRENCH, chunk=7)
    b = global_indices(P, quad, CUTTING_WRENCH, chunk=10**6)
    for k in PARTS:
        np.testing.assert_allclose(a.parts[k], b.parts[k], rtol=1e-12, atol=1e-14 * np.abs(b.parts[k]).max())


def test_quadrature_points_by_slices_cover_the_rule() -> None:
    quad = cylinder_quadrature(WS, 3, 8, 2)
    full, w = quad.points()
    parts = [quad.points(slice(s, s + 5)) for s in range(0, quad.size, 5)]
    np.testing.assert_array_equal(np.concatenate([p for p, _ in parts]), full)
    np.testing.assert_array_equal(np.concatenate([x for _, x in parts]), w)


def test_layer_grid_is_mirror_symmetric() -> None:
    g = layer_grid(WS, 4, 12)
    x, y = g.xy
    pairs = {(round(a, 12), round(b, 12)) for a, b in zip(x.ravel(), y.ravel())}
    assert {(round(-a, 12) + 0.0, round(b, 12)) for a, b in pairs} == {(a + 0.0, b) for a, b in pairs}


# ---------------------------------------------------------------------------------------- files

@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str]:
    out = tmp_path_factory.mktemp("maps")
    cap = io.StringIO()
    import contextlib

    with contextlib.redirect_stdout(cap):
        rc = main(["map", "--grid", "4x8", "--out", str(out), "--order", "3", "--orders", "1,2,3", "--symmetry-order", "2"])
    return out, rc, cap.getvalue()


def test_map_command_writes_all_files(coarse_run) -> None:
    out, rc, text = coarse_run
    assert rc == 0
    for name in FIGURES + DATA:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
        assert (out / name).stat().st_mode & 0o044, name  # readable by others, not mkstemp's 0600
    assert not list(out.glob(".*"))  # no temporary files left
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Global indices" in text and "Mirror parity" in text


def test_map_data_carry_parameters_and_version(coarse_run) -> None:
    out, _, _ = coarse_run
    with np.load(out / "maps.npz") as z:
        assert str(z["spr3pin_version"]) == __version__
        assert loads(str(z["params_toml"])) == P
        assert z["gravity"].shape == (3, 4, 8, 6)
        np.testing.assert_allclose(z["gravity"], z["gravity_platform"] + z["gravity_limbs_lumped"] + z["gravity_limbs_distributed"])
        np.testing.assert_allclose(z["wrench"], CUTTING_WRENCH)
    text = (out / "global_indices.csv").read_text()
    assert text.startswith(f"# spr3pin {__version__}")
    assert "# [mass]" in text
    rows = list(csv.reader(line for line in text.splitlines() if not line.startswith("#")))
    assert rows[0][:2] == ["group", "part"] and len(rows) == 1 + 5 * (1 + len(GROUPS))
    maps_rows = [line for line in (out / "maps.csv").read_text().splitlines() if not line.startswith("#")]
    assert len(maps_rows) == 1 + 3 * 4 * 8


def test_map_values_match_deflect(coarse_run) -> None:
    out, _, _ = coarse_run
    with np.load(out / "maps.npz") as z:
        pose = np.array([z["x"][2, 5], z["y"][2, 5], z["z"][1]])
        ref = deflect(P, pose, CUTTING_WRENCH)
        np.testing.assert_allclose(z["gravity"][1, 2, 5], ref.gravity[0], rtol=1e-12)
        np.testing.assert_allclose(z["external"][1, 2, 5], ref.parts["external"][0], rtol=1e-12)


def test_atomic_write_leaves_nothing_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "result.npz"

    def broken(path: Path) -> None:
        path.write_bytes(b"half a file")
        raise RuntimeError("interrupted mid-write")

    with pytest.raises(RuntimeError, match="interrupted"):
        write_with_atomic(target, broken)
    assert list(tmp_path.iterdir()) == []


def test_report_write_interrupted_keeps_previous_files_whole(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rep = compute(P, 3, 8, index_order=2, orders=(1, 2), symmetry_order=1)
    write(rep, tmp_path, with_figures=False)
    before = (tmp_path / "maps.csv").read_bytes()
    import spr3pin.studies.workspace_report as wr

    def boom(report):
        raise KeyboardInterrupt

    monkeypatch.setattr(wr, "maps_csv", boom)
    with pytest.raises(KeyboardInterrupt):
        write(rep, tmp_path, with_figures=False)
    assert (tmp_path / "maps.csv").read_bytes() == before
    assert not list(tmp_path.glob(".*"))


@pytest.mark.parametrize("grid", ["abc", "1", "5x2", "5x5x5", "-3", ""])
def test_bad_grid_exits_2_with_one_line(grid: str, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    rc = main(["map", "--grid", grid, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "--grid" in err
    assert not (tmp_path / "o").exists()


def test_parse_grid() -> None:
    assert parse_grid("31") == (31, None)
    assert parse_grid("21x80") == (21, 80)
    assert layer_grid(WS, *parse_grid("31")).shape == (3, 31, 120)


def test_report_write_shows_progress_over_the_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """The figure phase (most of ``spr3pin map``'s writing time) has a progress bar on stderr when it is a
    terminal, one step per figure; without ``progress``, or into a redirected stderr, it is silent. (Which
    steps are drawn depends on the figures' speed: tqdm redraws at most every 0.1 s, then clears the bar.)"""
    rep = compute(P, 3, 8, index_order=2, orders=(1, 2), symmetry_order=1)
    write(rep, tmp_path / "c", progress=True)  # stderr captured: not a terminal
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    write(rep, tmp_path / "a", progress=True)
    err = capsys.readouterr().err
    steps = [int(k) for k in re.findall(rf"(\d+)/{len(FIGURES)} ", err)]
    assert "figures" in err and steps[0] == 0 and max(steps) >= 1
    write(rep, tmp_path / "b", progress=False)
    assert capsys.readouterr().err == ""
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(p.name for p in (tmp_path / "b").iterdir())

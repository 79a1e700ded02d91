"""Tests of spr3pin.viz: the ghost configuration, the scale, the loads, the CLI, and the pages in a real
headless browser (Debian chromium + Playwright; skipped with the reason when absent)."""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin.cli import main
from spr3pin.closedloop import scene as closedloop_scene
from spr3pin.paper.closedform import CUTTING_WRENCH, deflect
from spr3pin.spr3 import model as model_mod
from spr3pin.spr3.kinematics import inverse_kinematics
from spr3pin.spr3.params import paper_params
from spr3pin.viz import headless
from spr3pin.viz import scene as spr3_viz

ROOT = Path(__file__).resolve().parents[2]
CONF1 = np.array([0.0, -0.2, 1.42])


@pytest.fixture(scope="module")
def spr3():
    return spr3_viz.spr3_robot(paper_params())


@pytest.fixture(scope="module")
def scene1():
    return spr3_viz.spr3_scene(paper_params(), CONF1, CUTTING_WRENCH)


def test_compliant_ghost_shows_the_whole_twist(scene1):
    """Default ghost: rho_t = J $t (Eqs. 14-15) on the actuators and the virtual y_4 joints, loops closed by
    the passive joints. To first order (S = 1) it shows the closed-form twist, rotation included; at the
    default magnification the geometric non-linearity of the magnified motion is what remains."""
    params = paper_params()
    t = deflect(params, CONF1, CUTTING_WRENCH).total[0]
    # the same closed form, but by the numpy reference or the compiled kernel (whichever an earlier test loaded):
    # equal to round-off, 1e-12 of the largest component (the kernel's agreement, pyproject's [fast] extra)
    assert np.abs(scene1.twist - t).max() <= 1e-12 * np.abs(t).max()
    assert scene1.solve.residuals[0] < 1e-12
    unit = spr3_viz.spr3_scene(params, CONF1, CUTTING_WRENCH, scale=1.0)
    assert np.abs(unit.achieved_twist - t)[:3].max() < 2e-4 * np.abs(t[:3]).max()
    assert np.abs(unit.achieved_twist - t)[3:].max() < 2e-4 * np.abs(t[3:]).max()
    # at x200: the dominant components within 3 % (it is what the label prints)
    for k in (1, 3):
        assert abs(scene1.achieved_twist[k] - t[k]) < 0.03 * abs(t[k])
    assert any("shows" in line for line in scene1.label)


def test_rigid_ghost_is_exact_at_P_and_has_the_rigid_orientation():
    """ghost="rigid": loops closed, P' = P + S dp exactly; the orientation is the rigid mechanism's at P',
    checked against the closed-form inverse kinematics (Eqs. 2-7), an independent model."""
    params = paper_params()
    scene = spr3_viz.spr3_scene(params, CONF1, CUTTING_WRENCH, ghost="rigid")
    S, t = scene.scale, scene.twist
    assert scene.solve.residuals[0] < 1e-12 and scene.solve.residuals[1] < 1e-12
    M = closedloop_scene.tool_placement(scene.robot, scene.q_deflected)
    assert np.allclose(M.translation, CONF1 + S * t[:3], atol=1e-12)
    R_ik = inverse_kinematics(params, CONF1 + S * t[:3]).R[0]
    assert np.abs(M.rotation - R_ik).max() < 1e-10
    # the gap between what the rigid ghost can show and the compliant twist is reported, not hidden
    assert np.allclose(scene.achieved_twist[:3], t[:3], atol=1e-15)
    assert not np.allclose(scene.achieved_twist[3:], t[3:], rtol=0.05)


def test_serial_stand_in_follows_the_whole_twist():
    """On a 6-dof serial robot (example-robot-data's UR5) position and orientation are both reached."""
    r = closedloop_scene.example_robot("ur5")
    q0 = pin.neutral(r.model)
    q0[1:5] = [-1.2, 1.5, -1.0, -1.5]
    tw = np.array([1e-4, -3e-4, 2e-5, 1e-4, -5e-5, 2e-4])
    sol = closedloop_scene.deflected_configuration(r, q0, tw, 50.0)
    assert np.allclose(closedloop_scene.achieved_twist(r, q0, sol.q, 50.0), tw, rtol=1e-8, atol=1e-14)


def test_default_scale_shows_a_few_percent(scene1):
    d = closedloop_scene.largest_displacement(scene1.robot, scene1.q_nominal, scene1.q_deflected)
    ratio = d / scene1.size
    assert 0.4 * closedloop_scene.DEFAULT_FRACTION < ratio <= closedloop_scene.DEFAULT_FRACTION
    assert f"x{scene1.scale:g}" in " ".join(scene1.label)


@settings(max_examples=50, deadline=None)
@given(st.floats(1e-9, 1e9))
def test_nice_floor(x):
    y = closedloop_scene.nice_floor(x)
    assert y <= x * (1 + 1e-12) and y > x / 2.5 * (1 - 1e-12)
    m = y / 10.0 ** np.floor(np.log10(y) + 1e-12)
    assert min(abs(m - c) for c in (1.0, 2.0, 5.0)) < 1e-9


def test_weights_at_the_centres_of_mass(spr3, scene1):
    """Weight arrows at G0 and G_i (Eq. 9 / Table 6 from the closed-form kinematics), pointing along g,
    with lengths in the ratio of the masses."""
    params = paper_params()
    m, g = params.mass, params.geometry
    kin = inverse_kinematics(params, CONF1)
    G0 = CONF1 + kin.R[0] @ (np.asarray(m.r_G0) - np.array([0.0, -g.d, g.e]))
    Gi = kin.A[0] - m.l_L * kin.s4[0] + m.t * kin.n[0]
    arrows = {a.name: a for a in scene1.arrows}
    weights = [a for n, a in arrows.items() if n.startswith("weight_")]
    assert len(weights) == 4
    origins = np.array([a.origin for a in weights])
    for G in Gi:
        assert np.linalg.norm(origins - G, axis=1).min() < 1e-9
    # the platform link carries m_P - 2 aux masses (urdf.py), its centre shifted by ~1e-5 m
    assert np.linalg.norm(origins - G0, axis=1).min() < 2e-5
    for a in weights:
        u = a.vector / np.linalg.norm(a.vector)
        assert np.allclose(u, [0.0, -1.0, 0.0], atol=1e-12)
    lengths = sorted(np.linalg.norm(a.vector) for a in weights)
    assert lengths[-1] / lengths[0] == pytest.approx(m.m_L / m.m_P, rel=1e-4)


def test_joint_deflection_hook(spr3):
    """A joint-space deflection along the closed-loop velocity map moves the tool by J_P dqa (first order)."""
    robot, m = spr3
    q0 = model_mod.assemble(m, CONF1)
    dqa = np.array([1e-6, -2e-6, 1.5e-6])
    dv = model_mod.velocity_map(m, q0) @ dqa
    sol = closedloop_scene.joint_deflection_configuration(robot, q0, dv, 10.0)
    assert sol.residuals[0] < 1e-12
    got = closedloop_scene.achieved_twist(robot, q0, sol.q, 10.0)
    want = model_mod.platform_jacobian(m, q0) @ dqa
    assert np.allclose(got, want, rtol=1e-3, atol=1e-12)


def test_cli_rejects_bad_input(capsys):
    assert main(["viz", "--pose", "0", "-0.2", "1.42", "--scale", "-1", "--html", "x.html"]) == 2
    assert "--scale" in capsys.readouterr().err
    assert main(["viz", "--pose", "0", "-0.2", "1.42"]) == 2  # neither --html nor --serve
    assert "one of the arguments --html --serve is required" in capsys.readouterr().err
    assert main(["viz", "--pose", "0", "0", "0", "--html", "x.html"]) == 2


# ----------------------------------------------------------------------------- real browser

needs_browser = pytest.mark.skipif(headless.missing() is not None, reason=f"headless browser: {headless.missing()}")


@pytest.fixture(scope="module")
def browser_ctx():
    """One headless Chromium for the module (Playwright's sync API allows one at a time)."""
    if headless.missing():
        pytest.skip(f"headless browser: {headless.missing()}")
    with headless.browser(1000, 700) as ctx:
        yield ctx


@pytest.fixture(scope="module")
def page1(tmp_path_factory, spr3, browser_ctx):
    """Configuration (1) exported by the CLI, opened in headless Chromium; records every request."""
    path = tmp_path_factory.mktemp("viz") / "conf1.html"
    assert main(["viz", "--pose", *map(str, CONF1), "--wrench", *map(str, CUTTING_WRENCH), "--html", str(path)]) == 0
    page = browser_ctx.new_page()
    urls: list[str] = []
    page.on("request", lambda req: urls.append(req.url))
    page.goto(path.as_uri())
    yield page, urls, spr3[0]
    page.close()


def _diff(a: bytes, b: bytes) -> float:
    """Fraction of pixels that differ by more than 8 (of 255) in some channel."""
    import io

    from PIL import Image

    x = np.asarray(Image.open(io.BytesIO(a)).convert("RGB"), int)
    y = np.asarray(Image.open(io.BytesIO(b)).convert("RGB"), int)
    return float((np.abs(x - y).max(axis=-1) > 8).mean())


@needs_browser
def test_page_holds_both_robots_and_needs_no_network(page1):
    page, urls, robot = page1
    n_vis = len(robot.visual_model.geometryObjects)
    n_moving = sum(g.parentJoint != 0 for g in robot.visual_model.geometryObjects)
    assert headless.wait_for_meshes(page, ["meshcat", "nominal"], n_vis) == n_vis
    assert headless.wait_for_meshes(page, ["meshcat", "deflected"], n_moving) == n_moving
    assert headless.wait_for_meshes(page, ["meshcat", "arrows"], 1) >= 2 * 4 + 3  # weights, force, moment, deflection
    assert headless.wait_for_meshes(page, ["meshcat", "cylinders"], 1) == 1
    assert page.evaluate(headless.COUNT_MESHES_JS, ["Cameras", "default", "rotated", "<object>", "label"]) == 1
    schemes = {re.match(r"^([a-z]+):", u).group(1) for u in urls}
    assert schemes <= {"file", "data", "blob"}, urls


@needs_browser
def test_screenshots_show_both_robots(page1):
    page, _, robot = page1
    headless.wait_for_meshes(page, ["meshcat", "deflected"], 1)
    base = headless.screenshot(page)
    for node in ("nominal", "deflected"):
        page.evaluate(headless.SET_VISIBLE_JS, [["meshcat", node], False])
        hidden = headless.screenshot(page)
        page.evaluate(headless.SET_VISIBLE_JS, [["meshcat", node], True])
        assert _diff(base, hidden) > 0.01, node  # > 1 % of the pixels change
    assert _diff(base, headless.screenshot(page)) == 0.0  # re-showing restores the picture
    # not blank: hiding everything under /meshcat changes a large part of the picture
    page.evaluate(headless.SET_VISIBLE_JS, [["meshcat"], False])
    empty = headless.screenshot(page)
    page.evaluate(headless.SET_VISIBLE_JS, [["meshcat"], True])
    assert _diff(base, empty) > 0.05


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@needs_browser
def test_live_server_serves_the_scene_and_leaves_nothing_behind(browser_ctx):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "spr3pin", "viz", "--pose", *map(str, CONF1), "--serve"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    server_pid = None
    try:
        # the timeouts here guard against a hang, they do not time anything: generous for a loaded machine
        ready, _, _ = select.select([proc.stdout], [], [], 300)
        assert ready, "no URL printed within 300 s"
        line = proc.stdout.readline()
        m = re.search(r"pid (\d+)\) at (http://127\.0\.0\.1:\d+/\S*)", line)
        assert m, line
        server_pid, url = int(m.group(1)), m.group(2)
        assert _pid_alive(server_pid)
        with urllib.request.urlopen(url, timeout=120) as resp:
            assert resp.status == 200 and "meshcat" in resp.read().decode("utf-8", "replace").lower()
        page = browser_ctx.new_page()
        page.goto(url)
        assert headless.wait_for_meshes(page, ["meshcat", "deflected"], 1) >= 1  # the scene came over the websocket
        page.close()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=120) == 0
        assert "stopped" in proc.stderr.read()
        assert not _pid_alive(server_pid)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if server_pid and _pid_alive(server_pid):
            os.kill(server_pid, signal.SIGKILL)

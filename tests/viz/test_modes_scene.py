"""``spr3pin viz --mode K``: the animated mode shape, its configurations, and the page in a real browser."""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from spr3pin.cli import main
from spr3pin.closedloop.constraints import closure_residual
from spr3pin.spr3.modes import lumped_modes
from spr3pin.spr3.params import paper_params
from spr3pin.viz import headless
from spr3pin.viz import scene as spr3_viz

CONF1 = np.array([0.0, -0.2, 1.42])


@pytest.fixture(scope="module")
def mode2():
    return spr3_viz.mode_scene(paper_params(), CONF1, 2)


def test_animation_is_one_period_of_the_mode(mode2):
    s = mode2
    assert len(s.animation) == spr3_viz.MODE_FRAMES and s.fps == spr3_viz.MODE_FRAMES
    model, cons = s.robot.model, s.robot.constraints
    data = model.createData()
    for q in s.animation:
        assert np.abs(closure_residual(model, data, q, cons)).max() < 1e-10
    assert np.allclose(s.animation[0], s.q_nominal, atol=1e-14)
    quarter = spr3_viz.MODE_FRAMES // 4
    assert np.allclose(s.animation[quarter], s.q_deflected, atol=1e-12)  # sin = 1: the peak
    md = lumped_modes(paper_params(), CONF1.reshape(1, 3), None).modes
    assert np.array_equal(s.twist, md.twist[0, :, 1])
    assert f"{md.frequency[0, 1]:.3f} Hz" in s.label[0]


def test_small_scale_shows_the_modal_twist():
    s = spr3_viz.mode_scene(paper_params(), CONF1, 1, scale=1e-4)
    assert np.allclose(s.achieved_twist, s.twist, rtol=1e-3, atol=1e-3 * np.abs(s.twist).max())


def test_bad_mode_is_refused(capsys):
    assert main(["viz", "--pose", *map(str, CONF1), "--mode", "7", "--html", "x.html"]) == 2
    assert "modes 1 to 6" in capsys.readouterr().err
    assert main(["viz", "--pose", *map(str, CONF1), "--mode", "1", "--ghost", "rigid", "--html", "x.html"]) == 2
    assert "--mode" in capsys.readouterr().err


def _diff(a: bytes, b: bytes) -> float:
    from PIL import Image

    x = np.asarray(Image.open(io.BytesIO(a)).convert("RGB"), int)
    y = np.asarray(Image.open(io.BytesIO(b)).convert("RGB"), int)
    return float((np.abs(x - y).max(axis=-1) > 8).mean())


ANIMATOR_JS = "() => ({actions: viewer.animator.actions.length, duration: viewer.animator.duration, playing: viewer.animator.playing})"


@pytest.mark.skipif(headless.missing() is not None, reason=f"headless browser: {headless.missing()}")
def test_exported_page_plays_the_mode(tmp_path):
    path = tmp_path / "mode1.html"
    assert main(["viz", "--pose", *map(str, CONF1), "--mode", "1", "--html", str(path)]) == 0
    with headless.browser(900, 650) as ctx:
        page = ctx.new_page()
        page.goto(path.as_uri())
        n = headless.wait_for_meshes(page, ["meshcat", "deflected"], 1)
        assert n > 10
        page.wait_for_function("() => viewer.animator.actions.length > 0", timeout=30_000)
        anim = page.evaluate(ANIMATOR_JS)
        assert anim["actions"] >= n and anim["playing"]
        assert anim["duration"] == pytest.approx(1.0)  # one period per second: (frames + 1 keyframes) / fps
        a = headless.screenshot(page)
        time.sleep(0.3)
        b = headless.screenshot(page)
        assert _diff(a, b) > 1e-3  # the ghost moves
        page.evaluate(headless.SET_VISIBLE_JS, [["meshcat", "deflected"], False])
        c = headless.screenshot(page)
        time.sleep(0.3)
        d = headless.screenshot(page)
        assert _diff(c, d) == 0.0  # and nothing else does


def test_the_mode_page_has_no_load_labels_or_arrows():
    """A mode shape is a free vibration: no weights, forces or arrow scales on its page (issue 22)."""
    s = spr3_viz.mode_scene(paper_params(), CONF1, 2)
    text = "\n".join(s.label)
    for words in ("weights", "kN", "force", "deflection of P"):
        assert words not in text
    assert "mode shape at P" in text
    assert [a.name for a in s.arrows] == ["deflection"]

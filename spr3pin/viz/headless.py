"""Headless rendering of a Meshcat page in a real browser (Debian ``chromium`` driven by Playwright).

Optional: needs ``pip install playwright`` (the ``test`` extra) and a Chromium binary; Playwright's own
browser download is never used. WebGL runs on SwiftShader (software), so no GPU is needed.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from playwright.sync_api import BrowserContext

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "COUNT_MESHES_JS", "SET_VISIBLE_JS", "TIMEOUT_MS", "browser", "missing", "page_png", "screenshot", "settle", "wait_for_meshes"]

#: Every wait on the browser (Playwright's default for navigation, screenshots, wait_for_function) in ms: a guard
#: against a hang, not a speed requirement, so that a loaded machine (software WebGL on one busy core) gets through.
TIMEOUT_MS = 120_000
#: Where Debian's ``apt-get install chromium`` puts the browser.
CHROMIUM = "/usr/bin/chromium"
#: Flags that make WebGL work headless as root (without ``--enable-unsafe-swiftshader`` the page is white).
CHROMIUM_ARGS = (
    "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--no-first-run",
)

#: JavaScript: number of meshes under a meshcat path (list of names), or -1 if the path is not there.
COUNT_MESHES_JS = """(path) => {
  if (typeof viewer === 'undefined' || !viewer.scene_tree) return -1;
  let node = viewer.scene_tree;
  for (const name of path) { node = node.children[name]; if (!node) return -1; }
  let n = 0; node.object.traverse(o => { if (o.isMesh) n++; }); return n;
}"""

#: JavaScript: show or hide a meshcat path and re-render.
SET_VISIBLE_JS = """([path, visible]) => { viewer.set_property(path, 'visible', visible); viewer.set_dirty(); }"""


def missing() -> str | None:
    """Why headless rendering is unavailable (None if it is available)."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install playwright; never 'playwright install')"
    if not shutil.which(CHROMIUM):
        return f"no Chromium at {CHROMIUM} (apt-get install -y chromium)"
    return None


@contextlib.contextmanager
def browser(width: int = 1200, height: int = 900) -> Iterator[BrowserContext]:
    """A Playwright persistent browser context on Debian's Chromium in a fresh profile directory."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="spr3pin-chromium-") as profile, sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=list(CHROMIUM_ARGS),
            viewport={"width": width, "height": height},
        )
        ctx.set_default_timeout(TIMEOUT_MS)
        try:
            yield ctx
        finally:
            ctx.close()


def wait_for_meshes(page, path: list[str], expected: int, timeout_ms: float = TIMEOUT_MS) -> int:
    """Wait until the meshcat node ``path`` holds at least ``expected`` meshes; return the count."""
    page.wait_for_function(f"(path) => ({COUNT_MESHES_JS})(path) >= {int(expected)}", arg=path, timeout=timeout_ms)
    return int(page.evaluate(COUNT_MESHES_JS, path))


def settle(page, frames: int = 3) -> None:
    """Let the viewer draw a few animation frames (after a scene change, before a screenshot)."""
    page.evaluate(f"() => new Promise(r => {{ let k = {frames}; const f = () => (--k > 0 ? requestAnimationFrame(f) : r()); requestAnimationFrame(f); }})")


def screenshot(page, path: str | None = None) -> bytes:
    """A PNG screenshot of the page after the scene has settled (textures loaded, frames drawn)."""
    settle(page)
    return page.screenshot(path=path)


def page_png(html: str | Path, width: int = 1200, height: int = 800) -> bytes:
    """A PNG of an exported scene page (the deflected ghost drawn, the controls hidden)."""
    with browser(width, height) as ctx:
        page = ctx.new_page()
        page.goto(Path(html).resolve().as_uri())
        wait_for_meshes(page, ["meshcat", "deflected"], 1)
        settle(page, 10)
        page.evaluate("() => { document.querySelectorAll('.dg').forEach(g => g.style.display = 'none'); }")  # hide the controls
        return screenshot(page)

"""The API reference (mkdocs.yml, docs/api/) builds from the docstrings with warnings as errors
(``mkdocs build --strict``): a docstring griffe cannot read, an object that does not resolve or a broken link
fails here. The build takes ~7 s (`mkdocs build --strict -d /tmp/site`, 2 shared cores)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_api_reference_builds_strict(tmp_path):
    pytest.importorskip("mkdocs", reason="mkdocs is not installed (the docs and test extras)")
    pytest.importorskip("mkdocstrings_handlers.python", reason="mkdocstrings-python is not installed (the docs and test extras)")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert not re.search(r"^WARNING", res.stderr, re.MULTILINE), res.stderr[-3000:]
    # the reference holds the documented objects, not empty pages
    page = (tmp_path / "site" / "api" / "spr3pin" / "index.html").read_text(encoding="utf-8")
    assert {'id="spr3pin.load"', 'id="spr3pin.load_mujoco"', 'id="spr3pin.machines"'} <= set(re.findall(r'id="spr3pin\.[a-z_.]+"', page))
    closedloop = (tmp_path / "site" / "api" / "closedloop" / "index.html").read_text(encoding="utf-8")
    assert 'id="spr3pin.closedloop.machine"' in closedloop


def test_every_api_page_is_in_the_nav():
    yml = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs" / "api").glob("*.md"))
    assert pages and all(p in yml for p in pages)
    assert all(f"{p.name}" in yml for p in (ROOT / "docs").glob("*.md")), "a page of docs/ missing from the nav of mkdocs.yml"

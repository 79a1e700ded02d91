"""ruff and mypy on spr3pin/ with the configuration of pyproject.toml ([tool.ruff], [tool.mypy]); CI runs them
through this test (ruff and mypy are in the test extra)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> list[str]:
    exe = Path(sys.executable).with_name(name)
    if exe.is_file():
        return [str(exe)]
    found = shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (pip install {name}; it is in the test extra)")
    return [found]


def test_ruff_is_clean_on_the_package():
    res = subprocess.run([*_tool("ruff"), "check", "spr3pin"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]


def test_mypy_is_clean_on_the_package():
    res = subprocess.run([*_tool("mypy"), "--no-incremental", "spr3pin"], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]

"""ruff and mypy on spr3pin/ with the configuration of pyproject.toml ([tool.ruff], [tool.mypy]); CI runs them
through this test (ruff and mypy are in the test extra). The verdict is that of the versions constraints.txt pins:
another version (a newer release finds other things) fails here with the command that installs the pinned one."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .test_constraints import pins

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> list[str]:
    exe = Path(sys.executable).with_name(name)
    if exe.is_file():
        return [str(exe)]
    found = shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (pip install {name}; it is in the test extra)")
    return [found]


def _pinned(name: str) -> list[str]:
    """The tool, after checking that it is the version constraints.txt pins (``NAME --version`` prints
    ``NAME X.Y.Z ...``)."""
    exe = _tool(name)
    res = subprocess.run([*exe, "--version"], capture_output=True, text=True, timeout=300)
    version = res.stdout.split()[1] if res.stdout.split()[:1] == [name] else res.stdout.strip()
    pinned = pins()[name]
    assert version == pinned, (f"{exe[0]} is {name} {version}; the suite's lint verdict is that of {name} {pinned}: "
                               f"pip install -c constraints.txt {name}=={pinned}")
    return exe


def test_ruff_is_clean_on_the_package():
    res = subprocess.run([*_pinned("ruff"), "check", "spr3pin"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]


def test_mypy_is_clean_on_the_package():
    res = subprocess.run([*_pinned("mypy"), "--no-incremental", "spr3pin"], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]

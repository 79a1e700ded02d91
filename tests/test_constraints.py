"""constraints.txt pins the suite's environment: exact versions (``name==version``), the lint tools among them,
every dependency pyproject.toml names for the test command's extras, and both the README's test command and
.ci/run install with it (the two commands are one: tests/test_readme.py)."""

from __future__ import annotations

import re
from pathlib import Path

import tomllib
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([0-9][A-Za-z0-9.+!-]*)$")


def pins() -> dict[str, str]:
    """{canonical name: version} of constraints.txt; every line that is not a comment is an exact pin."""
    out: dict[str, str] = {}
    for n, line in enumerate((ROOT / "constraints.txt").read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        m = PIN.match(line)
        assert m, f"constraints.txt:{n}: {line!r} is not an exact pin name==version"
        name = canonicalize_name(m.group(1))
        assert name not in out, f"constraints.txt:{n}: {name} pinned twice"
        out[name] = m.group(2)
    return out


def test_the_lint_tools_are_pinned_exactly():
    p = pins()
    assert {"ruff", "mypy", "mypy-extensions", "numpy"} <= set(p)  # numpy: its stubs are what mypy checks against
    assert not [n for n in p if n.startswith("types-")], "stub packages: pin them (none are used today)"


def test_every_dependency_of_the_test_command_is_pinned():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    wanted = [*project["dependencies"], *(r for e in ("test", "fe", "dask") for r in project["optional-dependencies"][e])]
    env = {"python_version": "3.11", "extra": ""}
    names = {canonicalize_name(r.name) for r in map(Requirement, wanted) if r.marker is None or r.marker.evaluate(env)}
    missing = sorted(names - set(pins()))
    assert not missing, f"not in constraints.txt: {missing} (python scripts/lock.py --write in the test venv)"


def test_the_test_command_installs_with_the_constraints():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    command = re.findall(r"```sh\n(.+?)\n```", readme)[1]
    assert "pip install -q -c constraints.txt -e " in command
    assert (ROOT / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1] == command

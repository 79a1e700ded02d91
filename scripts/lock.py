"""Write constraints.txt: the exact version of every package that the README's test command installs
(spr3pin with the extras test, fe and dask, and everything those require), read from the running environment.

    python scripts/lock.py            # print the file
    python scripts/lock.py --write    # replace constraints.txt at the top of the repository

Run it in a venv made by the README's test command after a deliberate upgrade (e.g. ``pip install -U mypy``
there), then run the whole suite and commit constraints.txt with the fixes the new versions need: the suite's
verdict (ruff and mypy's findings, the numbers of numpy, scipy and Pinocchio, hypothesis's examples) is that
of these versions, on a fresh machine today and next month alike.
"""

from __future__ import annotations

import argparse
import platform
import sys
from importlib import metadata
from pathlib import Path

import tomllib
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ("test", "fe", "dask")
HEADER = """\
# The exact versions the suite's verdict is taken with: every package `pip install -c constraints.txt -e ".[test,fe,dask]"`
# installs (the README's test command, and .ci/run: the same command). Upgrading a pin is a deliberate commit:
# upgrade in that venv, `python scripts/lock.py --write`, run the whole suite, commit the file with the fixes.
# Resolved on CPython {python} ({system} {machine}); another Python may need its own resolution (scripts/lock.py).
"""


def _requires(name: str) -> list[str]:
    """The requirement lines of a distribution; the project's own from this checkout's pyproject.toml (the
    installed metadata may be older than the checkout), in the metadata's ``; extra == "x"`` form."""
    if name != "spr3pin":
        return list(metadata.distribution(name).requires or [])
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    lines = list(project["dependencies"])
    for extra, reqs in project["optional-dependencies"].items():
        for r in reqs:
            req = Requirement(r)
            marker = f'({req.marker}) and extra == "{extra}"' if req.marker else f'extra == "{extra}"'
            lines.append(f"{str(req).split(';')[0]}; {marker}")
    return lines


def closure(root: str = "spr3pin", extras: tuple[str, ...] = EXTRAS) -> dict[str, str]:
    """{distribution name: installed version} of ``root``'s requirements with ``extras``, transitively, with the
    markers evaluated for this interpreter (the project itself left out)."""
    env = default_environment()
    seen: dict[str, str] = {}
    todo: list[tuple[str, tuple[str, ...]]] = [(root, extras)]
    visited: set[tuple[str, tuple[str, ...]]] = set()
    while todo:
        name, wanted = todo.pop()
        if (canonicalize_name(name), wanted) in visited:
            continue
        visited.add((canonicalize_name(name), wanted))
        for line in _requires(name):
            req = Requirement(line)
            if req.marker is None or any(req.marker.evaluate({**env, "extra": e}) for e in ("", *wanted)):
                seen[metadata.distribution(req.name).metadata["Name"]] = metadata.version(req.name)
                todo.append((req.name, tuple(sorted(req.extras))))
    seen.pop(metadata.distribution(root).metadata["Name"], None)
    return seen


def text() -> str:
    pins = closure()
    head = HEADER.format(python=platform.python_version(), system=platform.system(), machine=platform.machine())
    return head + "".join(f"{name}=={pins[name]}\n" for name in sorted(pins, key=str.lower))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace constraints.txt")
    args = ap.parse_args()
    if args.write:
        (ROOT / "constraints.txt").write_text(text(), encoding="utf-8")
    else:
        sys.stdout.write(text())
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The package fits its ecosystem: its runtime dependencies are what it imports at module level, the optional
imports are in extras, and the citation file names the software (at the package's version) and the paper."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import yaml

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "spr3pin"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: import name -> distribution name, where they differ
DIST = {"pinocchio": "pin", "yaml": "pyyaml", "tomli": "tomli", "tomli_w": "tomli-w", "openseespy": "openseespy", "distributed": "dask",
        "playwright": "playwright", "zmq": "meshcat", "PIL": "pillow"}  # zmq (pyzmq) comes with meshcat, whose server it talks to


def _dist(req: str) -> str:
    return re.split(r"[<>=!~;\[ ]", req, maxsplit=1)[0].strip().lower()


def _imports() -> tuple[set[str], set[str]]:
    """(top-level third-party imports at module level, those inside functions) of the package."""
    stdlib = set(sys.stdlib_module_names)
    top, lazy = set(), set()
    for path in PKG.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        def type_checking(node: ast.If) -> bool:  # `if TYPE_CHECKING:` imports are for the type checker only
            return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"

        module_level = {id(n) for n in tree.body} | {id(n) for node in tree.body if isinstance(node, ast.If)
                                                      and not type_checking(node) for n in node.body + node.orelse}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module.split(".")[0]]
            else:
                continue
            names = [n for n in names if n not in stdlib and n not in ("spr3pin", "__future__")]
            (top if id(node) in module_level else lazy).update(names)
    return top, lazy


def test_runtime_dependencies_are_what_the_package_imports():
    top, lazy = _imports()
    deps = {_dist(r) for r in PYPROJECT["project"]["dependencies"]}
    needed = {DIST.get(n, n) for n in top}
    assert needed <= deps, f"imported at module level but not a dependency: {sorted(needed - deps)}"
    unused = deps - needed - {DIST.get(n, n) for n in lazy}
    assert not unused, f"dependencies the package never imports: {sorted(unused)}"
    assert "example-robot-data" not in deps and "yourdfpy" not in deps


def test_optional_imports_are_in_extras():
    top, lazy = _imports()
    extras = {_dist(r) for reqs in PYPROJECT["project"]["optional-dependencies"].values() for r in reqs}
    deps = {_dist(r) for r in PYPROJECT["project"]["dependencies"]}
    missing = {DIST.get(n, n) for n in lazy - top} - deps - extras
    assert not missing, f"imported lazily but in no extra: {sorted(missing)}"
    test = {_dist(r) for r in PYPROJECT["project"]["optional-dependencies"]["test"]}
    assert {"mujoco", "pybullet", "yourdfpy", "example-robot-data", "nbclient"} <= test


def test_metadata_licence_and_citation():
    project = PYPROJECT["project"]
    assert project["license"] == {"text": "BSD-3-Clause"} and "BSD 3-Clause License" in (ROOT / "LICENSE").read_text()
    assert project["authors"] and any(c.startswith("License :: OSI Approved :: BSD") for c in project["classifiers"])
    assert (PKG / "py.typed").is_file()
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software" and cff["authors"]
    assert str(cff["version"]) == project["version"] and cff["license"] == "BSD-3-Clause"
    (paper,) = cff["references"]
    assert paper["journal"] == "Mechanism and Machine Theory" and paper["volume"] == 84 and paper["year"] == 2015
    assert [a["family-names"] for a in paper["authors"]] == ["Wang", "Liu", "Huang", "Chetwynd"]

"""The layer rules of docs/design.md, checked on every import statement of the package (lazy ones too).

* ``spr3pin.closedloop`` (generic) imports nothing of spr3pin but ``errors``, ``io`` and itself;
* ``spr3pin.spr3`` (the machine) never imports the paper's closed form, the FE model, the studies, viz,
  the registry or the CLI;
* nothing outside ``spr3pin.cli`` (and ``__main__``) imports the CLI;
* no private name (leading underscore) of one spr3pin module is imported by another.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "spr3pin"


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(absolute module, imported names, line) of every spr3pin import in the file."""
    mod = module_name(path)
    pkg = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "spr3pin":
                continue
            names = [a.name for a in node.names]
            if node.module is None or target == "spr3pin":  # from . import x: x may be a module
                for n in names:
                    out.append((f"{target}.{n}", [], node.lineno))
            else:
                out.append((target, names, node.lineno))
        elif isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names if a.name.split(".")[0] == "spr3pin"]
    return out


FILES = sorted(PKG.rglob("*.py"))


def under(mod: str, prefix: str) -> bool:
    return mod == prefix or mod.startswith(prefix + ".")


@pytest.mark.parametrize("path", FILES, ids=lambda p: module_name(p))
def test_layer_rules(path: Path) -> None:
    mod = module_name(path)
    for target, names, line in imports(path):
        where = f"{path.relative_to(PKG.parent)}:{line} imports {target}"
        if under(mod, "spr3pin.closedloop"):
            assert any(under(target, p) for p in ("spr3pin.closedloop", "spr3pin.errors", "spr3pin.io")), where
        if under(mod, "spr3pin.spr3"):
            for banned in ("spr3pin.paper", "spr3pin.fe", "spr3pin.studies", "spr3pin.viz", "spr3pin.registry", "spr3pin.cli"):
                assert not under(target, banned), where
        if not (under(mod, "spr3pin.cli") or mod == "spr3pin.__main__"):
            assert not under(target, "spr3pin.cli"), where
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        assert not private, f"{where}: private names {private}"


def test_every_module_is_seen() -> None:
    """The walk covers the layers (a moved folder must not silently escape the rules)."""
    seen = {module_name(p).split(".")[1] for p in FILES if "." in module_name(p)}
    assert {"closedloop", "spr3", "paper", "fe", "studies", "viz", "cli"} <= seen
    assert any(imports(p) for p in FILES if under(module_name(p), "spr3pin.closedloop"))

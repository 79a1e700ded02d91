"""The documents the command's messages and help name are ones a wheel user has: spr3pin/data/docs/NAME.md
(a link to docs/ in the repository, package data in the wheel); no message sends to a bare docs/ path."""

from __future__ import annotations

import re
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "spr3pin"
USER_FACING = [*sorted((PKG / "cli").glob("*.py")), PKG / "registry.py"]


def _strings(path: Path) -> str:
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body and isinstance(n.body[0], ast.Expr)}
    return "\n".join(n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
                     and id(n) not in docstrings)


def test_named_documents_ship_with_the_package():
    named = set()
    for path in USER_FACING:
        text = _strings(path)
        named |= set(re.findall(r"spr3pin/data/docs/([\w.]+\.md)", text))
        assert not re.search(r"(?<!data/)docs/\w+\.md", text), f"{path.name} names a docs/ path a wheel user lacks"
        assert "see README" not in text, path.name
    assert named  # the messages do name documents
    for name in named:
        assert (PKG / "data" / "docs" / name).is_file(), name

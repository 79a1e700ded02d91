"""The one helper of the tests that run a command with ``--json``: its record, and numbers as argv strings."""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

from spr3pin import cli


def run_json(capsys: Any, *argv: str) -> Any:
    """``spr3pin ARGV --json``'s record; the command must exit 0 (its stderr is the failure message)."""
    code = cli.main([*argv, "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return json.loads(cap.out)


def nums(v: Iterable[float]) -> list[str]:
    """Numbers as command-line arguments, to full precision."""
    return [repr(float(x)) for x in v]

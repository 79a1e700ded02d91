"""The one progress bar (spr3pin.io.progress): drawn on a terminal only, never into a redirected stderr; and no
other module of the package calls tqdm itself."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from spr3pin.io import progress

PKG = Path(__file__).resolve().parents[1] / "spr3pin"


class _Stream(io.StringIO):
    def __init__(self, tty: bool) -> None:
        super().__init__()
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty


@pytest.mark.parametrize(("tty", "enabled", "drawn"), [(True, True, True), (False, True, False), (True, False, False)])
def test_bar_only_on_a_terminal(monkeypatch, tty, enabled, drawn):
    stream = _Stream(tty)
    monkeypatch.setattr(sys, "stderr", stream)
    assert list(progress(range(5), desc="work", enabled=enabled)) == list(range(5))
    assert ("work" in stream.getvalue()) is drawn
    with progress(total=3, desc="total", enabled=enabled) as bar:
        bar.update(3)
    assert ("total" in stream.getvalue()) is drawn


def test_no_module_calls_tqdm_itself():
    users = [p.relative_to(PKG) for p in PKG.rglob("*.py") if "tqdm" in p.read_text(encoding="utf-8") and p.name != "io.py"]
    assert users == []

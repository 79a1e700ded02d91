"""The one loader of a script of scripts/ as a module, for the tests that check what a script writes or
computes (scripts/ is not a package)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def load_script(name: str) -> ModuleType:
    """scripts/NAME.py, executed as a module named NAME, with scripts/ on the path as ``python scripts/NAME.py``
    has it (the scripts import their helpers, e.g. ``_docblock``, from there)."""
    if str(SCRIPTS) not in sys.path:
        sys.path.append(str(SCRIPTS))
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None, name
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses of the script look their module up there
    spec.loader.exec_module(mod)
    return mod

"""The generated files the repository commits, their generators, and how the suite compares a committed file
with its regenerated text: as numbers (spr3pin.numtext), never as text, since the last digits of a float
depend on the CPU and the BLAS kernel (issue 19).

Per file:

* ``.urdf``, ``.xml`` (MJCF), ``.yaml``: written to 12 significant digits (spr3pin.closedloop.writers):
  ``digits=12``, a value at a rounding boundary may come out one unit of the 12th digit apart;
* ``.toml`` (springs files, written by tomli-w, an array one element per line): full precision (``repr``), rtol
  1e-12 of the entry's scale (a line is one TOML entry, its array's lines joined: spr3pin.numtext.entries);
  the ``gravity_rest`` lines are a least-squares fit's coefficients (spr3pin.spr3.routes.selfweight.sag_polynomial),
  determined to cond(A) eps of their line's scale (selfweight.sag_fit_condition): cond(A) = 9.1e5 for the
  paper's parameters, so cond(A) eps = 2.0e-10; their rtol is 10 cond(A) eps (the sags fitted carry a few eps
  of round-off of their own), ~2e-9; scripts/numtext_kernels.py measured 3.6e-14 between the kernels (SkylakeX,
  Haswell, Sandybridge, Prescott; every other line of every file identical), and a change of the limbs' mass
  by a fraction f moves them by f (the sag is proportional to the weight).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from types import ModuleType

import numpy as np
import tomllib

from spr3pin.numtext import difference
from spr3pin.spr3 import description as D
from spr3pin.spr3 import robot as U
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes.selfweight import sag_fit_condition

from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
HYBRID5 = ROOT / "machines" / "hybrid5"
#: the generated files and the command that regenerates each
FILES = {"spr3pin/data": "spr3pin urdf --out urdf", "machines/hybrid5": "python scripts/make_hybrid5.py",
         "machines/stewart": "python scripts/make_stewart.py", "machines/spr3_lumped": "python scripts/make_spr3_lumped.py"}
STEWART = ROOT / "machines" / "stewart"
SPR3_LUMPED = ROOT / "machines" / "spr3_lumped"


def make_hybrid5() -> ModuleType:
    """scripts/make_hybrid5.py as a module."""
    return load_script("make_hybrid5")


def generated_texts() -> dict[Path, str]:
    """{committed path: the text its generator writes today} for every generated file of FILES."""
    p = paper_params()
    out = {D.directory() / name: text for name, text in U.files(p).items()}
    head = tomllib.loads((HYBRID5 / "head.toml").read_text(encoding="utf-8"))
    mod = make_hybrid5()
    out.update({HYBRID5 / name: text for name, text in mod.files(p, head).items()})
    out.update({HYBRID5 / "component_conf1" / name: text for name, text in mod.component_files(p, head).items()})
    data = tomllib.loads((STEWART / "geometry.toml").read_text(encoding="utf-8"))
    out.update({STEWART / name: text for name, text in load_script("make_stewart").files(data).items()})
    out.update({SPR3_LUMPED / name: text for name, text in load_script("make_spr3_lumped").texts().items()})
    return out


@cache
def fit_rtol() -> float:
    """rtol of the fitted gravity_rest lines: 10 cond(A) eps (module docstring)."""
    return 10 * sag_fit_condition(paper_params()) * float(np.finfo(float).eps)


def same_numbers(actual: str, committed: str, path: Path) -> str | None:
    """None if the regenerated ``actual`` is the committed file's text up to its numbers' last digits (the
    file's tolerance of the module docstring); else the first difference and the command to rerun."""
    digits = None if path.suffix == ".toml" else 12
    try:
        name = str(path.relative_to(ROOT))
    except ValueError:
        name = str(path)
    msg = difference(actual, committed, name=name, digits=digits, rtols={"gravity_rest": fit_rtol()}, toml=path.suffix == ".toml")
    if msg is None:
        return None
    rerun = next((c for d, c in FILES.items() if name.startswith(d)), "its generator")
    return f"{msg}\nrerun `{rerun}` if the change is meant"

"""Write the shipped machine "spr3_lumped" into machines/spr3_lumped/: the 3-SPR of the paper's parameters with
the lumped route's virtual y_4 joints and its lumped springs (the files `spr3pin urdf --with-springs` writes:
spr3_lumped.urdf, .closures.yaml, .springs.toml and the MJCF springs twin spr3_lumped.xml at configuration (1)).

    python scripts/make_spr3_lumped.py [--out DIR]

machines/ is package data (spr3pin/data/machines is a link to it): spr3pin.load("spr3_lumped") and
`--robot spr3_lumped` read these files; tests/test_robots.py checks they are what the generators write.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from spr3pin.io import write_text_atomic
from spr3pin.spr3 import machine_files, springtwin

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "machines" / "spr3_lumped"


def texts() -> dict[str, str]:
    """{file name: text} of the shipped machine (the paper's parameters, the twin at configuration (1))."""
    out = machine_files.files(None)
    out.update(springtwin.files(None, None))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"output folder (default {OUT.relative_to(ROOT)})")
    args = ap.parse_args(argv)
    for name, text in texts().items():
        print(write_text_atomic(args.out / name, text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

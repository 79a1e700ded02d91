"""Write NAME.srdf of every shipped machine (spr3pin/data/spr3.srdf, machines/NAME/NAME.srdf): the collision
pairs that may touch (spr3pin.closedloop.collisions.srdf_text: links joined by a joint, and links in contact
at the assembled reference configuration q0), so that addAllCollisionPairs + removeCollisionPairs leaves no
pair in collision at q0. spr3pin.load(name) reads it; tests/test_robots.py checks the files are this script's.

    python scripts/make_srdf.py [NAME ...]

Run it after a generator (scripts/make_hybrid5.py, make_stewart.py, make_spr3_lumped.py, `spr3pin urdf`).
"""

from __future__ import annotations

import argparse

import spr3pin
from spr3pin import robots
from spr3pin.closedloop.collisions import srdf_text
from spr3pin.io import write_text_atomic


def text(name: str) -> str:
    """The SRDF of the shipped machine ``name``."""
    r = spr3pin.load(name)
    urdf = (robots.machine_path(name) / f"{name}.urdf").read_text(encoding="utf-8")
    return srdf_text(name, r.model, urdf, r.q0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=spr3pin.machines(), help="machines (default: all)")
    for name in ap.parse_args(argv).names:
        print(write_text_atomic(robots.srdf_path(name), text(name)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
